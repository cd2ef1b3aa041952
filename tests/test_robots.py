"""Robots as a named choice (``mujoco.model: NAME[:VARIANT]``), ``ftctrl list``'s robot numbers,
the robot-dependent values read from each robot, and the TurtleBot3 Burger's servo properties."""

import dataclasses
import math
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ftctrl import cli, controllers, gap, robots, scenario
from ftctrl.config import ConfigError
from ftctrl.disturbances import Disturbance, Sin
from ftctrl.plants.mujoco.config import MujocoSpec, RateLimit
from ftctrl.plants.mujoco.entry import robot_envelope, robot_parameters
from ftctrl.plants.mujoco.model import RobotGeometry, build_model, layout, robot_summary
from ftctrl.plants.mujoco.plant import MujocoPlant

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ("warehouse_amr", "turtlebot3_burger")
G = 9.81
DT = 1e-3


def test_the_bundled_robots_are_the_model_folders():
    assert set(robots.bundled()) == {p.parent.name for p in ROOT.glob("models/*/scene.xml")} >= set(ROBOTS)
    assert robots.is_name("turtlebot3_burger") and robots.is_name("turtlebot3_burger:spec")
    assert not robots.is_name("models/turtlebot3_burger/scene.xml") and not robots.is_name("no_such_robot")


@pytest.mark.parametrize("name", ROBOTS)
def test_a_robot_by_name_is_the_model_of_its_scene_file(name):
    by_name = build_model(MujocoSpec(model=name))
    by_path = build_model(MujocoSpec(model=f"models/{name}/scene.xml"))
    raw = mujoco.MjModel.from_xml_path(str(ROOT / "models" / name / "scene.xml"))
    assert layout(by_name) == layout(by_path) == layout(raw)
    for field in ("body_mass", "body_inertia", "body_pos", "geom_size", "geom_friction", "dof_armature", "dof_damping",
                  "actuator_gainprm", "actuator_biasprm", "actuator_ctrlrange", "actuator_forcerange"):
        np.testing.assert_array_equal(getattr(by_name, field), getattr(by_path, field), err_msg=field)
        np.testing.assert_array_equal(getattr(by_name, field), getattr(raw, field), err_msg=field)


def test_a_scenario_keeps_a_robots_name_and_a_path_still_works(tmp_path):
    scn = scenario.load(ROOT / "scenarios" / "tb3_minimal.yaml")
    assert scn.mujoco.model == "turtlebot3_burger"  # not turned into a path (the hash is where-installed-free)
    via_set = scenario.load(ROOT / "scenarios" / "minimal.yaml", ["mujoco.model=turtlebot3_burger"])
    assert via_set.mujoco.model == "turtlebot3_burger"
    (tmp_path / "s.yaml").write_text((ROOT / "scenarios" / "tb3_minimal.yaml").read_text().replace(
        "model: turtlebot3_burger", f"model: {ROOT / 'models' / 'turtlebot3_burger' / 'scene.xml'}"))
    by_path = scenario.load(tmp_path / "s.yaml")
    assert layout(build_model(by_path.mujoco)) == layout(build_model(scn.mujoco))


