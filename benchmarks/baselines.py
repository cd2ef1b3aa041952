"""The calibration baselines on the ideal plants: settling over five decades of initial distance,
and what the paper's disturbance cases do to them.

Runs ``aicardi1995`` (presets ``robotarium`` and ``robot``), ``aicardi1995_robust`` (``robust``)
and ``posq`` (``bench_mr``, ``robot``) on the ideal unicycle plant (7) and
``astolfi1996`` on the ideal chained plant (9), without disturbance, from 0.01, 0.1, 1, 10 and
100 m in 20 seeded directions each (headings uniform in (-1.2, 1.2) rad), and prints per
controller and distance: runs, failures, settled, median and worst settling time. Settling is
max(|x|, |y|, |theta|) <= 0.01 to the end with the heading wrapped to (-pi, pi] (the ideal
unicycle plant does not wrap it; ``settling_time`` in summaries does, ``ftctrl/metrics/``, and the
column "settling_time differs" counts the runs where the two disagree: 0 expected). Then the paper's cases (42)-(44)
from the bundled start (1, 1, atan 0.5): status, failure and final error.

Writes benchmarks/results/baselines.json and its section of docs/benchmarks.md.
Run: ``.venv/bin/python benchmarks/baselines.py``.
"""

from __future__ import annotations

import json
import math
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
from ftctrl.mathops import ARRAY  # noqa: E402
from ftctrl.results import versions  # noqa: E402
from ftctrl.tables import markdown_table, text_table  # noqa: E402

RADII = (0.01, 0.1, 1.0, 10.0, 100.0)
PER_RADIUS = 20
SEED = 2024
TOL = 0.01
# label: controller, preset, ideal.model, duration [s], control_dt [s]
CASES = [
    ("aicardi1995/robotarium", "aicardi1995", "robotarium", "unicycle", 40.0, 1e-3),
    ("aicardi1995/robot", "aicardi1995", "robot", "unicycle", 150.0, 1e-2),
    ("aicardi1995_robust/robust", "aicardi1995_robust", "robust", "unicycle", 150.0, 1e-2),
    ("posq/bench_mr", "posq", "bench_mr", "unicycle", 150.0, 1e-2),
    ("posq/robot", "posq", "robot", "unicycle", 150.0, 1e-2),
    ("astolfi1996/poles23", "astolfi1996", "poles23", "chained", 20.0, 1e-3),
]
START = (1.0, 1.0, 0.4636476)


def scn(name, preset, model, initial, duration, dt, disturbance="none"):
    return scenario.from_data({
        "name": "baseline", "plant": "ideal", "duration": duration, "control_dt": dt,
        "initial": dict(zip(("x", "y", "theta"), initial)), "controller": {"name": name, "preset": preset},
        "disturbance": {"preset": disturbance}, "ideal": {"model": model}, "metrics": {"tolerance": TOL},
    })


def settling(run) -> float | None:
    c = run.trajectory.columns
    err = np.maximum(np.maximum(np.abs(c["x"]), np.abs(c["y"])), np.abs(ARRAY.wrap(c["theta"])))
    out = np.flatnonzero(~(err <= TOL))
    if out.size == 0:
        return 0.0
    return None if out[-1] == err.size - 1 else float(c["t"][out[-1] + 1])


def initials():
    rng = np.random.default_rng(SEED)
    for r in RADII:
        for _ in range(PER_RADIUS):
            a, th = rng.uniform(-math.pi, math.pi), rng.uniform(-1.2, 1.2)
            yield r, (r * math.cos(a), r * math.sin(a), th)


