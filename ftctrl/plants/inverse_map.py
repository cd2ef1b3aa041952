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
Pure math, no MuJoCo: tested on its own (round trip and saturation rules).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

Saturation = Literal["scale", "omega_first", "v_first"]


@dataclass(frozen=True)
class DiffDrive:
    """Geometry and limits of a differential-drive robot: radius R [m], track L [m], w_max [rad/s]."""

    radius: float
    track: float
    w_max: float = math.inf
    saturation: Saturation = "scale"

    def chained_to_body(self, u0: float, u1: float, theta: float) -> tuple[float, float]:
        """Inverse of (8): ``(v, omega)`` [m/s, rad/s] from chained inputs at heading ``theta``."""
        c = math.cos(theta)
        return u0 / c, u1 * c * c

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
        h = 0.5 * self.track * omega
        w_l = (v - h) / self.radius
        w_r = (v + h) / self.radius
        wm = self.w_max
        if -wm <= w_l <= wm and -wm <= w_r <= wm:
            return w_l, w_r, False
        peak = max(abs(w_l), abs(w_r))
        if self.saturation == "scale":
            k = wm / peak
            return w_l * k, w_r * k, True
        R, h = self.radius, 0.5 * self.track
        if self.saturation == "omega_first":
            # the rotation alone needs |omega| h / R <= wm; then the largest |v| that fits
            om = math.copysign(min(abs(omega), wm * R / h), omega)
            room = wm * R - abs(om) * h
            vv = math.copysign(min(abs(v), room), v)
        else:  # v_first
            vv = math.copysign(min(abs(v), wm * R), v)
            room = wm * R - abs(vv)
            om = math.copysign(min(abs(omega), room / h), omega)
        w_l, w_r = self.body_to_wheels(vv, om)
        # guard rounding at the limit
        return max(-wm, min(wm, w_l)), max(-wm, min(wm, w_r)), True
