"""Speed benchmark of the ideal (kinematic) plant: scalar runs, batched runs, scenario I/O.

A script, not a test (pytest never collects it). Run from the repository root:

    .venv/bin/python benchmarks/ideal_speed.py            # full: 5 repeats per row
    .venv/bin/python benchmarks/ideal_speed.py --quick    # 2 repeats per row

It prints a plain-text table and writes ``benchmarks/results/ideal_speed.json`` (versions,
command, timestamp, CPU count, every row) and ``docs/benchmarks.md`` (its ``ideal_speed`` section, so the
document always shows the table of the last run).

Every row is timed with ``time.perf_counter`` ``reps`` times (after one untimed warm-up for the
simulation rows, and ``gc.collect()`` before each repeat); the table reports the best and the
median wall time, and rates computed from the median. The target of the issue: a single 12 s
run at control_dt = 1e-4 (120,000 steps) takes at most 1 s of wall time.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from ftctrl import controllers, loop, results, runner
from ftctrl import scenario as scenario_mod
from ftctrl.plants.ideal import IdealPlantBatch

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "ideal_speed.json"
DOC = ROOT / "docs" / "benchmarks.md"
sys.path.insert(0, str(ROOT / "benchmarks"))
from _docs import write_section  # noqa: E402

MINIMAL = ROOT / "scenarios" / "minimal.yaml"

CONTROLLERS = ("anftsmc", "nftsmc", "defoort2016")
MODELS = ("chained", "unicycle")
DT = 1e-4
DURATION = 12.0  # s, the single-run target: <= 1 s wall
TARGET_S = 1.0
INITIAL = (1.0, 1.0, math.atan(0.5))
# batched path: (batch, steps); the log is (steps, ncol, batch) float64, so batch 1024 gets
# fewer steps (20,000 x 10 x 1024 x 8 B = 1.6 GB would also take ~20 s per repeat)
BATCHES = ((1, 20_000), (16, 20_000), (128, 20_000), (1024, 5_000))
BATCH_SEED = 20240601
THETA_MAX = 1.2
LOAD_CALLS = 20  # scenario.load calls per repeat (one call is ~ms)


def scenario(controller: str, model: str, duration: float = DURATION) -> scenario_mod.Scenario:
    x, y, th = INITIAL
    return scenario_mod.from_data(
        {
            "name": f"bench_{controller}_{model}",
            "duration": duration,
            "control_dt": DT,
            "initial": {"x": x, "y": y, "theta": th},
            "controller": {"name": controller, "preset": "paper"},
            "disturbance": {"preset": "case1"},
            "ideal": {"model": model},
        },
        "<benchmark>",
    )


def timed(fn, reps: int, warmup: bool = False, setup=None) -> tuple[list[float], object]:
    """Wall times of ``reps`` calls of ``fn(*setup())`` (setup untimed); returns (times, last result)."""
    if warmup:
        fn(*(setup() if setup else ()))
    times, out = [], None
    for _ in range(reps):
        args = setup() if setup else ()
        out = None
        gc.collect()
        t0 = time.perf_counter()
        out = fn(*args)
        times.append(time.perf_counter() - t0)
    return times, out


def row(group, case, times, *, batch=None, steps=None, per_call=1, note="", ok=None, target=False) -> dict:
    times = [t / per_call for t in times]
    best, median = min(times), statistics.median(times)
    r = {
        "group": group,
        "case": case,
        "batch": batch,
        "steps": steps,
        "reps": len(times),
        "calls_per_rep": per_call,
        "times_s": times,
        "best_s": best,
        "median_s": median,
        "rate": None,
        "rate_unit": None,
        "ok": ok,
        "target_s": TARGET_S if target else None,
        "meets_target": (median <= TARGET_S) if target else None,
        "note": note,
    }
    if steps is not None:
        r["rate"] = (batch or 1) * steps / median
        r["rate_unit"] = "state-steps/s" if batch is not None else "steps/s"
    return r


def bench_single(reps: int) -> list[dict]:
    rows = []
    for model in MODELS:
        scn = scenario("anftsmc", model)
        times, _ = timed(lambda s=scn: runner.make_ideal_plant(s), reps)
        rows.append(row("IdealPlant build", f"{model}, {scn.n_steps} steps", times, note="disturbance sampled at RK4 stages"))
    for name in CONTROLLERS:
        for model in MODELS:
            scn = scenario(name, model)
            n = scn.n_steps
            ctrl = scn.controller.build()
            case = f"{name}/{model}"

            def fresh(s=scn, c=ctrl):
                return c, runner.make_ideal_plant(s), s.n_steps

            times, traj = timed(loop.simulate, reps, warmup=True, setup=fresh)
            rows.append(row("simulate", case, times, steps=n, ok=traj.ok, target=True, note="loop only"))
            times, run = timed(runner.run_ideal, reps, warmup=True, setup=lambda s=scn: (s,))
            ok = run.status == "ok"
            rows.append(row("run_ideal", case, times, steps=n, ok=ok, target=True, note="build + loop + metrics"))
            del traj, run
    return rows


def bench_batch(reps: int) -> list[dict]:
    rows = []
    ctrl = controllers.get("anftsmc")()
    ncol = 6 + len(ctrl.signal_names) + len(ctrl.memory_names)
    dist = scenario("anftsmc", "chained").disturbance.build()
    for batch, steps in BATCHES:
        rng = np.random.default_rng(BATCH_SEED)
        initial = (rng.uniform(-1.0, 1.0, batch), rng.uniform(-1.0, 1.0, batch), rng.uniform(-THETA_MAX, THETA_MAX, batch))

        def setup(b=initial, n=steps):
            return ctrl, IdealPlantBatch("chained", b, dist, DT, n), n

        times, out = timed(loop.simulate_batch, reps, warmup=batch <= 16, setup=setup)
        ok = all(tr.ok for tr in out)
        log_gb = steps * ncol * batch * 8 / 1e9
        note = f"{steps * DT:g} s sim, log {log_gb:.2g} GB"
        if steps != BATCHES[0][1]:
            note += f" (steps cut to {steps:,} for memory/time)"
        case = f"anftsmc/chained, seed {BATCH_SEED}"
        rows.append(row("simulate_batch", case, times, batch=batch, steps=steps, ok=ok, note=note))
        del out
    return rows


def bench_io(reps: int) -> list[dict]:
    rows = []

    def load_many():
        for _ in range(LOAD_CALLS):
            scn = scenario_mod.load(MINIMAL)
        return scn

    times, scn = timed(load_many, reps)
    note = f"per call, {LOAD_CALLS} calls per rep"
    rows.append(row("scenario.load", "scenarios/minimal.yaml", times, per_call=LOAD_CALLS, note=note))
    run = runner.run_ideal(scn)
    tmp = Path(tempfile.mkdtemp(prefix="ftctrl_bench_"))
    try:
        counter = iter(range(10**6))
        times, out_dir = timed(lambda: results.write(tmp / f"r{next(counter)}", scn, [run]), reps)
        size_mb = sum(p.stat().st_size for p in Path(out_dir).rglob("*") if p.is_file()) / 1e6
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    rows.append(
        row(
            "results.write",
            f"minimal, {scn.n_steps} rows",
            times,
            ok=run.status == "ok",
            note=f"summary.json + parquet, {size_mb:.1f} MB, temp dir",
        )
    )
    return rows


def fmt_s(t: float) -> str:
    return f"{t:.6f}" if t < 0.01 else f"{t:.4f}"


def fmt_rate(r: dict) -> str:
    if r["rate"] is None:
        return "-"
    unit = "st-st/s" if r["rate_unit"] == "state-steps/s" else "steps/s"
    return f"{r['rate']:,.0f} {unit}"


def table(rows: list[dict]) -> str:
    head = ("benchmark", "case", "batch", "steps", "reps", "best [s]", "median [s]", "rate (median)", "ok", "<=1 s", "note")
    lines = []
    for r in rows:
        lines.append(
            (
                r["group"],
                r["case"],
                "-" if r["batch"] is None else str(r["batch"]),
                "-" if r["steps"] is None else f"{r['steps']:,}",
                str(r["reps"]),
                fmt_s(r["best_s"]),
                fmt_s(r["median_s"]),
                fmt_rate(r),
                "-" if r["ok"] is None else ("yes" if r["ok"] else "NO"),
                "-" if r["meets_target"] is None else ("yes" if r["meets_target"] else "NO"),
                r["note"],
            )
        )
    widths = [max(len(h), *(len(line[i]) for line in lines)) for i, h in enumerate(head)]
    right = {2, 3, 4, 5, 6, 7}

    def fmt(cells):
        return "  ".join(c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(cells, widths))).rstrip()

    out = [fmt(head), fmt(tuple("-" * w for w in widths))]
    out += [fmt(line) for line in lines]
    return "\n".join(out)


def machine() -> dict:
    cpu_model = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu_model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    affinity = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    gpu = "NVIDIA driver present (not used: ftctrl is CPU-only)" if shutil.which("nvidia-smi") else "none"
    return {
        "cpu_count": os.cpu_count(),
        "cpu_affinity": affinity,
        "cpu_model": cpu_model,
        "platform": platform.platform(),
        "gpu": gpu,
    }


def command() -> str:
    exe = Path(sys.executable)
    try:
        exe_s = str(exe.relative_to(ROOT)) if exe.is_absolute() else str(exe)
    except ValueError:
        exe_s = str(exe)
    script = Path(sys.argv[0]).resolve()
    try:
        script_s = str(script.relative_to(ROOT))
    except ValueError:
        script_s = str(script)
    return " ".join([exe_s, script_s, *sys.argv[1:]])


def machine_note(m: dict) -> str:
    gpu = "no GPU" if m["gpu"] == "none" else m["gpu"]
    return f"{m['cpu_count']} cores ({m['cpu_model']}), {gpu}; {m['platform']}"


def write_doc(text: str, record: dict) -> None:
    v = record["versions"]
    single = [r for r in record["rows"] if r["target_s"] is not None]
    worst = max(single, key=lambda r: r["median_s"])
    verdict = "met" if all(r["meets_target"] for r in single) else "NOT met"
    doc = f"""## ideal_speed