def main():
    t0 = time.perf_counter()
    rows = []
    for label, name, preset, model, duration, dt in CASES:
        by_r: dict[float, list] = {r: [] for r in RADII}
        for r, init in initials():
            (run,) = runner.run(scn(name, preset, model, init, duration, dt))
            by_r[r].append((run.status, settling(run), run.metrics.get("settling_time")))
        for r in RADII:
            sel = by_r[r]
            ts = [s for st, s, _ in sel if st == "ok" and s is not None]
            differs = sum(1 for st, s, m in sel if st == "ok" and ((s is None) != (m is None) or (
                s is not None and abs(s - m) > 1.5 * dt)))
            rows.append([label, model, r, len(sel), sum(st != "ok" for st, _, _ in sel), len(ts), differs,
                         statistics.median(ts) if ts else None, max(ts) if ts else None, duration])
    headers = ["controller/preset", "plant", "distance [m]", "runs", "failed", "settled", "settling_time differs",
               "median settle [s]", "worst settle [s]", "horizon [s]"]
    dist_rows = []
    for label, name, preset, model, _, dt in CASES:
        for case in ("case1", "case2", "case3"):
            for duration in (12.0, 40.0):
                (run,) = runner.run(scn(name, preset, model, START, duration, min(dt, 1e-3), case))
                fl, f = run.trajectory.failure, run.trajectory.final
                dist_rows.append([label, case, duration, run.status, fl.reason.split(":")[0] if fl else "-",
                                  fl.t if fl else None, abs(f["x"]), abs(f["y"]), abs(float(ARRAY.wrap(f["theta"]))),
                                  settling(run)])
    dist_headers = ["controller/preset", "case", "duration [s]", "status", "failure", "at [s]", "final |x| [m]",
                    "final |y| [m]", "final |theta| mod 2 pi", "settle [s]"]
    wall = time.perf_counter() - t0
    print(text_table(headers, rows))
    print()
    print(text_table(dist_headers, dist_rows))
    print(f"\nwall time: {wall:.1f} s")
    command = ".venv/bin/python benchmarks/baselines.py"
    out = {"command": command, "wall_s": wall, "timestamp": datetime.now(timezone.utc).isoformat(timespec="seconds"),
           "versions": versions(), "decades": [dict(zip(headers, r)) for r in rows],
           "disturbance": [dict(zip(dist_headers, r)) for r in dist_rows]}
    (ROOT / "benchmarks" / "results").mkdir(parents=True, exist_ok=True)
    (ROOT / "benchmarks" / "results" / "baselines.json").write_text(json.dumps(out, indent=2) + "\n")
    doc = [
        "## Baselines on the ideal plants", "",
        "<!-- Generated by benchmarks/baselines.py: do not edit by hand, rerun the script. -->", "",
        f"Command: `{command}`; {wall:.1f} s; {out['timestamp']}.", "",
        "`aicardi1995`, `aicardi1995_robust` and `posq` on the ideal unicycle plant (7), `astolfi1996` on the ideal "
        "chained plant (9), no disturbance, "
        f"from {PER_RADIUS} seeded directions per distance (seed {SEED}, headings uniform in (-1.2, 1.2) rad). Settled: "
        f"max(|x|, |y|, |theta|) <= {TOL} to the end of the horizon, the heading wrapped to (-pi, pi] (a robot at "
        "the goal pose with theta = 2 pi n is settled), as `settling_time` in the summaries judges it "
        "(docs/metrics.md); 'settling_time differs' counts the runs where this script's own reckoning and the "
        "summary's `settling_time` disagree (by more than a control step). Gains: docs/interpretations.md rows B4, "
        "B8, B9 and B10 (no preset holds verified published values).", "",
        markdown_table(headers, rows), "",
        "The paper's disturbance cases (42)-(44) from the bundled start (1, 1, atan 0.5), control_dt = 1e-3 "
        "(D0 enters the unicycle plant as D0 / cos(theta): 'disturbance singularity' is where the heading "
        "reaches pi/2):", "",
        markdown_table(dist_headers, dist_rows), "",
    ]
    write_section("baselines", "\n".join(doc))
    print("wrote benchmarks/results/baselines.json and docs/benchmarks.md")


if __name__ == "__main__":
    main()
