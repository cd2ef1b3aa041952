"""The bounded baselines: POSQ (Palmieri and Arras 2014) and aicardi1995_robust (aicardi1995 on a
low-passed pose with a goal-hold region). Their laws at hand-computed states, the batched path
against the scalar one, the equilibrium of the hold under a constant disturbance, and settling on
the ideal unicycle plant."""

import math

import numpy as np
import pytest

from ftctrl import controllers, runner, scenario
from ftctrl.mathops import wrap as wrap_angle

DT = 1e-3
ENV = scenario.default_envelope()  # the warehouse AMR's (the default robot), for the robot-scaled presets
PI = math.pi


def posq(preset="bench_mr"):
    return controllers.get("posq").from_preset(preset, envelope=ENV)


def robust(preset="robust", **over):
    return controllers.get("aicardi1995_robust").from_preset(preset, envelope=ENV, **over)


# --- POSQ: the law at hand-computed states -----------------------------------------------------
# bench_mr: K_rho = 1.2, K_v = 1, K_alpha = 3, K_beta = -1. rho = |(x, y)|, alpha = wrap(atan2(-y, -x) - phi),
# beta = wrap(-phi - alpha); v = K_rho tanh(K_v rho), omega = K_alpha alpha + K_beta beta.


@pytest.mark.parametrize("pose, v, omega, alpha, beta", [
    # behind the goal, facing it: rho = 1, alpha = beta = 0 -> v = 1.2 tanh(1) = 0.9139129871, omega = 0
    ((-1.0, 0.0, 0.0), 0.9139129871469178, 0.0, 0.0, 0.0),
    # below the goal, heading +x: alpha = atan2(1, 0) = pi/2, beta = -pi/2 -> omega = 3 pi/2 + pi/2 = 2 pi
    ((0.0, -1.0, 0.0), 0.9139129871469178, 2.0 * PI, PI / 2, -PI / 2),
    # generic: rho = sqrt(5), atan2(-1, 2) = -0.4636476, alpha = -0.7636476, beta = -0.3 + 0.7636476 = 0.4636476
    # -> v = 1.2 tanh(2.2360680) = 1.2 * 0.9774122 = 1.1728947, omega = 3 (-0.7636476) - 0.4636476 = -2.7545904
    ((-2.0, 1.0, 0.3), 1.1728946827005344, -2.7545904360032245, -0.7636476090008061, 0.4636476090008061),
    # at the goal, heading 0.4: atan2(0, 0) = 0, alpha = -0.4, beta = 0 -> v = 0, omega = -1.2 (turns to 0)
    ((0.0, 0.0, 0.4), 0.0, -1.2, -0.4, 0.0),
])
def test_posq_law_at_hand_computed_states(pose, v, omega, alpha, beta):
    c = posq()
    u0, u1, (held,), (rho, a, b) = c.step(0.0, pose, c.initial_memory(), DT)
    assert (u0, u1) == pytest.approx((v, omega), abs=1e-12)
    assert (a, b) == pytest.approx((alpha, beta), abs=1e-12) and held == pytest.approx(beta, abs=1e-12)
    assert rho == pytest.approx(math.hypot(pose[0], pose[1]), rel=1e-15)


def test_posq_holds_beta_across_a_jump_of_more_than_pi():
    # at (-cos 3, -sin 3) with heading 3: atan2 = 3, alpha = 0, beta = wrap(-3) = -3 -> omega = +3;
    # with beta held at 3.0 (the step before, POSQ.hpp's oldBeta) the jump is 6 > pi: beta stays 3, omega = -3
    c = posq()
    pose = (-math.cos(3.0), -math.sin(3.0), 3.0)
    _, w0, (b0,), _ = c.step(0.0, pose, (0.0,), DT)
    _, w1, (b1,), _ = c.step(0.0, pose, (3.0,), DT)
    assert (w0, b0) == pytest.approx((3.0, -3.0), abs=1e-12)
    assert (w1, b1) == pytest.approx((-3.0, 3.0), abs=1e-12)