def test_an_unknown_robot_or_variant_is_a_one_line_error(tmp_path, capsys):
    with pytest.raises(ConfigError, match="mujoco.model.*variant of turtlebot3_burger.*turtlebot3_burger:spec"):
        build_model(MujocoSpec(model="turtlebot3_burger:fast"))
    assert cli.main(["run", "tb3_minimal", "--set", "mujoco.model=turtlebot_4", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "mujoco.model" in err and "turtlebot3_burger" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_the_spec_variant_sets_the_datasheet_speed_and_an_explicit_value_wins():
    m = build_model(MujocoSpec(model="turtlebot3_burger:spec"))
    act = m.actuator("left_motor")
    assert list(act.ctrlrange) == [-6.6667, 6.6667] and act.gainprm[0] == 0.21 and act.biasprm[2] == -0.21
    assert 0.033 * 6.6667 == pytest.approx(0.22, abs=1e-5)  # the e-manual's 0.22 m/s
    mine = build_model(MujocoSpec(model="turtlebot3_burger:spec", wheel_speed_limit=3.0))
    assert list(mine.actuator("left_motor").ctrlrange) == [-3.0, 3.0] and mine.actuator("left_motor").gainprm[0] == 0.21
    base = build_model(MujocoSpec(model="turtlebot3_burger")).actuator("left_motor")
    assert base.ctrlrange[1] == 5.969 and base.gainprm[0] == 0.2345 and base.forcerange[1] == 1.4


def _independent_numbers(name: str) -> dict[str, float]:
    """The key numbers straight from the compiled scene's arrays (not through RobotGeometry)."""
    m = mujoco.MjModel.from_xml_path(str(ROOT / "models" / name / "scene.xml"))
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    R = float(m.geom_size[m.geom("left_wheel").id][0])
    L = float(np.linalg.norm(d.xpos[m.body("left_wheel").id] - d.xpos[m.body("right_wheel").id]))
    w = float(m.actuator_ctrlrange[m.actuator("left_motor").id][1])
    return {"mass": float(m.body_mass[1:].sum()), "radius": R, "track": L, "wheel": w, "speed": R * w,
            "yaw": 2 * R * w / L, "torque": float(m.actuator_forcerange[m.actuator("left_motor").id][1]),
            "kv": float(m.actuator_gainprm[m.actuator("left_motor").id][0])}


def test_ftctrl_list_shows_each_robots_numbers_from_its_compiled_model(capsys):
    assert cli.main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ROBOTS:
        (line,) = [ln for ln in out.splitlines() if ln.split()[:1] == [name]]
        nums = [float(x) for x in re.findall(r"(-?\d+(?:\.\d+)?(?:e[-+]?\d+)?) (?:kg|m|rad/s|m/s|N m)\b", line)]
        want = _independent_numbers(name)
        got = dict(zip(("mass", "radius", "track", "wheel", "speed", "yaw", "torque", "kv"), nums))
        assert set(got) == set(want), line
        for k, v in want.items():
            assert got[k] == pytest.approx(v, rel=6e-3), (name, k, line)  # printed to 3-4 significant digits
    assert "turtlebot3_burger:spec" in out


def test_the_burgers_numbers_are_robotis_published_ones():
    k = robot_summary(MujocoSpec(model="turtlebot3_burger"))
    # burger.yaml: radius 0.033, separation 0.160; URDF masses 0.8257 + 2 x 0.0285 + 0.005 + 0.114
    assert k["wheel_radius"] == 0.033 and k["track"] == pytest.approx(0.160, abs=1e-12)
    assert k["mass"] == pytest.approx(0.82573504 + 2 * 0.02849894 + 0.005 + 0.114, abs=1e-9)
    # XL430-W250 at 11.1 V: 57 rpm no-load, 1.4 N m stall; kv puts the servo envelope on the motor line
    assert k["wheel_speed_limit"] == pytest.approx(57 * 2 * math.pi / 60, abs=5e-4)
    assert k["torque_limit"] == 1.4 and k["kv"] * k["wheel_speed_limit"] == pytest.approx(1.4, abs=1e-3)
    assert k["v_max"] == pytest.approx(0.197, abs=5e-4) and k["omega_max"] == pytest.approx(2.462, abs=1e-3)


@pytest.mark.parametrize("name", ROBOTS)
def test_robot_dependent_values_come_from_each_robot(name):
    """The @robot values of the ladders, the traction report's normal load and the rate limit's
    inertia, against hand computations from the model's arrays."""
    m = mujoco.MjModel.from_xml_path(str(ROOT / "models" / name / "scene.xml"))
    want = _independent_numbers(name)
    scn = scenario.load(ROOT / "scenarios" / "minimal.yaml", [f"mujoco.model={name}", "plant=mujoco"])
    p = robot_parameters(scn)
    assert (p["wheel_radius"], p["track"], p["wheel_speed_limit"], p["torque_limit"]) == pytest.approx(
        (want["radius"], want["track"], want["wheel"], want["torque"]))
    # m_eff = M + 2 (I_wheel + armature) / R^2, b_v = 2 kv / R^2 (models/*/README.md)
    I_w = float(m.body_inertia[m.body("left_wheel").id][1] + m.dof_armature[m.joint("left_wheel").dofadr[0]])
    m_eff = want["mass"] + 2 * I_w / want["radius"] ** 2
    assert p["servo_lag_v"] == pytest.approx(m_eff / (2 * want["kv"] / want["radius"] ** 2), rel=1e-9)
    # the wheels' normal load: the weight's moment about the caster contact (caster x_c behind the axle)
    plant = MujocoPlant(scn.mujoco, (0.0, 0.0, 0.0), scn.disturbance.build(), DT, 10)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    x_c = -float(d.geom_xpos[m.geom("caster").id][0] - d.xpos[1][0])
    x_com = -float(d.subtree_com[1][0] - d.xpos[1][0])
    assert plant.traction.normal_load == pytest.approx(want["mass"] * G * (x_c - x_com) / x_c, rel=3e-3)
    assert plant.m_eff == pytest.approx(m_eff, rel=1e-9)
    # the rate limit's default: torque_limit / J_eff, J_eff = max(m_eff R^2 / 2, 2 I_eff R^2 / L^2)
    J = max(plant.m_eff * want["radius"] ** 2 / 2, 2 * plant.I_eff * want["radius"] ** 2 / want["track"] ** 2)
    rl = MujocoPlant(dataclasses.replace(scn.mujoco, rate_limit=RateLimit(mode="wheel")), (0.0, 0.0, 0.0),
                     scn.disturbance.build(), DT, 10, inputs="unicycle")
    assert rl.rate_accel == pytest.approx(want["torque"] / J)


def test_the_burgers_normal_load_by_hand():
    # x_com = (0.8257 (-0.032) + 0.114 (-0.017) + 0.005 (-0.081)) / 1.00173 = -0.028717 m; the caster
    # 0.081 m behind the axle: N_wheels = M g (0.081 - 0.028717) / 0.081 = 6.343 N
    M = 0.82573504 + 2 * 0.02849894 + 0.005 + 0.114
    x_com = (0.82573504 * -0.032 + 0.114 * -0.017 + 0.005 * -0.081) / M
    n = M * G * (0.081 + x_com) / 0.081
    assert n == pytest.approx(6.343, abs=1e-3)
    plant = MujocoPlant(MujocoSpec(model="turtlebot3_burger"), (0.0, 0.0, 0.0), Disturbance((Sin(0.01, 1.0),), ()), DT, 10)
    assert plant.traction.normal_load == pytest.approx(n, rel=2e-3)


@pytest.mark.parametrize("name, w_max", [("warehouse_amr", 20.0), ("turtlebot3_burger", 5.969),
                                         ("turtlebot3_burger:spec", 6.6667)])
def test_the_robot_presets_are_scaled_to_the_scenarios_robot(name, w_max):
    R, L = (0.08, 0.44) if name == "warehouse_amr" else (0.033, 0.16)
    for preset, goal in (("robot", 0.0), ("robot_goal", 0.004)):
        scn = scenario.load(ROOT / "scenarios" / "baseline_aicardi1995.yaml",
                            [f"controller.preset={preset}", f"mujoco.model={name}"])
        g = scn.controller.gains
        assert g.v_max == pytest.approx(0.8 * R * w_max) and g.omega_max == pytest.approx(0.8 * 2 * R * w_max / L)
        assert g.goal_radius == goal and (g.gamma, g.k, g.h) == (1.0, 2.7, 1.0)  # the robotarium gains
    # an explicit wheel speed limit moves the envelope; an explicit gain still wins
    scn = scenario.load(ROOT / "scenarios" / "baseline_aicardi1995.yaml",
                        ["controller.preset=robot", f"mujoco.model={name}", "mujoco.wheel_speed_limit=2.0",
                         "controller.gains.k=3.0"])
    assert scn.controller.gains.v_max == pytest.approx(0.8 * R * 2.0) and scn.controller.gains.k == 3.0
    assert robot_envelope({"model": name})["wheel_speed_limit"] == w_max


def test_a_robot_preset_outside_a_scenario_needs_the_envelope():
    cls = controllers.get("aicardi1995")
    with pytest.raises(TypeError, match="envelope"):
        cls.from_preset("robot")
    c = cls.from_preset("robot", envelope={"wheel_radius": 0.033, "track": 0.16, "wheel_speed_limit": 5.969})
    assert c.gains.v_max == pytest.approx(0.8 * 0.033 * 5.969)


# --- the Burger's servo: settle and saturation properties ------------------------------------------


def _drive(wl: float, wr: float, t_end: float = 2.0, model: str = "turtlebot3_burger"):
    m = build_model(MujocoSpec(model=model))
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, nstep=200)  # settle 0.2 s
    geo = RobotGeometry(m, MujocoSpec(model=model))
    n = int(round(t_end / m.opt.timestep))
    v, wz, tau, w = [], [], [], []
    for _ in range(n):
        d.ctrl[geo.act_l], d.ctrl[geo.act_r] = wl, wr
        mujoco.mj_step(m, d)
        q = d.qpos[3:7]
        yaw = math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))
        v.append(d.qvel[0] * math.cos(yaw) + d.qvel[1] * math.sin(yaw))
        wz.append(d.qvel[5])
        tau.append((d.actuator_force[geo.act_l], d.actuator_force[geo.act_r]))
        w.append((d.qvel[geo.dof_l], d.qvel[m.joint("right_wheel").dofadr[0]]))
    return geo, np.array(v), np.array(wz), np.array(tau), np.array(w)


