"""Controllers: pure math from (t, chained state) to chained inputs (u0, u1).

Registered controllers (``controller.name`` in a scenario):

- ``anftsmc``: the paper's adaptive NFTSMC with the T1 switching strategy, eqs. (40)-(41).
- ``nftsmc``: the same strategy with the non-adaptive law (21) and known bounds d0, d1, d2.
- ``defoort2016``: Defoort et al. 2016 as printed in the paper, eqs. (45)-(46).
- ``aicardi1995``: baseline, Aicardi et al. (1995) polar-coordinate Lyapunov law (unicycle coordinates).
- ``aicardi1995_robust``: baseline, aicardi1995 on a low-passed pose with a linear hold inside a goal region.
- ``posq``: baseline, Palmieri and Arras (2014) POSQ, a bounded-speed polar-coordinate law (unicycle coordinates).
- ``astolfi1996``: baseline, Astolfi (1996) discontinuous sigma-process law for the chained form.
"""

from __future__ import annotations

from . import aicardi1995, aicardi1995_robust, anftsmc, astolfi1996, defoort2016, nftsmc, posq  # noqa: E402,F401  (register the built-ins)
from .base import Controller, RobotScaled, Tunable  # noqa: F401
from .registry import _REGISTRY, get, names, register, unregister  # noqa: F401

__all__ = ["Controller", "RobotScaled", "Tunable", "register", "unregister", "get", "names"]
