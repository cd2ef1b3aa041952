# Composable disturbance terms on top of a preset: a step, a phase-shifted sine and held noise.
name: composed_disturbance
description: "case 2 plus a 0.2 step on D1 at 6 s, a phase-shifted sine and seeded noise on D0"
plant: ideal
duration: 12.0
control_dt: 1.0e-4
initial: {x: 5.0, y: 5.0, theta: 0.8}
controller: {name: anftsmc, preset: paper}
disturbance:
  preset: case2
  D0:
    - {type: sin, amplitude: 0.1, frequency: 3.0, phase: 1.5708}
    - {type: noise, std: 0.05, hold: 0.01, seed: 7}
  D1:
    - {type: step, amplitude: 0.2, start: 6.0}
metrics: {tolerance: 0.01}
