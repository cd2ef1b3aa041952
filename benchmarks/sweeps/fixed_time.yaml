# The paper's central claim: settling time against initial-condition magnitude, over several
# decades (log-spaced radii, seeded random directions and headings), per controller.
# 2 controllers x 10 radii x 50 directions = 1,000 runs of 12 s at control_dt = 1e-4.
name: fixed_time
base: ../../scenarios/paper_case1_anftsmc.yaml
batch: 500
axes:
  - grid: {controller.name: [anftsmc, defoort2016]}
  - initial: {radius: {logspace: [-2, 2, 10]}, directions: 50, seed: 3, theta: [-1.2, 1.2]}
