"""The reality-gap ladder (ftctrl gap): rung resolution, the table and its files."""

import json
import textwrap

import pyarrow.parquet as pq
import pytest

from ftctrl import cli, gap, runner, scenario
from ftctrl.resources import bundled_scenarios

IDEAL_LADDER = textwrap.dedent("""\
    name: ideal_only
    rungs:
      - {name: ideal_chained, plant: ideal, set: {ideal.model: chained}, requires: chained}
      - {name: ideal_unicycle, plant: ideal, set: {ideal.model: unicycle}}
      - {name: big_k2, plant: ideal, set: {controller.gains.K2: 3.0}}
      - {name: back, plant: ideal, reset: [controller.gains.K2, ideal.model]}
      - {name: fresh, plant: ideal, inherit: false, set: {disturbance.preset: none}}
    """)
SHORT = ["duration=3.0", "control_dt=1.0e-3"]


def ladder(tmp_path, text=IDEAL_LADDER):
    p = tmp_path / "ladder.yaml"
    p.write_text(text)
    return gap.load_ladder(p)


def test_overrides_accumulate_reset_and_inherit(tmp_path):
    lad, _ = ladder(tmp_path)
    path = bundled_scenarios()["physics_case1_anftsmc"]
    data = scenario.load_data(path, SHORT)
    rungs = {r.rung.name: r.scenario for r in gap.resolve(data, lad, str(path))}
    base = scenario.load(path, SHORT)
    assert rungs["ideal_chained"].ideal.model == "chained" and rungs["ideal_chained"].controller.gains.K2 == 1.0
    assert rungs["big_k2"].ideal.model == "unicycle" and rungs["big_k2"].controller.gains.K2 == 3.0  # accumulated
    assert rungs["back"].controller.gains.K2 == base.controller.gains.K2 and rungs["back"].ideal.model == "unicycle"
    assert rungs["fresh"].disturbance.preset == "none" and rungs["fresh"].ideal.model == base.ideal.model
    assert all(str(s.plant) == "ideal" for s in rungs.values())


def test_a_unicycle_controller_skips_the_chained_only_rung(tmp_path):
    lad, _ = ladder(tmp_path, IDEAL_LADDER.replace("controller.gains.K2: 3.0", "controller.gains.k: 3.0").replace(
        "controller.gains.K2, ", "controller.gains.k, "))
    path = bundled_scenarios()["baseline_aicardi1995"]
    out = gap.resolve(scenario.load_data(path, SHORT), lad, str(path))
    assert out[0].scenario is None and "needs a chained controller" in out[0].skipped
    assert all(r.scenario is not None for r in out[1:])


def test_the_first_rung_equals_ftctrl_run_on_the_ideal_plant(tmp_path, capsys):
    """paper_case1_anftsmc runs on the chained form (9): the default ladder's first rung is the
    same run, number for number."""
    out = tmp_path / "g"
    (tmp_path / "l.yaml").write_text(IDEAL_LADDER)
    assert cli.main(["gap", "paper_case1_anftsmc", "--set", "duration=3.0", "--ladder", str(tmp_path / "l.yaml"),
                     "--out", str(out)]) == 0
    assert cli.main(["run", "paper_case1_anftsmc", "--set", "duration=3.0", "--plant", "ideal",
                     "--out", str(tmp_path / "r")]) == 0
    g = json.loads((out / "gap.json").read_text())
    r = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert g["rungs"][0]["name"] == "ideal_chained" and g["rungs"][0]["metrics"] == r["runs"][0]["metrics"]
    a = pq.read_table(out / "rungs" / "ideal_chained" / "timeseries.parquet")
    b = pq.read_table(tmp_path / "r" / "ideal" / "timeseries.parquet")
    assert a.equals(b)


