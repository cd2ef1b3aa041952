"""Paths mean what a user expects: relative paths against the file that names them, --set
values against the working directory, errors naming where the bad value came from."""

import shutil
import textwrap
from pathlib import Path

import pytest

from ftctrl import cli, scenario, sweep

TINY = Path(__file__).parent / "data" / "tiny_bot" / "scene.xml"
ROBOT = ("{chassis: chassis_link, root_joint: world_float, left_joint: wheel_L, right_joint: wheel_R, "
         "left_actuator: drive_L, right_actuator: drive_R}")


@pytest.fixture
def project(tmp_path):
    """A user's project: proj/scen.yaml names robot/scene.xml relative to itself."""
    proj = tmp_path / "proj"
    (proj / "robot").mkdir(parents=True)
    shutil.copy(TINY, proj / "robot" / "scene.xml")
    (proj / "scen.yaml").write_text(textwrap.dedent(f"""\
        name: mine
        plant: mujoco
        duration: 0.2
        control_dt: 2.0e-3
        initial: {{x: 0.5, y: 0.2, theta: 0.1}}
        mujoco:
          model: robot/scene.xml
          robot: {ROBOT}
        """))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    return proj, elsewhere


def test_model_path_is_relative_to_the_scenario_file(project, monkeypatch, capsys):
    proj, elsewhere = project
    monkeypatch.chdir(elsewhere)
    assert cli.main(["validate", str(proj / "scen.yaml")]) == 0, capsys.readouterr().err
    scn = scenario.load(proj / "scen.yaml")
    assert scn.mujoco.model == str(proj / "robot" / "scene.xml")
    monkeypatch.chdir(proj)
    assert scenario.load("scen.yaml").hash() == scn.hash()  # the same scenario from any directory


def test_missing_model_names_the_file_and_the_resolved_path(project, monkeypatch, capsys):
    proj, elsewhere = project
    (proj / "robot" / "scene.xml").unlink()
    monkeypatch.chdir(elsewhere)
    assert cli.main(["validate", str(proj / "scen.yaml")]) == 2
    err = capsys.readouterr().err
    assert str(proj / "scen.yaml") in err and "mujoco.model" in err and str(proj / "robot" / "scene.xml") in err


def test_set_path_is_relative_to_the_working_directory(project, monkeypatch, capsys):
    proj, elsewhere = project
    shutil.copy(TINY, elsewhere / "other.xml")
    monkeypatch.chdir(elsewhere)
    scn = scenario.load(proj / "scen.yaml", ["mujoco.model=other.xml"])
    assert scn.mujoco.model == str(elsewhere / "other.xml")


def test_bundled_model_names_keep_the_hash_independent_of_the_install(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    scn = scenario.load(Path(__file__).resolve().parents[1] / "scenarios" / "physics_case1_anftsmc.yaml")
    assert scn.mujoco.model == "models/warehouse_amr/scene.xml"


def test_sweep_paths_from_any_directory(project, monkeypatch, capsys):
    proj, elsewhere = project
    (proj / "sweeps").mkdir()
    (proj / "sweeps" / "s.yaml").write_text(textwrap.dedent("""\
        name: s
        base: ../scen.yaml
        set: {mujoco.model: ../robot/scene.xml}
        axes: [{list: [{initial.x: 0.5}, {initial.x: 0.6}]}]
        """))
    runs = {}
    for cwd in (elsewhere, proj / "robot"):
        monkeypatch.chdir(cwd)
        sw = sweep.load(proj / "sweeps" / "s.yaml")
        runs[cwd] = [r.scenario_hash for r in sw.runs]
        assert sw.runs[0].scenario.mujoco.model == str(proj / "robot" / "scene.xml")
    assert runs[elsewhere] == runs[proj / "robot"]
    monkeypatch.chdir(elsewhere)
    assert cli.main(["sweep", str(proj / "sweeps" / "s.yaml"), "--out", str(elsewhere / "o")]) in (0, 1)


@pytest.mark.parametrize(
    "override, expect",
    [
        ("controller.gains.K2=-1", "error: --set controller.gains.K2=-1: controller.gains.K2: expected a number > 0, got -1"),
        ("initial={x: 1.0}", "error: --set initial={x: 1.0}: initial.y: expected a number"),
        ("controller.gains.h9=1", "error: --set controller.gains.h9=1: controller.gains.h9: unknown key"),
        ("nonsense", "error: --set nonsense: expected KEY.PATH=VALUE"),
        ("disturbance.D0.3.amplitude=1",
         "error: --set disturbance.D0.3.amplitude=1: disturbance.D0: expected a list of mappings"),
    ],
)
def test_set_errors_name_the_set(override, expect, capsys):
    assert cli.main(["validate", "minimal", "--set", override]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(expect), err
    assert "minimal.yaml" not in err


def test_file_errors_still_name_the_file(tmp_path, capsys):
    p = tmp_path / "s.yaml"
    p.write_text("name: s\nduration: 0.3\ncontrol_dt: 1.0e-3\ninitial: {x: 1, y: 1, theta: 0.1}\nspeed: 3\n")
    assert cli.main(["validate", str(p), "--set", "controller.gains.K2=2"]) == 2
    assert capsys.readouterr().err.startswith(f"error: {p}: speed: unknown key")
