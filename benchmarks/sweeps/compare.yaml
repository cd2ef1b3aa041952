# ANFTSMC, NFTSMC and Defoort (paper presets) on the paper's three cases, ideal (unicycle) and
# MuJoCo, from three initial conditions: 27 runs x 2 plants.
name: compare
base: ../../scenarios/physics_case1_anftsmc.yaml
axes:
  - grid: {controller.name: [anftsmc, nftsmc, defoort2016], disturbance.preset: [case1, case2, case3]}
  - list:
      - {initial.x: 1.0, initial.y: 1.0, initial.theta: 0.4636476}
      - {initial.x: 10.0, initial.y: 10.0, initial.theta: 0.4636476}
      - {initial.x: 0.5, initial.y: -0.5, initial.theta: -0.3}
