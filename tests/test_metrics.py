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


# --- the accumulators, on synthetic blocks with known answers --------------------------------------


def _feed(names, cols, dt, block_rows, alive_rows=None, controller=None, final=None):
    """Stream ``cols`` (name -> (n, batch)) through BatchMetrics in blocks of ``block_rows``."""
    n, B = next(iter(cols.values())).shape
    acc = metrics.BatchMetrics(B, names, dt, n, 0.01, 0.01, controller, (0.0, 0.0))
    alive = np.ones((n, B), dtype=bool)
    if alive_rows is not None:
        for b, rows in enumerate(alive_rows):
            alive[rows:, b] = False
    data = np.stack([cols[k] for k in names], axis=1)  # (n, ncol, B)
    for k0 in range(0, n, block_rows):
        acc.update(k0, data[k0 : k0 + block_rows], alive[k0 : k0 + block_rows])
    final = final or {"t": n * dt, "x": 0.0, "y": 0.0, "theta": 0.0}
    return [acc.result(b, final, False) for b in range(B)]


@pytest.mark.parametrize("block_rows", [1, 7, 100, 1000])
def test_input_effort_of_a_square_wave_is_the_same_in_any_blocks(block_rows):
    n, dt = 1000, 1e-2
    u0 = np.tile([1.0, -1.0], n // 2)[:, None] * np.array([1.0, 2.0])  # member 1: twice the amplitude
    z = np.zeros((n, 2))
    cols = {"t": np.arange(n)[:, None] * dt + z, "z0": z, "z1": z, "z2": z, "u0": u0, "u1": z + 0.5}
    out = _feed(tuple(cols), cols, dt, block_rows)
    for b, amp in enumerate((1.0, 2.0)):
        m = out[b]
        assert m["energy_u0"] == pytest.approx(amp**2 * n * dt)
        assert m["energy_u1"] == pytest.approx(0.25 * n * dt) and m["energy"] == pytest.approx((amp**2 + 0.25) * n * dt)
        assert m["peak_u0"] == amp and m["peak_u1"] == 0.5
        assert m["tv_u0"] == pytest.approx((n - 1) * 2 * amp / (n * dt)) and m["tv_u1"] == 0.0


def test_a_member_that_dies_mid_block_counts_only_its_rows():
    n, dt = 100, 0.1
    one = np.ones((n, 2))
    cols = {"t": np.arange(n)[:, None] * dt * one, "z0": 0 * one, "z1": 0 * one, "z2": 0 * one, "u0": one, "u1": 0 * one}
    out = _feed(tuple(cols), cols, dt, 30, alive_rows=[n, 45])
    assert out[0]["energy_u0"] == pytest.approx(n * dt) and out[1]["energy_u0"] == pytest.approx(45 * dt)
    assert out[1]["iae"] == 0.0


def test_settling_across_blocks_on_the_pose():
    n, dt = 1000, 1e-2
    t = np.arange(n) * dt
    x = np.exp(-t)[:, None]
    z = np.zeros((n, 1))
    cols = {"t": t[:, None], "z0": x, "z1": z, "z2": z, "u0": z, "u1": z}
    (m,) = _feed(tuple(cols), cols, dt, 64, final={"t": n * dt, "x": float(np.exp(-n * dt)), "y": 0.0, "theta": 0.0})
    assert m["settling_time"] == metrics.settling_time(np.r_[t, n * dt], np.r_[x[:, 0], np.exp(-n * dt)], 0.01)
    assert m["settling_time"] == pytest.approx(4.61, abs=0.01) and m["settling_time_y"] == 0.0


def test_physics_accumulator_reads_the_plant_columns():
    n, dt = 200, 1e-3
    z = np.zeros((n, 1))
    lat = np.r_[np.zeros(100), np.full(100, 0.3)][:, None]
    cols = {"t": np.arange(n)[:, None] * dt, "z0": z, "z1": z, "z2": z, "u0": z, "u1": z,
            "torque_l": np.linspace(-5, 4, n)[:, None], "torque_r": z + 1.0, "saturated": (np.arange(n) % 4 == 0)[:, None] * 1.0,
            "slip_lateral": lat, "slip_long_l": z - 0.2, "slip_long_r": z + 0.1}
    (m,) = _feed(tuple(cols), cols, dt, 37)
    assert m["peak_torque"] == 5.0 and m["time_in_saturation"] == pytest.approx(50 * dt)
    assert m["saturation_fraction"] == pytest.approx(0.25) and m["peak_slip_lateral"] == pytest.approx(0.3)
    assert m["rms_slip_lateral"] == pytest.approx(0.3 / np.sqrt(2)) and m["peak_slip_long"] == pytest.approx(0.2)
    z = {k: v for k, v in cols.items() if k not in ("torque_l",)}
    (m2,) = _feed(tuple(z), z, dt, 37)
    assert "peak_torque" not in m2  # the metric applies only where its columns are


def test_a_registered_accumulator_reaches_every_run(short_scenario):
    from ftctrl import runner

    @metrics.register
    class FinalDistance(metrics.Accumulator):
        """``final_distance``: |(x, y)| at the end [m]."""

        def result(self, b, final, failed, n_rows, m):
            return {"final_distance": math.hypot(final["x"], final["y"])}

    try:
        (r,) = runner.run(short_scenario)
        f = r.trajectory.final
        assert r.metrics["final_distance"] == pytest.approx(math.hypot(f["x"], f["y"]))
    finally:
        metrics.unregister("FinalDistance")
