"""The MuJoCo plant package: the model's own sensors are read, the per-step maths is one
function per step evaluated on floats (single plant) and arrays (batch) with the same numbers,
raw forces are held (not accumulated) and checked at build."""

import math
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest
from helpers import ConstantInput as Hold

from ftctrl.config import ConfigError
from ftctrl.disturbances import PRESETS, Constant, Disturbance, Sin
from ftctrl.loop import simulate
from ftctrl.mathops import ARRAY, SCALAR
from ftctrl.plants.inverse_map import DiffDrive, chained_to_unicycle, wheel_commands
from ftctrl.plants.mujoco import maths
from ftctrl.plants.mujoco.config import Force, MujocoSpec, RobotNames
from ftctrl.plants.mujoco.model import build_model
from ftctrl.plants.mujoco.plant import MujocoPlant
from ftctrl.plants.mujoco.sensors import SENSORS, find_sensors, sensor_index
from ftctrl.plants.mujoco.wrench import servo_inverse

ROOT = Path(__file__).resolve().parents[1]
AMR = ROOT / "models" / "warehouse_amr"
TINY = ROOT / "tests" / "data" / "tiny_bot" / "scene.xml"
TINY_NAMES = RobotNames(chassis="chassis_link", root_joint="world_float", left_joint="wheel_L", right_joint="wheel_R",
                        left_actuator="drive_L", right_actuator="drive_R")
DT = 1e-3


@pytest.mark.parametrize("robot", ["warehouse_amr", "turtlebot3_burger"])
def test_a_bundled_robot_is_measured_by_its_own_sensors(robot):
    m = build_model(MujocoSpec(model=robot))
    names = [m.sensor(i).name for i in range(m.nsensor)]
    assert not any(n.startswith("ftctrl_") for n in names) and m.nsensor == 10  # nothing added
    assert all(m.site(i).name != "ftctrl_axle" for i in range(m.nsite))
    found = find_sensors(m, RobotNames())
    assert {k: m.sensor(i).name for k, i in found.items()} == {
        "axle_vel": "base_vel", "axle_gyro": "base_gyro", "pos_l": "left_wheel_pos", "pos_r": "right_wheel_pos",
        "vel_l": "left_wheel_vel", "vel_r": "right_wheel_vel", "torque_l": "left_torque", "torque_r": "right_torque"}
    lo, hi, idx = sensor_index(m, RobotNames())
    expected = [a for key, *_, dim in SENSORS for a in range(m.sensor(found[key]).adr[0], m.sensor(found[key]).adr[0] + dim)]
    assert [lo + i for i in idx] == expected


def test_a_robot_without_sensors_gets_the_plants_own():
    m = build_model(MujocoSpec(model=str(TINY), robot=TINY_NAMES))
    assert sorted(m.sensor(i).name for i in range(m.nsensor)) == sorted(f"ftctrl_{key}" for key, *_ in SENSORS)
    axle = m.site("ftctrl_axle")
    assert axle.bodyid[0] == m.body("chassis_link").id


def test_own_sensors_and_added_sensors_give_the_same_time_series(tmp_path):
    # warehouse_amr with its <sensor> block removed: the plant adds its own at the same places
    # and every column is bit for bit the one measured through the model's sensors
    robot = (AMR / "warehouse_amr.xml").read_text()
    stripped, n = re.subn(r"<sensor>.*?</sensor>", "", robot, flags=re.S)
    assert n == 1
    (tmp_path / "warehouse_amr.xml").write_text(stripped)
    (tmp_path / "scene.xml").write_text((AMR / "scene.xml").read_text())
    runs = []
    for scene in (AMR / "scene.xml", tmp_path / "scene.xml"):
        plant = MujocoPlant(MujocoSpec(model=str(scene)), (0.0, 0.0, 0.3), Disturbance((Sin(0.02, 1.0),), ()), DT, 1500)
        runs.append(simulate(Hold(0.6, 0.8), plant, 1500))
    assert build_model(MujocoSpec(model=str(tmp_path / "scene.xml"))).nsensor == 8
    ours, added = (r.columns for r in runs)
    assert np.max(np.abs(ours["slip_long_l"])) > 0 and np.max(np.abs(ours["torque_l"])) > 0
    for k in ours:
        np.testing.assert_array_equal(ours[k], added[k], err_msg=k)


