# The controller sees wheel odometry, not the true pose, while a side push makes the robot slip:
# odometry does not see the slide, so the robot "settles" where its odometry says zero.
name: physics_odometry_slip
description: "odometry feedback under a 300 N side push: odometry drifts from ground truth"
plant: mujoco
duration: 12.0
control_dt: 1.0e-3
initial: {x: 1.0, y: 0.5, theta: 0.0}
controller: {name: anftsmc, preset: physics}
mujoco:
  feedback: odometry
  forces:
    - {frame: body, fy: [{type: step, amplitude: 300.0, start: 2.0, stop: 2.3}]}
