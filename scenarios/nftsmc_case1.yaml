# The non-adaptive law (21) with known bound d0 = 0.8 (not printed), same switching strategy.
name: nftsmc_case1
description: "case 1 (42), non-adaptive NFTSMC (21), d0 = 0.8, d1 = d2 = 0"
plant: ideal
duration: 12.0
control_dt: 1.0e-4
initial: {x: 1.0, y: 1.0, theta: 0.4636476}
controller: {name: nftsmc, preset: paper}
disturbance: {preset: case1}
