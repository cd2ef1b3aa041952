# Monte Carlo over disturbance amplitude and phase, floor friction, payload and sensor noise on
# the MuJoCo robot (200 seeded draws).
name: robustness
base: robustness_base.yaml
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
