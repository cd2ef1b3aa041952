"""Cost of rerun logging against the run itself (12 s runs), measured side by side in one process.

For each case: the run without a recorder, and the same run streaming into a saved recording
(``--rerun save:``: series by send_columns, robot transforms, the progressive path, documents,
the blueprint), the difference being the logging cost. The two are interleaved (without,
with, without, ...) so that load from other processes hits both alike; the table gives the
best of each and the median of the per-pair ratios. Cases: the ideal plant at control_dt = 1e-4
(120,000 rows; logged at 1 kHz, and at every row), and both plants at control_dt = 1e-3 (12,000
rows each).

Writes benchmarks/results/rerun_cost.json and docs/benchmarks.md (``--print-only``: neither).
Run: ``.venv/bin/python benchmarks/rerun_cost.py [--quick] [--print-only]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _docs import write_section  # noqa: E402

from ftctrl import runner, scenario  # noqa: E402
from ftctrl.recording.run import Recorder  # noqa: E402
from ftctrl.recording.scene import RobotShape  # noqa: E402
from ftctrl.results import versions  # noqa: E402
from ftctrl.tables import markdown_table, text_table  # noqa: E402

CASES = [
    ("ideal, dt 1e-4, logged at 1 kHz", "paper_case1_anftsmc", [], 1000.0),
    ("ideal, dt 1e-4, every row logged", "paper_case1_anftsmc", [], 0.0),
    ("both plants, dt 1e-3, every row", "physics_side_push", [], 1000.0),
]


def once(name, over, rate, record, tmp):
    scn = scenario.load(ROOT / "scenarios" / f"{name}.yaml", over)
    built = runner.build_plants(scn)
    t0, c0 = time.perf_counter(), time.process_time()
    size = 0
    if record:
        rrd = Path(tmp) / f"{name}.rrd"
        rrd.unlink(missing_ok=True)  # a new file, as in a real run (truncating the last one costs ext4 a flush)
        t0, c0 = time.perf_counter(), time.process_time()
        rec = Recorder(f"save:{rrd}", Path(tmp), scn, list(built), max_rate=rate, announce=lambda m: None)
        if built.get("mujoco") is not None:
            rec.set_shape(RobotShape(built["mujoco"].geo.radius, built["mujoco"].geo.track))
        runs = runner.run(scn, None, {p: rec.observer(p) for p in built}, built)
        for r in runs:
            rec.failure(r.plant, r.trajectory.failure)
        rec.finish("metrics")
        size = rrd.stat().st_size
    else:
        runs = runner.run(scn, None, None, built)
    # CPU time of every thread of the process (rerun encodes and writes in threads of its own)
    return time.perf_counter() - t0, sum(r.trajectory.n_rows for r in runs), size, time.process_time() - c0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--print-only", action="store_true", help="print the table; write neither the JSON nor docs/benchmarks.md")
    ap.add_argument("--reps", type=int, default=0, help="pairs per case (default 9: the machine is shared; --quick 2)")
    args = ap.parse_args()
    reps = args.reps or (2 if args.quick else 9)
    t_start = time.perf_counter()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, name, over, rate in CASES:
            once(name, over, rate, True, tmp)  # warm-up (imports, first recording)
            base, rec = [], []
            for _ in range(reps):  # interleaved: without, with, without, ...
                base.append(once(name, over, rate, False, tmp))
                rec.append(once(name, over, rate, True, tmp))
            b, r = min(x[0] for x in base), min(x[0] for x in rec)
            pair = statistics.median((x[0] - y[0]) / y[0] for x, y in zip(rec, base))
            cpu = (min(x[3] for x in rec) - min(y[3] for y in base)) / min(y[3] for y in base)
            rows.append([label, rec[0][1], b, statistics.median(x[0] for x in base), r, statistics.median(x[0] for x in rec),
                         r - b, (r - b) / b, pair, cpu, rec[0][2] / 1e6])
    wall = time.perf_counter() - t_start
    headers = ["case", "rows", "run best [s]", "run median [s]", "run+rerun best [s]", "run+rerun median [s]",
               "logging [s]", "logging / run", "median pair ratio", "CPU logging / run", "rrd [MB]"]
    print(text_table(headers, rows))
    print(f"load average at the end: {os.getloadavg()[0]:.2f} (numbers are comparable on an idle machine only)")
    if args.print_only:
        return
    out = {
        "command": "python benchmarks/rerun_cost.py" + (" --quick" if args.quick else ""),
        "timestamp": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "cpu_count": os.cpu_count(),
        "versions": versions(),
        "rows": [dict(zip(headers, r)) for r in rows],
        "wall_s": wall,
    }
    res = ROOT / "benchmarks" / "results"
    res.mkdir(parents=True, exist_ok=True)
    (res / "rerun_cost.json").write_text(json.dumps(out, indent=2) + "\n")
    doc = [
        "# Cost of rerun logging",
        "",
        "<!-- Generated by benchmarks/rerun_cost.py: do not edit by hand, rerun the script. -->",
        "",
        f"Command: `{out['command']}`. Run at {out['timestamp']}, {os.cpu_count()} CPUs, rerun-sdk "
        f"{out['versions']['rerun-sdk']}, total {wall:.1f} s. 12 s runs; the logging cost is the best run with a "
        "saved recording minus the best run without (model build excluded); runs with and without interleaved; "
        "'median pair ratio' is the median over the pairs of (with - without) / without; 'CPU logging / run' the same "
        "from the best process CPU times (all threads: rerun encodes and writes in threads of its own).",
        "",
        markdown_table(headers, rows),
        "",
    ]
    write_section("rerun_cost", "\n".join(doc).replace("# ", "## ", 1))
    print(f"\nwrote benchmarks/results/rerun_cost.json and docs/benchmarks.md ({wall:.1f} s)")


if __name__ == "__main__":
    main()
