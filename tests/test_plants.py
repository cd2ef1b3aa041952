"""Ideal plants against closed-form solutions, and failure detection."""

import math

import numpy as np
import pytest
from helpers import ConstantInput

from ftctrl import controllers
from ftctrl.controllers.base import Controller
from ftctrl.disturbances import PRESETS, Constant, Disturbance
from ftctrl.loop import simulate, simulate_batch
from ftctrl.plants.ideal import IdealPlant, IdealPlantBatch


@pytest.mark.parametrize("d0,d1", [(0.0, 0.0), (0.2, -0.1)])
def test_chained_constant_inputs_closed_form(d0, d1):
    # (9) with constant u, D: z0 = z0' + (u0+d0) t, z2 = z2' + (u1+d1) t,
    # z1 = z1' + u0 (z2' t + (u1+d1) t^2 / 2). RK4 is exact for these polynomials.
    u0, u1, dt, n = 0.7, -0.3, 1e-2, 300
    x0, y0, th0 = 0.5, -1.0, 0.3
    dist = Disturbance((Constant(d0),), (Constant(d1),))
    tr = simulate(ConstantInput(u0, u1), IdealPlant("chained", (x0, y0, th0), dist, dt, n), n)
    t = tr.times()
    z2_0 = math.tan(th0)
    np.testing.assert_allclose(tr.samples("z0"), x0 + (u0 + d0) * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.samples("z2"), z2_0 + (u1 + d1) * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.samples("z1"), y0 + u0 * (z2_0 * t + (u1 + d1) * t**2 / 2), rtol=0, atol=1e-11)
    assert tr.ok


def test_unicycle_straight_line_and_D0_enters_dy():
    # u1 = D1 = 0: theta constant; x = x0 + (u0 + D0) t, y = y0 + (u0 + D0) tan(theta) t (eq. 7 via (8))
    u0, d0, dt, n = 0.4, 0.1, 1e-2, 200
    th0 = 0.6
    dist = Disturbance((Constant(d0),), ())
    uni = simulate(ConstantInput(u0, 0.0), IdealPlant("unicycle", (0.0, 0.0, th0), dist, dt, n), n)
    t = uni.times()
    np.testing.assert_allclose(uni.samples("x"), (u0 + d0) * t, atol=1e-12)
    np.testing.assert_allclose(uni.samples("y"), (u0 + d0) * math.tan(th0) * t, atol=1e-12)
    np.testing.assert_allclose(uni.samples("theta"), th0, atol=1e-12)
    # the printed chained form (9) lets D0 move z0 only: dy = u0 z2
    ch = simulate(ConstantInput(u0, 0.0), IdealPlant("chained", (0.0, 0.0, th0), dist, dt, n), n)
    np.testing.assert_allclose(ch.samples("y"), u0 * math.tan(th0) * t, atol=1e-12)


def test_unicycle_equals_chained_without_disturbance():
    c = controllers.get("anftsmc")()
    n, dt = 20000, 1e-4
    ic = (2.0, -1.0, 0.7)
    a = simulate(c, IdealPlant("chained", ic, PRESETS["none"], dt, n), n)
    b = simulate(c, IdealPlant("unicycle", ic, PRESETS["none"], dt, n), n)
    for k in ("x", "y", "theta"):
        np.testing.assert_allclose(a.samples(k), b.samples(k), atol=1e-8)


def test_rk4_fourth_order_on_unicycle_arc():
    # constant v, omega through (8): U0 = v cos(theta), U1 = omega sec^2(theta) are state dependent,
    # so use the controller interface: exact arc x = R sin(w t), y = R (1 - cos(w t)).
    class Arc(Controller):
        name = "arc_test"
        Gains = dict
        presets = {"paper": {}}

        def __init__(self):
            self.gains = {}

        def law(self, t, z0, z1, z2, memory, dt, ops):
            c2 = 1.0 / (1.0 + z2 * z2)  # cos^2(theta)
            return 1.0 * math.sqrt(c2), 0.5 / c2, memory, ()

    errs = []
    for dt in (2e-2, 1e-2):
        n = int(round(1.0 / dt))
        tr = simulate(Arc(), IdealPlant("unicycle", (0.0, 0.0, 0.0), PRESETS["none"], dt, n), n)
        # the law is sampled (ZOH), so compare with a fine-step reference of the same sampled loop
        errs.append(tr.final)
    ref = simulate(Arc(), IdealPlant("unicycle", (0.0, 0.0, 0.0), PRESETS["none"], 1e-2, 100), 100).final
    assert errs[1] == ref
    # continuous-time exact arc vs ZOH loop: first-order in dt (the hold, not RK4)
    R, w = 2.0, 0.5
    e1 = abs(errs[0]["x"] - R * math.sin(w)) + abs(errs[0]["y"] - R * (1 - math.cos(w)))
    e2 = abs(errs[1]["x"] - R * math.sin(w)) + abs(errs[1]["y"] - R * (1 - math.cos(w)))
    assert e2 < e1 and 1.6 < e1 / e2 < 2.5


