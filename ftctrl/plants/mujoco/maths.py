"""The per-step maths of the MuJoCo plant, written once against an :class:`~ftctrl.mathops.Ops`
backend: :class:`~.plant.MujocoPlant` calls it on Python floats (``SCALAR``), and
:class:`~.batch.MujocoPlantBatch` on arrays with a leading member axis (``ARRAY``). No MuJoCo
import. The inverse map and the wheel commands are :mod:`ftctrl.plants.inverse_map`'s, the
disturbance wrench is :mod:`.wrench`'s.

Angles in rad, lengths in m, wheel angles in rad, speeds in m/s and rad/s.
"""

from __future__ import annotations

import math

from ...mathops import ARRAY, SCALAR, Ops
from ..base import disturbance_singularity_reason as _disturbance_reason
from ..base import singularity_reason  # noqa: F401  (the one wording, for the plant and the batch)

UPRIGHT_MIN = 0.5  # cos of the largest chassis tilt before a run counts as flipped (60 degrees)


def chassis_pose(ops: Ops, x, y, w, qx, qy, qz, state_limit):
    """``(theta, up, ok)`` from the chassis free joint's position ``x, y`` [m] and unit
    quaternion ``(w, qx, qy, qz)`` (MuJoCo's order): the yaw about the world z axis, the world-z
    component of the chassis z axis (the cos of its tilt) and whether the pose is usable
    (finite, within ``state_limit``, tilted less than 60 degrees; :func:`failure_reason` says
    why not). Floats, or arrays (then ``ok`` is a mask)."""
    up = 1.0 - 2.0 * (qx * qx + qy * qy)
    ok = (abs(x) <= state_limit) & (abs(y) <= state_limit) & (up >= UPRIGHT_MIN)
    return ops.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz)), up, ok


def failure_reason(x: float, y: float, up: float, state_limit: float) -> str | None:
    """Why one robot's pose after a step is not usable, or ``None`` (checked in this order)."""
    if not (abs(x) <= state_limit and abs(y) <= state_limit):
        if not (math.isfinite(x) and math.isfinite(y)):
            return "non-finite MuJoCo state (NaN or inf)"
        return f"state blow-up: |x| or |y| > state_limit = {state_limit:g} m"
    if up < UPRIGHT_MIN:
        return "robot flipped (chassis tilted more than 60 degrees)"
    return None


def warning_reason(warning_names, counts) -> str:
    """The failure reason for MuJoCo warning counters ``counts`` (one per ``mjtWarning``): the first."""
    first = next(i for i, n in enumerate(counts) if n)
    return f"MuJoCo warning {warning_names[first]} (unstable simulation)"


def heading_ok(theta, theta_max):
    """True (a mask) where the feedback heading is far enough from +-pi/2 for tan(theta) (not NaN)."""
    return abs(theta) <= theta_max


def odometry(ops: Ops, pose, enc, q_l, q_r, radius, track):
    """Dead reckoning over one control step: the new ``(x, y, theta)`` from ``pose`` and the
    wheel encoder increments ``q - enc`` [rad] (midpoint heading)."""
    dl, dr = q_l - enc[0], q_r - enc[1]
    ds, dth = 0.5 * radius * (dl + dr), radius * (dr - dl) / track
    x, y, th = pose
    mid = th + 0.5 * dth
    return x + ds * ops.cos(mid), y + ds * ops.sin(mid), ops.wrap(th + dth)


def slips(vx, vy, gz, w_l, w_r, radius, track):
    """``(lateral, long_l, long_r)`` [m/s]: the sideways speed at the axle midpoint and each rim
    speed minus the ground speed under its wheel, from the axle velocimeter ``vx, vy``, the yaw
    rate ``gz`` and the wheel speeds."""
    h = 0.5 * track
    return vy, radius * w_l - (vx - gz * h), radius * w_r - (vx + gz * h)


def disturbance_singularity_reason(theta_max: float) -> str:
    return _disturbance_reason(theta_max, "enters the unicycle inputs as D0 / cos(theta) (disturbance_mapping: wheel_velocity)")


def traction_ratios(fx, fy, tau, force_available, torque_available):
    """``(|F| / F_available, |tau| / tau_available)``: the horizontal chassis force ``(fx, fy)`` [N]
    and yaw torque ``tau`` [N m] held over a step against what the wheels carry (floats or arrays)."""
    f2 = fx * fx + fy * fy  # sqrt on floats and arrays alike (``** 0.5`` would be pow on floats)
    return (SCALAR if isinstance(f2, float) else ARRAY).sqrt(f2) / force_available, abs(tau) / torque_available
