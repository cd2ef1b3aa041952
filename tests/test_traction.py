"""Issue 11, sections 2 and 3: D0, D1 as wheel-velocity errors (``disturbance_mapping:
wheel_velocity``), the traction report (what the forces ask of the wheels against mu N), and the
rate limit on the wheel set-points (``mujoco.rate_limit``)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers import ConstantInput

from ftctrl import cli, runner, scenario
from ftctrl.config import ConfigError
from ftctrl.disturbances import PRESETS, Constant, Disturbance
from ftctrl.loop import simulate
from ftctrl.mathops import ARRAY, SCALAR
from ftctrl.plants.base import RunFailure
from ftctrl.plants.inverse_map import rate_limit
from ftctrl.plants.mujoco.batch import MujocoPlantBatch
from ftctrl.plants.mujoco.config import Force, MujocoSpec, RateLimit
from ftctrl.plants.mujoco.plant import MujocoPlant

ROOT = Path(__file__).resolve().parents[1]
DT = 1e-3
CONST = Disturbance((Constant(0.1),), (Constant(0.2),))  # D0 = 0.1 m/s, D1 = 0.2 1/s
# the warehouse AMR (models/warehouse_amr/warehouse_amr.xml): wheel radius R = 0.08 m, track L = 0.44 m
R, L = 0.08, 0.44


def mapping(name: str, **kw) -> MujocoSpec:
    return MujocoSpec(disturbance_mapping=name, **kw)


# --- section 2: the wheel_velocity mapping --------------------------------------------------------


def test_wheel_velocity_set_points_for_chained_inputs_by_hand():
    # theta = 0.3, u0 = 0.5, u1 = 0.4, D0 = 0.1, D1 = 0.2 (held from t = 0):
    #   v = (u0 + D0) / cos(0.3) = 0.6 / 0.955336 = 0.628051 m/s
    #   omega = (u1 + D1) cos^2(0.3) = 0.6 * 0.912668 = 0.547601 rad/s
    #   w_l = (v - omega L/2) / R = (0.628051 - 0.120472) / 0.08 = 6.344737 rad/s
    #   w_r = (v + omega L/2) / R = (0.628051 + 0.120472) / 0.08 = 9.356542 rad/s
    plant = MujocoPlant(mapping("wheel_velocity"), (0.0, 0.0, 0.3), CONST, DT, 10)
    assert (plant.geo.radius, plant.geo.track) == pytest.approx((R, L))
    plant.step(0, 0.5, 0.4)
    c = plant.columns(None, 0, 1)
    assert c["wheel_cmd_l"][0] == pytest.approx(6.344737, abs=1e-5)
    assert c["wheel_cmd_r"][0] == pytest.approx(9.356542, abs=1e-5)
    assert plant.data.ctrl[plant.geo.act_l] == c["wheel_cmd_l"][0]
    # the controller's own command, through (8) alone, is what v_cmd, omega_cmd log
    assert (c["v_cmd"][0], c["omega_cmd"][0]) == pytest.approx((0.5 / math.cos(0.3), 0.4 * math.cos(0.3) ** 2))
    assert not np.any(plant.data.xfrc_applied)  # no wrench: the disturbance reaches the robot through the servos
    assert "traction_force_ratio" not in c  # and so no traction report
    # the servo_inverse default commands what (8) alone gives, and pushes the chassis instead
    ref = MujocoPlant(MujocoSpec(), (0.0, 0.0, 0.3), CONST, DT, 10)
    ref.step(0, 0.5, 0.4)
    rc = ref.columns(None, 0, 1)
    assert rc["wheel_cmd_l"][0] == pytest.approx((0.5 / math.cos(0.3) - 0.4 * math.cos(0.3) ** 2 * L / 2) / R)
    assert np.any(ref.data.xfrc_applied)


def test_wheel_velocity_set_points_for_unicycle_inputs_and_the_batch():
    # v = 0.5, omega = 0.4 at theta = 0.3: v' = v + D0 / cos(0.3) = 0.5 + 0.1046752 = 0.6046752 m/s,
    # omega' = omega + D1 cos^2(0.3) = 0.4 + 0.1825337 = 0.5825337 rad/s, omega' L/2 = 0.1281574 m/s,
    # w_l = (0.6046752 - 0.1281574) / 0.08 = 5.956472, w_r = (0.6046752 + 0.1281574) / 0.08 = 9.160408 rad/s
    plant = MujocoPlant(mapping("wheel_velocity"), (0.0, 0.0, 0.3), CONST, DT, 10, inputs="unicycle")
    plant.step(0, 0.5, 0.4)
    c = plant.columns(None, 0, 1)
    assert (c["wheel_cmd_l"][0], c["wheel_cmd_r"][0]) == pytest.approx((5.956472, 9.160408), abs=1e-5)
    assert (c["v_cmd"][0], c["omega_cmd"][0]) == (0.5, 0.4)
    # the batch calls the same function: the same set-points, member by member
    for inputs, u in (("unicycle", (0.5, 0.4)), ("chained", (0.5, 0.4))):
        b = MujocoPlantBatch(mapping("wheel_velocity"), ((0.0, 1.0), (0.0, 0.0), (0.3, -0.2)), CONST, DT, 10, nthread=1,
                             inputs=inputs)
        b.step(0, np.array([u[0]] * 2), np.array([u[1]] * 2), np.ones(2, dtype=bool))
        for i, th in enumerate((0.3, -0.2)):
            one = MujocoPlant(mapping("wheel_velocity"), (0.0, 0.0, th), CONST, DT, 10, inputs=inputs)
            one.step(0, *u)
            assert b.ctrl[i, one.geo.act_l] == pytest.approx(one.data.ctrl[one.geo.act_l], rel=1e-15)
            assert b.ctrl[i, one.geo.act_r] == pytest.approx(one.data.ctrl[one.geo.act_r], rel=1e-15)


def test_wheel_velocity_unicycle_fails_at_the_disturbance_singularity():
    # a unicycle controller turning in place: D0 / cos(theta) is singular at pi/2, so the run
    # fails there (as the ideal unicycle plant does), and only with D0 != 0
    plant = MujocoPlant(mapping("wheel_velocity"), (0.0, 0.0, 1.2), CONST, DT, 2000, inputs="unicycle")
    with pytest.raises(RunFailure, match="disturbance singularity"):
        for k in range(2000):
            plant.step(k, 0.0, 2.0)
    assert plant._theta_fb > math.pi / 2 - 1e-3
    free = MujocoPlant(mapping("wheel_velocity"), (0.0, 0.0, 1.2), Disturbance((), (Constant(0.2),)), DT, 2000,
                       inputs="unicycle")
    for k in range(700):  # D1 alone: nothing singular, the robot turns past pi/2
        free.step(k, 0.0, 2.0)
    assert free.true_pose()[2] > 1.8


def test_wheel_velocity_is_a_documented_choice_and_others_are_refused():
    s = scenario.load(ROOT / "scenarios" / "physics_case1_anftsmc.yaml", ["mujoco.disturbance_mapping=wheel_velocity"])
    assert s.mujoco.disturbance_mapping == "wheel_velocity"
    with pytest.raises(ConfigError, match="wheel_velocity"):
        scenario.load(ROOT / "scenarios" / "physics_case1_anftsmc.yaml", ["mujoco.disturbance_mapping=wheels"])


# --- section 2: the traction report ---------------------------------------------------------------


def test_traction_ratio_against_a_hand_computation():
    # The robot (warehouse_amr.xml): chassis 28 kg at x = -0.15 m, caster 0.3 kg on it at x = -0.42 m
    # (its contact too), wheels 2 x 1.5 kg on the axle (x = 0); M = 31.3 kg, x_com = -0.13818 m.
    # Moments about the caster contact: N_wheels = M g (0.42 - 0.13818) / 0.42 = 31.3 * 9.81 *
    # 0.670996 = 206.01 N. mu = 0.7 (the override) -> 144.21 N and 144.22 * L/2 = 31.73 N m.
    # servo_inverse (wrench.py) for constant D0 = 0.1, D1 = 0.2 (no rates) at theta = 0.3:
    # F = b_v D0 / cos(theta) = 1562.5 * 0.1 / 0.955336 = 163.55 N -> ratio 163.55 / 144.22 = 1.1341;
    # tau = b_w D1 cos^2(theta) = 75.625 * 0.2 * 0.912668 = 13.804 N m -> ratio 13.804 / 31.73 = 0.4351
    M, x_com = 31.3, (28 * -0.15 + 0.3 * -0.42) / 31.3
    n_wheels = M * 9.81 * (0.42 + x_com) / 0.42
    assert n_wheels == pytest.approx(206.01, abs=0.01)
    plant = MujocoPlant(MujocoSpec(friction=0.7), (0.0, 0.0, 0.3), CONST, DT, 10)
    assert (plant.b_v, plant.b_w) == pytest.approx((1562.5, 75.625))
    tr = simulate(ConstantInput(0.0, 0.0), plant, 1)
    c = tr.columns
    assert plant.traction.normal_load == pytest.approx(n_wheels, rel=2e-3)  # MuJoCo's soft contacts
    assert plant.traction.mu == 0.7
    assert c["traction_force_ratio"][0] == pytest.approx(1.1341, rel=3e-3)
    assert c["traction_torque_ratio"][0] == pytest.approx(0.4351, rel=3e-3)
    # exactly: the applied wrench over what the contacts carry
    assert c["traction_force_ratio"][0] == pytest.approx(1562.5 * 0.1 / math.cos(0.3) / (0.7 * plant.traction.normal_load))
    m = runner.run_on(scenario.from_data({**_scn(), "mujoco": {"friction": 0.7}, "duration": 0.001,
                                          "initial": {"x": 0.0, "y": 0.0, "theta": 0.3}}), "mujoco").metrics
    assert m["traction_force_ratio"] == pytest.approx(c["traction_force_ratio"][0])
    assert m["traction_available_force"] == pytest.approx(0.7 * plant.traction.normal_load)
    assert m["traction_available_torque"] == pytest.approx(0.7 * plant.traction.normal_load * L / 2)
    assert m["traction_mu"] == 0.7 and m["traction_normal_load"] == pytest.approx(n_wheels, rel=2e-3)
    # at heading 0 (the nominal, what D asks whatever the heading): 156.25 N / 144.22 N
    assert m["traction_force_ratio_nominal"] == pytest.approx(156.25 / (0.7 * plant.traction.normal_load))
    assert m["traction_torque_ratio_nominal"] == pytest.approx(75.625 * 0.2 / (0.7 * plant.traction.normal_load * L / 2))


def _scn():
    return {"name": "trac", "duration": 0.5, "control_dt": DT, "initial": {"x": 0.5, "y": 0.2, "theta": 0.1},
            "plant": "mujoco", "controller": {"name": "anftsmc", "preset": "physics"},
            "disturbance": {"D0": [{"type": "constant", "value": 0.1}], "D1": [{"type": "constant", "value": 0.2}]}}


def test_raw_forces_are_reported_against_traction():
    # a 300 N side push at the axle midpoint (body frame) and a 20 N m yaw torque: 300 / 206 = 1.456 and,
    # about the axle midpoint (the push has no moment there), 20 / 45.33 = 0.441
    cfg = MujocoSpec(disturbance_mapping="none", forces=(Force(frame="body", fy=(Constant(300.0),), tz=(Constant(20.0),)),))
    plant = MujocoPlant(cfg, (0.0, 0.0, 0.0), PRESETS["none"], DT, 50)
    tr = simulate(ConstantInput(0.0, 0.0), plant, 50)
    n = plant.traction.normal_load
    # (the world-frame sum: the chassis tilts a little under the push)
    assert np.allclose(tr.columns["traction_force_ratio"], 300.0 / n, rtol=1e-5)
    assert np.allclose(tr.columns["traction_torque_ratio"], 20.0 / (n * L / 2), rtol=1e-5)


def test_runs_without_forces_have_no_traction_keys():
    s = scenario.from_data({**_scn(), "mujoco": {"disturbance_mapping": "none"}})
    (r,) = runner.run(s)
    assert not any(k.startswith("traction") for k in r.metrics)
    assert "traction_force_ratio" not in r.trajectory.columns


@pytest.mark.parametrize("mujoco", [{"disturbance_mapping": "none"}, {}, {"rate_limit": {"mode": "curvature"}},
                                    {"disturbance_mapping": "wheel_velocity", "rate_limit": {"mode": "wheel"}}])
def test_the_memory_estimate_counts_the_optional_columns(mujoco):
    from ftctrl import limits

    s = scenario.from_data({**_scn(), "duration": 0.01, "mujoco": mujoco})
    (r,) = runner.run(s)
    assert len(r.trajectory.columns) == limits.columns(s, "mujoco"), sorted(r.trajectory.columns)


def test_batched_traction_and_wheel_velocity_equal_single_runs():
    # per-member friction (one shared model, Batch.expand) and payload: the traction constants
    # per member, the ratios' peaks as the single runs give them
    from test_physics import assert_batch_equals_singles

    over = [{"mujoco.friction": 0.5}, {"mujoco.friction": 0.9}, {"mujoco.friction": 0.6, "mujoco.payload_mass": 10.0}]
    base = scenario.from_data(_scn())
    members = [scenario.from_data(_set(_scn(), o)) for o in over]
    ics = [(0.5, 0.2, 0.1), (0.4, -0.2, 0.0), (0.6, 0.1, 0.2)]
    batch = runner.run_batch_metrics(base, "mujoco", ics, nthread=2, members=members)
    assert_batch_equals_singles(batch, members, ics)
    assert len({round(r["metrics"]["traction_available_force"], 6) for r in batch}) == 3
    wv = [scenario.from_data(_set(_scn(), {**o, "mujoco.disturbance_mapping": "wheel_velocity"})) for o in over]
    assert_batch_equals_singles(runner.run_batch_metrics(wv[0], "mujoco", ics, nthread=2, members=wv), wv, ics)


def _set(data, over):
    data = json.loads(json.dumps(data))
    for k, v in over.items():
        scenario.set_dotted(data, k, v, "test")
    return data


def test_ftctrl_run_reports_and_flags_the_traction(tmp_path, capsys):
    # the paper's case 1 through servo_inverse: about 690 N at heading 0 against 206 N (3.35x)
    out = tmp_path / "c1"
    rc = cli.main(["run", "physics_case1_anftsmc", "--plant", "mujoco", "--set", "duration=2.0", "--out", str(out), "-q"])
    text = capsys.readouterr().out
    assert rc == 0
    notes = [ln for ln in text.splitlines() if ln.startswith("note:")]
    assert len(notes) == 1
    assert "physics_case1_anftsmc (mujoco) asks for 3.35x the traction the wheels carry" in notes[0]
    assert "held at heading 0 the wheels cannot carry it" in notes[0] and "scales with the servo gain kv" in notes[0]
    header = next(ln for ln in text.splitlines() if ln.startswith("plant"))
    assert "traction F" in header and "traction M" in header
    m = json.loads((out / "summary.json").read_text())["runs"][0]["metrics"]
    assert m["traction_force_ratio_nominal"] == pytest.approx(3.35, abs=0.01)
    assert m["traction_available_force"] == pytest.approx(206.0, abs=0.1)
    assert m["traction_available_torque"] == pytest.approx(45.3, abs=0.05)
    assert m["traction_force_ratio"] >= m["traction_force_ratio_nominal"] * 0.99  # |F| / cos(theta) >= |F(0)|
    # without forces: no note, no traction columns
    rc = cli.main(["run", "physics_case1_anftsmc", "--plant", "mujoco", "--set", "duration=0.2", "--set",
                   "mujoco.disturbance_mapping=wheel_velocity", "--out", str(tmp_path / "wv"), "-q"])
    text = capsys.readouterr().out
    assert rc == 0 and "note:" not in text and "traction F" not in text


# --- section 3: the rate limit --------------------------------------------------------------------


@pytest.mark.parametrize("mode, want", [
    ("wheel", (0.5, 0.5)),  # each wheel by at most 0.5 (curvature lost: w_l = w_r)
    ("yaw_first", (-0.5, 0.5)),  # d: 1 -> 0.5 first, s: 2 -> what is left (0)
    ("curvature", (1 / 6, 0.5)),  # s (1, 3) with s = min(0.5 / 1, 0.5 / 3)
])
def test_rate_limit_rules_by_hand(mode, want):
    # from rest (0, 0) towards (1, 3) with at most 0.5 per step
    wl, wr, lim = rate_limit(SCALAR, 1.0, 3.0, 0.0, 0.0, 0.5, mode)
    assert lim is True and (wl, wr) == pytest.approx(want)
    assert rate_limit(SCALAR, 0.2, 0.4, 0.0, 0.0, 0.5, mode) == (0.2, 0.4, False)  # within the limit: untouched


def test_rate_limit_curvature_falls_back_to_yaw_first_on_a_reversal():
    # (1, 1) -> (-1, 1): no factor s in [0, 1] puts s (-1, 1) within 0.1 of (1, 1); yaw first:
    # d 0 -> 1 limited to 0.1, s 1 -> 0 gets nothing: (0.9, 1.1)
    assert rate_limit(SCALAR, -1.0, 1.0, 1.0, 1.0, 0.1, "curvature")[:2] == pytest.approx((0.9, 1.1))
    assert rate_limit(SCALAR, -1.0, 1.0, 1.0, 1.0, 0.1, "yaw_first")[:2] == pytest.approx((0.9, 1.1))
    assert rate_limit(SCALAR, 5.0, 5.0, 0.0, 0.0, 10.0, "wheel", w_max=2.0) == (5.0, 5.0, False)  # not limited: as given
    assert rate_limit(SCALAR, 5.0, -5.0, 1.9, -1.9, 1.0, "wheel", w_max=2.0)[:2] == (2.0, -2.0)  # clipped to w_max


@pytest.mark.parametrize("mode", ["wheel", "yaw_first", "curvature"])
def test_rate_limit_is_one_function_for_floats_and_arrays(mode):
    rng = np.random.default_rng(3)
    w, p = rng.normal(0, 3, (2, 200)), rng.normal(0, 3, (2, 200))
    w[:, :20] = 0.0  # zero commands (the curvature rule's division)
    dw = rng.uniform(0.01, 2.0, 200)
    al, ar, am = rate_limit(ARRAY, w[0], w[1], p[0], p[1], dw, mode, 4.0)
    for i in range(200):
        sl, sr, sm = rate_limit(SCALAR, float(w[0, i]), float(w[1, i]), float(p[0, i]), float(p[1, i]), float(dw[i]), mode,
                                4.0)
        assert (al[i], ar[i], bool(am[i])) == (pytest.approx(sl, abs=1e-12), pytest.approx(sr, abs=1e-12), sm)
        assert abs(al[i] - p[0, i]) <= dw[i] + 1e-12 or abs(al[i]) == 4.0
        assert abs(ar[i] - p[1, i]) <= dw[i] + 1e-12 or abs(ar[i]) == 4.0


def test_rate_limit_default_from_torque_limit_and_inertia():
    # J_eff = max(m_eff R^2 / 2, 2 I_eff R^2 / L^2) = max(33.12 * 0.0064 / 2, 2 * 2.233 * 0.0064 / 0.1936)
    #       = max(0.1060, 0.1476) = 0.1476 kg m^2 -> a_max = 6 N m / 0.1476 = 40.6 rad/s^2 (3.25 m/s^2 at the rim)
    plant = MujocoPlant(MujocoSpec(rate_limit=RateLimit(mode="wheel")), (0.0, 0.0, 0.0), PRESETS["none"], DT, 600,
                        inputs="unicycle")
    J = max(plant.m_eff * R**2 / 2, 2 * plant.I_eff * R**2 / L**2)
    assert J == pytest.approx(0.1476, abs=1e-4)
    assert plant.rate_accel == pytest.approx(6.0 / J) and plant.rate_accel == pytest.approx(40.6, abs=0.05)
    # a step to v = 1 m/s (12.5 rad/s on both wheels): a ramp of a_max dt per step, then the command
    tr = simulate(ConstantInput(1.0, 0.0), plant, 600)
    c = tr.columns
    k = np.arange(600)
    want = np.minimum((k + 1) * plant.rate_accel * DT, 12.5)
    np.testing.assert_allclose(c["wheel_cmd_l"], want, rtol=1e-12)
    np.testing.assert_allclose(c["wheel_cmd_r"], want, rtol=1e-12)
    n_lim = int(np.ceil(12.5 / (plant.rate_accel * DT))) - 1  # the steps before the ramp reaches 12.5
    assert c["rate_limited"].sum() == n_lim
    assert np.max(np.abs(c["torque_l"])) < 6.0  # the servo never needed more than its limit
    # an explicit accel; off by default, and then no column
    fast = MujocoPlant(MujocoSpec(rate_limit=RateLimit(mode="wheel", accel=100.0)), (0.0, 0.0, 0.0), PRESETS["none"], DT, 5)
    assert fast.rate_accel == 100.0
    assert MujocoSpec().rate_limit.mode == "off"
    off = MujocoPlant(MujocoSpec(), (0.0, 0.0, 0.0), PRESETS["none"], DT, 5)
    assert off.rate_accel is None and "rate_limited" not in simulate(ConstantInput(1.0, 0.0), off, 5).columns


def test_rate_limit_metrics_and_batch_equal_single_runs():
    from test_physics import assert_batch_equals_singles

    over = [{"mujoco.rate_limit.mode": m, "mujoco.payload_mass": p} for m, p in (("yaw_first", 5.0), ("yaw_first", 20.0))]
    members = [scenario.from_data(_set(_scn(), o)) for o in over]
    ics = [(0.5, 0.2, 0.1), (0.4, -0.2, 0.0)]
    batch = runner.run_batch_metrics(members[0], "mujoco", ics, nthread=2, members=members)
    assert_batch_equals_singles(batch, members, ics)
    m = batch[0]["metrics"]
    assert 0.0 < m["rate_limited_fraction"] <= 1.0
    assert m["time_rate_limited"] == pytest.approx(m["rate_limited_fraction"] * 0.5)
    assert batch[0]["metrics"]["rate_limit_accel"] > batch[1]["metrics"]["rate_limit_accel"]  # heavier: slower ramps
    for mode in ("wheel", "curvature"):
        one = [scenario.from_data(_set(_scn(), {"mujoco.rate_limit.mode": mode}))]
        assert_batch_equals_singles(runner.run_batch_metrics(one[0], "mujoco", ics[:1], nthread=1, members=one), one, ics[:1])


def test_body_reading_set_points_by_hand_and_no_singularity():
    # body reading: v' = v + D0, omega' = omega + D1 for unicycle inputs (0.5, 0.4), D0 = 0.1, D1 = 0.2:
    #   v' = 0.6 m/s, omega' = 0.6 rad/s, omega' L/2 = 0.132 m/s,
    #   w_l = (0.6 - 0.132) / 0.08 = 5.85 rad/s, w_r = (0.6 + 0.132) / 0.08 = 9.15 rad/s, at any heading
    for th in (0.3, 1.5707):
        plant = MujocoPlant(mapping("body"), (0.0, 0.0, th), CONST, DT, 10, inputs="unicycle")
        plant.step(0, 0.5, 0.4)
        c = plant.columns(None, 0, 1)
        assert (c["wheel_cmd_l"][0], c["wheel_cmd_r"][0]) == pytest.approx((5.85, 9.15), abs=1e-9)
    # chained inputs (0.5, 0.4) at theta = 0.3 go through (8) first: v = 0.5 / 0.9553365 = 0.5233758,
    # omega = 0.4 * 0.9126678 = 0.3650671, then + D: v' = 0.6233758, omega' = 0.5650671,
    # omega' L/2 = 0.1243148, w_l = (0.6233758 - 0.1243148) / 0.08 = 6.238263 rad/s
    plant = MujocoPlant(mapping("body"), (0.0, 0.0, 0.3), CONST, DT, 10)
    plant.step(0, 0.5, 0.4)
    assert plant.columns(None, 0, 1)["wheel_cmd_l"][0] == pytest.approx(6.238263, abs=1e-5)
    # a unicycle controller turns through pi/2 with D0 != 0 and does not fail
    turn = MujocoPlant(mapping("body"), (0.0, 0.0, 1.2), CONST, DT, 2000, inputs="unicycle")
    for k in range(1500):
        turn.step(k, 0.0, 1.0)
    assert turn.true_pose()[2] > math.pi / 2