def _samples(n=400, seed=3):
    rng = np.random.default_rng(seed)
    v = rng.normal(scale=1.5, size=n)
    om = rng.normal(scale=8.0, size=n)
    v[:20], om[:20] = 0.0, 0.0  # exactly at rest
    return v, om


@pytest.mark.parametrize("rule", ["scale", "omega_first", "v_first"])
def test_wheel_commands_are_the_same_numbers_on_floats_and_arrays(rule):
    v, om = _samples()
    drive = DiffDrive(0.08, 0.44, 20.0, rule)
    wl, wr, sat = wheel_commands(ARRAY, v, om, drive)
    assert 0 < np.count_nonzero(sat) < len(v)  # both branches sampled
    for i in range(len(v)):
        one = wheel_commands(SCALAR, float(v[i]), float(om[i]), drive)
        assert one == (wl[i], wr[i], bool(sat[i]))  # exactly, branch by branch
        assert max(abs(one[0]), abs(one[1])) <= 20.0 + 1e-12  # scale: w * (w_max / |w|), not clipped
    # per-member limits (a batch whose members differ in wheel_speed_limit)
    limits = np.where(np.arange(len(v)) % 2 == 0, 20.0, 12.0)
    wl2, wr2, _ = wheel_commands(ARRAY, v, om, DiffDrive(0.08, 0.44, limits, rule))
    assert np.all(np.maximum(np.abs(wl2), np.abs(wr2)) <= limits + 1e-12)


def test_a_nan_command_fails_the_single_run_as_it_fails_a_batch_member():
    assert all(x != x for x in wheel_commands(SCALAR, math.nan, 0.1, DiffDrive(0.08, 0.44, 20.0, "omega_first"))[:2])
    plant = MujocoPlant(MujocoSpec(), (0.0, 0.0, 0.0), PRESETS["none"], DT, 100)
    tr = simulate(Hold(math.nan, 0.1), plant, 100)
    assert not tr.ok and "mjWARN_BADCTRL" in tr.failure.reason  # not driven at full wheel speed


@pytest.mark.parametrize("theta", [0.0, 0.9, -1.3, math.pi / 2 - 1e-3, -(math.pi / 2 - 1e-3)])
def test_per_step_maths_agree_on_floats_and_arrays(theta):
    rng = np.random.default_rng(7)
    th = theta + rng.normal(scale=1e-4, size=50)
    u0, u1 = rng.normal(size=50), rng.normal(size=50)
    q = rng.normal(size=(4, 50)) * [[1.0], [0.1], [0.1], [1.0]]
    w, qx, qy, qz = q / np.linalg.norm(q, axis=0)
    x, y = rng.normal(size=50), rng.normal(size=50)
    enc, ql, qr = (np.zeros(50), np.zeros(50)), rng.normal(size=50), rng.normal(size=50)
    d = rng.normal(size=(4, 50))
    vec = {
        "unicycle": chained_to_unicycle(ARRAY, u0, u1, th),
        "pose": maths.chassis_pose(ARRAY, x, y, w, qx, qy, qz, 1e6),
        "odometry": maths.odometry(ARRAY, (x, y, th), enc, ql, qr, 0.08, 0.44),
        "slips": maths.slips(x, y, th, ql, qr, 0.08, 0.44),
        "wrench": servo_inverse(ARRAY, th, *d, 33.1, 2.23, 1562.0, 75.6),
    }
    for i in range(50):
        one = {
            "unicycle": chained_to_unicycle(SCALAR, u0[i], u1[i], th[i]),
            "pose": maths.chassis_pose(SCALAR, x[i], y[i], w[i], qx[i], qy[i], qz[i], 1e6),
            "odometry": maths.odometry(SCALAR, (x[i], y[i], th[i]), (0.0, 0.0), ql[i], qr[i], 0.08, 0.44),
            "slips": maths.slips(x[i], y[i], th[i], ql[i], qr[i], 0.08, 0.44),
            "wrench": servo_inverse(SCALAR, th[i], *d[:, i], 33.1, 2.23, 1562.0, 75.6),
        }
        for k, vals in one.items():  # math's and numpy's cos/atan2 may differ in the last bit
            assert np.allclose(vals, [a[i] for a in vec[k]], rtol=1e-13, atol=1e-15), (k, i)


