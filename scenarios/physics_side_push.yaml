# A 300 N sideways shove for 0.3 s at t = 2 s (body frame, at the axle midpoint): more than the
# wheels' lateral traction (mu x wheel load = 1.0 x 206 N; the caster has none), so it slips.
name: physics_side_push
description: "300 N lateral push at t = 2-2.3 s: lateral slip, ideal vs MuJoCo"
plant: both
duration: 12.0
control_dt: 1.0e-3
initial: {x: 1.0, y: 0.5, theta: 0.0}
controller: {name: anftsmc, preset: physics}
ideal: {model: unicycle}
mujoco:
  forces:
    - {frame: body, point: [0.0, 0.0, 0.0], fy: [{type: step, amplitude: 300.0, start: 2.0, stop: 2.3}]}
