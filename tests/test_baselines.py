"""The calibration baselines: Aicardi et al. (1995) in unicycle coordinates, Astolfi (1996) on the
chained form. Their laws at hand-computed states, the Lyapunov decrease of Aicardi's law, the
batched path, and their settling on the ideal plants over five decades of initial distance."""

import math

import numpy as np
import pytest

from ftctrl import controllers, runner, scenario
from ftctrl.mathops import ARRAY, SCALAR

DT = 1e-3
PI = math.pi


# the warehouse AMR's envelope (models/warehouse_amr: R 0.08 m, L 0.44 m, 20 rad/s) for the robot-scaled presets;
# tests/test_robots.py checks that a scenario scales them from its own compiled robot
AMR_ENVELOPE = {"wheel_radius": 0.08, "track": 0.44, "wheel_speed_limit": 20.0}


def aicardi(preset="robotarium"):
    return controllers.get("aicardi1995").from_preset(preset, envelope=AMR_ENVELOPE)


def astolfi():
    return controllers.get("astolfi1996")()


# --- Aicardi et al. (1995): the law at hand-computed states ------------------------------------
# robotarium preset: gamma = 1, k = 2.7, h = 1.  e = |(x, y)|, theta = atan2(-y, -x), alpha = theta - phi,
# v = gamma cos(alpha) e, omega = k alpha + gamma cos(alpha) (sin(alpha)/alpha) (alpha + h theta).


@pytest.mark.parametrize(
    "pose, v, omega, alpha, theta",
    [
        # behind the goal, facing it: e = 1, theta = atan2(0, 1) = 0, alpha = 0 -> v = 1, omega = 0
        ((-1.0, 0.0, 0.0), 1.0, 0.0, 0.0, 0.0),
        # below the goal, heading +x: theta = atan2(1, 0) = pi/2, alpha = pi/2, cos(alpha) = 0
        # -> v = 0, omega = 2.7 pi/2 = 4.241150082346221
        ((0.0, -1.0, 0.0), 0.0, 2.7 * PI / 2, PI / 2, PI / 2),
        # facing the goal from (-1, -1): theta = atan2(1, 1) = pi/4, alpha = 0, e = sqrt(2)
        # -> v = sqrt(2) = 1.4142135623730951, omega = 0 + 1 * 1 * (0 + pi/4) = 0.7853981633974483
        ((-1.0, -1.0, PI / 4), math.sqrt(2.0), PI / 4, 0.0, PI / 4),
        # in front of the goal on its +x half-line, facing away: theta = atan2(0, -1) = pi, alpha = pi
        # -> v = cos(pi) = -1 (reverses), omega = 2.7 pi + (-1) (sin(pi)/pi = 0) (2 pi) = 8.482300164692441
        ((1.0, 0.0, 0.0), -1.0, 2.7 * PI, PI, PI),
        # generic: e = sqrt(5) = 2.2360680, theta = atan2(-1, 2) = -0.4636476, alpha = -0.7636476,
        # cos(alpha) = 0.7223183, sin(alpha)/alpha = 0.9056020 -> v = 0.7223183 * 2.2360680 = 1.6151528,
        # omega = 2.7 (-0.7636476) + 0.7223183 * 0.9056020 * (-0.7636476 - 0.4636476)
        #       = -2.0618485 - 0.8028142 = -2.8646627
        ((-2.0, 1.0, 0.3), 1.6151528, -2.8646627, -0.7636476, -0.4636476),
    ],
)
def test_aicardi_law_at_hand_computed_states(pose, v, omega, alpha, theta):
    u0, u1, mem, (e, a, th) = aicardi().step(0.0, pose, (), DT)
    assert (u0, u1) == pytest.approx((v, omega), abs=5e-7)
    assert (a, th) == pytest.approx((alpha, theta), abs=5e-7)
    assert e == pytest.approx(math.hypot(pose[0], pose[1]), rel=1e-15) and mem == ()


