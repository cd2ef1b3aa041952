# Case 1 on the unicycle kinematics (7) driven through the inverse of (8): D0 also perturbs dy/dt.
name: unicycle_case1_anftsmc
description: "case 1 (42) on the unicycle model (7), ANFTSMC"
plant: ideal
duration: 12.0
control_dt: 1.0e-4
initial: {x: 1.0, y: 1.0, theta: 0.4636476}
controller: {name: anftsmc, preset: paper}
disturbance: {preset: case1}
ideal: {model: unicycle}
