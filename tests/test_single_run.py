"""The single MuJoCo run's per-step paths and docs/benchmarks.md's 'Speed of a single run' section.

MujocoPlant.reset binds a step for the common configuration (``_plain_step``: ground truth, no
noise, no wheel-velocity disturbance, wrench, forces or rate limit); it must give the general
step's trajectory bit for bit, failure included. The docs section is what
benchmarks/single_run_speed.py renders from its results file, and the file's ratios are the
ones its times give."""

import json
from pathlib import Path

import benchmark_script
import numpy as np
import pytest

from ftctrl import runner, scenario
from ftctrl.loop import simulate
from ftctrl.resources import bundled_scenarios

ROOT = Path(__file__).resolve().parents[1]
RECORD = ROOT / "benchmarks" / "results" / "single_run_speed.json"

CASES = {
    # a unicycle controller driving at its wheel-speed limit (saturated), 2 physics steps per control step
    "aicardi": ("baseline_aicardi1995", ["duration=3", "control_dt=0.002", "initial.x=8", "initial.y=4"]),
    # a chained controller that ends at the tan(theta) singularity (a failed run) without a disturbance
    "anftsmc_fails": ("physics_case1_anftsmc", ["duration=3", "disturbance.preset=none", "initial.x=3",
                                                "initial.y=3", "initial.theta=1.45"]),
    "anftsmc": ("physics_case1_anftsmc", ["duration=3", "disturbance.preset=none"]),
}


def _run(name, sets, general: bool):
    scn = scenario.load(bundled_scenarios()[name], ["plant=mujoco", *sets])
    plant = runner.build_plant(scn, "mujoco")
    assert getattr(plant.step, "__self__", None) is None  # the plain step, bound by reset
    if general:
        plant.step = plant._step  # (the plant is fresh: simulate's reset keeps it)
    return simulate(scn.controller.build(), plant, scn.n_steps)


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_plain_step_gives_the_general_steps_trajectory_bit_for_bit(case):
    name, sets = CASES[case]
    a, b = _run(name, sets, False), _run(name, sets, True)
    assert a.columns.keys() == b.columns.keys() and a.n_rows == b.n_rows > 0
    for k in a.columns:
        assert np.array_equal(a.columns[k], b.columns[k], equal_nan=True), k
    assert a.final == b.final
    assert (a.failure is None) == (b.failure is None) == (case != "anftsmc_fails")
    if a.failure is not None:
        assert (a.failure.reason, a.failure.t, a.failure.state) == (b.failure.reason, b.failure.t, b.failure.state)
        assert "singularity" in a.failure.reason and a.n_rows * a.dt == pytest.approx(a.failure.t)  # the failing row kept


def test_a_pushed_robot_takes_the_general_step():
    scn = scenario.load(bundled_scenarios()["physics_case1_anftsmc"], ["plant=mujoco", "duration=1"])
    plant = runner.build_plant(scn, "mujoco")
    assert plant.step == plant._step  # the case 1 wrench on the chassis: not the plain configuration


def _script():
    return benchmark_script.load("single_run_speed")


@pytest.fixture(scope="module")
def record():
    if not RECORD.exists():
        pytest.skip("no committed results yet (python benchmarks/single_run_speed.py)")
    return json.loads(RECORD.read_text())


def test_committed_section_is_generated_from_the_results_file(record):
    doc = (ROOT / "docs" / "benchmarks.md").read_text()
    begin, end = "<!-- begin single_run_speed -->\n", "\n<!-- end single_run_speed -->"
    assert doc[doc.index(begin) + len(begin):doc.index(end)] == _script().render(record).strip()


def test_the_results_files_ratios_are_its_times(record):
    labels = [r["label"] for r in record["runs"]]
    assert {"before", "after"} <= set(labels) and len(labels) == len(set(labels))
    for r in record["runs"]:
        for e in r["end_to_end"]:
            assert e["raw_s"] == min(e["raw_all"]) and e["run_s"] == min(e["run_all"])
            assert e["ratio"] == pytest.approx(e["raw_s"] / e["run_s"])
            assert e["ratio_cpu"] == pytest.approx(min(e["raw_cpu_all"]) / min(e["run_cpu_all"]))
            assert (e["failed_at"] is None) == (e["exit"] == 0)
        b = r["batched_ideal"]
        assert b["numpy_over_numba"] == pytest.approx(min(b["times"]["numba"]) / min(b["times"]["numpy"]))
        assert b["metrics_over_numba_cpu"] == pytest.approx(min(b["cpu_times"]["numba"]) / min(b["cpu_times"]["metrics"]))
        assert b["rows_equal"] and b["max_abs_dz_at_3s"] < 1e-9  # the numba loop is the same law


def test_readme_quotes_the_results_files_after_ratios(record):
    # the README's sentence on the compiled path quotes the "after" run: both paths, both ratios,
    # and the batch's metrics / numba with the compiled and the ARRAY law
    text = " ".join((ROOT / "README.md").read_text().split())
    after = next(r for r in record["runs"] if r["label"] == "after")
    rows = {e["physics_steps_per_control"]: e for e in after["end_to_end"] if e["scenario"] == "baseline_aicardi1995"}
    assert all(rows[n]["compiled"] for n in (2, 1))
    want = (f"run` {rows[2]['ratio']:.2f} at 2 physics steps per control step and {rows[1]['ratio']:.2f} at 1, "
            f"against {rows[2]['ratio_python']:.2f} and {rows[1]['ratio_python']:.2f} on the Python path")
    assert want in text, want
    b = after["batched_ideal"]
    want = f"metrics / numba {b['metrics_over_numba']:.2f} against {b['metrics_python_over_numba']:.2f} with the ARRAY law"
    assert b["compiled_law"] and want in text, want
