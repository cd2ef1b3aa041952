"""Initial headings by coordinates: |theta0| < pi/2 only where the chained form (8) is used (a
chained controller, the chained ideal plant, D0 read through 1/cos(theta)); a unicycle law on a
unicycle plant starts from any heading in (-pi, pi], on the ideal plant and the robot, single and
batched."""

import math

import pytest

from ftctrl import runner, scenario
from ftctrl.cli import main
from ftctrl.config import ConfigError
from ftctrl.mathops import wrap as wrap_angle

SINE = {"D0": [{"type": "sin", "amplitude": 0.02, "frequency": 1.0}],
        "D1": [{"type": "sin", "amplitude": 0.05, "frequency": 1.0}]}


def data(theta, controller="aicardi1995", preset="robotarium", plant="ideal", model="unicycle", duration=25.0, dt=1e-2,
         **extra):
    d = {"name": "heading", "plant": plant, "duration": duration, "control_dt": dt,
         "initial": {"x": 1.0, "y": 0.5, "theta": theta}, "controller": {"name": controller, "preset": preset},
         "ideal": {"model": model}}
    d.update(extra)
    return d


@pytest.mark.parametrize("theta", [2.5, -3.0, math.pi])
def test_unicycle_law_on_the_ideal_unicycle_plant_settles_from_any_heading(theta):
    (run,) = runner.run(scenario.from_data(data(theta)))
    assert run.status == "ok"
    f = run.trajectory.final
    # at the goal pose: the position within 1e-6 m, the heading at 2 pi n
    assert max(abs(f["x"]), abs(f["y"]), abs(float(wrap_angle(f["theta"])))) < 1e-3
    # aicardi1995 settles exponentially: within the 0.01 band well inside the 25 s
    assert run.metrics["settling_time"] is not None and run.metrics["settling_time"] < 20.0


def test_a_batch_sweep_from_headings_past_pi_half_equals_its_single_runs():
    s = scenario.from_data(data(0.0, duration=15.0))
    ics = [(1.0, 0.5, 2.5), (1.0, 0.5, -3.0), (-0.5, 0.8, 1.9)]
    batch = runner.run_ideal_batch_metrics(s, ics)
    for ic, res in zip(ics, batch):
        one = data(ic[2], duration=15.0) | {"initial": {"x": ic[0], "y": ic[1], "theta": ic[2]}}
        (single,) = runner.run(scenario.from_data(one))
        assert res["failure"] is None and single.status == "ok"
        for k in ("x", "y", "theta"):
            assert res["final"][k] == pytest.approx(single.trajectory.final[k], abs=1e-12)
        assert res["metrics"]["settling_time"] == pytest.approx(single.metrics["settling_time"])


@pytest.mark.parametrize("theta", [2.5, -3.0])
def test_unicycle_law_on_the_robot_from_a_heading_past_pi_half(theta):
    # the robot (ground truth feedback, no disturbance) turns round and drives to the goal; the
    # chained-form map (8) is never used, so no tan(theta) failure
    s = scenario.from_data(data(theta, preset="robot", plant="mujoco", duration=4.0, dt=1e-3))
    (run,) = runner.run(s)
    assert run.status == "ok"
    # it has turned round and closed on the goal: the distance fell below 70 % of the 1.118 m start
    f = run.trajectory.final
    assert math.hypot(f["x"], f["y"]) < 0.7 * math.hypot(1.0, 0.5)
    batch = runner.run_batch_metrics(s, "mujoco", [(1.0, 0.5, theta), (1.0, 0.5, 0.0)], nthread=1)
    assert batch[0]["failure"] is None and batch[1]["failure"] is None
    for k in ("x", "y", "theta"):
        assert batch[0]["final"][k] == pytest.approx(f[k], rel=1e-7, abs=1e-9)


def test_a_small_sweep_on_the_robot_from_headings_past_pi_half(tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text(scenario_yaml(data(0.0, preset="robot", plant="mujoco", duration=2.0, dt=1e-3)))
    sw = tmp_path / "sw.yaml"
    sw.write_text(f"name: headings\nbase: {base}\naxes:\n  - list: [{{initial.theta: 2.5}}, {{initial.theta: -3.0}}]\n")
    out = tmp_path / "o"
    assert main(["sweep", str(sw), "--out", str(out)]) == 0
    import pyarrow.parquet as pq

    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert sorted(r["initial.theta"] for r in rows) == [-3.0, 2.5]


def scenario_yaml(d) -> str:
    import yaml

    return yaml.safe_dump(d)


@pytest.mark.parametrize("patch, why", [
    ({"controller": {"name": "anftsmc", "preset": "paper"}}, "controller anftsmc is in chained coordinates"),
    ({"ideal": {"model": "chained"}}, "ideal.model: chained"),
    ({"disturbance": SINE}, "ideal.disturbance_reading: chained"),
    ({"plant": "mujoco", "control_dt": 1e-3, "disturbance": SINE}, "mujoco.disturbance_mapping: servo_inverse"),
    ({"plant": "mujoco", "control_dt": 1e-3, "disturbance": SINE, "mujoco": {"disturbance_mapping": "wheel_velocity"}},
     "mujoco.disturbance_mapping: wheel_velocity"),
])
def test_the_chained_form_still_refuses_a_heading_past_pi_half(patch, why):
    with pytest.raises(ConfigError) as err:
        scenario.from_data(data(2.5) | patch, "f.yaml")
    assert err.value.key == "initial.theta" and why in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("patch", [
    {"disturbance": SINE, "ideal": {"model": "unicycle", "disturbance_reading": "body"}},
    {"plant": "mujoco", "control_dt": 1e-3, "disturbance": SINE, "mujoco": {"disturbance_mapping": "body"}},
    {"plant": "mujoco", "control_dt": 1e-3, "disturbance": SINE, "mujoco": {"disturbance_mapping": "none"}},
    # D1 alone enters as D1 cos^2(theta): nowhere singular
    {"disturbance": {"D1": SINE["D1"]}},
])
def test_readings_without_tan_theta_accept_any_heading(patch):
    assert scenario.from_data(data(-3.0) | patch).initial.theta == -3.0


def test_headings_outside_minus_pi_pi_are_refused():
    for theta in (-math.pi, 3.5):
        with pytest.raises(ConfigError) as err:
            scenario.from_data(data(theta))
        assert err.value.key == "initial.theta"


def test_a_chained_controller_from_2_5_is_refused_in_one_line_with_exit_2(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "paper_case1_anftsmc", "--set", "initial.theta=2.5", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "initial.theta" in err and "pi/2" in err and "chained" in err
    assert not out.exists()
    # the unicycle baseline from the same heading runs (the example)
    assert main(["run", "baseline_aicardi1995", "--set", "initial.theta=2.5", "--set", "duration=1.0",
                 "--out", str(tmp_path / "ok")]) == 0
