"""The inverse map from chained inputs to wheel speed commands, with explicit saturation.

(u0, u1) -> (v, omega) by inverting (8): ``v = u0 / cos(theta)``, ``omega = u1 cos^2(theta)``;
then differential drive: ``w_r = (v + omega L / 2) / R``, ``w_l = (v - omega L / 2) / R``
(R wheel radius [m], L track [m], w in rad/s, positive = forward).

When a wheel command exceeds the speed limit ``w_max`` the map saturates by one of three
explicit rules (``mujoco.saturation``):

- ``scale``: scale both wheel speeds by the same factor: keeps the path curvature omega / v, loses speed;
- ``omega_first``: keep omega (as far as it fits alone), reduce |v| until both wheels fit;
- ``v_first``: keep v (as far as it fits alone), reduce |omega| until both wheels fit.

Every call reports whether it saturated; the plant records it and the metrics count it.

Two optional stages (``mujoco:`` options, both off by default):

- :func:`wheel_velocity_inputs` (``disturbance_mapping: wheel_velocity``): D0, D1 added to the
  inputs before the map, the input-additive reading of (9);
- :func:`rate_limit` (``rate_limit``): an acceleration limit on the wheel set-points, applied after
  the speed saturation, with a named rule for what gives when it binds.
Pure math, no MuJoCo: tested on its own (round trip and saturation rules). The two functions
:func:`chained_to_unicycle` and :func:`wheel_commands` are written once against an
:class:`~ftctrl.mathops.Ops` backend: the single MuJoCo plant calls them on floats, the batch on
arrays with a leading member axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ..mathops import SCALAR, Ops

Saturation = Literal["scale", "omega_first", "v_first"]
RateMode = Literal["off", "wheel", "yaw_first", "curvature"]


def chained_to_unicycle(ops: Ops, u0, u1, theta):
    """Inverse of (8): ``(v, omega)`` [m/s, rad/s] from the chained inputs at heading ``theta``
    [rad]: ``v = u0 / cos(theta)``, ``omega = u1 cos^2(theta)``.

    The MuJoCo plants pass the *feedback* heading (the one the controller saw when it computed
    ``u0, u1``: the true heading under ``feedback: ground_truth`` without noise, else the noisy
    or dead-reckoned one), not the true one, as a real robot would.
    """
    c = ops.cos(theta)
    return u0 / c, u1 * c * c


def wheel_velocity_inputs(ops: Ops, a, b, d0, d1, theta, chained: bool, body: bool = False):
    """``(v, omega)`` [m/s, rad/s] with the disturbance as wheel-velocity errors
    (``disturbance_mapping: wheel_velocity``), at the feedback heading ``theta`` [rad]:

    - chained inputs ``(a, b) = (u0, u1)``: D0, D1 added before the inverse of (8), as in (9):
      ``v = (u0 + D0) / cos(theta)``, ``omega = (u1 + D1) cos^2(theta)``;
    - unicycle inputs ``(a, b) = (v, omega)``: the same reading of (9) in the robot's velocities,
      ``v' = v + D0 / cos(theta)``, ``omega' = omega + D1 cos^2(theta)`` (singular at
      ``|theta| = pi/2`` when D0 != 0: the plant fails there, as the ideal unicycle plant does).

    ``body`` (``mujoco.disturbance_mapping: body``): D0, D1 are body-speed errors
    instead, ``v' = v + D0`` [m/s], ``omega' = omega + D1`` [rad/s], whatever the heading and the
    controller's coordinates (chained inputs go through (8) first): the same physical wheel-speed
    error for every controller, and nothing singular (the (9) reading asks a robot heading along y
    for a dx/dt that no wheel speed produces).

    ``D0, D1`` are the values at the start of the control step, held over it."""
    if body:
        v, om = chained_to_unicycle(ops, a, b, theta) if chained else (a, b)
        return v + d0, om + d1
    if chained:
        return chained_to_unicycle(ops, a + d0, b + d1, theta)
    c = ops.cos(theta)
    return a + d0 / c, b + d1 * c * c


def wheel_commands(ops: Ops, v, omega, drive: DiffDrive):
    """Wheel speed commands ``(w_l, w_r, saturated)`` [rad/s] for the body velocities ``(v,
    omega)`` of ``drive``, saturated at its ``w_max`` by its rule (module docstring). Floats in,
    floats and a bool out (``SCALAR``), or arrays and a mask (``ARRAY``; the drive's ``radius``,
    ``track`` and ``w_max`` may then be per-member arrays)."""
    radius, w_max, saturation = drive.radius, drive.w_max, drive.saturation
    h = 0.5 * drive.track
    w_l = (v - h * omega) / radius
    w_r = (v + h * omega) / radius
    sat = (abs(w_l) > w_max) | (abs(w_r) > w_max)
    if not ops.any(sat):
        return w_l, w_r, sat
    copysign, minimum, maximum = ops.copysign, ops.minimum, ops.maximum
    if saturation == "scale":
        k = w_max / maximum(maximum(abs(w_l), abs(w_r)), 1e-300)
        w_l2, w_r2 = w_l * k, w_r * k
    else:
        top = w_max * radius  # the fastest rim speed [m/s]
        if saturation == "omega_first":
            # the rotation alone needs |omega| h / R <= w_max; then the largest |v| that fits
            om = copysign(minimum(abs(omega), top / h), omega)
            vv = copysign(minimum(abs(v), top - abs(om) * h), v)
        else:  # v_first
            vv = copysign(minimum(abs(v), top), v)
            om = copysign(minimum(abs(omega), (top - abs(vv)) / h), omega)
        # clipped to [-w_max, w_max]: guards rounding at the limit
        w_l2 = minimum(maximum((vv - h * om) / radius, -w_max), w_max)
        w_r2 = minimum(maximum((vv + h * om) / radius, -w_max), w_max)
    if sat is True:  # one robot (floats), saturated
        return w_l2, w_r2, sat
    return ops.where(sat, w_l2, w_l), ops.where(sat, w_r2, w_r), sat


def _clip(ops: Ops, x, lim):
    return ops.minimum(ops.maximum(x, -lim), lim)


def _ray_bounds(ops: Ops, w, p, dw):
    """The factors ``s`` with ``|s w - p| <= dw``: ``(lo, hi)``, empty (lo > hi) when none."""
    zero = w == 0.0
    ws = ops.where(zero, 1.0, w)
    a, b = (p - dw) / ws, (p + dw) / ws
    reach = abs(p) <= dw  # w = 0: every s or none
    lo = ops.where(zero, ops.where(reach, -math.inf, math.inf), ops.minimum(a, b))
    hi = ops.where(zero, ops.where(reach, math.inf, -math.inf), ops.maximum(a, b))
    return lo, hi


def rate_limit(ops: Ops, w_l, w_r, p_l, p_r, dw, mode: RateMode, w_max=math.inf):
    """Wheel set-points ``(w_l, w_r, limited)`` [rad/s] that differ from the previous ones ``(p_l,
    p_r)`` by at most ``dw`` (= acceleration limit x control_dt) each; ``limited``: whether the
    limit changed them. ``mode`` (``mujoco.rate_limit.mode``) says what gives when it binds:

    - ``wheel``: each wheel clipped on its own, ``p + clip(w - p, -dw, dw)``;
    - ``yaw_first``: with the mean ``s = (w_l + w_r) / 2`` (forward speed) and half-difference
      ``d = (w_r - w_l) / 2`` (rotation), whose changes cost ``|ds| + |dd| <= dw``: ``dd`` clipped
      to ``dw``, then ``ds`` to what is left (the heading loop keeps its authority, as
      ``saturation: omega_first`` does for the speed limit);
    - ``curvature``: the commanded pair scaled, ``s (w_l, w_r)``, by the largest ``s`` in [0, 1]
      that fits (the commanded curvature omega / v kept, the speed given up); where no such ``s``
      exists (e.g. a reversal of the turn), ``yaw_first``.

    The result is clipped to ``[-w_max, w_max]``. Floats (``SCALAR``) or arrays with a leading
    member axis (``ARRAY``; ``dw``, ``w_max`` may be per-member arrays)."""
    dl, dr = w_l - p_l, w_r - p_r
    limited = (abs(dl) > dw) | (abs(dr) > dw)
    if not ops.any(limited):
        return w_l, w_r, limited
    if mode == "wheel":
        nl, nr = p_l + _clip(ops, dl, dw), p_r + _clip(ops, dr, dw)
    else:
        ds, dd = 0.5 * (dl + dr), 0.5 * (dr - dl)
        dd2 = _clip(ops, dd, dw)
        ds2 = ops.copysign(ops.minimum(abs(ds), dw - abs(dd2)), ds)
        nl, nr = p_l + ds2 - dd2, p_r + ds2 + dd2
        if mode == "curvature":
            lo_l, hi_l = _ray_bounds(ops, w_l, p_l, dw)
            lo_r, hi_r = _ray_bounds(ops, w_r, p_r, dw)
            lo = ops.maximum(ops.maximum(lo_l, lo_r), 0.0)
            hi = ops.minimum(ops.minimum(hi_l, hi_r), 1.0)
            fits = lo <= hi
            hi = ops.where(fits, hi, 0.0)  # (no -inf * 0 where it does not fit)
            nl, nr = ops.where(fits, hi * w_l, nl), ops.where(fits, hi * w_r, nr)
    nl, nr = _clip(ops, nl, w_max), _clip(ops, nr, w_max)
    if limited is True:  # one robot (floats), limited
        return nl, nr, limited
    return ops.where(limited, nl, w_l), ops.where(limited, nr, w_r), limited


@dataclass(frozen=True)
class DiffDrive:
    """Geometry and limits of a differential-drive robot: radius R [m], track L [m], w_max [rad/s]."""

    radius: float
    track: float
    w_max: float = math.inf
    saturation: Saturation = "scale"

    def chained_to_body(self, u0: float, u1: float, theta: float) -> tuple[float, float]:
        """Inverse of (8): ``(v, omega)`` [m/s, rad/s] from chained inputs at heading ``theta``."""
        return chained_to_unicycle(SCALAR, u0, u1, theta)

    def body_to_chained(self, v: float, omega: float, theta: float) -> tuple[float, float]:
        """(8): ``U0 = v cos(theta)``, ``U1 = omega sec^2(theta)``."""
        c = math.cos(theta)
        return v * c, omega / (c * c)

    def body_to_wheels(self, v: float, omega: float) -> tuple[float, float]:
        """``(w_l, w_r)`` [rad/s] before saturation."""
        h = 0.5 * self.track * omega
        return (v - h) / self.radius, (v + h) / self.radius

    def wheels_to_body(self, w_l: float, w_r: float) -> tuple[float, float]:
        """``(v, omega)`` from wheel speeds (the forward kinematics used by odometry)."""
        return 0.5 * self.radius * (w_r + w_l), self.radius * (w_r - w_l) / self.track

    def wheel_commands(self, v: float, omega: float) -> tuple[float, float, bool]:
        """Saturated ``(w_l, w_r, saturated)`` for the requested ``(v, omega)``."""
        return wheel_commands(SCALAR, v, omega, self)