def test_the_burger_drives_straight_at_its_no_load_speed_and_not_beyond():
    geo, v, _, tau, w = _drive(10.0, 10.0)  # a command above the limit: ctrlrange clamps it to 5.969 rad/s
    steady = slice(-500, None)
    assert np.all(w[steady] <= geo.w_max + 1e-9) and np.mean(w[steady]) == pytest.approx(geo.w_max, rel=1e-6)
    # the rolling robot: the effective radius is R minus half the 0.37 mm contact sinkage (0.6 %)
    assert np.mean(v[steady]) == pytest.approx(geo.radius * geo.w_max, rel=1e-2) and np.mean(v[steady]) < 0.1970
    # the step starts at the stall torque (kv * w_max = 1.4 N m) and never exceeds it
    assert np.max(np.abs(tau)) == pytest.approx(1.4, abs=2e-3) and np.max(np.abs(tau)) <= 1.4 + 1e-12
    # 63 % rise time = (I_wheel + armature + m R^2 / 2) / kv = 0.045 s (README.md)
    t63 = (np.argmax(v >= 0.632 * np.mean(v[steady])) + 1) * DT
    assert t63 == pytest.approx((2.0712558e-05 + 0.01 + 1.00173292 * 0.033**2 / 2) / 0.2345, rel=0.08)


