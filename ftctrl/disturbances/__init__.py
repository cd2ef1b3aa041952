"""Disturbances D0(t), D1(t) of eq. (9): presets for the paper's cases and composable terms.

A :class:`Disturbance` is two tuples of :class:`~ftctrl.disturbances.terms.Term`, summed per
channel. Presets (``disturbance.preset`` in a scenario):

- ``none``:  D0 = D1 = 0
- ``case1``: D0 = 0.3 sin(25t) + 0.1 cos(10t),       D1 = 0.5 sin(t) + 0.3 cos(15t)      (42)
- ``case2``: D0 = 0.2 sin(t),                        D1 = 0.3 sin(t)                     (43)
- ``case3``: D0 = -0.2 tanh(20t - 10) + 0.1 cos(10t), D1 = -0.2 tanh(25t - 10) + 0.3 cos(15t) (44)

Extra terms listed under ``D0:`` / ``D1:`` in a scenario are added to the preset.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .terms import Constant, Cos, Noise, Sin, Step, Tanh, Term, register_term, term_types, unregister_term


@dataclass(frozen=True)
class Disturbance:
    """``D0(t) = sum(D0 terms)``, ``D1(t) = sum(D1 terms)``; vectorised over time."""

    D0: tuple[Term, ...] = ()
    D1: tuple[Term, ...] = ()

    def __call__(self, t) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)
        d0 = np.zeros_like(t)
        d1 = np.zeros_like(t)
        for term in self.D0:
            d0 = d0 + term(t)
        for term in self.D1:
            d1 = d1 + term(t)
        return d0, d1

    def bounds(self) -> tuple[float, float]:
        """Upper bounds on sup|D0| and sup|D1| from the terms (sum of the terms' bounds)."""
        return sum(term.bound() for term in self.D0), sum(term.bound() for term in self.D1)

    def plus(self, other: Disturbance) -> Disturbance:
        return Disturbance(self.D0 + other.D0, self.D1 + other.D1)


PRESETS: dict[str, Disturbance] = {
    "none": Disturbance(),
    "case1": Disturbance(  # (42)
        D0=(Sin(0.3, 25.0), Cos(0.1, 10.0)),
        D1=(Sin(0.5, 1.0), Cos(0.3, 15.0)),
    ),
    "case2": Disturbance(  # (43)
        D0=(Sin(0.2, 1.0),),
        D1=(Sin(0.3, 1.0),),
    ),
    "case3": Disturbance(  # (44)
        D0=(Tanh(-0.2, 20.0, 10.0), Cos(0.1, 10.0)),
        D1=(Tanh(-0.2, 25.0, 10.0), Cos(0.3, 15.0)),
    ),
}

__all__ = [
    "Disturbance",
    "PRESETS",
    "Term",
    "Constant",
    "Sin",
    "Cos",
    "Tanh",
    "Step",
    "Noise",
    "register_term",
    "term_types",
    "unregister_term",
]
