# A slippery floor: wheel-floor friction 0.3 (wet, polished concrete), no disturbance. The physics
# preset and a gentle start (1, 0.5, 0) are used so the robot survives the baseline (mu = 1).
name: physics_low_friction
description: "ANFTSMC physics preset on a mu = 0.3 floor, ideal vs MuJoCo"
plant: both
duration: 12.0
control_dt: 1.0e-3
initial: {x: 1.0, y: 0.5, theta: 0.0}
controller: {name: anftsmc, preset: physics}
ideal: {model: unicycle}
mujoco: {friction: 0.3}