Speed of the ideal (kinematic) plant; raw numbers (every repeat): `benchmarks/results/ideal_speed.json`.

Command (from the repository root):

```bash
{record["command"]}
```

Machine: {machine_note(record["machine"])}.
Run at {record["timestamp"]}, mode `{record["mode"]}`, total wall time {record["total_wall_s"]:.1f} s.
Versions: python {v.get("python")}, ftctrl {v.get("ftctrl")}, numpy {v.get("numpy")}, pyarrow {v.get("pyarrow")}.

Target of the issue: a single 12 s run at control_dt = 1e-4 (120,000 steps) takes at most
{TARGET_S:g} s of wall time. Result: **{verdict}** (slowest median: {worst["group"]} {worst["case"]},
{worst["median_s"]:.3f} s).

```text
{text}
```

Columns: best and median wall time of `reps` repeats (`time.perf_counter`, one untimed warm-up
for the simulation rows, `gc.collect()` before each repeat); rate = steps / median (st-st/s =
state-steps/s = batch x steps / median); `ok` = every run completed without a numerical failure;
`<=1 s` = median within the target.

- `IdealPlant build`: `ftctrl.runner.make_ideal_plant` (samples the disturbance at the RK4 stage
  times of every hold).
- `simulate`: `ftctrl.loop.simulate(controller, plant, 120000)` only (scalar fast path), case 1
  (42), initial (1, 1, atan(0.5)), `paper` gains.
