# The robustness Monte Carlo of robustness.yaml for the classical baseline: aicardi1995 inside the
# robot's envelope, with D0, D1 as body-speed errors of the wheels (body: the same
# physical wheel-speed error for any controller, nothing singular). Issue 11's calibration target:
# a controller that works on real robots settles in at least 95 % of these runs.
name: robustness_aicardi
base: robustness_base.yaml
set: {controller: {name: aicardi1995, preset: robot}, mujoco.disturbance_mapping: body}
axes:
  - random:
      n: 200
      seed: 11
      keys:
        disturbance.D0.0.amplitude: {uniform: [0.0, 0.05]}
        disturbance.D0.0.phase: {uniform: [0.0, 6.283185]}
        disturbance.D1.0.amplitude: {uniform: [0.0, 0.08]}
        disturbance.D1.0.phase: {uniform: [0.0, 6.283185]}
        mujoco.friction: {uniform: [0.3, 1.0]}
        mujoco.payload_mass: {uniform: [0.0, 30.0]}
        mujoco.noise.position_std: {uniform: [0.0, 0.005]}
        mujoco.noise.heading_std: {uniform: [0.0, 0.005]}
        mujoco.noise.seed: {choice: [1, 2, 3, 4, 5, 6, 7, 8]}
