"""What the suite's speed-ups keep: a batch member's results do not depend on the batch it shares
(its group-mates, their failures, the batch's size), so ``ftctrl bench run`` gives the same
records whether its tasks run one after another or side by side in worker processes."""

import json
import tempfile
from pathlib import Path

import benchmark_script
import pytest

from ftctrl import runner, scenario
from ftctrl.bench import run as bench_run
from ftctrl.bench import suite as suite_mod
from ftctrl.resources import resolve_scenario


def test_a_members_metrics_do_not_depend_on_its_group_mates_failing():
    # case 3 through servo_inverse on the robot for 3 s: members 1 and 2 reach the tan(theta)
    # singularity near 0.8 s, so the rest of their batch's blocks take the masked path; members 0
    # and 3 get the same numbers bit for bit in a batch of their own, where no member fails
    base = scenario.load(resolve_scenario("physics_case1_anftsmc"), ["plant=mujoco", "duration=3.0", "disturbance.preset=case3"])
    ics = [(1.0, 1.0, 0.4636476), (0.5, -0.3, 1.2), (1.2, 0.3, -1.3), (0.8, 0.2, 0.1)]
    four = runner.run_batch_metrics(base, "mujoco", ics, nthread=1, split=False)
    two = runner.run_batch_metrics(base, "mujoco", [ics[0], ics[3]], nthread=1, split=False)
    assert [r["failure"] is None for r in four] == [True, False, False, True]
    assert four[1]["failure"].t < 1.0 and four[2]["failure"].t < 1.0
    for a, b in zip((four[0], four[3]), two):
        assert a["final"] == b["final"]
        assert a["metrics"] == b["metrics"]  # energies, ISE and variations included


def test_bench_records_are_the_same_run_in_one_process_or_in_two():
    # workers 1: the tasks one after another in this process; 2: side by side, a task per process
    s = suite_mod.load("default")
    ctrl = bench_run.controller_spec("aicardi1995_robust/robust_wide")
    kw = {"tasks": ["ideal_clean", "robot_pushes"], "limit": 1}  # one seed a task: two tasks, two processes
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        one = bench_run.run_tasks(s, ctrl, "dev", None, Path(a), workers=1, **kw)
        two = bench_run.run_tasks(s, ctrl, "dev", None, Path(b), workers=2, **kw)
    assert len(one) == 2 and one == two
    assert {r["task"] for r in one if r["status"] == "ok"} >= {"robot_pushes"}  # the pushed episodes ran (batched)


RECORD = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "bench_suite.json"


def _bench_suite_script():
    return benchmark_script.load("bench_suite")


def test_the_committed_suite_timing_section_and_episode_count_are_the_results_files():
    if not RECORD.exists():
        pytest.skip("no committed results yet (python benchmarks/bench_suite.py)")
    rec = json.loads(RECORD.read_text())
    docs = RECORD.parents[2] / "docs"
    text = (docs / "benchmarks.md").read_text()
    begin, end = "<!-- begin bench_suite -->\n", "\n<!-- end bench_suite -->"
    assert text[text.index(begin) + len(begin):text.index(end)] == _bench_suite_script().render(rec).strip()
    # every controller ran the whole default dev suite, and docs/bench.md says how many episodes that is
    s = suite_mod.load("default")
    n = len(s.spec.dev_seeds) * len(s.tasks)
    assert rec["suite_episodes"] == n and all(r["episodes"] == n for r in rec["rows"])
    assert f"{n} episodes" in (docs / "bench.md").read_text()
    for r in rec["rows"]:  # the derived columns are the measured ones'
        assert r["per_episode_s"] == pytest.approx(r["wall_s"] / r["episodes"], rel=1e-12)
        assert r["per_episode_vs_cli"] == pytest.approx(r["per_episode_s"] / r["single_cli_s"], rel=1e-12)
        assert r["wall_at_reference_s"] == pytest.approx(r["wall_s"] * r["raw_mj_step_per_s"] / rec["reference_rate"],
                                                         rel=1e-12)
