"""Every command gets a plant's own concerns from its registry entry (ftctrl.plants.PlantEntry):
``ftctrl run``, ``validate``, ``sweep`` and ``gap`` print the timestep note the MuJoCo plant
writes when it chooses the physics timestep itself, and refuse (one line, exit 2, before anything
runs or is written) a scenario whose physics steps exceed ``--limit steps``."""

import textwrap

import pytest
import yaml
from test_limits import refused, scen

from ftctrl import cli, limits, plants, scenario

NOTE = "note: mujoco.timestep set to 0.0001 s (control_dt 0.0001 s is not a multiple of the model's 0.001 s)"

# 10 s at control_dt 1 ms with a 1e-5 s physics timestep: 1e4 control steps (under the limit of
# 5e5 given below), 1e6 physics steps (over it)
HEAVY = textwrap.dedent(
    """\
    name: heavy
    duration: 10.0
    control_dt: 1.0e-3
    plant: mujoco
    initial: {x: 1.0, y: 1.0, theta: 0.4636476}
    controller: {name: anftsmc, preset: paper}
    mujoco: {timestep: 1.0e-5}
    """
)
# control_dt 1e-4 s, not a multiple of the model's 1e-3 s: the plant sets the timestep to 1e-4 s
NOTED = HEAVY.replace("duration: 10.0", "duration: 0.002").replace("control_dt: 1.0e-3", "control_dt: 1.0e-4").replace(
    "mujoco: {timestep: 1.0e-5}\n", "")
LADDER = "name: one\nrungs: [{name: robot, plant: mujoco, set: {mujoco.friction: 0.9}}]\n"
STEPS = "100 physics steps per control step is 1e+06 physics steps; the limit is 5e+05 per run"


def _sweep(tmp_path, base: str) -> str:
    return scen(tmp_path, f"name: sw\nbase: {base}\naxes:\n  - grid: {{initial.x: [1.0, 0.9]}}\n", "sw.yaml")


def _notes(err: str) -> list[str]:
    return [x for x in err.splitlines() if x.startswith("note:")]


def test_sweep_over_the_physics_step_limit_is_refused_before_it_runs(tmp_path, capsys):
    sw = _sweep(tmp_path, scen(tmp_path, HEAVY))
    line = refused(capsys, ["sweep", sw, "--limit", "steps=5e5", "--out", str(tmp_path / "o")], STEPS,
                   "a larger mujoco.timestep", "sweep run 0")
    assert line.startswith(f"error: {sw}: duration:"), line
    assert not (tmp_path / "o").exists()


def test_gap_over_the_physics_step_limit_is_refused_before_it_runs(tmp_path, capsys):
    p = scen(tmp_path, HEAVY)
    lad = scen(tmp_path, LADDER, "l.yaml")
    line = refused(capsys, ["gap", p, "--ladder", lad, "--limit", "steps=5e5", "--out", str(tmp_path / "o")], STEPS,
                   "(ladder rung robot)")
    assert line.startswith(f"error: {p} (ladder rung robot): duration:"), line
    assert not (tmp_path / "o").exists()


def test_the_limit_counts_physics_steps_not_control_steps(tmp_path, capsys):
    """The same scenario under a limit above its physics steps runs the checks through (validate)."""
    p = scen(tmp_path, HEAVY)
    assert cli.main(["validate", p, "--limit", "steps=2e6"]) == 0
    assert cli.main(["validate", p, "--limit", "steps=9.9e5"]) == 2
    assert STEPS.replace("5e+05", "9.9e+05") in capsys.readouterr().err


@pytest.mark.parametrize("command", ["run", "validate", "sweep", "gap"])
def test_every_command_prints_the_timestep_note_once(command, tmp_path, capsys):
    p = scen(tmp_path, NOTED)
    out = ["--out", str(tmp_path / "o")]
    argv = {"run": ["run", p, *out], "validate": ["validate", p], "sweep": ["sweep", _sweep(tmp_path, p), *out, "--quiet"],
            "gap": ["gap", p, "--ladder", scen(tmp_path, LADDER, "l.yaml"), *out, "--quiet"]}[command]
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code in (0, 1), err  # the 2 ms runs may fail; the note is what is checked
    assert _notes(err) == [NOTE], err


def test_the_plan_from_the_scenario_equals_the_built_plants():
    """The entry's plan without a plant (what sweep and gap use) equals the one read from the built
    plant (run, validate): the same note and physics steps per control step."""
    from ftctrl import runner

    cases = ((NOTED, 1, True), (HEAVY.replace("duration: 10.0", "duration: 0.01"), 100, False),
             (NOTED.replace("control_dt: 1.0e-4", "control_dt: 2.5e-3").replace("duration: 0.002", "duration: 0.01"), 3, True))
    for text, n, noted in cases:
        scn = scenario.from_data(yaml.safe_load(text))
        built = runner.build_plant(scn, "mujoco")
        plan = plants.plan_of(scn, "mujoco")
        assert plan == plants.plan_of(scn, "mujoco", built)
        assert plan.steps_per_control == built.n_sub == n and bool(plan.notes) == noted
        assert n * built.model.opt.timestep == pytest.approx(scn.control_dt, rel=1e-12)
    assert limits.check_run(scn, ["ideal"]) == []  # the ideal plant has no notes, one step per control step


def test_list_shows_each_plant_with_its_entry_doc(capsys):
    assert cli.main(["list"]) == 0
    out = capsys.readouterr().out
    for name in plants.names():
        assert f"  {name:14s} {plants.get(name).doc}\n" in out
    assert "robots (mujoco.model: NAME or NAME:VARIANT" in out  # the MuJoCo entry's own listing