def test_the_burger_spins_in_place_at_its_yaw_limit():
    geo, v, wz, _, _ = _drive(-5.969, 5.969)
    steady = slice(-500, None)
    limit = 2 * geo.radius * geo.w_max / geo.track  # 2.462 rad/s
    assert np.mean(wz[steady]) == pytest.approx(limit, rel=1e-2) and np.mean(wz[steady]) <= limit
    assert np.max(np.abs(v[steady])) < 2e-3  # in place


def test_the_burger_envelope_is_the_motor_line():
    """At the command limit the servo torque is tau_stall (1 - w / w0), the DC motor's line."""
    geo, _, _, tau, w = _drive(5.969, 5.969, t_end=0.3)
    # the torque of a step comes from the wheel speed at its start, the speed logged one step before
    line = 1.4 * (1.0 - w[:-1, 0] / 5.969)
    np.testing.assert_allclose(tau[1:, 0], line, atol=1e-3)  # within 0.07 % of the stall torque
    assert tau[0, 0] == pytest.approx(1.4, abs=1e-3) and np.all(np.diff(tau[:, 0]) < 0)  # falls from stall


def test_gap_runs_on_the_burger_with_the_robots_own_values(tmp_path, capsys):
    path = ROOT / "scenarios" / "tb3_case2_anftsmc.yaml"
    lad, _ = gap.load_ladder(None)
    rungs = {r.rung.name: r.scenario for r in gap.resolve(scenario.load_data(path, ["duration=0.3"]), lad, str(path))}
    act = rungs["wheel_speed_limit"].ideal.actuator
    assert (act.wheel_radius, act.track, act.wheel_speed_limit) == pytest.approx((0.033, 0.16, 5.969))
    assert cli.main(["gap", str(path), "--set", "duration=0.3", "--out", str(tmp_path / "g")]) in (0, 1)
    assert (tmp_path / "g" / "gap.json").is_file()
