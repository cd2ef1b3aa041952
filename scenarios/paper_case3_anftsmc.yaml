# Paper, Section 4, case 3: disturbance (44), ANFTSMC with the printed gains.
# The paper prints no initial condition; (1, 1, atan(0.5)) is ours (docs/reproduction.md uses several).
name: paper_case3_anftsmc
description: "paper case 3 (44), ANFTSMC (40)-(41), printed gains, K2 = 1 (not printed)"
plant: ideal
duration: 12.0
control_dt: 1.0e-4
initial: {x: 1.0, y: 1.0, theta: 0.4636476}
controller: {name: anftsmc, preset: paper}
disturbance: {preset: case3}
