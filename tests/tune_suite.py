"""The small suite the tune tests share (tests/test_tune.py, tests/test_tune_stop.py): two scored
ideal-plant tasks, near and far, and a stress task, each a few seconds of posq."""

SUITE = """\
name: tiny
version: "0.1"
dev_seeds: [1, 2]
test_episodes: 2
control_dt: 5.0e-3
tasks:
  - name: near
    why: "a unicycle law settles here"
    base: minimal
    plant: ideal
    set: {ideal.model: unicycle, disturbance.preset: none}
    horizon: 8.0
    tolerance: 0.05
    v_max: 1.0
    start: {radius: [0.5, 1.0], heading: [-0.8, 0.8]}
  - name: far
    why: "further out, so the two tasks score differently"
    base: minimal
    plant: ideal
    set: {ideal.model: unicycle, disturbance.preset: none}
    horizon: 8.0
    tolerance: 0.05
    v_max: 1.0
    start: {radius: [1.0, 1.5], heading: [-0.8, 0.8]}
  - name: shove
    why: "a stress task (not scored)"
    stress: true
    base: minimal
    plant: ideal
    set: {ideal.model: unicycle, disturbance.preset: none}
    horizon: 8.0
    tolerance: 0.05
    v_max: 1.0
    start: {radius: [0.5, 1.0], heading: [-0.8, 0.8]}
"""
