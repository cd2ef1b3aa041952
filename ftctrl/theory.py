"""Settling-time bounds implied by the gains (the fixed-time claims, made checkable).

After T1 both switching strategies drive Z0 with a law of the form
``U0 = -sum_i c_i sig(Z0)^p_i - k sign(Z0)``; with ``|D0| <= D0_bar``, V = |Z0| obeys the
comparison equation ``dV/dt <= -(sum_i c_i V^p_i + (k - D0_bar))``, so V reaches 0 no later than

    T_z0(V0) = integral_0^V0 dV / (sum_i c_i V^p_i + k - D0_bar)        (exact comparison bound)

and, when some p_i > 1 and k >= D0_bar, ``T_z0(inf)`` is finite: a fixed-time bound. For the
paper's law (10), Polyakov (2012, Lemma 1) gives the closed form
``1 / (c0 (alpha1 - 1)) + 1 / (c1 (1 - alpha2))``, which is looser. The whole closed loop then
settles by ``T1 + T_z0`` *provided* Z1 = Z2 = 0 at T1 and the post-switch Z2 law dominates D1
(Theorem 3); the metrics report whether those conditions held.

The reaching bound (29) of the sliding phase is not a fixed-time bound: its coefficients
contain ``|Z2|^(beta1 - 1)``, which vanishes at Z2 = 0, so no finite bound follows from it.
"""

from __future__ import annotations

import bisect
import functools
import math

import numpy as np


def polyakov_bound(c0: float, alpha1: float, c1: float, alpha2: float) -> float:
    """Polyakov's fixed-time bound for ``dV <= -c0 V^alpha1 - c1 V^alpha2`` (alpha1 > 1 > alpha2 > 0)."""
    if not (alpha1 > 1.0 and 0.0 < alpha2 < 1.0 and c0 > 0.0 and c1 > 0.0):
        raise ValueError("needs alpha1 > 1 > alpha2 > 0 and c0, c1 > 0")
    return 1.0 / (c0 * (alpha1 - 1.0)) + 1.0 / (c1 * (1.0 - alpha2))


def two_power_integral(c0: float, a: float, c1: float, b: float) -> float:
    """Closed form of ``integral_0^inf dV / (c0 V^a + c1 V^b)`` for a > 1 > b >= 0 (Beta function).

    Independent of :func:`comparison_bound`; used to check it.
    """
    s = (1.0 - b) / (a - b)
    return (c1 / c0) ** s / c1 * math.pi / ((a - b) * math.sin(math.pi * s))


def comparison_bound(terms, k: float, d_bar: float = 0.0, v0: float = math.inf) -> float:
    """``integral_0^v0 dV / (sum c V^p + k - d_bar)``: time for V = |Z0| to reach 0 (s).

    Args:
        terms: ``((c, p), ...)``, the power terms of the law.
        k: gain on sign(Z0); d_bar: bound on |D0|; v0: initial |Z0| (``inf``: worst case).

    Returns ``inf`` when the integral diverges (no fixed-time bound) and ``nan`` when
    ``k < d_bar`` with no term able to dominate D0 near 0 (the bound does not apply).
    """
    k_eff = k - d_bar
    if k_eff < 0.0:
        return math.nan
    if v0 <= 0.0:
        return 0.0
    ps = [p for c, p in terms if c > 0]
    if math.isinf(v0) and not any(p > 1.0 for p in ps):
        return math.inf
    if k_eff == 0.0 and not any(p < 1.0 for p in ps):
        return math.inf

    def rate(v):
        return sum(c * v**p for c, p in terms) + k_eff

    lo, hi = 1e-30, min(v0, 1e12)
    if hi <= lo:
        return hi / rate(hi)
    s = np.linspace(math.log(lo), math.log(hi), 20001)
    v = np.exp(s)
    integrand = v / rate(v)
    h = s[1] - s[0]  # composite Simpson on the log grid (20001 points: even number of intervals)
    total = float(h / 3.0 * (integrand[0] + integrand[-1] + 4.0 * integrand[1:-1:2].sum() + 2.0 * integrand[2:-1:2].sum()))
    if k_eff > 0.0:  # [0, lo]: the rate is ~ k_eff there
        total += lo / k_eff
    else:  # ... or dominated by the smallest power
        c, p = min(((c, p) for c, p in terms if c > 0), key=lambda cp: cp[1])
        total += lo ** (1.0 - p) / (c * (1.0 - p))
    if math.isinf(v0):  # [hi, inf): dominated by the largest power
        c, p = max(((c, p) for c, p in terms if p > 1.0), key=lambda cp: cp[1])
        total += hi ** (1.0 - p) / (c * (p - 1.0))
    return total


# the log grid of :func:`comparison_bound_from`'s table: [1e-30, 1e12] m in 40,000 intervals
# (2.4e-3 in log V, finer than comparison_bound's 20,000 over at most the same span)
_TABLE_LO, _TABLE_HI, _TABLE_INTERVALS = 1e-30, 1e12, 40000


@functools.lru_cache(maxsize=64)
def _cumulative(terms, k_eff: float):
    """``(s, g, C)``: the log grid ``s``, the integrand ``g = V / rate(V)`` on it and the composite
    Simpson integral ``C[j]`` from ``s[0]`` to ``s[2 j]`` (cumulative, one per pair of intervals)."""
    s = np.linspace(math.log(_TABLE_LO), math.log(_TABLE_HI), _TABLE_INTERVALS + 1)
    v = np.exp(s)
    g = v / (sum(c * v**p for c, p in terms) + k_eff)
    h = s[1] - s[0]
    pairs = h / 3.0 * (g[0:-1:2] + 4.0 * g[1::2] + g[2::2])
    return s.tolist(), g, np.concatenate(([0.0], np.cumsum(pairs))).tolist()


def comparison_bound_from(terms, k: float, d_bar: float, v0: float) -> float:
    """:func:`comparison_bound` from a finite start ``v0``, read off a table built once per law
    (``terms, k, d_bar``): the cumulative Simpson integral on a fixed log grid up to the grid node
    below ``log v0``, then Simpson's rule on the rest (one part of at most two grid intervals).
    The batched metrics call this once per member (each its own ``|Z0(T1)|``); it agrees with
    :func:`comparison_bound` to about 1e-12 relative (tests/test_theory.py)."""
    k_eff = k - d_bar
    terms = tuple(terms)
    if not (_TABLE_LO < v0 <= _TABLE_HI) or k_eff < 0.0 or (k_eff == 0.0 and not any(p < 1.0 for c, p in terms if c > 0)):
        return comparison_bound(terms, k, d_bar, v0)  # the edge cases (and starts off the table): as there
    s, g, cum = _cumulative(terms, k_eff)
    s0 = math.log(v0)
    j = min((bisect.bisect_right(s, s0) - 1) // 2, len(cum) - 1)  # the last even node at or below s0
    a = s[2 * j]
    total = cum[j]
    if s0 > a:  # [s_2j, s0]: Simpson with its own midpoint

        def rate(v):
            return sum(c * v**p for c, p in terms) + k_eff

        half = 0.5 * (s0 - a)
        vm = math.exp(a + half)
        total += half / 3.0 * (float(g[2 * j]) + 4.0 * vm / rate(vm) + v0 / rate(v0))
    if k_eff > 0.0:  # [0, lo]: the rate is ~ k_eff there
        total += _TABLE_LO / k_eff
    else:  # ... or dominated by the smallest power
        c, p = min(((c, p) for c, p in terms if c > 0), key=lambda cp: cp[1])
        total += _TABLE_LO ** (1.0 - p) / (c * (1.0 - p))
    return total
