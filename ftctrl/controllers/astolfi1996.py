"""Astolfi (1996): discontinuous stabilisation of the chained form through a sigma-process.

Reference: A. Astolfi, "Discontinuous control of nonholonomic systems", Systems & Control
Letters 27 (1996) 37-45 (the paper's ref. [7]); the same construction is in Astolfi's chapter
"Stabilization of Nonholonomic Systems" of S. S. Ge, F. L. Lewis (eds.), "Autonomous Mobile
Robots", CRC 2006, section 5.5, eqs. (5.24)-(5.27).

A calibration baseline for the chained controllers (``coordinates = "chained"``). For the chained
form (9) without disturbance, ``dz0/dt = u0``, ``dz1/dt = u0 z2``, ``dz2/dt = u1`` (Astolfi's
``x1 = z0``, ``x2 = z2``, ``x3 = z1``), the sigma-process ``zeta = z1 / z0`` gives
``dzeta/dt = (z2 - zeta) u0 / z0``. The law

    u0 = -k z0
    u1 = p2 z2 + p3 z1 / z0

makes z0 = z0(0) e^(-k t) and turns the (z2, zeta) subsystem linear:
``d/dt [z2, zeta] = A [z2, zeta]``, ``A = [[p2, p3], [-k, k]]``, with characteristic polynomial
``s^2 - (p2 + k) s + k (p2 + p3)``. A is Hurwitz iff ``p2 < -k`` and ``p3 > -p2``; then z2 and zeta
decay exponentially and z1 = zeta z0 faster still. For closed-loop poles -l1, -l2:
``p2 = -(l1 + l2) - k``, ``p3 = l1 l2 / k - p2``. The law is discontinuous on z0 = 0 (it is not
defined there), which the closed loop never reaches from z0(0) != 0: every trajectory stays on
its side of z0 = 0 and approaches it exponentially.

Interpretations (docs/interpretations.md, rows B6-B8):

- At z0 = 0 exactly with z1 != 0 (a state on the singular plane), the preliminary open-loop move
  Astolfi prescribes for x1(0) = 0 is ``u0 = kick`` for that hold (``z1/z0`` taken as 0), which
  leaves the plane; ``kick`` is a gain (m/s). With z0 = z1 = 0 there is nothing to leave the
  plane for: u0 = 0 and u1 = p2 z2, so the origin is an equilibrium. One hold of ``kick`` leaves
  a tiny z0 and a large z1/z0: states near z0 = 0 are poorly conditioned for this law.
- The law takes no account of D0, D1: a D0 that pushes z0 through 0 makes z1/z0 blow up. This is
  a property of the law, measured in ``tests/test_baselines.py``, not hidden by a guard.

Gains. Astolfi's published simulation gains could not be checked (the SCL paper was not
reachable from this project's sources). There is no ``paper`` preset: preset ``poles23`` (the
default) holds k = 1 1/s and the (z2, zeta) poles placed at -2 and -3 1/s (``p2 = -6``, ``p3 =
12``): k = 1 matches the time scale of the benchmarked paper (T1 = 4 s, convergence in about 5.4
s: e^(-4.6) = 0.01), and poles faster than k let zeta settle before z0 does. These are this
project's choice, NOT published values.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..config import param
from .base import Controller
from .registry import register


@dataclass(frozen=True)
class AstolfiGains:
    """Gains of u0 = -k z0, u1 = p2 z2 + p3 z1/z0 (not published values: module docstring)."""

    k: float = param(1.0, "u0 = -k z0 [1/s] (chosen, not published)", gt=0.0)
    p2: float = param(-6.0, "u1 = p2 z2 + ... [1/s]; Hurwitz needs p2 < -k (chosen: poles -2, -3)")
    p3: float = param(12.0, "u1 = ... + p3 z1/z0 [1/s]; Hurwitz needs p3 > -p2 (chosen: poles -2, -3)")
    kick: float = param(0.1, "u0 for a hold that starts exactly on z0 = 0 (leaves the singular plane) [m/s]")


@register
class Astolfi1996(Controller):
    """Astolfi (1996) sigma-process law: ``u0 = -k z0``, ``u1 = p2 z2 + p3 z1 / z0``."""

    name = "astolfi1996"
    coordinates = "chained"
    Gains = AstolfiGains
    default_preset = "poles23"
    presets = {"poles23": AstolfiGains()}
    signal_names = ("zeta",)

    def law(self, t, z0, z1, z2, memory, dt, ops):
        g = self.gains
        off = z0 != 0.0  # a bool or a boolean array: 1 off the singular plane, 0 on it
        zeta = z1 / (z0 + (1 - off)) * off  # z1 / z0, and 0 on z0 = 0
        u0 = -g.k * z0 + g.kick * (1 - off) * ops.sign(abs(z1))  # the kick only where z1 != 0 needs it
        u1 = g.p2 * z2 + g.p3 * zeta
        return u0, u1, memory, (zeta,)