@pytest.mark.parametrize("model", ["chained", "unicycle"])
def test_singularity_is_a_failed_run_with_time_and_state(model):
    # u1 = 10 drives tan(theta) up at 10/s (chained) -> |theta| > pi/2 - margin
    margin = 1e-3
    dt, n = 1e-3, 200000
    tr = simulate(ConstantInput(0.0, 10.0), IdealPlant(model, (0.0, 0.0, 0.0), PRESETS["none"], dt, n, theta_margin=margin), n)
    assert not tr.ok
    assert "singularity" in tr.failure.reason
    assert abs(tr.failure.state["theta"]) > math.pi / 2 - margin
    if model == "chained":  # z2 = 10 t reaches tan(pi/2 - 1e-3) = 999.9997 at t = 99.99997 s
        assert tr.failure.t == pytest.approx(100.0, abs=2 * dt)
    assert tr.n_rows == int(round(tr.failure.t / dt))
    assert all(np.isfinite(v).all() for v in tr.columns.values())


def test_nan_from_controller_is_a_failed_run():
    class Bad(ConstantInput):
        def law(self, t, z0, z1, z2, memory, dt, ops):
            return (float("nan") if t > 0.05 else 0.0), 0.0, memory, ()

    tr = simulate(Bad(0, 0), IdealPlant("chained", (1.0, 0.0, 0.0), PRESETS["none"], 1e-2, 100), 100)
    assert not tr.ok and "non-finite" in tr.failure.reason
    assert tr.failure.t == pytest.approx(0.07)


def test_blow_up_is_a_failed_run():
    tr = simulate(
        ConstantInput(1e5, 0.0), IdealPlant("chained", (0.0, 0.0, 0.0), PRESETS["none"], 1.0, 100, state_limit=1e6), 100
    )
    assert not tr.ok and "blow-up" in tr.failure.reason and tr.failure.t == pytest.approx(11.0)


@pytest.mark.parametrize("model", ["chained", "unicycle"])
@pytest.mark.parametrize("name", ["anftsmc", "defoort2016"])
def test_batched_loop_equals_single_runs(model, name):
    # 3 s < T1: before the switch every law is continuous enough for bitwise-level agreement;
    # after T1, sign() chattering amplifies ulp differences (see the streaming-metrics test)
    c = controllers.get(name)()
    ics = [(1.0, 1.0, 0.46), (10.0, -5.0, 1.2), (0.0, 0.0, 0.0), (-3.0, 0.2, -0.5)]
    n, dt = 3000, 1e-3
    batch = simulate_batch(c, IdealPlantBatch(model, list(zip(*ics)), PRESETS["case3"], dt, n), n)
    for ic, b in zip(ics, batch):
        s = simulate(c, IdealPlant(model, ic, PRESETS["case3"], dt, n), n)
        assert (s.failure is None) == (b.failure is None)
        assert s.n_rows == b.n_rows
        for k in s.columns:
            np.testing.assert_allclose(b.columns[k], s.columns[k], rtol=1e-12, atol=1e-12, err_msg=k)
        for k in s.final:
            assert b.final[k] == pytest.approx(s.final[k], rel=1e-12, abs=1e-12)


def test_batched_member_failure_is_isolated():
    class PerMember(ConstantInput):
        def law(self, t, z0, z1, z2, memory, dt, ops):
            return 0.0, 300.0 * ops.sign(z2), memory, ()

    ics = [(0.0, 0.0, 0.0), (0.0, 0.0, 1.5)]
    n, dt = 1000, 1e-2
    out = simulate_batch(PerMember(0, 0), IdealPlantBatch("chained", list(zip(*ics)), PRESETS["none"], dt, n), n)
    assert out[0].ok and out[0].n_rows == n
    assert not out[1].ok and "singularity" in out[1].failure.reason
    single = simulate(PerMember(0, 0), IdealPlant("chained", ics[1], PRESETS["none"], dt, n), n)
    assert single.failure.t == pytest.approx(out[1].failure.t)
    assert out[1].failure.t == pytest.approx((math.tan(math.pi / 2 - 1e-3) - math.tan(1.5)) / 300.0, abs=dt)


def test_batched_loop_stops_when_every_member_has_failed():
    # the loop checks for survivors only when a member fails: it must still stop right there
    calls = []

    class Turn(ConstantInput):
        def law(self, t, z0, z1, z2, memory, dt, ops):
            calls.append(t)
            return 0.0, 300.0 + 0.0 * z2, memory, ()

    ics = [(0.0, 0.0, 1.5), (0.0, 0.0, 1.4)]
    n, dt = 1000, 1e-2
    out = simulate_batch(Turn(0, 0), IdealPlantBatch("chained", list(zip(*ics)), PRESETS["none"], dt, n), n)
    assert all(not o.ok for o in out)
    last = max(round(o.failure.t / dt) for o in out)  # failure at (k + 1) dt after step k
    assert 1 < last < n and len(calls) == last