def test_aicardi_robot_preset_scales_into_the_wheel_envelope_keeping_the_curvature():
    g = aicardi("robot").gains
    # warehouse AMR at 80 %: v_max = 0.8 * 0.08 m * 20 rad/s = 1.28 m/s,
    # omega_max = 0.8 * 2 * 0.08 * 20 / 0.44 = 5.818181818 rad/s
    assert (g.v_max, g.omega_max) == pytest.approx((1.28, 5.818181818181818), rel=1e-12)
    # state (1, 0, 0) of the paper table: v = -1, omega = 2.7 pi = 8.4823002;
    # r = 1/1.28 + 8.4823002/5.8181818 = 0.78125 + 1.4579054 = 2.2391454, s = 1/r = 0.4465990
    # -> v = -0.4465990, omega = 8.4823002 * 0.4465990 = 3.7881865
    v, w, _, _ = aicardi("robot").step(0.0, (1.0, 0.0, 0.0), (), DT)
    assert (v, w) == pytest.approx((-0.4465990, 3.7881865), abs=5e-7)
    # inside the envelope nothing changes: (-0.5, 0, 0) asks for v = 0.5, omega = 0
    assert aicardi("robot").step(0.0, (-0.5, 0.0, 0.0), (), DT)[:2] == (0.5, 0.0)
    rng = np.random.default_rng(3)
    pose = tuple(rng.uniform(-5.0, 5.0, size=(3, 500)))
    vp, wp, _, _ = aicardi().step_batch(0.0, pose, (), DT)
    vr, wr, _, _ = aicardi("robot").step_batch(0.0, pose, (), DT)
    assert np.all(np.abs(vr) / 1.28 + np.abs(wr) / 5.818181818181818 <= 1.0 + 1e-12)
    s = vr / vp
    np.testing.assert_allclose(wr, s * wp, rtol=1e-12)  # one factor for both: the curvature is kept
    assert np.all((s > 0.0) & (s <= 1.0))


def test_aicardi_alpha_to_zero_and_angle_wrapping():
    c = aicardi()
    # alpha -> 0: cos(alpha) sin(alpha)/alpha -> 1, so omega is continuous through alpha = 0
    # robot at (-1, -1) facing pi/4 + a: alpha = -a
    w0 = c.step(0.0, (-1.0, -1.0, PI / 4), (), DT)[1]
    for a in (1e-12, -1e-9, 1e-6):
        wa = c.step(0.0, (-1.0, -1.0, PI / 4 + a), (), DT)[1]
        # omega = 2.7 (-a) + (1 - O(a^2)) (-a + pi/4): the difference is -3.7 a to first order
        assert wa - w0 == pytest.approx(-3.7 * a, rel=1e-4, abs=1e-15)
    # the heading enters modulo 2 pi: a robot that has turned a full circle gets the same inputs
    for pose in ((0.3, -1.0, 1.2), (2.0, 0.5, -0.4), (1.0, 0.0, 0.0)):
        a = c.step(0.0, pose, (), DT)
        for n in (-2, 1, 3):
            b = c.step(0.0, (pose[0], pose[1], pose[2] + 2 * PI * n), (), DT)
            assert b[:2] == pytest.approx(a[:2], abs=1e-12)
            assert -PI < b[3][1] <= PI
    # theta on the +x half-line is pi, for y = 0.0 and y = -0.0 alike (no -pi from atan2(-0.0, x))
    assert c.step(0.0, (2.0, 0.0, 0.1), (), DT)[3][2] == PI
    assert c.step(0.0, (2.0, -0.0, 0.1), (), DT)[3][2] == PI
    # at the goal: theta = atan2(0, 0) = 0, alpha = -phi; heading 0 there is an equilibrium
    assert c.step(0.0, (0.0, 0.0, 0.0), (), DT)[:2] == (0.0, 0.0)
    # and a robot on the goal turns on the spot toward heading 0:
    # omega = 2.7 (-0.5) + cos(0.5) sin(-0.5) = -1.35 - 0.8775826 * 0.4794255 = -1.7707355
    v, w, _, _ = c.step(0.0, (0.0, 0.0, 0.5), (), DT)
    assert v == 0.0 and w == pytest.approx(-1.7707355, abs=5e-7)