def test_posq_speed_is_bounded_and_its_presets_meet_the_stability_conditions():
    for preset in ("bench_mr", "robot"):
        g = posq(preset).gains
        assert min(g.conditions()) > 0.0  # POSQ.hpp's K_a + K_b - K_rho K_v > 0, K_a + 2 K_b - 2/pi K_rho K_v > 0
    assert posq().gains.conditions() == pytest.approx((0.8, 1.0 - 2.4 / PI))
    c = posq()
    for r in (1e-3, 1.0, 10.0, 1e4):
        v, _, _, _ = c.step(0.0, (-r, 0.0, 0.0), (0.0,), DT)
        assert 0.0 < v <= 1.2 and v == pytest.approx(1.2 * math.tanh(r), rel=1e-14)
    # robot: inside the warehouse AMR's envelope at 80 %, |v|/1.28 + |omega|/5.818 <= 1, the curvature kept
    g = posq("robot").gains
    rng = np.random.default_rng(3)
    for pose in rng.normal(scale=3.0, size=(50, 3)):
        v, w, _, _ = posq("robot").step(0.0, tuple(pose), (0.0,), DT)
        v0, w0, _, _ = posq().step(0.0, tuple(pose), (0.0,), DT)
        assert abs(v) / g.v_max + abs(w) / g.omega_max <= 1.0 + 1e-12
        assert v * w0 == pytest.approx(v0 * w, abs=1e-12)


# --- aicardi1995_robust: the filter and the hold at hand-computed states -----------------------


def test_robust_pose_filter_starts_at_the_measurement_and_low_passes_it():
    c = robust()  # filter_tau = 10 ms: a = 1 - exp(-0.1) = 0.0951626 per 1 ms hold
    a = 1.0 - math.exp(-0.1)
    _, _, mem, _ = c.step(0.0, (1.0, 0.5, 0.2), c.initial_memory(), DT)
    assert mem[:4] == pytest.approx((1.0, 0.5, 0.2, 1.0), abs=1e-15)  # started at the measured pose
    _, _, mem2, _ = c.step(DT, (2.0, 0.5, 0.2 + 0.1), mem, DT)
    assert mem2[0] == pytest.approx(1.0 + a * 1.0, rel=1e-14) and mem2[1] == pytest.approx(0.5)
    assert mem2[2] == pytest.approx(0.2 + a * 0.1, rel=1e-14)
    # the heading is filtered on the wrapped difference: from 3.1 toward -3.1 it goes up through pi
    _, _, m3, _ = c.step(0.0, (1.0, 0.5, 3.1), c.initial_memory(), DT)
    _, _, m4, _ = c.step(DT, (1.0, 0.5, -3.1), m3, DT)
    assert m4[2] == pytest.approx(3.1 + a * (2 * PI - 6.2), rel=1e-12)
    # the law sees the filtered pose: the commands equal aicardi1995/robot's at the filtered pose
    ref = controllers.get("aicardi1995").from_preset("robot", envelope=ENV)
    v, w, _, _ = c.step(DT, (2.0, 0.5, 0.3), mem, DT)
    vr, wr, _, _ = ref.step(DT, (mem2[0], mem2[1], mem2[2]), (0.0,), DT)
    assert (v, w) == pytest.approx((vr, wr), rel=1e-12)


def test_robust_hold_inside_the_goal_region_with_hysteresis():
    c = robust("robust_nofilter")
    # e = 2.24 mm < 4 mm: v = -15 (0.002 cos 0.1 + 0.001 sin 0.1) = -0.0313476, omega = -25 * 0.1 = -2.5
    # (|v|/1.28 + |omega|/5.818 = 0.454 < 1: inside the envelope, not scaled)
    v, w, mem, _ = c.step(0.0, (0.002, 0.001, 0.1), c.initial_memory(), DT)
    assert (v, w) == pytest.approx((-0.031347626208043204, -2.5), rel=1e-12) and mem[4] == 1.0
    # at 6 mm: still the hold once inside (left beyond 8 mm), the polar law when coming from outside
    pose = (0.006, 0.0, 0.1)
    vh, wh, mh, _ = c.step(0.0, pose, mem, DT)
    vp, wp, mp, _ = c.step(0.0, pose, c.initial_memory(), DT)
    ref = controllers.get("aicardi1995").from_preset("robot", envelope=ENV)
    assert (vh, wh) == pytest.approx((-15 * 0.006 * math.cos(0.1), -2.5), rel=1e-12) and mh[4] == 1.0
    assert (vp, wp) == pytest.approx(ref.step(0.0, pose, (0.0,), DT)[:2], rel=1e-12) and mp[4] == 0.0
    _, _, mo, _ = c.step(0.0, (0.0085, 0.0, 0.1), mem, DT)
    assert mo[4] == 0.0
    # a large heading error inside the region is scaled into the envelope like the law
    v, w, _, _ = c.step(0.0, (0.001, 0.0, 1.0), c.initial_memory(), DT)
    assert abs(v) / c.gains.v_max + abs(w) / c.gains.omega_max == pytest.approx(1.0)


