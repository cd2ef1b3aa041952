"""The MuJoCo plant: model, servos, contact, slip, odometry, overrides, failures, CLI."""

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pyarrow.parquet as pq
import pytest
from helpers import ConstantInput as Hold

from ftctrl import cli, runner, scenario
from ftctrl.config import ConfigError
from ftctrl.disturbances import PRESETS, Constant, Disturbance, Sin
from ftctrl.loop import simulate
from ftctrl.plants.ideal import IdealPlant
from ftctrl.plants.mujoco.config import Force, MujocoSpec, RobotNames
from ftctrl.plants.mujoco.model import build_model
from ftctrl.plants.mujoco.plant import MujocoPlant

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted(ROOT.glob("models/**/scene.xml"))
TINY = ROOT / "tests" / "data" / "tiny_bot" / "scene.xml"
DT = 1e-3


def physics(n, cfg=None, ic=(0.0, 0.0, 0.0), u=(0.3, 0.2), dist=None):
    plant = MujocoPlant(cfg or MujocoSpec(), ic, dist or PRESETS["none"], DT, n)
    return simulate(Hold(*u), plant, n), plant


@pytest.mark.parametrize("path", SCENES, ids=[p.parent.name for p in SCENES])
def test_every_bundled_scene_compiles_steps_without_warning_and_has_named_parts(path):
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    d.ctrl[:] = 5.0
    mujoco.mj_step(m, d, nstep=2000)
    assert all(w.number == 0 for w in d.warning)
    for kind, name in [("body", "base"), ("joint", "root"), ("joint", "left_wheel"), ("joint", "right_wheel"),
                       ("actuator", "left_motor"), ("actuator", "right_motor"), ("site", "base"),
                       ("sensor", "base_pos"), ("sensor", "left_torque"), ("geom", "caster")]:
        assert mujoco.mj_name2id(m, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), name) >= 0, (kind, name)
    for i in range(m.ngeom):  # every geom named in the robot file
        if m.geom_bodyid[i] != 0:
            assert m.geom(i).name


def test_low_speed_high_friction_tracks_commands_and_the_ideal_path():
    n = 4000
    tr, _ = physics(n, u=(0.3, 0.2))
    ideal = simulate(Hold(0.3, 0.2), IdealPlant("unicycle", (0.0, 0.0, 0.0), PRESETS["none"], DT, n), n)
    c = tr.columns
    after = slice(500, None)  # after the 0.5 s start-up transient of the servos
    assert np.max(np.abs(c["v"][after] - c["v_cmd"][after])) < 0.01  # m/s
    assert np.max(np.abs(c["omega"][after] - c["omega_cmd"][after])) < 0.01  # rad/s
    dev = np.hypot(ideal.columns["x"] - c["x"], ideal.columns["y"] - c["y"])
    assert np.max(dev) < 0.05  # m, over 4 s and 1.2 m of arc
    assert np.max(np.abs(c["slip_lateral"])) < 0.002  # m/s: rolls without sliding
    assert tr.ok


def test_strong_lateral_push_slips_weak_does_not():
    # wheel-floor traction ~ mu * wheel load = 1.0 * 206 N; the caster has none
    weak, _ = physics(2000, MujocoSpec(forces=(Force(frame="body", fy=(Constant(50.0),)),)), u=(0.0, 0.0))
    strong, _ = physics(2000, MujocoSpec(forces=(Force(frame="body", fy=(Constant(400.0),)),)), u=(0.0, 0.0))
    assert np.max(np.abs(weak.columns["slip_lateral"])) < 0.005 and abs(weak.final["y"]) < 0.005
    assert np.max(np.abs(strong.columns["slip_lateral"])) > 1.0 and strong.final["y"] > 0.3


def test_odometry_drifts_under_slip_and_not_without():
    def gap(tr):
        c = tr.columns
        return np.max(np.hypot(c["x"] - c["z0"], c["y"] - c["z1"]))

    clean, _ = physics(3000, MujocoSpec(feedback="odometry"))
    slipped, _ = physics(3000, MujocoSpec(feedback="odometry", forces=(Force(frame="body", fy=(Constant(300.0),)),)))
    truth, _ = physics(3000, MujocoSpec(feedback="ground_truth"))
    assert gap(clean) < 0.01  # m: encoder odometry is good while the wheels roll
    assert gap(slipped) > 0.5
    assert gap(truth) == 0.0  # ground truth feedback is the free joint itself


