# written by ftctrl tune: the best trial of 8 complete trials on suite default (dev split), tasks robot_clean, robot_body_disturbance; dev score 0.1560.
# A scenario fragment (merge it into a scenario), or on the command line:
#   ftctrl run SCENARIO --set controller.name=anftsmc --set controller.preset=physics --set 'controller.gains={T1: 8.55151020449742, h1: 4.163597226075319, h2: 0.055087349761003664, a: 1.5821899961194195, K2: 4.786800508662936, boundary_layer: 0.07133407671882765}'
# On the scored suite: ftctrl bench run anftsmc/bench_tuned --plugin best_preset.py
controller:
  name: anftsmc
  preset: physics
  gains:
    T1: 8.55151020449742
    h1: 4.163597226075319
    h2: 0.055087349761003664
    a: 1.5821899961194195
    K2: 4.786800508662936
    boundary_layer: 0.07133407671882765