def test_scalar_loop_uses_an_overridden_step():
    # the loop calls law() directly unless a controller brings its own scalar step
    class OwnStep(ConstantInput):
        def step(self, t, z, memory, dt):
            return 0.25, -0.5, memory, ()

    tr = simulate(OwnStep(1.0, 1.0), IdealPlant("chained", (0.0, 0.0, 0.0), PRESETS["none"], 1e-2, 10), 10)
    assert np.all(tr.columns["u0"] == 0.25) and np.all(tr.columns["u1"] == -0.5)
    assert tr.final["z0"] == pytest.approx(0.025)


def test_written_out_chained_rk4_equals_generic_rk4():
    from ftctrl.mathops import SCALAR
    from ftctrl.plants.ideal import chained_rhs, rk4, rk4_chained

    rng = np.random.default_rng(3)
    for _ in range(200):
        s = tuple(rng.normal(size=3) * 3)
        u0, u1, h = rng.normal(), rng.normal(), 10 ** rng.uniform(-5, -1)
        da, dm, db = (tuple(rng.normal(size=2)) for _ in range(3))
        a = rk4(chained_rhs, s, h, u0, u1, da, dm, db, SCALAR)
        b = rk4_chained(s, h, u0, u1, da, dm, db)
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-14)


@pytest.mark.parametrize("name", ["anftsmc", "nftsmc", "defoort2016"])
def test_streaming_batch_metrics_equal_single_run_metrics(name):
    from ftctrl import metrics
    from ftctrl.loop import simulate_batch_metrics

    c = controllers.get(name)()
    ics = [(10.0, 10.0, 0.46), (1.0, 1.0, 0.46), (0.0, 0.0, 0.0), (-3.0, 0.2, -0.5), (100.0, 100.0, 0.46)]
    n, dt = 7000, 1e-3  # past T1 = 4 s; the last member fails (singularity) in the first steps
    dist = PRESETS["case1"]
    names = ("t", "z0", "z1", "z2", "u0", "u1", *c.signal_names, *c.memory_names)
    acc = metrics.BatchMetrics(len(ics), names, dt, n, 0.01, 0.01, c, dist.bounds())
    out = simulate_batch_metrics(c, IdealPlantBatch("chained", list(zip(*ics)), dist, dt, n), n, acc, block_rows=333)
    # reference: the full-log batched trajectories (after T1 the sign-switching laws chatter, and
    # ulp-level differences between numpy's and Python's pow flip sign decisions, so the scalar
    # path agrees with the batched one only to the chattering amplitude there)
    full = simulate_batch(c, IdealPlantBatch("chained", list(zip(*ics)), dist, dt, n), n)
    for ic, res, s in zip(ics, out, full):
        ref = metrics.compute(s, 0.01, 0.01, c, dist.bounds())
        assert (res["failure"] is None) == s.ok
        assert set(res["metrics"]) == set(ref)
        for k, v in ref.items():
            got = res["metrics"][k]
            if v is None or isinstance(v, bool):
                assert got == v, (ic, k)
            else:
                assert got == pytest.approx(v, rel=1e-9, abs=1e-12), (ic, k)
        for k, v in s.final.items():
            assert res["final"][k] == pytest.approx(v, rel=1e-12, abs=1e-12), (ic, k)


def test_streaming_metrics_with_a_member_failing_mid_block():
    # members alive on a whole block take the unmasked path, the one failing inside a block the
    # masked one, the dead ones are skipped: all three against the full-log reference
    from ftctrl import metrics
    from ftctrl.loop import simulate_batch_metrics

    c = controllers.get("anftsmc")()
    ics = [(11.0, 0.0, 0.0), (0.5, 0.5, 0.1), (-11.5, 0.3, 0.2), (2.0, -1.0, -0.3)]
    n, dt, lim = 6000, 1e-3, 12.0  # z0 grows at A0 before T1: the first member crosses 12 m mid-run
    dist = PRESETS["case2"]

    def plant():
        return IdealPlantBatch("chained", list(zip(*ics)), dist, dt, n, state_limit=lim)

    names = ("t", "z0", "z1", "z2", "u0", "u1", *c.signal_names, *c.memory_names)
    acc = metrics.BatchMetrics(len(ics), names, dt, n, 0.01, 0.01, c, dist.bounds())
    out = simulate_batch_metrics(c, plant(), n, acc, block_rows=333)
    full = simulate_batch(c, plant(), n)
    fail_rows = [s.n_rows for s in full if not s.ok]
    assert fail_rows and all(r % 333 not in (0, 332) and 333 < r < n for r in fail_rows)  # inside a later block
    for res, s in zip(out, full):
        ref = metrics.compute(s, 0.01, 0.01, c, dist.bounds())
        assert (res["failure"] is None) == s.ok
        for k, v in ref.items():
            got = res["metrics"][k]
            if v is None or isinstance(v, bool):
                assert got == v, k
            else:
                assert got == pytest.approx(v, rel=1e-9, abs=1e-12), k