def test_same_scenario_twice_is_identical():
    scn = scenario.load(ROOT / "scenarios" / "physics_side_push.yaml", ["duration=3.0"])
    a, b = runner.run(scn)[1], runner.run(scn)[1]
    for k in a.trajectory.columns:
        np.testing.assert_array_equal(a.trajectory.columns[k], b.trajectory.columns[k], err_msg=k)


def test_yaml_overrides_reach_the_compiled_model():
    cfg = MujocoSpec(
        timestep=5e-4, integrator="implicitfast", cone="pyramidal", impratio=2.0, noslip_iterations=4, friction=0.25,
        payload_mass=12.0, servo_kv=3.0, torque_limit=4.0, wheel_speed_limit=15.0, motor_lag=0.03,
    )
    m = build_model(cfg)
    base = build_model(MujocoSpec())
    assert m.opt.timestep == 5e-4 and m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL and m.opt.impratio == 2.0 and m.opt.noslip_iterations == 4
    for w in ("left_wheel", "right_wheel"):
        assert m.geom(w).friction[0] == 0.25
    chassis = m.body("base").id
    assert m.body_subtreemass[chassis] == pytest.approx(base.body_subtreemass[chassis] + 12.0)
    for a in ("left_motor", "right_motor"):
        act = m.actuator(a)
        assert act.gainprm[0] == 3.0 and act.biasprm[2] == -3.0
        assert list(act.forcerange) == [-4.0, 4.0] and list(act.ctrlrange) == [-15.0, 15.0]
        assert act.dyntype[0] == mujoco.mjtDyn.mjDYN_FILTEREXACT and act.dynprm[0] == 0.03
    # and from YAML through the scenario loader
    scn = scenario.load(ROOT / "scenarios" / "physics_low_friction.yaml", ["mujoco.payload_mass=7.5"])
    plant = runner.build_plant(scn, "mujoco")
    assert plant.model.geom("left_wheel").friction[0] == 0.3
    assert plant.model.body_subtreemass[chassis] == pytest.approx(base.body_subtreemass[chassis] + 7.5)


def test_servo_inverse_mapping_reproduces_small_velocity_disturbance():
    # D0 = 0.02 sin(t): the body speed deviates by v_d = D0 / cos(theta) (theta ~ 0 here)
    dist = Disturbance((Sin(0.02, 1.0),), ())
    tr, plant = physics(6000, u=(0.5, 0.0), dist=dist)
    c = tr.columns
    k = slice(1000, None)
    dev = c["v"][k] - c["v_cmd"][k]
    v_d = c["D0"][k] / np.cos(c["theta"][k])
    assert np.corrcoef(dev, v_d)[0, 1] > 0.99
    assert np.sqrt(np.mean(dev**2)) / np.sqrt(np.mean(v_d**2)) == pytest.approx(1.0, abs=0.1)
    assert plant.b_v == pytest.approx(2 * 5.0 / 0.08**2)


