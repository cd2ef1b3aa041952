"""docs/benchmarks.md's 'Both robots: the compare benchmark and the robust baseline's Monte Carlo'
section is what its results file benchmarks/results/robots_compare.json gives
(benchmarks/robots_compare.py writes both), and the file holds the runs it says."""

import json
from pathlib import Path

import benchmark_script
import pytest

ROOT = Path(__file__).resolve().parents[1]
RECORD = ROOT / "benchmarks" / "results" / "robots_compare.json"


def _script():
    return benchmark_script.load("robots_compare")


@pytest.fixture(scope="module")
def record():
    if not RECORD.exists():
        pytest.skip("no committed results yet (python benchmarks/robots_compare.py)")
    return json.loads(RECORD.read_text())


def test_committed_section_is_generated_from_the_results_file(record):
    rc = _script()
    doc = (ROOT / "docs" / "benchmarks.md").read_text()
    begin, end = "<!-- begin robots_compare -->\n", "\n<!-- end robots_compare -->"
    assert doc[doc.index(begin) + len(begin):doc.index(end)] == rc.render(record).strip()


def test_the_results_file_holds_every_run_of_both_robots(record):
    rc = _script()
    for robot in rc.ROBOTS:
        starts = rc.COMPARE[robot]["starts"]
        for case in rc.CASES:
            runs = record["compare"][robot][case]
            assert sorted((r["controller.name"], r["initial.x"], r["initial.y"]) for r in runs) == sorted(
                (c, x, y) for c in rc.CONTROLLERS for x, y, _ in starts)
            assert all((r["status"] == "ok") == (r["failure"] is None) for r in runs)
        mc = record["robust_mc"][robot]
        assert len(mc) == record["n"]
        s = rc.summary(mc)
        assert s["settled"] == sum(r["settling_time"] is not None and r["status"] == "ok" for r in mc) <= s["completed"]
