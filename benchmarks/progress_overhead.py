"""Cost of the progress display (``ftctrl.progress``) against the run itself, in one process.

Each case runs with no display and with an active display on a fake terminal (a stream whose
``isatty()`` is true and that discards what it is given, so terminal rendering, done by another
process, is not counted), interleaved rep by rep (off, on, off, on, ...) after a warm-up.
Cases: a 12 s ideal run at control_dt = 1e-4 (``runner.run_ideal``, 120,000 steps: the loop
reports every 1,000 steps); 256 batched ideal members, 12 s at 1e-3 (``run_ideal_batch_metrics``:
a report per block of 100 rows); 64 batched physics members, 2 s at 1e-3, in two Python
threads (``run_batch_metrics``, nthread 2: reports from both threads, under the lock).

Writes benchmarks/results/progress_overhead.json and the ``progress_overhead`` section of
docs/benchmarks.md. Run: ``.venv/bin/python benchmarks/progress_overhead.py [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _docs import write_section  # noqa: E402

from ftctrl import runner, scenario  # noqa: E402
from ftctrl.progress import Progress  # noqa: E402
from ftctrl.results import versions  # noqa: E402
from ftctrl.tables import markdown_table, text_table  # noqa: E402


class FakeTerminal:
    """A terminal that discards its output and counts the writes."""

    def __init__(self):
        self.writes = 0

    def isatty(self) -> bool:
        return True

    def write(self, s: str) -> int:
        self.writes += 1
        return len(s)

    def flush(self) -> None:
        pass


def _ideal_single():
    scn = scenario.load(ROOT / "scenarios" / "paper_case1_anftsmc.yaml", ["duration=12.0", "control_dt=1.0e-4"])
    return scn, lambda: runner.run_ideal(scn)


def _ideal_batch():
    scn = scenario.load(ROOT / "scenarios" / "paper_case1_anftsmc.yaml", ["duration=12.0", "control_dt=1.0e-3"])
    rng = np.random.default_rng(1)
    initials = [(float(x), float(y), float(t)) for x, y, t in
                zip(rng.uniform(-5, 5, 256), rng.uniform(-5, 5, 256), rng.uniform(-1, 1, 256))]
    return scn, lambda: runner.run_ideal_batch_metrics(scn, initials)


def _physics_batch():
    scn = scenario.load(ROOT / "scenarios" / "physics_case1_anftsmc.yaml", ["plant=mujoco", "duration=2.0"])
    rng = np.random.default_rng(2)
    initials = [(float(x), float(y), 0.0) for x, y in zip(rng.uniform(-2, 2, 64), rng.uniform(-2, 2, 64))]
    return scn, lambda: runner.run_batch_metrics(scn, "mujoco", initials, nthread=2)


CASES = [
    ("ideal single, 12 s at dt 1e-4", _ideal_single, 1),
    ("ideal batch 256, 12 s at dt 1e-3", _ideal_batch, 256),
    ("physics batch 64 (2 threads), 2 s at dt 1e-3", _physics_batch, 64),
]


def timed(fn, scn, members, on: bool) -> tuple[float, float, int]:
    """(wall s, CPU s of the process, redraws) of one call."""
    if not on:
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        return time.perf_counter() - t0, time.process_time() - c0, 0
    term = FakeTerminal()
    with Progress("bench", scn.duration * members, stream=term, part=scn.duration):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return wall, cpu, term.writes - 1  # the last write erases the line


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    reps = 3 if args.quick else 15
    t_start = time.perf_counter()
    rows = []
    for label, make, members in CASES:
        scn, fn = make()
        fn()  # warm-up
        off, on = [], []
        for _ in range(reps):
            off.append(timed(fn, scn, members, False))
            on.append(timed(fn, scn, members, True))
        wo, wn = (statistics.median(x[0] for x in v) for v in (off, on))
        co, cn = (statistics.median(x[1] for x in v) for v in (off, on))
        bo, bn = (min(x[1] for x in v) for v in (off, on))
        rows.append([label, wo, wn, wn / wo, co, cn, cn / co, bn / bo, statistics.median(x[2] for x in on)])
        print(f"  {label}: wall off {wo:.4f} s, on {wn:.4f} s; CPU off {co:.4f} s, on {cn:.4f} s (medians of {reps})",
              flush=True)
    wall = time.perf_counter() - t_start
    headers = ["case", "wall off [s]", "wall on [s]", "wall on/off", "CPU off [s]", "CPU on [s]", "CPU on/off",
               "best CPU on/off", "redraws"]
    print(text_table(headers, rows))
    out = {
        "command": "python benchmarks/progress_overhead.py" + (" --quick" if args.quick else ""),
        "timestamp": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "cpu_count": os.cpu_count(),
        "versions": versions(),
        "reps": reps,
        "rows": [dict(zip(headers, r)) for r in rows],
        "wall_s": wall,
    }
    res = ROOT / "benchmarks" / "results"
    res.mkdir(parents=True, exist_ok=True)
    (res / "progress_overhead.json").write_text(json.dumps(out, indent=2) + "\n")
    doc = [
        "# Cost of the progress display",
        "",
        "<!-- Generated by benchmarks/progress_overhead.py: do not edit by hand, rerun the script. -->",
        "",
        f"Command: `{out['command']}`. Run at {out['timestamp']}, {os.cpu_count()} CPUs, total {wall:.1f} s. "
        f"Each case without a display and with one on a fake terminal, interleaved, {reps} repeats after a warm-up "
        "(plant and model builds included, as in a command). Medians of wall time and of the process's CPU time "
        "(all threads; less disturbed by other load on the machine than wall time), and the ratio of the best CPU "
        "times; 'redraws' is the display's writes during one call (at most 10 a second plus the first). "
        "On/off within the spread between repeats (a few per cent) means no measurable cost.",
        "",
        markdown_table(headers, rows),
        "",
    ]
    write_section("progress_overhead", "\n".join(doc).replace("# ", "## ", 1))
    print(f"\nwrote benchmarks/results/progress_overhead.json and docs/benchmarks.md ({wall:.1f} s)")


if __name__ == "__main__":
    main()
