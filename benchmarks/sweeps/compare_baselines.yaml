# The classical baselines in the controller comparison: aicardi1995 (inside the robot's envelope,
# unicycle coordinates), the bounded baselines aicardi1995_robust (pose filter, goal-hold region)
# and posq (Palmieri and Arras 2014, inside the same envelope), and astolfi1996 (chained form) on
# the compare sweep's cases and initial conditions, ideal (unicycle) and MuJoCo, under two readings of the disturbance: D0, D1 as in (9)
# with the servo_inverse chassis force on the robot (what compare.yaml runs), and D0, D1 as
# body-speed errors on both plants (ideal.disturbance_reading: body, body on the
# robot: the same physical error for every controller, nothing singular). 72 runs x 2 plants.
name: compare_baselines
base: ../../scenarios/physics_case1_anftsmc.yaml
axes:
  - list:
      - {controller.name: aicardi1995, controller.preset: robot}
      - {controller.name: aicardi1995_robust, controller.preset: robust}
      - {controller.name: posq, controller.preset: robot}
      - {controller.name: astolfi1996, controller.preset: poles23}
  - grid: {disturbance.preset: [case1, case2, case3]}
  - list:
      - {mujoco.disturbance_mapping: servo_inverse, ideal.disturbance_reading: chained}
      - {mujoco.disturbance_mapping: body, ideal.disturbance_reading: body}
  - list:
      - {initial.x: 1.0, initial.y: 1.0, initial.theta: 0.4636476}
      - {initial.x: 10.0, initial.y: 10.0, initial.theta: 0.4636476}
      - {initial.x: 0.5, initial.y: -0.5, initial.theta: -0.3}
