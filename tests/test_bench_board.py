"""The committed leaderboard (docs/leaderboard.md and README's top rows) is what its record
benchmarks/results/leaderboard.json gives (benchmarks/board.py writes all three), and the record's
numbers are the statistics of its own entries."""

import json
from pathlib import Path

import benchmark_script
import pytest

from ftctrl.bench import stats

ROOT = Path(__file__).resolve().parents[1]
RECORD = ROOT / "benchmarks" / "results" / "leaderboard.json"


def _board_script():
    return benchmark_script.load("board")


@pytest.fixture(scope="module")
def record():
    if not RECORD.exists():
        pytest.skip("no committed leaderboard yet (python benchmarks/board.py)")
    return json.loads(RECORD.read_text())


def test_committed_board_and_readme_rows_are_generated_from_the_record(record):
    b = _board_script()
    assert (ROOT / "docs" / "leaderboard.md").read_text() == b.doc_text(record)
    readme = (ROOT / "README.md").read_text()
    assert b.readme_block(record) in readme


def test_every_builtin_controller_and_preset_is_on_the_board(record):
    """Every preset, except those named in benchmarks/board.py PENDING (added since the record was
    generated; the next full run puts them on), and no entry that is not a preset any more."""
    b = _board_script()
    on_board = {e["entry"] for e in record["entries"]}
    assert set(b.PENDING) <= set(b.entries())
    assert on_board == set(b.entries()) - (set(b.PENDING) - on_board)


def test_board_ranks_by_mean_and_each_task_summary_is_consistent(record):
    means = [e["aggregate"]["mean"] for e in record["entries"]]
    assert means == sorted(means, reverse=True)
    for e in record["entries"]:
        for t in e["tasks"].values():
            assert t["success_ci"] == pytest.approx(list(stats.wilson(t["successes"], t["episodes"])))
            assert t["success_rate"] == pytest.approx(t["successes"] / t["episodes"])
        scored = [t for t in e["tasks"].values() if not t["stress"]]
        assert e["aggregate"]["mean"] == pytest.approx(sum(t["composite_mean"] for t in scored) / len(scored))
