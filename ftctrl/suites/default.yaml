# The default scored suite of ftctrl bench (ftctrl/bench/suite.py documents every key).
# Tasks span difficulty: the easy tiers should be passed by every sound controller, the hard ones
# by none yet. Each task says why it is here. Change anything here and bump `version`: results are
# comparable only within one version (their manifests hold this file's SHA-256).
name: default
version: "1.2"
description: "stabilise a unicycle robot to the origin: the ideal model, then the MuJoCo warehouse AMR and TurtleBot3 Burger, clean to hard"
# SHA-256 of the maintainers' held-out salt (never stored here): `--split test --salt-file FILE`.
# 1.2 (2026-12-23): the tasks of 1.1 with a new salt, since the salt behind 1.1's commitment
# (7c50f46d...) was lost with the machine that held it: 1.1's test split can no longer be run.
commitment: 339a38f908e9c0e8d15d297274fc043861c74e50f7ecd1aba714c595ad54ccdf
dev_seeds: [11, 12, 13, 14, 15, 16, 17, 18]
test_episodes: 20
control_dt: 1.0e-3
weights: {time: 0.4, bound: 0.3, effort: 0.15, chattering: 0.15}
tasks:
  - name: ideal_clean
    tier: 1
    why: >-
      The kinematic unicycle (7) with no disturbance, headings inside the chained form's domain
      (|theta0| <= 1.2 rad): any law that stabilises the unicycle passes it; a failure here is a
      bug or a gain problem, not physics.
    base: minimal
    plant: ideal
    set: {ideal.model: unicycle, disturbance.preset: none}
    horizon: 20.0
    tolerance: 0.02
    v_max: 1.0
    start: {radius: [0.5, 2.0], heading: [-1.2, 1.2]}
  - name: ideal_paper_disturbances
    tier: 2
    why: >-
      The paper's disturbance cases (42)-(44), one drawn per episode, read as body-speed errors
      (v + D0, omega + D1: the same physical disturbance for every controller, no tan(theta)).
      A robust law settles inside the tolerance despite them.
    base: minimal
    plant: ideal
    set: {ideal.model: unicycle, ideal.disturbance_reading: body}
    horizon: 20.0
    tolerance: 0.02
    v_max: 1.0
    start: {radius: [0.5, 2.0], heading: [-1.2, 1.2]}
    random:
      disturbance.preset: {choice: [case1, case2, case3]}
  - name: robot_clean
    tier: 2
    why: >-
      The MuJoCo warehouse AMR (wheel contact, servos with their speed and torque limits) with no
      disturbance and ground-truth feedback, from any heading: what the robot itself adds to the
      kinematics. A chained-form law cannot start from |theta0| >= pi/2 (episodes scored 0).
    base: physics_case1_anftsmc
    plant: mujoco
    set: {disturbance.preset: none, mujoco.disturbance_mapping: none}
    horizon: 20.0
    tolerance: 0.02
    start: {radius: [0.3, 1.5], heading: [-3.14159, 3.14159]}
  - name: robot_body_disturbance
    tier: 3
    why: >-
      The paper's disturbance cases on the robot as body-speed errors (mujoco.disturbance_mapping:
      body): within the wheels' traction, so a robust law can reject them.
    base: physics_case1_anftsmc
    plant: mujoco
    set: {mujoco.disturbance_mapping: body}
    horizon: 20.0
    tolerance: 0.02
    start: {radius: [0.3, 1.5], heading: [-3.14159, 3.14159]}
    random:
      disturbance.preset: {choice: [case1, case2, case3]}
  - name: robot_low_friction_payload
    tier: 3
    why: >-
      Low tyre friction (mu 0.3-0.5, wet or dusty floor) and a heavy payload (10-30 kg on a 31 kg
      robot), no disturbance: the wheels slip when the law asks for hard accelerations.
    base: physics_case1_anftsmc
    plant: mujoco
    set: {disturbance.preset: none, mujoco.disturbance_mapping: none}
    horizon: 20.0
    tolerance: 0.02
    start: {radius: [0.3, 1.5], heading: [-3.14159, 3.14159]}
    random:
      mujoco.friction: {uniform: [0.3, 0.5]}
      mujoco.payload_mass: {uniform: [10.0, 30.0]}
  - name: robot_pushes
    tier: 3
    why: >-
      Three seeded shoves (mujoco.pushes) of 0.6 mu m g for 1 s each, in random world directions at
      random times in [1, 18] s, on the clean AMR: 184 N, 0.89x what its wheels carry (mu x 206 N;
      the caster rolls), so the wheels hold and a law that recovers in time settles; one late in the
      horizon leaves it little time. aicardi1995_robust/robust_wide settles 4 of 8 dev episodes
      (composite mean 0.189; docs/bench.md, pushes): neither trivial nor impossible.
    base: physics_case1_anftsmc
    plant: mujoco
    set: {disturbance.preset: none, mujoco.disturbance_mapping: none,
          mujoco.pushes: {fraction: 0.6, duration: 1.0, count: 3, window: [1.0, 18.0]}}
    horizon: 20.0
    tolerance: 0.02
    start: {radius: [0.3, 1.5], heading: [-3.14159, 3.14159]}
    random:
      mujoco.pushes.seed: {choice: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]}
  - name: robot_odometry_noise
    tier: 4
    why: >-
      The controller fed wheel odometry (which drifts when the wheels slip) plus seeded pose noise
      (5 mm, 5 mrad), with the body-speed disturbances: what a deployed robot without external
      localisation sees. Sign-based laws chatter on the noise.
    base: physics_case1_anftsmc
    plant: mujoco
    set: {mujoco.disturbance_mapping: body, mujoco.feedback: odometry, mujoco.noise.position_std: 0.005,
          mujoco.noise.heading_std: 0.005}
    horizon: 20.0
    tolerance: 0.02
    start: {radius: [0.3, 1.5], heading: [-3.14159, 3.14159]}
    random:
      disturbance.preset: {choice: [case1, case2, case3]}
      mujoco.noise.seed: {choice: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]}
  - name: robot_servo_inverse_stress
    tier: 5
    stress: true
    why: >-
      A labelled stress tier, left out of the aggregates: the paper's D0, D1 as chassis forces
      through the servo-inverse mapping (what the design asks for), which demands 1.5-3.4x the
      wheels' traction at heading 0 (docs/benchmarks.md, traction): no controller can hold the
      robot, so this tier measures how it fails, not whether it passes.
    base: physics_case1_anftsmc
    plant: mujoco
    set: {mujoco.disturbance_mapping: servo_inverse}
    horizon: 20.0
    tolerance: 0.02
    start: {radius: [0.3, 1.5], heading: [-3.14159, 3.14159]}
    random:
      disturbance.preset: {choice: [case1, case2, case3]}
  - name: tb3_clean
    tier: 2
    why: >-
      The second robot, the 1 kg TurtleBot3 Burger (models/turtlebot3_burger: 0.197 m/s, 2.46 rad/s,
      1.4 N m servos), clean, from any heading within 0.8 m: a finding that holds on the 31 kg AMR
      and not here (or the reverse) is one robot's quirk, not the law's.
    base: tb3_minimal
    plant: mujoco
    set: {disturbance.preset: none, mujoco.disturbance_mapping: none}
    horizon: 20.0
    tolerance: 0.02
    start: {radius: [0.2, 0.8], heading: [-3.14159, 3.14159]}
  - name: tb3_body_disturbance
    tier: 3
    why: >-
      The paper's case 2 (43) scaled to the Burger's speeds (D0 x 0.123, D1 x 0.339: the ratios of
      top speed and spin rate, scenarios/tb3_case2_anftsmc.yaml) as body-speed errors.
    base: tb3_case2_anftsmc
    plant: mujoco
    set: {mujoco.disturbance_mapping: body}
    horizon: 20.0
    tolerance: 0.02
    start: {radius: [0.2, 0.8], heading: [-3.14159, 3.14159]}
