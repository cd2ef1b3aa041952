"""Metrics on synthetic signals with known answers."""

import math

import numpy as np
import pytest

from ftctrl import metrics
from ftctrl.loop import Trajectory


def test_settling_time_exponential():
    t = np.linspace(0.0, 10.0, 10001)
    e = np.exp(-t)
    # exp(-t) <= 0.01 from t = ln(100) = 4.60517; first grid point at or after it
    assert metrics.settling_time(t, e, 0.01) == pytest.approx(4.605, abs=1e-3)


def test_settling_time_reentry_never_and_immediate():
    t = np.arange(10.0)
    e = np.array([1, 0, 0, 1, 0, 0, 0, 0, 0, 0.0])
    assert metrics.settling_time(t, e, 0.5) == 4.0  # leaves the band at t = 3, back for good at 4
    assert metrics.settling_time(t, np.r_[e[:-1], 1.0], 0.5) is None
    assert metrics.settling_time(t, np.zeros(10), 0.5) == 0.0
    assert metrics.settling_time(t, np.r_[np.zeros(5), np.nan, np.zeros(4)], 0.5) == 6.0
    assert metrics.settling_time(t, -e, 0.5) == 4.0  # absolute value


def test_reaching_time_stops_at_end_of_sliding_phase():
    t = np.arange(10.0)
    s = np.array([2, 1, 0.001, 0.0, 0.0, np.nan, np.nan, np.nan, np.nan, np.nan])
    assert metrics.reaching_time(t, s, 0.01) == 2.0
    assert metrics.reaching_time(t, np.r_[s[:4], 1.0, s[5:]], 0.01) is None


def test_total_variation_of_square_wave():
    u = np.tile([1.0, -1.0], 50)  # 99 jumps of 2 over 10 s
    assert metrics.total_variation_rate(u, 10.0) == pytest.approx(99 * 2 / 10.0)
    assert metrics.total_variation_rate(np.full(100, 3.0), 10.0) == 0.0


def test_integral_errors_known_values():
    dt = 1e-3
    t = np.arange(0, 2.0, dt)
    s = np.column_stack([np.full_like(t, 0.5), -np.full_like(t, 0.5), np.zeros_like(t)])
    out = metrics.integral_errors(t, s, dt)
    assert out["iae"] == pytest.approx(1.0 * 2.0)
    assert out["ise"] == pytest.approx(0.5 * 2.0)
    assert out["itae"] == pytest.approx(1.0 * (2.0**2) / 2, rel=1e-3)


def _traj(n=1000, dt=1e-2):
    t = np.arange(n) * dt
    x = np.exp(-t)
    cols = {
        "t": t,
        "z0": x,
        "z1": 0 * t,
        "z2": 0 * t,
        "x": x,
        "y": 0 * t,
        "theta": 0 * t,
        "u0": -x,
        "u1": np.full(n, 2.0),
        "D0": 0 * t,
        "D1": 0 * t,
    }
    final = {"t": n * dt, "x": math.exp(-n * dt), "y": 0.0, "theta": 0.0, "z0": math.exp(-n * dt), "z1": 0.0, "z2": 0.0}
    return Trajectory(cols, final, None, dt, n)


def test_compute_energy_peaks_and_settling():
    tr = _traj()
    m = metrics.compute(tr, tolerance=0.01)
    assert m["settling_time"] == pytest.approx(4.61, abs=0.011)
    assert m["settling_time_x"] == m["settling_time"] and m["settling_time_y"] == 0.0
    assert m["peak_u0"] == 1.0 and m["peak_u1"] == 2.0
    # int_0^10 4 dt = 40 ; int exp(-2t) ~ 0.5 (left rectangle, dt = 0.01)
    assert m["energy_u1"] == pytest.approx(40.0)
    assert m["energy_u0"] == pytest.approx(0.5, rel=0.02)
    assert m["energy"] == pytest.approx(m["energy_u0"] + m["energy_u1"])
    assert m["tv_u1"] == 0.0 and m["tv_u0"] == pytest.approx((1 - math.exp(-9.99)) / 10.0)
