"""Any scenario on both plants: with ``mujoco.timestep`` null, a control_dt that is not a whole
multiple of the model's timestep gets a compatible physics timestep and a one-line note."""

import json

import pytest

from ftctrl import cli

NOTE = "note: mujoco.timestep set to 0.0001 s (control_dt 0.0001 s is not a multiple of the model's 0.001 s)\n"


@pytest.mark.parametrize(
    "model_dt, control_dt, expected",
    [(1e-3, 1e-4, 1e-4), (1e-3, 2e-3, 1e-3), (1e-3, 1e-3, 1e-3), (1e-3, 2.5e-3, 2.5e-3 / 3), (2e-3, 3e-3, 1.5e-3)],
)
def test_compatible_timestep_is_the_largest_divisor_at_most_the_models(model_dt, control_dt, expected):
    from ftctrl.plants.mujoco.timing import compatible_timestep

    h = compatible_timestep(model_dt, control_dt)
    assert h == pytest.approx(expected, rel=1e-12) and h <= model_dt * (1 + 1e-12)
    assert round(control_dt / h) == pytest.approx(control_dt / h, abs=1e-9)


def _notes(err: str) -> str:
    """stderr without the T1 warning these short runs (0.05 s < T1 = 4 s) get."""
    return "".join(x for x in err.splitlines(keepends=True) if not x.startswith("warning:"))


def test_an_ideal_scenario_runs_on_both_plants_with_a_note(tmp_path, capsys):
    out = tmp_path / "o"
    code = cli.main(["run", "paper_case2_anftsmc", "--plant", "both", "--set", "duration=0.05", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert _notes(captured.err) == NOTE
    runs = json.loads((out / "summary.json").read_text())["runs"]
    assert [r["plant"] for r in runs] == ["ideal", "mujoco"] and all(r["status"] == "ok" for r in runs)
    assert cli.main(["validate", "paper_case2_anftsmc", "--plant", "both"]) == 0
    captured = capsys.readouterr()
    assert _notes(captured.err) == NOTE and captured.out.startswith("ok: paper_case2_anftsmc")


def test_the_chosen_timestep_equals_setting_it(tmp_path, capsys):
    base = ["run", "paper_case2_anftsmc", "--plant", "mujoco", "--set", "duration=0.05"]
    assert cli.main([*base, "--out", str(tmp_path / "auto")]) == 0
    assert cli.main([*base, "--set", "mujoco.timestep=0.0001", "--out", str(tmp_path / "set")]) == 0
    assert _notes(capsys.readouterr().err) == NOTE  # only the run that left mujoco.timestep null has a note
    auto, given = (json.loads((tmp_path / d / "summary.json").read_text())["runs"][0] for d in ("auto", "set"))
    assert auto["metrics"] == given["metrics"] and auto["final"] == given["final"]


def test_a_timestep_the_user_set_is_kept_and_checked(tmp_path, capsys):
    code = cli.main(["run", "paper_case2_anftsmc", "--plant", "both", "--set", "duration=0.05",
                     "--set", "mujoco.timestep=0.001", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "note:" not in err
    assert "control_dt: expected a whole multiple of the physics timestep 0.001 s, got 0.0001" in err
    assert not (tmp_path / "o").exists()


def test_a_multiple_of_the_models_timestep_gets_no_note(capsys):
    assert cli.main(["validate", "physics_case1_anftsmc"]) == 0
    assert capsys.readouterr().err == ""
