"""ANFTSMC, the paper's controller: eqs. (10), (17), (19)-(20), (30)-(33), (40)-(41).

Identical to :mod:`ftctrl.controllers.nftsmc` except that the bound coefficients of (16) are
replaced by the adaptive estimates ``d0_hat, d1_hat, d2_hat`` (30), the controller's memory,
driven by the adaptive laws (31)-(33).

Interpretations (in addition to those of nftsmc):

- The controller is a sampled-data (digital) controller: (31)-(33) are integrated with forward
  Euler over each hold ``dt``, using the state at the sample.
- The adaptive laws act only while (30) is in use (t <= T1). After the switch, U1 = -K2 sign(Z2)
  does not use the estimates and they stay frozen at their T1 values.
- The initial estimates are not printed; they default to 0 (``d0_hat0`` ... gains).
- For A0 != 1 the laws (31)-(33) carry the factor ``|A0|^beta1`` (derived in nftsmc's docstring).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..config import param
from .base import Tunable
from .nftsmc import (
    SWITCHING_TUNABLE,
    SwitchingController,
    SwitchingGains,
    _nan_like,
    adaptation_weight,
    fixed_time_u0,
    sliding_u1,
)
from .registry import register


@dataclass(frozen=True)
class ANFTSMCGains(SwitchingGains):
    """SwitchingGains plus the adaptation rates (31)-(33) and initial estimates."""

    mu0: float = param(0.0118, "adaptation rate of d0_hat, (31)", gt=0.0)
    mu1: float = param(0.01, "adaptation rate of d1_hat, (32)", gt=0.0)
    mu2: float = param(0.01, "adaptation rate of d2_hat, (33)", gt=0.0)
    d0_hat0: float = param(0.0, "initial d0_hat; NOT printed", ge=0.0)
    d1_hat0: float = param(0.0, "initial d1_hat; NOT printed", ge=0.0)
    d2_hat0: float = param(0.0, "initial d2_hat; NOT printed", ge=0.0)


@register
class ANFTSMC(SwitchingController):
    """Adaptive NFTSMC (30)-(33) inside the T1 switching strategy (40)-(41)."""

    name = "anftsmc"
    Gains = ANFTSMCGains
    presets = {
        "paper": ANFTSMCGains(),
        "boundary_layer": ANFTSMCGains(boundary_layer=0.01),
        # NOT the paper's values. With the printed a = 0.1 the equivalent control (19), with its
        # coefficient 1/(beta1 a) = 6, balances the switching term (20) at a small |Z2| and the
        # reaching phase stalls there for small initial states (docs/reproduction.md). a = 0.5
        # raises that stall speed and h2 = 2 adds reaching margin; all else as printed.
        "tuned": ANFTSMCGains(a=0.5, h2=2.0),
        # NOT the paper's values. "tuned" asks for yaw rates (|U1| ~ 9 at the start) that the
        # torque-limited warehouse_amr cannot follow: its heading overshoots into the tan(theta)
        # singularity. h1 = 0.5 lowers the initial yaw demand and a 0.05 boundary layer removes
        # the sample-rate chattering the servos cannot follow. Used by the physics scenarios.
        "physics": ANFTSMCGains(a=0.5, h2=2.0, h1=0.5, boundary_layer=0.05),
        # NOT the paper's values: found by `ftctrl tune` (docs/tune.md, "ANFTSMC tuned for the robot"),
        # six gains searched on the default suite 1.1's dev seeds of robot_clean and
        # robot_body_disturbance (8 episodes each), starting from the previous bench_tuned (the
        # best of an 8-trial random start on suite 1.0, "physics" below it): 40 trials (TPE seed 1,
        # 4 runs of --trials 10), 34 complete, 6 pruned; best trial 33, dev score 0.116
        # (robot_clean 0.231, 4/8 settled; robot_body_disturbance 0.000) against 0.062 for the
        # previous gains (trial 0). Study: benchmarks/results/tune_anftsmc_robot/. Command:
        # ftctrl tune anftsmc/bench_tuned --suite default --tasks robot_clean,robot_body_disturbance
        # --gains T1,h1,h2,a,K2,boundary_layer --start-at-preset --trials 10 --seed 1 --workers 1
        # --preset-name bench_tuned (run 4 times on one --out). On unseen episodes (suite 1.2) it scores
        # 0.092 dev / 0.093 test against physics's 0.088 / 0.088: the study's gain did not generalise.
        "bench_tuned": ANFTSMCGains(a=1.7543441499620631, h2=0.9911719866258343, h1=0.25706974377533376,
                                    boundary_layer=0.27142332013341386, T1=8.502449734576654, K2=1.049072647293005),
    }
    # ftctrl tune's search space: the switching gains (nftsmc.SWITCHING_TUNABLE: A0, T1 and c0, c1,
    # c2 of (10)/(40), h1 and h2 of (20), a and b of (17), K2 of (41), the boundary-layer width)
    # and the adaptation rates mu0, mu1, mu2 of (31)-(33). Exponents (alpha1, alpha2, beta1, beta2)
    # are not searched: the fixed-time proof constrains them (alpha1 > 1 > alpha2, 1 < beta1 < beta2).
    tunable = (*SWITCHING_TUNABLE,
               Tunable("mu0", 1e-3, 1.0, log=True, doc="mu0, adaptation rate of d0_hat in (31) (0.0118)"),
               Tunable("mu1", 1e-3, 1.0, log=True, doc="mu1, adaptation rate of d1_hat in (32) (0.01)"),
               Tunable("mu2", 1e-3, 1.0, log=True, doc="mu2, adaptation rate of d2_hat in (33) (0.01)"))
    memory_names = ("d0_hat", "d1_hat", "d2_hat")

    def initial_memory(self):
        g = self.gains
        return (g.d0_hat0, g.d1_hat0, g.d2_hat0)

    def law(self, t, z0, z1, z2, memory, dt, ops):
        g = self.gains
        d0h, d1h, d2h = memory
        if t <= g.T1:
            u1, sigma, az1, az2, p_b1 = sliding_u1(g, z1, z2, d0h, d1h, d2h, ops)  # (30)
            kA = adaptation_weight(g)  # |A0|^beta1 (1.0 for the printed A0 = 1; nftsmc's docstring)
            asig = abs(sigma)
            w = asig * ops.power(az2, g.beta1 - 1.0)
            # |Z2|^beta1: sliding_u1's |A0 Z2|^beta1 where |A0| = 1 (A0 Z2 = +-Z2 exactly), else its own power
            r2 = dt * g.mu2 * asig * (p_b1 if abs(g.A0) == 1.0 else ops.power(az2, g.beta1))
            if kA != 1.0:  # (times exactly 1.0 for |A0| = 1: the products would be themselves)
                w, r2 = w * kA, r2 * kA
            memory = (
                d0h + dt * g.mu0 * w,  # (31)
                d1h + dt * g.mu1 * w * az1,  # (32)
                d2h + r2,  # (33)
            )
            return g.A0, u1, memory, (sigma,)
        u0 = fixed_time_u0(g, z0, ops)  # (40)
        u1 = -g.K2 * ops.switch(z2, g.boundary_layer)  # (41), t > T1
        return u0, u1, memory, (_nan_like(z0),)