@pytest.mark.parametrize("preset", ["robotarium", "robot"])
def test_aicardi_lyapunov_function_decreases_at_random_states(preset):
    """V = (lambda e^2 + alpha^2 + h theta^2)/2: dV/dt through the Cartesian kinematics (7) with
    the law's (v, omega) and the exact partial derivatives of e, alpha, theta in (x, y, phi):
    de = (x dx + y dy)/e, dtheta = (x dy - y dx)/e^2, dalpha = dtheta - dphi. It must equal
    s (-lambda gamma cos^2(alpha) e^2 - k alpha^2) (s = 1 unscaled) and be negative."""
    c = aicardi(preset)
    g = c.gains
    rng = np.random.default_rng(11)
    n = 2000
    r = 10.0 ** rng.uniform(-3.0, 2.0, n)
    ang = rng.uniform(-PI, PI, n)
    x, y, phi = r * np.cos(ang), r * np.sin(ang), rng.uniform(-3 * PI, 3 * PI, n)
    v, w, _, (e, alpha, theta) = c.step_batch(0.0, (x, y, phi), (), DT)
    xd, yd, phid = v * np.cos(phi), v * np.sin(phi), w  # (7)
    ed = (x * xd + y * yd) / e
    thd = (x * yd - y * xd) / e**2
    ad = thd - phid
    for lam in (0.1, 1.0, 7.0):
        terms = (lam * e * ed, alpha * ad, g.h * theta * thd)
        vdot = sum(terms)
        s = v / (g.gamma * np.cos(alpha) * e) if preset == "robot" else 1.0
        closed = s * (-lam * g.gamma * np.cos(alpha) ** 2 * e**2 - g.k * alpha**2)
        assert np.all(np.abs(vdot - closed) <= 1e-12 * sum(np.abs(t) for t in terms))  # rounding only
        assert np.all(vdot < 0.0)


# --- Astolfi (1996): the law at hand-computed states -------------------------------------------
# poles23 preset (this project's choice, not published): k = 1, p2 = -6, p3 = 12.
# u0 = -k z0, u1 = p2 z2 + p3 z1/z0.


@pytest.mark.parametrize(
    "z, u0, u1, zeta",
    [
        ((2.0, 1.0, 0.5), -2.0, 3.0, 0.5),  # zeta = 1/2; u1 = -6 * 0.5 + 12 * 0.5 = 3
        ((-0.5, 0.25, -1.0), 0.5, 0.0, -0.5),  # zeta = -1/2; u1 = 6 - 6 = 0
        ((0.0, 1.0, 0.5), 0.1, -3.0, 0.0),  # on z0 = 0: the kick u0 = 0.1, zeta := 0, u1 = -6 * 0.5
        ((0.0, 0.0, 0.5), 0.0, -3.0, 0.0),  # z0 = z1 = 0: no kick, u1 = -6 * 0.5
        ((0.0, 0.0, 0.0), 0.0, 0.0, 0.0),  # the origin is an equilibrium
    ],
)
def test_astolfi_law_at_hand_computed_states(z, u0, u1, zeta):
    a, b, mem, (zt,) = astolfi().step(0.0, z, (), DT)
    assert (a, b, zt) == pytest.approx((u0, u1, zeta), abs=1e-15) and mem == ()


def test_astolfi_poles23_gains_place_the_sigma_process_poles_at_minus_2_and_minus_3():
    g = astolfi().gains
    # d/dt [z2, zeta] = [[p2, p3], [-k, k]] [z2, zeta]: trace = -6 + 1 = -5, det = -6 * 1 + 12 * 1 = 6,
    # s^2 + 5 s + 6 = (s + 2)(s + 3)
    a = np.array([[g.p2, g.p3], [-g.k, g.k]])
    assert sorted(np.linalg.eigvals(a).real) == pytest.approx([-3.0, -2.0], rel=1e-12)
    # the same matrix, from the law through (9): finite differences of (dz2/dt, dzeta/dt) at a state
    z0, z1, z2 = 1.7, -0.4, 0.3
    u0, u1, _, (zeta,) = astolfi().step(0.0, (z0, z1, z2), (), DT)
    zeta_dot = (u0 * z2) / z0 - z1 * u0 / z0**2  # d(z1/z0)/dt with dz1 = u0 z2, dz0 = u0
    assert (u1, zeta_dot) == pytest.approx(tuple(a @ [z2, zeta]), rel=1e-12)


