# Base scenario of the robustness Monte Carlo: the physics preset from a gentle start on the
# MuJoCo robot, with a sine on D0 and D1 whose amplitude and phase the sweep draws.
name: robustness_base
plant: mujoco
duration: 20.0
control_dt: 1.0e-3
initial: {x: 1.0, y: 0.5, theta: 0.0}
controller: {name: anftsmc, preset: physics}
disturbance:
  D0: [{type: sin, amplitude: 0.02, frequency: 1.0, phase: 0.0}]
  D1: [{type: sin, amplitude: 0.05, frequency: 1.0, phase: 0.0}]