def test_the_table_and_summary(tmp_path, capsys):
    (tmp_path / "l.yaml").write_text(IDEAL_LADDER)
    out = tmp_path / "g"
    assert cli.main(["gap", "physics_case1_anftsmc", *sum((["--set", s] for s in SHORT), []), "--ladder",
                     str(tmp_path / "l.yaml"), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "ideal_chained" in text and "the largest jump is at" in text
    rows = pq.read_table(out / "gap.parquet").to_pylist()
    assert [r["rung"] for r in rows] == ["ideal_chained", "ideal_unicycle", "big_k2", "back", "fresh"]
    assert rows[0]["dev_prev_max_position"] is None and rows[1]["dev_prev_max_position"] > 0
    # back restores the unicycle rung's settings: no deviation from ideal_unicycle's run, measured from big_k2
    assert rows[3]["dev_first_max_position"] == pytest.approx(rows[1]["dev_first_max_position"], abs=1e-12)
    summary = json.loads((out / "gap.json").read_text())["summary"]
    assert summary["largest_jump_rung"] == max(rows[1:], key=lambda r: r["dev_prev_max_position"])["rung"]


@pytest.mark.parametrize("text, expect", [
    ("name: l\nrungs: [{name: a, plant: moon}]\n", "rungs.0.plant: expected one of"),
    ("name: l\nrungs: [{name: a, plant: ideal}, {name: a, plant: ideal}]\n", "rungs: expected distinct rung names"),
    ("name: l\nrungs: [{name: a, plant: ideal, set: {ideal.model: cubic}}]\n", "ladder rung a: ideal.model: expected one of"),
    ("name: l\nrungs: []\n", "rungs: expected at least one rung"),
])
def test_bad_ladders_are_one_line(text, expect, tmp_path, capsys):
    (tmp_path / "l.yaml").write_text(text)
    assert cli.main(["gap", "minimal", "--ladder", str(tmp_path / "l.yaml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expect in err[0], err
    assert not (tmp_path / "o").exists()


def test_runner_comparison_is_what_the_table_reports(tmp_path):
    lad, _ = ladder(tmp_path)
    path = bundled_scenarios()["physics_case1_anftsmc"]
    rungs = gap.resolve(scenario.load_data(path, SHORT), lad, str(path))
    rows, runs, _ = gap.run_ladder(rungs)
    c = runner.comparison(runs["ideal_chained"], runs["ideal_unicycle"])
    assert rows[1]["dev_prev_max_position"] == c["max_position_deviation"]


def test_a_rungs_overrides_reach_the_compiled_model(tmp_path):
    """The default ladder's MuJoCo rungs run the robot's own limits and friction (nothing lifted);
    @robot values on the ideal rungs."""
    lad, _ = gap.load_ladder()
    path = bundled_scenarios()["physics_case1_anftsmc"]
    rungs = {r.rung.name: r for r in gap.resolve(scenario.load_data(path, SHORT), lad, str(path))}
    base = runner.build_plant(scenario.load(path, [*SHORT, "plant=mujoco"]), "mujoco")
    wheel_geom = int(base.model.body_geomadr[base.geo.body_l])
    for name in ("mujoco", "feedback_noise"):
        robot = runner.build_plant(rungs[name].scenario, "mujoco")
        act = robot.model.actuator(robot.cfg.robot.left_actuator)
        assert act.forcerange[1] == base.geo.torque_limit == 6.0 and act.ctrlrange[1] == base.geo.w_max == 20.0
        assert robot.model.geom_friction[wheel_geom][0] == base.model.geom_friction[wheel_geom][0] == 1.0
    assert rungs["mujoco"].scenario.mujoco.disturbance_mapping == "body"
    assert rungs["actuator_lag"].scenario.ideal.disturbance_reading == "body"
    lag = rungs["actuator_lag"].scenario.ideal.actuator
    params = gap.robot_parameters(base_scn := scenario.load(path, SHORT))
    assert lag.lag_v == params["servo_lag_v"] and lag.wheel_speed_limit == params["wheel_speed_limit"] == 20.0
    assert base_scn.ideal.actuator.active is False


@pytest.mark.parametrize("name, extra", [(f"physics_case{c}_anftsmc", []) for c in (1, 2, 3)] + [
    ("physics_case1_anftsmc", ["controller={name: aicardi1995, preset: robot}"]),
    ("physics_case2_anftsmc", ["controller={name: astolfi1996, preset: poles23}"])])
def test_the_default_ladder_changes_one_effect_group_per_rung(name, extra):
    """Each rung of the default ladder differs from the one before in exactly one effect group
    (ftctrl.gap.EFFECT_GROUPS), for a chained and a unicycle controller (whose first rung is skipped)."""
    path = bundled_scenarios()[name]
    rungs = gap.resolve(scenario.load_data(path, extra), *gap.load_ladder())
    assert gap.one_effect_problems(rungs) == []
    ch = gap.changes(rungs)
    ran = [(rr, c) for rr, c in zip(rungs, ch) if rr.scenario is not None]
    assert ran[0][1] is None and all(c for _, c in ran[1:])
    groups = {rr.rung.name: gap.groups_of(c) for rr, c in ran[1:]}
    assert groups["mujoco"] == ["plant"] and groups["disturbance_forces"] == ["disturbance reading"]
    assert groups["actuator_lag"] == ["lag"] and groups["feedback_noise"] == ["noise"]
    # the ideal-to-MuJoCo step keeps the reading (body-speed errors), the speed limit and the lags
    step = {c["key"]: c for c in next(c for rr, c in ran if rr.rung.name == "mujoco")}
    assert step["plant"]["old"] == "ideal" and step["plant"]["new"] == "mujoco"
    assert step["mujoco.torque_limit"]["new"] == 6.0 and "comes with the plant" in step["mujoco.torque_limit"]["note"]


def test_a_rung_with_two_effects_is_found(tmp_path, capsys):
    """The old ladder's `mujoco_clean` (plant, both limits, friction and the reading at once) fails the check."""
    text = ("name: l\nrungs:\n  - {name: u, plant: ideal, set: {ideal.model: unicycle}}\n"
            "  - {name: clean, plant: mujoco, set: {mujoco.torque_limit: 1.0e+4, mujoco.friction: 3.0, "
            "mujoco.disturbance_mapping: none}}\n  - {name: torque, plant: mujoco, reset: [mujoco.torque_limit]}\n")
    lad, _ = ladder(tmp_path, text)
    path = bundled_scenarios()["physics_case1_anftsmc"]
    rungs = gap.resolve(scenario.load_data(path, SHORT), lad, str(path))
    problems = gap.one_effect_problems(rungs)
    # from the unicycle without actuator: the plant, the robot's speed limit and servo lags, and the three set
    assert problems == ["rung clean changes 6 effect groups (plant, wheel speed limit, lag, disturbance reading, "
                        "torque limit, friction)"]
    (tmp_path / "l.yaml").write_text(text)
    assert cli.main(["gap", "physics_case1_anftsmc", "--set", "duration=0.2", "--ladder", str(tmp_path / "l.yaml"),
                     "--out", str(tmp_path / "g"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "note: rung clean changes 6 effect groups" in err and "rung torque" not in err
    doc = json.loads((tmp_path / "g" / "gap.json").read_text())
    assert [r["groups"] for r in doc["rungs"]][1:] == [["plant", "wheel speed limit", "lag", "disturbance reading",
                                                       "torque limit", "friction"], ["torque limit"]]
    torque = gap.changes(rungs)[2]
    assert torque == [{"group": "torque limit", "key": "mujoco.torque_limit", "old": 1.0e4, "new": 6.0}]


def test_every_value_of_the_default_ladder_is_physical():
    """Torque at most the motors' 6 N m, wheel speed at most their 20 rad/s, friction within tyre values."""
    path = bundled_scenarios()["physics_case1_anftsmc"]
    params = gap.robot_parameters(scenario.load(path))
    for rr in gap.resolve(scenario.load_data(path), *gap.load_ladder()):
        m, a = rr.scenario.mujoco, rr.scenario.ideal.actuator
        assert m.torque_limit is None or m.torque_limit <= params["torque_limit"] == 6.0
        assert m.wheel_speed_limit is None or m.wheel_speed_limit <= params["wheel_speed_limit"]
        assert a.wheel_speed_limit is None or a.wheel_speed_limit <= params["wheel_speed_limit"]
        assert m.friction is None or 0.3 <= m.friction <= 1.2


def test_identical_runs_are_counted_once(tmp_path):
    """With D0, D1 mapped to nothing a change of the disturbance preset gives the same run: the rung
    says whose run it is, the summary counts it once, and the two runs agree number for number."""
    text = ("name: l\nrungs:\n  - {name: a, plant: mujoco, set: {mujoco.disturbance_mapping: none}}\n"
            "  - {name: b, plant: mujoco, set: {disturbance.preset: case2}}\n"
            "  - {name: c, plant: mujoco, set: {mujoco.disturbance_mapping: wheel_velocity_body}}\n")
    (tmp_path / "l.yaml").write_text(text)
    out = tmp_path / "g"
    assert cli.main(["gap", "physics_case1_anftsmc", "--set", "duration=1.0", "--ladder", str(tmp_path / "l.yaml"),
                     "--out", str(out), "--quiet"]) == 0
    g = json.loads((out / "gap.json").read_text())
    res = {r["name"]: r["result"] for r in g["rungs"]}
    assert g["rungs"][1]["scenario_hash"] != g["rungs"][0]["scenario_hash"]  # distinct-looking scenarios ...
    assert res["b"]["run_id"] == res["a"]["run_id"] and res["b"]["same_run_as"] == "a"  # ... one run
    assert res["c"]["run_id"] != res["a"]["run_id"] and res["c"]["same_run_as"] is None
    assert g["summary"]["runs"] == 3 and g["summary"]["distinct_runs"] == 2
    assert "2 distinct runs of 3 (b is the run of a)" in g["summary"]["line"]
    a = pq.read_table(out / "rungs" / "a" / "timeseries.parquet").to_pydict()
    b = pq.read_table(out / "rungs" / "b" / "timeseries.parquet").to_pydict()
    assert a["x"] == b["x"] and a["theta"] == b["theta"] and res["b"]["dev_prev_max_position"] == 0.0
    # across the paper's cases: the same rung with no disturbance is one run, with one it is three
    def ids(mapping):
        out = []
        for c in (1, 2, 3):
            scn = scenario.load(bundled_scenarios()[f"physics_case{c}_anftsmc"], [f"mujoco.disturbance_mapping={mapping}",
                                                                                 "plant=mujoco"])
            out.append(gap.run_identity(scn, "mujoco"))
        return out
    assert gap.distinct(ids("none")) == 1 and gap.distinct(ids("servo_inverse")) == 3
    assert gap.distinct([None, None, "x", "x"]) == 3


def test_changing_only_the_controller_name_says_to_set_the_preset_too(tmp_path, capsys):
    # the bundled physics scenarios name preset 'paper', which the baselines do not have
    out = tmp_path / "g"
    code = cli.main(["gap", "physics_case1_anftsmc", "--set", "controller.name=aicardi1995", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and not out.exists()
    assert len(err.splitlines()) == 1 and "controller.preset" in err and "got 'paper'" in err
    assert "controller={name: aicardi1995, preset: robotarium}" in err
    code = cli.main(["validate", "physics_case1_anftsmc", "--set", "controller={name: aicardi1995, preset: robotarium}"])
    assert code == 0


def test_the_printed_table_keeps_the_whole_failure_and_its_time():
    """A failure reason longer than 60 characters is printed whole, its time in its own column."""
    reason = "MuJoCo warning: Nan, Inf or huge value in QACC at DOF 0 (the simulation is unstable); counted as failed"
    assert len(reason) > 60
    rows = [{k: None for k in gap.ROW_KEYS} | {"rung": "a", "plant": "ideal", "status": "ok"},
            {k: None for k in gap.ROW_KEYS} | {"rung": "b", "plant": "mujoco", "status": "failed", "failure": reason,
                                               "failure_t": 9.4512}]
    lines = gap.table(rows).splitlines()
    header = lines[0]
    col = header.index("failed at[s]")
    assert lines[3].rstrip().endswith(reason)
    assert lines[3][col:].split()[0] == "9.451" and lines[2][col:].split()[0] == "-"
