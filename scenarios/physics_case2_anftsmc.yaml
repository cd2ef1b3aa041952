# Paper case 2 (43) on both plants: the ideal unicycle (7) and the MuJoCo warehouse_amr.
# Same controller object and settings on both; D0, D1 enter the physics as a chassis force and
# yaw torque (servo_inverse mapping, models/warehouse_amr/README.md).
name: physics_case2_anftsmc
description: "case 2 (43), ANFTSMC paper gains, ideal (unicycle) vs MuJoCo"
plant: both
duration: 12.0
control_dt: 1.0e-3
initial: {x: 1.0, y: 1.0, theta: 0.4636476}
controller: {name: anftsmc, preset: paper}
disturbance: {preset: case2}
ideal: {model: unicycle}
