"""Fixed-time bounds: the quadrature against closed forms, and the law (10) against its bound."""

import math

import numpy as np
import pytest

from ftctrl import controllers, theory
from ftctrl.disturbances import Disturbance, Sin
from ftctrl.loop import simulate_batch
from ftctrl.metrics import settling_time
from ftctrl.plants.ideal import IdealPlantBatch

PAPER = ((0.78, 1.2), (0.78, 0.3))


def test_comparison_bound_matches_beta_function_closed_form():
    for c0, a, c1, b in [(0.78, 1.2, 0.78, 0.3), (2.0, 1.5, 0.5, 0.5), (1.0, 3.0, 3.0, 0.1)]:
        assert theory.comparison_bound(((c0, a), (c1, b)), 0.0) == pytest.approx(
            theory.two_power_integral(c0, a, c1, b), rel=1e-7
        )


def test_comparison_bound_matches_arctan_closed_form():
    # int_0^inf dV / (a V^2 + c) = pi / (2 sqrt(a c)): Defoort's (45) with c = zeta_mu1 + kappa_mu2 - D0_bar
    for a, c in [(0.78, 0.88), (0.78, 0.48), (5.0, 0.1)]:
        assert theory.comparison_bound(((a, 2.0),), c) == pytest.approx(math.pi / (2 * math.sqrt(a * c)), rel=1e-7)


def test_polyakov_is_looser_than_exact_and_bounds_are_monotone():
    exact = theory.comparison_bound(PAPER, 0.0)
    assert theory.polyakov_bound(0.78, 1.2, 0.78, 0.3) == pytest.approx(1 / (0.78 * 0.2) + 1 / (0.78 * 0.7))
    assert exact < theory.polyakov_bound(0.78, 1.2, 0.78, 0.3)
    # more sign gain -> faster; larger start -> later, but never past the fixed-time bound
    assert theory.comparison_bound(PAPER, 3.0) < exact
    v = [theory.comparison_bound(PAPER, 3.0, 0.4, v0) for v0 in (0.1, 1.0, 10.0, 1e3, 1e6)]
    assert all(np.diff(v) > 0) and v[-1] < theory.comparison_bound(PAPER, 3.0, 0.4)


def test_no_fixed_time_without_a_superlinear_term_and_no_bound_if_D0_wins():
    assert math.isinf(theory.comparison_bound(((1.0, 0.5),), 1.0))  # finite-time only
    assert math.isnan(theory.comparison_bound(PAPER, 0.3, 0.4))  # sign gain below sup|D0|


# Up to 1e6 m for (10); Defoort's quadratic law (45) is only stable under a 1e-4 s zero-order hold
# while 0.78 |z0| dt < 2, i.e. |z0| < 2.6e4 (see test_sampling_limits_the_basin_of_the_quadratic_law).
@pytest.mark.parametrize("name,top", [("anftsmc", 6), ("defoort2016", 4)])
def test_fixed_time_z0_law_settles_within_its_bound_over_decades(name, top):
    # Z1 = Z2 = 0 and T1 = 0: only the Z0 law (10)/(45) acts, against |D0| <= 0.4.
    cls = controllers.get(name)
    c = cls.from_preset("paper", T1=0.0)
    (terms, k) = c.z0_comparison()
    d0_bar = 0.4
    dist = Disturbance((Sin(0.3, 25.0), Sin(0.1, 10.0, 1.0)), ())
    bound = theory.comparison_bound(terms, k, d0_bar)
    dt = 1e-4
    n = int(math.ceil((bound + 0.5) / dt))
    mags = np.logspace(-2, top, top + 3)
    z0 = np.concatenate([mags, -mags])
    zeros = np.zeros_like(z0)
    out = simulate_batch(c, IdealPlantBatch("chained", (z0, zeros, zeros), dist, dt, n, state_limit=1e9), n)
    for x0, tr in zip(z0, out):
        assert tr.ok
        t_s = settling_time(tr.times(), tr.samples("z0"), 1e-3)
        assert t_s is not None
        assert t_s <= bound, (x0, t_s, bound)
        assert t_s <= theory.comparison_bound(terms, k, d0_bar, abs(x0)) + 2 * dt
    # the bound is meaningful, not vacuous: the largest start takes a good part of it
    assert settling_time(out[len(mags) - 1].times(), out[len(mags) - 1].samples("z0"), 1e-3) > 0.3 * bound


def test_sampling_limits_the_basin_of_the_quadratic_law():
    # z <- z - dt * 0.78 z^2 overshoots and diverges once 0.78 |z| dt > 2: a failed run, not a crash
    c = controllers.get("defoort2016").from_preset("paper", T1=0.0)
    z0 = np.array([2.0e4, 3.0e4])
    zeros = np.zeros(2)
    n = 30000
    ok, bad = simulate_batch(c, IdealPlantBatch("chained", (z0, zeros, zeros), Disturbance(), 1e-4, n, state_limit=1e9), n)
    assert ok.ok and abs(ok.final["z0"]) < 1e-3
    assert not bad.ok and ("blow-up" in bad.failure.reason or "non-finite" in bad.failure.reason)


@pytest.mark.parametrize("terms,k,d_bar", [(PAPER, 3.0, 0.4), (PAPER, 0.4, 0.4), (PAPER, 1.0, 0.0), (((0.78, 2.0),), 0.88, 0.4)])
def test_the_tabled_bound_from_a_start_agrees_with_the_quadrature(terms, k, d_bar):
    """comparison_bound_from (a cumulative table built once per law, what the metrics use) against
    comparison_bound's own 20,001-point quadrature, from 1e-25 to 1e12 and on the edges."""
    for v0 in [*np.logspace(-25, 12, 75), 1e-31, 0.0, 3e12]:
        exact = theory.comparison_bound(terms, k, d_bar, v0)
        assert theory.comparison_bound_from(terms, k, d_bar, v0) == pytest.approx(exact, rel=1e-10, abs=0.0)
