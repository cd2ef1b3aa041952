# A 30 kg tote stack on the payload site (about the robot's own mass); physics preset, gentle start.
name: physics_heavy_payload
description: "ANFTSMC physics preset carrying 30 kg, ideal vs MuJoCo"
plant: both
duration: 12.0
control_dt: 1.0e-3
initial: {x: 1.0, y: 0.5, theta: 0.0}
controller: {name: anftsmc, preset: physics}
ideal: {model: unicycle}
mujoco: {payload_mass: 30.0}