# --- both: the batched path equals the scalar path ---------------------------------------------


@pytest.mark.parametrize("name, preset", [("aicardi1995", "robotarium"), ("aicardi1995", "robot"), ("astolfi1996", "poles23")])
def test_baseline_batched_path_equals_scalar_path(name, preset):
    c = controllers.get(name).from_preset(preset, envelope=AMR_ENVELOPE)
    rng = np.random.default_rng(5)
    z = rng.normal(scale=3.0, size=(64, 3))
    z[0] = 0.0  # at the goal / origin
    z[1] = [2.0, 0.0, 0.1]  # on the +x half-line (theta = pi)
    z[2] = [-1.0, -1.0, PI / 4]  # alpha = 0 exactly
    z[3] = [0.0, 1.0, 0.5]  # z0 = 0: Astolfi's kick
    z[4] = [1e-12, -1e-12, 1e-12]
    z[5, 2] = 7.5  # a heading beyond 2 pi
    for t in (0.0, 5.0):
        u0b, u1b, _, sigb = c.step_batch(t, tuple(z.T), (), DT)
        for i in range(64):
            u0, u1, _, sig = c.step(t, tuple(z[i]), (), DT)
            np.testing.assert_allclose([u0, u1], [u0b[i], u1b[i]], rtol=1e-14, atol=1e-300)
            np.testing.assert_allclose(sig, [s[i] for s in sigb], rtol=1e-14, atol=1e-300)
    for ops in (SCALAR, ARRAY):
        assert ops.sinc(0.0) == 1.0 and float(ops.wrap(-PI)) == PI and float(ops.wrap(3 * PI / 2)) == -PI / 2


def scn(name, initial, model, preset=None, duration=40.0, control_dt=DT, disturbance="none", **extra):
    return scenario.from_data({
        "name": "baseline", "plant": "ideal", "duration": duration, "control_dt": control_dt,
        "initial": dict(zip(("x", "y", "theta"), initial)),
        "controller": {"name": name, **({"preset": preset} if preset else {})},
        "disturbance": {"preset": disturbance, **extra}, "ideal": {"model": model},
    })


def test_batched_runs_equal_single_runs():
    for name, model, init in (("aicardi1995", "unicycle", (0.3, -1.0, 1.2)), ("astolfi1996", "chained", (1.0, 1.0, 0.4636476))):
        s = scn(name, init, model, duration=6.0)
        (single,) = runner.run(s)
        (res,) = runner.run_ideal_batch_metrics(s, [init])
        assert res["failure"] is None and single.status == "ok"
        for k in ("x", "y", "theta"):
            assert res["final"][k] == pytest.approx(single.trajectory.final[k], abs=1e-12)


# --- settling on the ideal plants over five decades of initial distance ------------------------


def settling(run, tol=0.01):
    """Earliest time after which max(|x|, |y|, |wrap(theta)|) <= tol to the end (None if never):
    the heading modulo 2 pi (the ideal unicycle plant does not wrap it; a robot that settles at
    theta = 2 pi is at the goal pose)."""
    c = run.trajectory.columns
    th = np.abs(ARRAY.wrap(c["theta"]))
    err = np.maximum(np.maximum(np.abs(c["x"]), np.abs(c["y"])), th)
    out = np.flatnonzero(~(err <= tol))
    if out.size == 0:
        return 0.0
    return None if out[-1] == err.size - 1 else float(c["t"][out[-1] + 1])


