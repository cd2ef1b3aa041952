# written by ftctrl tune: the best trial of 34 complete trials on suite default (dev split), tasks robot_clean, robot_body_disturbance; dev score 0.1156.
# A scenario fragment (merge it into a scenario), or on the command line:
#   ftctrl run SCENARIO --set controller.name=anftsmc --set controller.preset=bench_tuned --set 'controller.gains={T1: 8.502449734576654, h1: 0.25706974377533376, h2: 0.9911719866258343, a: 1.7543441499620631, K2: 1.049072647293005, boundary_layer: 0.27142332013341386}'
# On the scored suite: ftctrl bench run anftsmc/bench_tuned --plugin best_preset.py
controller:
  name: anftsmc
  preset: bench_tuned
  gains:
    T1: 8.502449734576654
    h1: 0.25706974377533376
    h2: 0.9911719866258343
    a: 1.7543441499620631
    K2: 1.049072647293005
    boundary_layer: 0.27142332013341386