def test_servo_inverse_and_odometry_by_hand():
    # heading 60 degrees: v_d = D0 / cos = 2 D0, w_d = D1 cos^2 = D1 / 4; F along the heading
    fx, fy, tau = servo_inverse(SCALAR, math.pi / 3, 0.1, 0.4, 0.0, 0.0, 30.0, 2.0, 1000.0, 80.0)
    assert math.hypot(fx, fy) == pytest.approx(1000.0 * 0.2) and math.atan2(fy, fx) == pytest.approx(math.pi / 3)
    assert tau == pytest.approx(80.0 * 0.1)
    # both wheels turn by 1 rad: straight ahead by R; opposite: a turn in place by 2 R / L
    assert maths.odometry(SCALAR, (0.0, 0.0, 0.0), (0.0, 0.0), 1.0, 1.0, 0.08, 0.44) == pytest.approx((0.08, 0.0, 0.0))
    assert maths.odometry(SCALAR, (0.0, 0.0, 0.0), (0.0, 0.0), -1.0, 1.0, 0.08, 0.44) == pytest.approx((0.0, 0.0, 0.16 / 0.44))
    assert maths.failure_reason(math.nan, 0.0, 1.0, 1e6).startswith("non-finite")
    assert maths.failure_reason(2e6, 0.0, 1.0, 1e6).startswith("state blow-up")
    assert maths.failure_reason(0.0, 0.0, 0.4, 1e6).startswith("robot flipped")
    assert maths.failure_reason(0.0, 0.0, 0.9, 1e6) is None


def test_a_force_on_another_body_is_held_not_accumulated():
    # a constant 2 N on the left wheel while D0 drives the servo_inverse wrench on the chassis:
    # the wheel's applied force is the same 2 N at every step
    cfg = MujocoSpec(forces=(Force(body="left_wheel", frame="world", fx=(Constant(2.0),)),))
    plant = MujocoPlant(cfg, (0.0, 0.0, 0.0), Disturbance((Sin(0.02, 1.0),), ()), DT, 50)
    wheel = plant.model.body("left_wheel").id
    for k in range(50):
        plant.step(k, 0.2, 0.0)
    np.testing.assert_allclose(plant.data.xfrc_applied[wheel, :3], [2.0, 0.0, 0.0])
    assert np.any(plant.data.xfrc_applied[plant.chassis] != 0.0)  # and the chassis wrench is there


def test_a_force_on_an_unknown_body_is_refused_when_the_plant_is_built():
    cfg = MujocoSpec(forces=(Force(fx=(Constant(1.0),)), Force(body="nope", fx=(Constant(1.0),))))
    with pytest.raises(ConfigError, match=r"mujoco\.forces\.1\.body.*nope"):
        MujocoPlant(cfg, (0.0, 0.0, 0.0), PRESETS["none"], DT, 10)


def test_the_pose_is_the_free_joint_read_by_name():
    plant = MujocoPlant(MujocoSpec(), (0.4, -0.2, 0.5), PRESETS["none"], DT, 10)
    root = plant.data.joint("root").qpos
    x, y, th = plant.true_pose()
    assert (x, y) == (root[0], root[1]) and th == pytest.approx(0.5, abs=1e-3)
    assert mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_SENSOR, "base_pos") >= 0  # kept for users, not read