@pytest.mark.parametrize("name, preset", [("posq", "bench_mr"), ("posq", "robot"), ("aicardi1995_robust", "robust"),
                                          ("aicardi1995_robust", "robust_nofilter")])
def test_bounded_baselines_batched_path_equals_scalar_path(name, preset):
    c = controllers.get(name).from_preset(preset, envelope=ENV)
    rng = np.random.default_rng(8)
    z = rng.normal(scale=2.0, size=(64, 3))
    z[0] = 0.0
    z[1] = [2.0, 0.0, 0.1]
    z[2] = [0.002, 0.001, 0.1]  # inside the goal region
    z[3] = [0.006, 0.0, -0.2]  # between r and 2 r
    z[4, 2] = 7.5
    mem0 = c.initial_memory()
    mem = tuple(np.full(64, m) for m in mem0)
    for step in range(3):  # three steps: the memory (filter, hold flag, held beta) evolves alike
        zb = z + 0.01 * step
        u0b, u1b, memb, sigb = c.step_batch(step * DT, tuple(zb.T), mem, DT)
        for i in range(64):
            u0, u1, mi, sig = c.step(step * DT, tuple(zb[i]), tuple(float(m[i]) for m in mem), DT)
            np.testing.assert_allclose([u0, u1], [u0b[i], u1b[i]], rtol=1e-13, atol=1e-15)
            np.testing.assert_allclose(mi, [m[i] for m in memb], rtol=1e-13, atol=1e-15)
            np.testing.assert_allclose(sig, [s[i] for s in sigb], rtol=1e-13, atol=1e-15)
        mem = memb


def scn(name, preset, initial, duration=30.0, dt=1e-2, **extra):
    d = {"name": "bounded", "plant": "ideal", "duration": duration, "control_dt": dt,
         "initial": dict(zip(("x", "y", "theta"), initial)), "controller": {"name": name, "preset": preset},
         "ideal": {"model": "unicycle"}}
    d.update(extra)
    return scenario.from_data(d)


STARTS = [(1.0, 0.5, 0.0), (-2.0, 1.0, 2.5), (0.3, -3.0, -3.0), (5.0, 5.0, 1.2), (0.05, 0.0, 0.0)]


@pytest.mark.parametrize("name, preset", [("posq", "bench_mr"), ("posq", "robot"), ("aicardi1995_robust", "robust")])
def test_bounded_baselines_settle_on_the_ideal_unicycle(name, preset):
    for init in STARTS:
        (run,) = runner.run(scn(name, preset, init))
        assert run.status == "ok", init
        f = run.trajectory.final
        assert max(abs(f["x"]), abs(f["y"]), abs(float(wrap_angle(f["theta"])))) <= 0.01, (init, f)
        # bounded speed: at most K_rho (POSQ) or v_max (the envelope) from 7 m: settles within 20 s
        assert run.metrics["settling_time"] is not None and run.metrics["settling_time"] < 20.0, init


def test_robust_hold_equilibrium_under_a_constant_body_speed_disturbance():
    # inside the region, a constant body-speed error D0 [m/s], D1 [rad/s] is balanced where
    # -k1 e_x + D0 = 0 and -k2 phi + D1 = 0: e_x = D0 / k1 = 3.333 mm, phi = D1 / k2 = 3.2 mrad
    d0, d1 = 0.05, 0.08
    s = scn("aicardi1995_robust", "robust", (0.003, 0.001, 0.0), duration=5.0, dt=1e-3,
            disturbance={"D0": [{"type": "constant", "value": d0}], "D1": [{"type": "constant", "value": d1}]})
    s = scenario.from_data({**s.to_dict(), "ideal": {"model": "unicycle", "disturbance_reading": "body"}})
    (run,) = runner.run(s)
    f = run.trajectory.final
    th = float(wrap_angle(f["theta"]))
    assert th == pytest.approx(d1 / 25.0, rel=1e-6)
    assert f["x"] * math.cos(th) + f["y"] * math.sin(th) == pytest.approx(d0 / 15.0, rel=1e-6)
    assert run.trajectory.columns["in_goal_zone"][-1] == 1.0
