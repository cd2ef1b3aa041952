# The default reality-gap ladder (ftctrl gap SCENARIO): from the paper's model to the robot, one
# physical effect per rung. Overrides accumulate down the ladder; `reset` restores a key to the
# scenario's own value; "@robot.NAME" is the robot's parameter read from its compiled model.
#
# One effect per rung: each rung differs from the one before in exactly one effect group of
# ftctrl.gap.EFFECT_GROUPS (plant, wheel speed limit, torque limit, lag, friction, disturbance
# reading, feedback source, noise, ...). `ftctrl gap` writes what each rung changed (keys, old -> new,
# group) into gap.json (`rungs[i].changes`), and tests/test_gap.py fails when two consecutive rungs of
# this ladder differ in more than one group.
#
# The disturbance keeps one reading across the ideal-to-MuJoCo step: D0, D1 as body-speed errors
# (`ideal.disturbance_reading: body` on the ideal rungs, `mujoco.disturbance_mapping:
# body` on the robot), so that the step `mujoco` measures the plant alone. Later rungs
# change the reading: body-speed errors -> wheel-velocity errors as in (9) -> forces; each replaces
# the reading before it (it does not add to it) and is one effect, "disturbance reading".
#
# Physical ranges (every value on every rung lies inside them; nothing is "lifted"):
# - wheel speed limit: the robot's own, 20 rad/s (the motors' `ctrlrange`, 1.6 m/s top speed;
#   models/warehouse_amr/README.md); the ideal rungs before `wheel_speed_limit` have none (the
#   kinematic model has no wheels).
# - torque limit: the robot's own, 6 N m per wheel (`forcerange`, the motors' limit in
#   models/warehouse_amr/README.md; 12 N m already let the robot pitch over when braking). The ideal
#   plant has no torque model, so the limit arrives with the plant at the step `mujoco` (gap.json
#   lists it under that rung's `plant` group) and is never raised above 6 N m.
# - friction: the scenario's (the model's 1.0, rubber on concrete: README of the model); tyre-floor
#   values lie at about 0.3-1.2 (0.3 a wet or dusty floor, the low end of the robustness Monte Carlo,
#   benchmarks/sweeps/robustness.yaml; 1.2 clean dry concrete). This ladder does not change it.
# - servo lags: the servos' own time constants (tau_v = m_eff / b_v, tau_omega = I_eff / b_w, from
#   the compiled model).
# - feedback noise: 5 mm, 5 mrad (an indoor localisation system's order of magnitude).
name: default
description: "the chained form (9) -> the unicycle (7) -> its actuator -> MuJoCo -> the robot's disturbance readings and sensors, one effect per rung"
rungs:
  - name: ideal_chained
    plant: ideal
    doc: "plant: the chained form (9) as printed, D0, D1 as in (9) (chained controllers only: a unicycle law is not defined on it)"
    requires: chained
    set: {ideal.model: chained, ideal.disturbance_reading: chained}
  - name: ideal_unicycle
    plant: ideal
    doc: "plant: the unicycle kinematics (7) driven through (8), D0, D1 still read as in (9) (v + D0 / cos(theta), omega + D1 cos^2(theta))"
    set: {ideal.model: unicycle}
  - name: disturbance_body
    plant: ideal
    doc: "disturbance reading: D0, D1 as body-speed errors (v + D0 [m/s], omega + D1 [rad/s]) instead of as in (9)"
    set: {ideal.disturbance_reading: body}
  - name: wheel_speed_limit
    plant: ideal
    doc: "wheel speed limit: the robot's (20 rad/s) on the unicycle, with the robot's saturation rule"
    set: {ideal.actuator.wheel_radius: "@robot.wheel_radius", ideal.actuator.track: "@robot.track",
          ideal.actuator.wheel_speed_limit: "@robot.wheel_speed_limit"}
  - name: actuator_lag
    plant: ideal
    doc: "lag: first-order lags of the body speeds matched to the servos (tau_v = m_eff / b_v, tau_omega = I_eff / b_w)"
    set: {ideal.actuator.lag_v: "@robot.servo_lag_v", ideal.actuator.lag_omega: "@robot.servo_lag_omega"}
  - name: mujoco
    plant: mujoco
    doc: "plant: MuJoCo (wheel contact and slip, the servos with the robot's 6 N m torque limit, the scenario's friction), same wheel speed limit, D0, D1 still body-speed errors (body), ground-truth feedback"
    set: {mujoco.disturbance_mapping: body, mujoco.feedback: ground_truth, mujoco.noise.position_std: 0.0,
          mujoco.noise.heading_std: 0.0}
  - name: disturbance_wheel_velocity
    plant: mujoco
    doc: "disturbance reading: D0, D1 as in (9), added to the chained inputs before the inverse map (wheel_velocity), instead of as body-speed errors"
    set: {mujoco.disturbance_mapping: wheel_velocity}
  - name: disturbance_forces
    plant: mujoco
    doc: "disturbance reading: D0, D1 as a chassis force and yaw torque (servo_inverse, the bundled physics scenarios), instead of as wheel-velocity errors"
    set: {mujoco.disturbance_mapping: servo_inverse}
  - name: odometry
    plant: mujoco
    doc: "feedback source: wheel odometry instead of the true pose"
    set: {mujoco.feedback: odometry}
  - name: feedback_noise
    plant: mujoco
    doc: "noise: seeded feedback noise (5 mm, 5 mrad)"
    set: {mujoco.noise.position_std: 0.005, mujoco.noise.heading_std: 0.005}