def initials(seed=2024, per_decade=3):
    """Seeded directions and headings at 0.01, 0.1, 1, 10, 100 m."""
    rng = np.random.default_rng(seed)
    out = []
    for r in (0.01, 0.1, 1.0, 10.0, 100.0):
        for _ in range(per_decade):
            a, th = rng.uniform(-PI, PI), rng.uniform(-1.2, 1.2)
            out.append((r, (r * math.cos(a), r * math.sin(a), th)))
    return out


# three seeded directions per decade, settling (tolerance 0.01 m / rad, heading mod 2 pi) within a
# bound; the measured table over 20 directions per decade is benchmarks/baselines.py's section of
# docs/benchmarks.md ("Baselines on the ideal plants")
CASES = {
    # name, model, preset, duration, control_dt, upper bound on the settling time [s]
    "aicardi1995/robotarium": ("aicardi1995", "unicycle", "robotarium", 40.0, 1e-3, 20.0),
    "aicardi1995/robot": ("aicardi1995", "unicycle", "robot", 150.0, 1e-2, 100.0),
    "astolfi1996/poles23": ("astolfi1996", "chained", "poles23", 20.0, 1e-3, 12.0),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_baseline_settles_from_five_decades_of_initial_distance(case):
    name, model, preset, duration, dt, bound = CASES[case]
    times = []
    starts = initials()
    # one batch (each member equals its single run bit for bit: tests/test_batch_exact.py); the
    # settling time is the metric's, tolerance 0.01 m / rad with the heading modulo 2 pi (= settling())
    s = scn(name, starts[0][1], model, preset=preset, duration=duration, control_dt=dt)
    assert s.metrics.tolerance == 0.01
    for (r, init), res in zip(starts, runner.run_ideal_batch_metrics(s, [init for _, init in starts]), strict=True):
        assert res["failure"] is None, (r, init, res["failure"])
        ts = res["metrics"]["settling_time"]
        assert ts is not None and ts <= bound, (r, init, ts)
        times.append((r, ts))
    # the distance decays exponentially: settling grows at most logarithmically with it, or linearly
    # at the envelope's top speed (robot: 1.28 m/s from 100 m)
    worst = {r: max(t for rr, t in times if rr == r) for r, _ in times}
    # (the robot's path is curved: up to 1.25 times the straight line at top speed, measured)
    assert worst[100.0] <= worst[1.0] + (1.25 * 100.0 / 1.28 if preset == "robot" else 3 * math.log(100.0))


def test_aicardi_may_settle_at_a_heading_of_2_pi_which_the_settling_metric_counts():
    """From (0.7158, 0.6982, 1.17), in front of the goal, alpha = wrap(-3.54) = 2.74: the robot
    reverses, turns left and ends at the goal pose with theta = 2 pi (measured). The ideal unicycle
    plant does not wrap theta; the metrics take the heading modulo 2 pi (``mathops.wrap``,
    as the MuJoCo plant's atan2 does), so the run settles at 15.2 s."""
    (run,) = runner.run(scn("aicardi1995", (0.7158, 0.6982, 1.17), "unicycle", duration=40.0))
    f = run.trajectory.final
    assert f["theta"] == pytest.approx(2 * PI, abs=1e-6) and max(abs(f["x"]), abs(f["y"])) < 1e-12
    assert settling(run) == pytest.approx(15.21, abs=0.02)
    assert run.metrics["settling_time"] == pytest.approx(settling(run), abs=1e-9)


def test_aicardi_turns_through_theta_pi_half_without_failing():
    """Below the goal, heading up: the robot turns through pi/2 and beyond (max |theta| = 2.26 rad
    measured) and settles, on the unicycle plant; on the chained plant (9) the same start meets the
    tan(theta) singularity."""
    (run,) = runner.run(scn("aicardi1995", (0.3, -1.0, 1.2), "unicycle", duration=25.0))
    th = run.trajectory.columns["theta"]
    assert run.status == "ok" and np.max(np.abs(th)) > PI / 2 + 0.5
    assert settling(run) == pytest.approx(14.38, abs=0.05)
    (chained,) = runner.run(scn("aicardi1995", (0.3, -1.0, 1.2), "chained", duration=25.0))
    assert chained.trajectory.failure is not None and "tan(theta) singularity" in chained.trajectory.failure.reason


# --- the paper's disturbance cases: what happens (measured, not assumed) -----------------------


def test_aicardi_under_the_papers_case2_meets_the_disturbance_singularity_of_the_unicycle_plant():
    """D0 of (9) perturbs dx/dt; on the unicycle plant it enters as D0/cos(theta). Aicardi's law,
    steering near the goal, swings the heading through pi/2 and the run ends there (measured for
    every start of the decade table and for the bundled start). With D0 = 0 and case 2's
    D1 = 0.3 sin(t) alone the run completes with a bounded final error."""
    (run,) = runner.run(scn("aicardi1995", (-1.0, 0.5, 0.0), "unicycle", duration=30.0, disturbance="case2"))
    fl = run.trajectory.failure
    assert fl is not None and fl.reason.startswith("disturbance singularity")
    d1_only = scn("aicardi1995", (-1.0, 0.5, 0.0), "unicycle", duration=30.0,
                  D1=[{"type": "sin", "amplitude": 0.3, "frequency": 1.0}])
    (run,) = runner.run(d1_only)
    f = run.trajectory.final
    assert run.status == "ok" and settling(run) is None  # never within 0.01
    assert max(abs(f["x"]), abs(f["y"])) < 0.1 and abs(ARRAY.wrap(f["theta"])) < 0.2


@pytest.mark.parametrize("case, duration, outcome", [
    ("case1", 12.0, (0.0064, 1e-4, 0.053)), ("case1", 40.0, 17.504),
    ("case2", 12.0, (0.139, 0.0028, 0.0066)), ("case2", 40.0, (0.142, 0.0029, 0.0042)),
    ("case3", 12.0, (0.194, 0.0033, 0.0193)), ("case3", 40.0, (0.209, 0.0032, 0.0071)),
])
def test_astolfi_under_the_papers_cases(case, duration, outcome):
    """From the bundled start (1, 1, atan 0.5) on the chained plant: z0 follows dz0/dt = -z0 + D0
    and never settles; case 1's fast D0 (0.3 sin 25t + 0.1 cos 10t) drives z0 through 0 while
    z1 != 0, z1/z0 blows up and the run meets the tan(theta) singularity at t = 17.50 s (a 12 s run
    ends just before, outside the band); cases 2 and 3 stay bounded (final values measured)."""
    (run,) = runner.run(scn("astolfi1996", (1.0, 1.0, 0.4636476), "chained", duration=duration, disturbance=case))
    if not isinstance(outcome, tuple):
        fl = run.trajectory.failure
        assert fl is not None and "tan(theta) singularity" in fl.reason and fl.t == pytest.approx(outcome, abs=2e-3)
        return
    f = run.trajectory.final
    assert run.status == "ok" and settling(run) is None
    assert all(abs(f[k]) < bound for k, bound in zip(("x", "y", "theta"), outcome))


def test_bundled_baseline_scenarios_run_through_the_cli(tmp_path, capsys):
    """``ftctrl run`` writes a unicycle controller's log (no z or u columns: its state and inputs
    are x_fb, y_fb, theta_fb, v_cmd, omega_cmd) and the chained baseline's."""
    import json

    import pyarrow.parquet as pq

    from ftctrl import cli

    for name, settle, cols in (("baseline_aicardi1995", 15.785, {"v_cmd", "omega_cmd", "alpha", "theta_goal"}),
                               ("baseline_astolfi1996", 4.603, {"z0", "u0", "u1", "zeta"})):
        out = tmp_path / name
        assert cli.main(["run", name, "--out", str(out)]) == 0
        (run,) = json.loads((out / "summary.json").read_text())["runs"]
        assert run["status"] == "ok" and run["metrics"]["settling_time"] == pytest.approx(settle, abs=1e-3)
        assert cols <= set(pq.read_table(out / "ideal" / "timeseries.parquet").column_names)
    capsys.readouterr()
