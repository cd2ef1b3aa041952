# Paper, Section 4, case 3: disturbance (44), Defoort et al. 2016 (45)-(46) as printed.
name: paper_case3_defoort
description: "paper case 3 (44), Defoort et al. 2016 (45)-(46), printed gains"
plant: ideal
duration: 12.0
control_dt: 1.0e-4
initial: {x: 1.0, y: 1.0, theta: 0.4636476}
controller: {name: defoort2016, preset: paper}
disturbance: {preset: case3}
