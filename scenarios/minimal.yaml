# The smallest complete scenario: every other key takes its documented default (ftctrl keys).
name: minimal
plant: ideal
duration: 12.0
control_dt: 1.0e-4
initial: {x: 1.0, y: 1.0, theta: 0.4636476}
controller: {name: anftsmc, preset: paper, gains: {K2: 1.0}}
disturbance: {preset: case1}
