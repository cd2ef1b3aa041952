"""NFTSMC with the T1 switching strategy: eqs. (10), (17), (19)-(21), (40)-(41), known bounds.

For ``t <= T1``: ``U0 = A0`` (10) and ``U1`` is the non-adaptive law (21) with the disturbance
bound ``delta1 = d0 + d1 |Z1| + d2 |Z2|`` (16) taken from the gains. For ``t > T1``: ``U0`` is the
fixed-time law (10)/(40) and ``U1 = -K2 sign(Z2)`` (41).

Interpretations (named here and in docs/interpretations.md):

- The paper gives law (21) for the second-order subsystem only; run on the chained system (9) it
  uses the same T1 switching as the adaptive law (Theorem 3 with (21) in place of (30)).
- (17) uses dZ1/dt. During ``t <= T1``, dZ1/dt = U0 Z2 = A0 Z2 (by (9) and (10)), so
  ``sigma = Z1 + b sig(Z1)^beta2 + a sig(A0 Z2)^beta1``. The printed (19)-(20), (31)-(33) take
  A0 = 1 ((14) has dZ1/dt = Z2); for a general A0 they are derived again from (17) and (9)
  (docs/interpretations.md, row 4):
  ``dsigma/dt = A0 Z2 (1 + beta2 b |Z1|^(beta2-1)) + a beta1 |A0|^(beta1-1) A0 |Z2|^(beta1-1) (U1 + D1)``,
  so the equivalent control (19) gains the factor ``|A0|^(1 - beta1)``, the switching term (20)
  the factor ``sign(A0)`` (U1 acts on sigma through A0: for A0 < 0 its sign flips), and, with the
  Lyapunov function (34) as printed, the adaptive laws (31)-(33) the factor ``|A0|^beta1``. For
  A0 = 1 every factor is exactly 1.0: the printed laws, bit for bit. A0 = 0 is rejected (U0 = 0
  leaves Z1 uncontrolled); A0 < 0 is admitted (the robot backs up until T1; nothing in the
  analysis needs A0 > 0 once (20) carries sign(A0)).
- "sing" in (20) is sign. Eq. (41) is garbled; we read it as (30) until T1, then ``-K2 sign(Z2)``.
- ``K2`` is not printed. Theorem 3 needs ``K2 > delta1 >= sup |D1|``; the paper's cases have
  sup |D1| = 0.8 (42), 0.3 (43), 0.5 (44), so the ``paper`` preset uses ``K2 = 1.0``, the
  smallest round value above all three.
- ``d0, d1, d2`` are not printed either (the paper only simulates the adaptive law). The
  disturbances are functions of time alone, so ``d1 = d2 = 0`` and ``d0 = 0.8 = max sup|D1|``
  over the three cases is a valid bound (16); that is the ``paper`` preset.
- ``boundary_layer > 0`` replaces every sign() by sat(x / boundary_layer): a named variant,
  0 (pure sign, as printed) in ``paper``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..config import ConfigError, param
from ..mathops import Ops
from .base import Controller, Tunable
from .registry import register


@dataclass(frozen=True)
class SwitchingGains:
    """Gains shared by the NFTSMC and ANFTSMC switching strategies (printed values, Section 4)."""

    A0: float = param(1.0, "constant U0 for t <= T1, eq. (10) [m/s]")
    T1: float = param(4.0, "switching time, eqs. (40)-(41) [s]", ge=0.0)
    alpha1: float = param(1.2, "exponent > 1 of the fixed-time z0 law (10)", gt=1.0)
    alpha2: float = param(0.3, "exponent in (0, 1) of the fixed-time z0 law (10)", gt=0.0, lt=1.0)
    c0: float = param(0.78, "gain on sig(Z0)^alpha1 in (10)", gt=0.0)
    c1: float = param(0.78, "gain on sig(Z0)^alpha2 in (10)", gt=0.0)
    c2: float = param(3.0, "gain on sign(Z0) in (10)", ge=0.0)
    h1: float = param(2.0, "linear reaching gain on sigma, (20)", ge=0.0)
    h2: float = param(0.5, "margin h2 of K1 = delta1 + h2, (20)", gt=0.0)
    a: float = param(0.1, "sliding-variable gain a in (17)", gt=0.0)
    b: float = param(1.0, "sliding-variable gain b in (17)", gt=0.0)
    beta1: float = param(5.0 / 3.0, "exponent 1 < beta1 < 2 in (17)", gt=1.0, lt=2.0)
    beta2: float = param(2.0, "exponent beta2 > beta1 in (17)", gt=1.0)
    K2: float = param(1.0, "U1 = -K2 sign(Z2) for t > T1, (41); NOT printed (chosen > sup|D1| = 0.8)", gt=0.0)
    boundary_layer: float = param(0.0, "0: sign() as printed; > 0: sat(x/width) variant", ge=0.0)

    def __post_init__(self):
        if self.A0 == 0.0:
            raise ConfigError("A0", "a non-zero number (Section 3)", self.A0)
        if not self.beta2 > self.beta1:
            raise ConfigError("beta2", f"a number > beta1 = {self.beta1:g} (17)", self.beta2)


# The search space of ftctrl tune for the switching laws (paper symbols; printed values in brackets).
# boundary_layer's printed 0 (pure sign) lies outside its log range: a log scale cannot reach 0,
# and tuning a width means using the named sat() variant, not the printed law.
SWITCHING_TUNABLE = (
    Tunable("A0", 0.2, 1.5, doc="U0 = A0 for t <= T1, (10) [m/s] (1.0): the forward speed of the reaching phase"),
    Tunable("T1", 1.0, 12.0, doc="switching time of (40)-(41) [s] (4.0); below the suite's 20 s horizons"),
    Tunable("c0", 0.1, 5.0, log=True, doc="gain on sig(Z0)^alpha1 in (10) (0.78)"),
    Tunable("c1", 0.1, 5.0, log=True, doc="gain on sig(Z0)^alpha2 in (10) (0.78)"),
    Tunable("c2", 0.1, 5.0, log=True, doc="gain on sign(Z0) in (10) (3.0)"),
    Tunable("h1", 0.05, 10.0, log=True, doc="h1, the linear reaching gain on sigma in (20) (2.0)"),
    Tunable("h2", 0.05, 10.0, log=True, doc="h2 of K1 = delta1 + h2 in (20) (0.5)"),
    Tunable("a", 0.05, 5.0, log=True, doc="a, the gain on sig(dZ1/dt)^beta1 in the sliding variable (17) (0.1)"),
    Tunable("b", 0.1, 10.0, log=True, doc="b, the gain on sig(Z1)^beta2 in (17) (1.0)"),
    Tunable("K2", 0.1, 5.0, log=True, doc="U1 = -K2 sign(Z2) for t > T1, (41) (not printed; 1.0)"),
    Tunable("boundary_layer", 1e-3, 0.3, log=True, doc="sat(x / width) for sign(x) (0: sign, as printed)"),
)


def sliding_u1(g: SwitchingGains, z1, z2, d0, d1, d2, ops: Ops):
    """U1 of (21)/(30) for t <= T1 with disturbance-bound coefficients (d0, d1, d2).

    Returns ``(u1, sigma, |Z1|, |Z2|, |A0 Z2|^beta1)`` (the last, the power in sig(A0 Z2)^beta1, is
    ``|Z2|^beta1`` bit for bit when ``|A0| = 1``: the adaptive law (33) reuses it).
    """
    az1 = abs(z1)
    az2 = abs(z2)
    # (17) with dZ1/dt = A0 Z2 during t <= T1; sig(x)^p = |x|^p sign(x) (Ops.sig, written out to keep the power)
    a0z2 = g.A0 * z2
    p_b1 = ops.power(abs(a0z2), g.beta1)
    sigma = z1 + g.b * (ops.power(az1, g.beta2) * ops.sign(z1)) + g.a * (p_b1 * ops.sign(a0z2))
    # (19): equivalent control, for a general A0 (module docstring): the printed law times |A0|^(1 - beta1)
    u_eq = -(1.0 / (g.beta1 * g.a)) * ops.power(az2, 2.0 - g.beta1)
    u_eq = u_eq * (1.0 + g.beta2 * g.b * ops.power(az1, g.beta2 - 1.0)) * ops.sign(z2)
    if abs(g.A0) != 1.0:  # (a factor of exactly 1.0 for |A0| = 1: the product would be u_eq itself)
        u_eq = u_eq * abs(g.A0) ** (1.0 - g.beta1)
    # (20): switching control with K1 = delta1 + h2, delta1 from (16); times sign(A0), through which U1 acts on sigma
    u_sw = -g.h1 * sigma - (d0 + d1 * az1 + d2 * az2 + g.h2) * ops.switch(sigma, g.boundary_layer)
    if not g.A0 > 0.0:  # (times 1.0 for A0 > 0: itself)
        u_sw = u_sw * -1.0
    return u_sw + u_eq, sigma, az1, az2, p_b1


def adaptation_weight(g: SwitchingGains) -> float:
    """``|A0|^beta1``: the factor of the adaptive laws (31)-(33) for a general A0 (1.0 for A0 = 1)."""
    return abs(g.A0) ** g.beta1


def fixed_time_u0(g: SwitchingGains, z0, ops: Ops):
    """U0 for t > T1, eq. (10)/(40): ``-c0 sig(Z0)^alpha1 - c1 sig(Z0)^alpha2 - c2 sign(Z0)`` (Ops.sig
    written out, ``|Z0|`` and ``sign(Z0)`` computed once)."""
    a, s = abs(z0), ops.sign(z0)
    sw = s if g.boundary_layer <= 0.0 else ops.switch(z0, g.boundary_layer)  # (Ops.switch: sign for no layer)
    return -g.c0 * (ops.power(a, g.alpha1) * s) - g.c1 * (ops.power(a, g.alpha2) * s) - g.c2 * sw


@dataclass(frozen=True)
class NFTSMCGains(SwitchingGains):
    """SwitchingGains plus the known bound coefficients of (16)."""

    d0: float = param(0.8, "delta1 = d0 + d1|Z1| + d2|Z2| (16); NOT printed (0.8 = max sup|D1|)", ge=0.0)
    d1: float = param(0.0, "coefficient of |Z1| in (16); NOT printed", ge=0.0)
    d2: float = param(0.0, "coefficient of |Z2| in (16); NOT printed", ge=0.0)


class SwitchingController(Controller):
    """Shared pieces of the NFTSMC/ANFTSMC switching strategy (Theorem 3)."""

    signal_names = ("sigma",)
    claims_fixed_time = True

    def z0_comparison(self):
        g = self.gains
        return ((g.c0, g.alpha1), (g.c1, g.alpha2)), g.c2

    def z2_hold_gain(self):
        return self.gains.K2


@register
class NFTSMC(SwitchingController):
    """Non-adaptive NFTSMC (21) inside the T1 switching strategy (40)-(41)."""

    name = "nftsmc"
    Gains = NFTSMCGains
    presets = {
        "paper": NFTSMCGains(),
        "boundary_layer": NFTSMCGains(boundary_layer=0.01),
        "tuned": NFTSMCGains(a=0.5, h2=2.0),  # NOT printed; same reason as anftsmc's "tuned"
    }
    tunable = (*SWITCHING_TUNABLE,
               Tunable("d0", 0.05, 5.0, log=True, doc="d0 of the bound delta1 = d0 + d1|Z1| + d2|Z2| (16) (not printed; 0.8)"))

    def law(self, t, z0, z1, z2, memory, dt, ops):
        g = self.gains
        if t <= g.T1:
            u1, sigma = sliding_u1(g, z1, z2, g.d0, g.d1, g.d2, ops)[:2]  # (21)
            return g.A0, u1, memory, (sigma,)
        u0 = fixed_time_u0(g, z0, ops)  # (40)
        u1 = -g.K2 * ops.switch(z2, g.boundary_layer)  # (41), t > T1
        return u0, u1, memory, (_nan_like(z0),)


def _nan_like(x):
    """NaN with the shape of ``x``: sigma is not defined once the law has switched (t > T1)."""
    return x * float("nan")


__all__ = ["SwitchingGains", "NFTSMCGains", "NFTSMC", "adaptation_weight", "sliding_u1", "fixed_time_u0"]