- `run_ideal`: `ftctrl.runner.run_ideal(scenario)`: controller and plant build, loop, metrics.
- `simulate_batch`: `ftctrl.loop.simulate_batch` on `IdealPlantBatch` (ANFTSMC, chained, case 1),
  random initial states from `numpy.random.default_rng({BATCH_SEED})`, x, y in [-1, 1],
  |theta| < {THETA_MAX}; plant built outside the timing. The log is (steps, columns, batch) float64,
  so batch 1024 runs 5,000 steps instead of 20,000.
- `scenario.load`: `ftctrl.scenario.load("scenarios/minimal.yaml")`, per call.
- `results.write`: `ftctrl.results.write` of the minimal scenario's run (summary.json + parquet)
  into a temporary directory.
"""
    write_section("ideal_speed", doc)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2 repeats per row instead of 5")
    args = parser.parse_args(argv)
    reps = 2 if args.quick else 5
    t_start = time.perf_counter()
    stamp = datetime.now(timezone.utc).isoformat(timespec="seconds")

    rows = []
    for part in (bench_single, bench_batch, bench_io):
        rows += part(reps)
        print(f"  {part.__name__}: done at {time.perf_counter() - t_start:.1f} s", file=sys.stderr, flush=True)
    total = time.perf_counter() - t_start

    text = table(rows)
    print(text)
    single = [r for r in rows if r["target_s"] is not None]
    worst = max(single, key=lambda r: r["median_s"])
    ok_all = all(r["meets_target"] for r in single)
    print(
        f"\ntarget (single 12 s run <= {TARGET_S:g} s): {'met' if ok_all else 'NOT met'}; "
        f"slowest median {worst['group']} {worst['case']} = {worst['median_s']:.3f} s"
    )
    print(f"total benchmark wall time: {total:.1f} s")

    record = {
        "benchmark": "ideal_speed",
        "command": command(),
        "mode": "quick" if args.quick else "full",
        "timestamp": stamp,
        "cpu_count": os.cpu_count(),
        "machine": machine(),
        "versions": results.versions(),
        "settings": {
            "control_dt": DT,
            "duration_s": DURATION,
            "initial": list(INITIAL),
            "disturbance": "case1",
            "batches": [list(b) for b in BATCHES],
            "batch_seed": BATCH_SEED,
            "theta_max": THETA_MAX,
            "reps": reps,
            "target_s": TARGET_S,
        },
        "target_met": ok_all,
        "total_wall_s": total,
        "rows": rows,
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(record, indent=2) + "\n")
    write_doc(text, record)
    print(f"wrote {RESULTS.relative_to(ROOT)} and {DOC.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
