"""Defoort et al. 2016 (ref. [32] of the paper), as printed in the paper: eqs. (45)-(46).

With the chained states ``eps0, eps1, eps2 = Z0, Z1, Z2``:

- t <= T1: ``tau0 = 1`` and
  ``tau1 = -(mu1 + 2 zeta_mu2 + 3 mu2 eps^2)/2 sign(s) - sig(mu3 s + mu4 sig(s)^3)^0.5`` (46)
  on the manifold ``s = eps2 + sig(sig(eps2)^2 + phi1 eps1 + phi2 sig(eps1)^3)^0.5``;
- t > T1: ``tau0 = -kappa_mu1 |eps0|^2 sign(eps0) - (zeta_mu1 + kappa_mu2) sign(eps0)`` (45)
  and ``tau1 = -v_i sign(eps2)`` (46).

Interpretations:

- The paper prints the gains as products (kappa*mu1 = 0.78, ...); each product is one gain here
  (``kappa_mu1`` ...), and ``2 zeta mu2`` is ``2 * zeta_mu2``.
- "eps^2" in (46) is read as ``eps1^2``: this is the fixed-time second-order law of Zuo (2015),
  ``-(alpha + 3 beta x1^2 + 2 delta)/2 sign(s) - ...``, where x1 is the position-like state.
  ``eps_squared: eps2`` selects the other reading.
- ``sig(x)^a`` is ``|x|^a sign(x)``; ``|eps0|^2 sign(eps0)`` is taken literally.
- T1 is not printed for this controller; the paper says "the same conditions", so T1 = 4 s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from ..config import param
from .base import Controller
from .registry import register


@dataclass(frozen=True)
class DefoortGains:
    """Gains of (45)-(46), printed values (Section 4)."""

    A0: float = param(1.0, "tau0 for t <= T1, (45) (printed as 1)")
    T1: float = param(4.0, "switching time (not printed for [32]; 'same conditions')", ge=0.0)
    kappa_mu1: float = param(0.78, "kappa*mu1 in (45)", ge=0.0)
    zeta_mu1: float = param(0.78, "zeta*mu1 in (45)", ge=0.0)
    kappa_mu2: float = param(0.1, "kappa*mu2 in (45)", ge=0.0)
    mu1: float = param(4.2, "mu1 in (46)", ge=0.0)
    mu2: float = param(4.2, "mu2 in (46)", ge=0.0)
    mu3: float = param(2.1, "mu3 in (46)", ge=0.0)
    mu4: float = param(2.1, "mu4 in (46)", ge=0.0)
    zeta_mu2: float = param(0.3, "zeta*mu2 in (46)", ge=0.0)
    phi1: float = param(4.2, "phi1 of the manifold s", ge=0.0)
    phi2: float = param(4.2, "phi2 of the manifold s", ge=0.0)
    v_i: float = param(0.3, "tau1 = -v_i sign(eps2) for t > T1, (46)", ge=0.0)
    eps_squared: Literal["eps1", "eps2"] = param("eps1", "reading of 'eps^2' in (46)")
    boundary_layer: float = param(0.0, "0: sign() as printed; > 0: sat(x/width) variant", ge=0.0)


@register
class Defoort2016(Controller):
    """Fixed-time switching controller of Defoort et al. 2016, (45)-(46)."""

    name = "defoort2016"
    Gains = DefoortGains
    presets = {
        "paper": DefoortGains(),
        "boundary_layer": DefoortGains(boundary_layer=0.01),
        # NOT the printed value: v_i = 0.3 is below sup|D1| of cases (42) and (44) (0.8, 0.5), so
        # -v_i sign(eps2) cannot hold eps2 at 0 after T1. v_i = 1.0 matches ANFTSMC's K2.
        "tuned": DefoortGains(v_i=1.0),
    }
    signal_names = ("sigma",)
    claims_fixed_time = True

    def law(self, t, z0, z1, z2, memory, dt, ops):
        g = self.gains
        w = g.boundary_layer
        if t <= g.T1:
            s = z2 + ops.sig(ops.sig(z2, 2.0) + g.phi1 * z1 + g.phi2 * ops.sig(z1, 3.0), 0.5)
            eps = z1 if g.eps_squared == "eps1" else z2
            tau1 = -(g.mu1 + 2.0 * g.zeta_mu2 + 3.0 * g.mu2 * eps * eps) / 2.0 * ops.switch(s, w) - ops.sig(
                g.mu3 * s + g.mu4 * ops.sig(s, 3.0), 0.5
            )  # (46), t <= T1
            return g.A0, tau1, memory, (s,)
        tau0 = -g.kappa_mu1 * ops.power(abs(z0), 2.0) * ops.sign(z0) - (g.zeta_mu1 + g.kappa_mu2) * ops.switch(z0, w)  # (45)
        tau1 = -g.v_i * ops.switch(z2, w)  # (46), t > T1
        return tau0, tau1, memory, (z0 * float("nan"),)

    def z0_comparison(self):
        g = self.gains
        return ((g.kappa_mu1, 2.0),), g.zeta_mu1 + g.kappa_mu2

    def z2_hold_gain(self):
        return self.gains.v_i