def test_control_dt_must_be_a_whole_multiple_of_the_timestep(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text((ROOT / "scenarios" / "physics_side_push.yaml").read_text())
    code = cli.main(["run", str(path), "--set", "mujoco.timestep=0.0007", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "control_dt: expected a whole multiple of the physics timestep" in err and str(path) in err
    assert not (tmp_path / "o").exists()
    code = cli.main(["validate", str(path), "--set", "mujoco.robot.left_joint=nope"])
    err = capsys.readouterr().err
    assert code == 2 and "mujoco.robot.left_joint" in err and "nope" in err
    assert cli.main(["validate", str(path), "--set", "mujoco.model=missing.xml"]) == 2
    assert "mujoco.model" in capsys.readouterr().err


def test_unstable_physics_is_a_failed_run_not_a_crash():
    # explicit Euler with a very stiff servo at a long timestep diverges
    cfg = MujocoSpec(integrator="euler", servo_kv=500.0, torque_limit=1e6, timestep=0.005)
    plant = MujocoPlant(cfg, (0.0, 0.0, 0.0), PRESETS["none"], 0.005, 400)
    tr = simulate(Hold(0.5, 0.5), plant, 400)
    assert not tr.ok
    assert any(s in tr.failure.reason for s in ("MuJoCo warning", "non-finite", "flipped", "blow-up", "singularity"))
    assert tr.failure.t > 0 and "x" in tr.failure.state


def test_both_plants_write_comparison_and_physics_columns(tmp_path):
    out = tmp_path / "o"
    code = cli.main(["run", "physics_side_push", "--set", "duration=3.0", "--out", str(out)])
    assert code in (0, 1)
    s = json.loads((out / "summary.json").read_text())
    assert [r["plant"] for r in s["runs"]] == ["ideal", "mujoco"]
    cmp = s["comparison"]
    assert {"max_position_deviation", "max_heading_deviation", "settling_time_difference"} <= set(cmp)
    assert cmp["max_position_deviation"] > 0
    m = s["runs"][1]["metrics"]
    assert {"peak_torque", "time_in_saturation", "peak_slip_lateral", "rms_slip_lateral"} <= set(m)
    assert m["peak_slip_lateral"] > 0.3  # the 300 N push at t = 2 s slides the robot
    cols = set(pq.read_table(out / "mujoco" / "timeseries.parquet").column_names)
    need = "t x y theta z0 z1 z2 u0 u1 D0 D1 v omega wheel_cmd_l wheel_cmd_r wheel_vel_l wheel_vel_r torque_l torque_r"
    need += " slip_lateral slip_long_l slip_long_r"
    assert set(need.split()) <= cols
    assert (out / "ideal" / "timeseries.parquet").exists()


def test_bring_your_own_robot(tmp_path):
    names = RobotNames(chassis="chassis_link", root_joint="world_float", left_joint="wheel_L", right_joint="wheel_R",
                       left_actuator="drive_L", right_actuator="drive_R")
    cfg = MujocoSpec(model=str(TINY), robot=names)
    plant = MujocoPlant(cfg, (0.0, 0.0, 0.0), PRESETS["none"], DT, 3000)
    assert plant.geo.radius == pytest.approx(0.05) and plant.geo.track == pytest.approx(0.2)
    assert plant.n_sub == 2  # 1 ms control over 0.5 ms physics
    tr = simulate(Hold(0.2, 0.0), plant, 3000)
    assert tr.ok and tr.final["x"] == pytest.approx(0.2 * 3.0, abs=0.05)
    # and through a scenario file
    path = tmp_path / "byo.yaml"
    path.write_text(
        "name: byo\nplant: mujoco\nduration: 1.0\ncontrol_dt: 1.0e-3\n"
        "initial: {x: 0.5, y: 0.2, theta: 0.1}\ncontroller: {name: anftsmc, preset: physics}\n"
        f"mujoco:\n  model: {TINY}\n  robot: {{chassis: chassis_link, root_joint: world_float, left_joint: wheel_L,"
        " right_joint: wheel_R, left_actuator: drive_L, right_actuator: drive_R}\n"
    )
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o")]) in (0, 1)
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["runs"][0]["plant"] == "mujoco"
    with pytest.raises(ConfigError, match="mujoco.robot.chassis"):
        build_model(MujocoSpec(model=str(TINY)))  # default names are not in this model


def test_flipped_robot_is_detected():
    # a huge upward torque about the body x axis rolls the robot over
    cfg = MujocoSpec(forces=(Force(frame="body", point=(0.0, 0.0, 0.0), tx=(Constant(400.0),)),))
    tr, _ = physics(2000, cfg, u=(0.0, 0.0))
    assert not tr.ok and "flipped" in tr.failure.reason
    assert math.isfinite(tr.failure.t)


POSE_AND_CHAINED = ("x", "y", "theta", "z0", "z1", "z2")


def assert_batch_equals_singles(batch, members, ics, metric_keys=None, final_keys=POSE_AND_CHAINED):
    """Each batched result against its member run alone from its initial pose: the outcome,
    the final state (rel 1e-7) and the metrics (rel 1e-6; every metric when ``metric_keys`` is None)."""
    for ic, one, res in zip(ics, members, batch):
        single = runner.run(scenario.from_data({**one.to_dict(), "initial": dict(zip(("x", "y", "theta"), ic))}))[0]
        assert (res["failure"] is None) == (single.status == "ok")
        for k in final_keys:
            assert res["final"][k] == pytest.approx(single.trajectory.final[k], rel=1e-7, abs=1e-9), (ic, k)
        for k in metric_keys if metric_keys is not None else single.metrics:
            v, got = single.metrics[k], res["metrics"][k]
            if v is None or isinstance(v, bool):
                assert got == v, (ic, k)
            else:
                assert got == pytest.approx(v, rel=1e-6, abs=1e-9), (ic, k)


@pytest.mark.parametrize("split", [True, False])
def test_batched_physics_equals_single_runs_member_by_member(split):
    # mujoco.batch.Batch members against MujocoPlant one by one, same controller (the smooth
    # "physics" preset), case 2 forces through servo_inverse; split: two single-threaded
    # groups (2 + 1 members) in two Python threads, else one Batch with two C threads
    scn = scenario.load(ROOT / "scenarios" / "physics_low_friction.yaml",
                        ["plant=mujoco", "duration=3.0", "disturbance.preset=case2", "mujoco.friction=1.0"])
    ics = [(1.0, 0.5, 0.0), (0.5, -0.3, 0.2), (2.0, 0.2, -0.1)]
    batch = runner.run_batch_metrics(scn, "mujoco", ics, nthread=2, split=split)
    assert len(batch) == len(ics)
    assert runner.batchable(scn, "mujoco")
    assert_batch_equals_singles(batch, [scn] * len(ics), ics)


def test_batched_physics_per_member_models_and_disturbances_equal_single_runs():
    # members differing in friction, payload, servo gain and disturbance amplitude share one
    # Batch (Batch.set_models, a per-member wrench), split over two threads; each equals its
    # single run
    base = scenario.load(ROOT / "scenarios" / "physics_low_friction.yaml",
                         ["plant=mujoco", "duration=2.0", "disturbance.preset=case2"])
    over = [{"mujoco.friction": 1.0, "mujoco.payload_mass": 5.0},
            {"mujoco.friction": 0.4, "mujoco.payload_mass": 20.0, "mujoco.servo_kv": 6.0},
            {"mujoco.friction": 0.7, "mujoco.payload_mass": 1.0, "disturbance.preset": "case3"}]
    members = [scenario.load(ROOT / "scenarios" / "physics_low_friction.yaml",
                             ["plant=mujoco", "duration=2.0", "disturbance.preset=case2",
                              *[f"{k}={v}" for k, v in o.items()]]) for o in over]
    ics = [(1.0, 0.5, 0.0), (0.5, -0.3, 0.2), (1.5, 0.2, -0.1)]
    plants = runner.make_batch(base, "mujoco", ics, nthread=2, members=members)
    assert [p.batch for p in plants] == [2, 1]
    assert plants[0].sim.models is not None  # one compiled model per member
    batch = runner.run_batch_metrics(base, "mujoco", ics, groups=plants, members=members)
    assert_batch_equals_singles(batch, members, ics, metric_keys=("peak_torque", "peak_slip_lateral", "rms_slip_lateral",
                                                                  "energy", "iae", "d1_bar", "fixed_time_bound"))
    # the members really differ (else the test would not test anything)
    assert len({round(r["metrics"]["rms_slip_lateral"], 9) for r in batch}) == 3


def test_batch_refuses_members_whose_models_differ_in_layout():
    from ftctrl.plants.mujoco.batch import MujocoPlantBatch

    a = MujocoSpec(payload_mass=0.0)
    b = MujocoSpec(payload_mass=5.0)  # adds a geom
    with pytest.raises(ValueError, match="differ"):
        MujocoPlantBatch([a, b], ((1.0, 1.0), (0.0, 0.0), (0.0, 0.0)), PRESETS["none"], 1e-3, 100)
    with pytest.raises(ValueError, match="differ in mujoco"):
        MujocoPlantBatch([a, MujocoSpec(feedback="odometry")], ((1.0, 1.0), (0.0, 0.0), (0.0, 0.0)), PRESETS["none"], 1e-3, 100)


@pytest.mark.parametrize("feedback", ["ground_truth", "odometry"])
def test_batched_physics_with_noise_and_odometry_equals_single_runs(feedback):
    # per-member noise (std and seed) and dead-reckoning feedback: the controller sees a noisy
    # or drifting pose, the metrics are on the true pose, in the batch as in a single run
    f = ROOT / "scenarios" / "physics_low_friction.yaml"
    common = ["plant=mujoco", "duration=1.5", "mujoco.friction=1.0", f"mujoco.feedback={feedback}"]
    over = [["mujoco.noise.position_std=0.004", "mujoco.noise.heading_std=0.003", "mujoco.noise.seed=1"],
            ["mujoco.noise.position_std=0.002", "mujoco.noise.seed=2"],
            [],
            ["mujoco.noise.heading_std=0.005", "mujoco.noise.seed=1"]]
    members = [scenario.load(f, [*common, *o]) for o in over]
    ics = [(1.0, 0.5, 0.0), (0.5, -0.3, 0.2), (1.5, 0.2, -0.1), (0.8, 0.8, 0.3)]
    batch = runner.run_batch_metrics(members[0], "mujoco", ics, nthread=2, members=members)
    assert_batch_equals_singles(batch, members, ics)
    # the feedback really differed from the pose (noise or odometry drift reached the controller)
    assert any(abs(r["final"]["z0"] - r["final"]["x"]) > 1e-6 for r in batch)


def test_batched_friction_axis_uses_one_model_and_equals_single_runs():
    # members differing only in friction: one shared model with a per-simulation geom_friction
    # (Batch.expand), no model copies; each member equals its single run
    f = ROOT / "scenarios" / "physics_low_friction.yaml"
    members = [scenario.load(f, ["plant=mujoco", "duration=1.5", f"mujoco.friction={mu}"]) for mu in (1.0, 0.3, 0.6)]
    ics = [(1.0, 0.5, 0.0)] * 3
    plants = runner.make_batch(members[0], "mujoco", ics, nthread=1, members=members)
    (plant,) = plants
    assert plant.sim.models is None and plant.sim.expanded("geom_friction") is not None
    batch = runner.run_batch_metrics(members[0], "mujoco", ics, groups=plants, members=members)
    for one, res in zip(members, batch):
        single = runner.run(one)[0]
        for k in ("x", "y", "theta"):
            assert res["final"][k] == pytest.approx(single.trajectory.final[k], rel=1e-7, abs=1e-9), k
        for k in ("peak_slip_lateral", "rms_slip_lateral", "peak_slip_long", "energy"):
            assert res["metrics"][k] == pytest.approx(single.metrics[k], rel=1e-6, abs=1e-9), k
    assert len({round(r["metrics"]["peak_slip_long"], 9) for r in batch}) == 3  # the friction took effect


@pytest.mark.parametrize("over", [
    # the gap ladder's MuJoCo rungs that share a batch key: limits and friction per member, no disturbance
    [{"mujoco.disturbance_mapping": "none", "mujoco.wheel_speed_limit": 1.0e4, "mujoco.torque_limit": 1.0e4,
      "mujoco.friction": 3.0}, {"mujoco.disturbance_mapping": "none", "mujoco.torque_limit": 1.0e4, "mujoco.friction": 3.0},
     {"mujoco.disturbance_mapping": "none"}],
    # servo_inverse forces with per-member friction, and odometry feedback (the pose logged once)
    [{"mujoco.friction": 0.8}, {"mujoco.friction": 1.0}],
    [{"mujoco.feedback": "odometry", "mujoco.friction": 0.8}, {"mujoco.feedback": "odometry", "mujoco.friction": 1.0}],
])
def test_a_full_batch_log_equals_each_members_single_run_column_by_column(over):
    from ftctrl.loop import simulate_batch

    base = scenario.load(ROOT / "scenarios" / "physics_case2_anftsmc.yaml", ["plant=mujoco", "duration=1.5"])
    members = [scenario.from_data(_with(base.to_dict(), o)) for o in over]
    ic = (base.initial.x, base.initial.y, base.initial.theta)
    groups = runner.make_batch(base, "mujoco", [ic] * len(members), members=members, nthread=1, split=False, full_log=True)
    batch = simulate_batch(base.controller.build(), groups[0], base.n_steps)
    for one, got in zip(members, batch):
        want = runner.run_on(one, "mujoco").trajectory
        assert set(got.columns) == set(want.columns)
        assert (got.failure is None) == (want.failure is None) and got.n_rows == want.n_rows
        for k, v in want.columns.items():
            np.testing.assert_allclose(got.columns[k], v, rtol=1e-7, atol=1e-7, err_msg=k)  # as the batched metrics
        for k, v in want.final.items():
            assert got.final[k] == pytest.approx(v, rel=1e-7, abs=1e-9), k


def test_a_batch_without_the_full_log_refuses_to_give_a_time_series():
    from ftctrl.loop import simulate_batch

    scn = scenario.load(ROOT / "scenarios" / "physics_case2_anftsmc.yaml", ["plant=mujoco", "duration=0.01"])
    groups = runner.make_batch(scn, "mujoco", [(1.0, 1.0, 0.4)], nthread=1, split=False)
    with pytest.raises(ValueError, match="full_log"):
        simulate_batch(scn.controller.build(), groups[0], scn.n_steps)


def _with(data, over):
    data = json.loads(json.dumps(data))
    for k, v in over.items():
        scenario.set_dotted(data, k, v, "test")
    return data
