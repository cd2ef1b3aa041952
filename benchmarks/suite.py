"""Controller comparison and robustness Monte Carlo (the bundled benchmark sweeps).

- ``compare`` (benchmarks/sweeps/compare.yaml): ANFTSMC, NFTSMC and Defoort with the paper's
  presets on cases (42)-(44), ideal (unicycle model) and MuJoCo, three initial conditions:
  settled fraction, settling time, energy, peak input, chattering, peak torque, slip, failures.
- ``compare_baselines`` (benchmarks/sweeps/compare_baselines.yaml): the classical baselines
  aicardi1995 (``robot`` preset) and astolfi1996 (``poles23``) on the same cases and initial
  conditions, under the paper's reading of the disturbance (what ``compare`` runs) and as body-speed
  errors on both plants: runs, completed, settled, failures, final distance and heading.
- ``robustness`` (benchmarks/sweeps/robustness.yaml): 200 seeded draws of disturbance amplitude
  and phase, friction, payload and sensor noise on the MuJoCo robot (``physics`` preset):
  success rate, settling-time distribution, failures, and success rate by friction and payload.

Writes benchmarks/results/{compare,compare_baselines,robustness}.json, the compare, compare_baselines and
robustness sections of docs/benchmarks.md and
docs/figures/{compare,robustness}/ (ftctrl.plotting). Run: ``.venv/bin/python benchmarks/suite.py [--workers 2]``.

``--set KEY=VALUE`` (repeatable) adds dotted scenario keys to every run of both sweeps (e.g.
``--set mujoco.rate_limit.mode=yaw_first``) and only prints the tables: the committed results hold
the defaults. ``benchmarks/variants.py`` puts such variants side by side.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import tempfile
import time
from collections import Counter
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _docs import write_section  # noqa: E402

from ftctrl import sweep  # noqa: E402
from ftctrl.mathops import wrap as wrap_angle  # noqa: E402
from ftctrl.results import versions  # noqa: E402
from ftctrl.tables import markdown_table, text_table  # noqa: E402


class _Quiet:
    def advance(self, n, failed):
        pass

    def finish(self):
        pass


def load_sweep(name, overrides=None):
    """The bundled sweep ``name``, with ``overrides`` (dotted key -> value) added to its ``set``."""
    path = ROOT / "benchmarks" / "sweeps" / f"{name}.yaml"
    if not overrides:
        return sweep.load(path)
    from ftctrl import scenario

    data = scenario.read_yaml(path)
    data["base"] = str((path.parent / data["base"]).resolve())
    data["set"] = {**(data.get("set") or {}), **overrides}
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / path.name
        p.write_text(json.dumps(data))  # JSON is YAML
        return sweep.load(p)


def parse_sets(texts) -> dict:
    """``["a.b=1", ...]`` -> ``{"a.b": 1}`` (values parsed as by ``ftctrl run --set``)."""
    from ftctrl import scenario

    out = {}
    for text in texts or ():
        parts, value = scenario.parse_override(text)
        out[".".join(parts)] = value
    return out


def run_sweep(name, workers, overrides=None):
    sw = load_sweep(name, overrides)
    tmp = Path(tempfile.mkdtemp())
    t0 = time.perf_counter()
    sweep.execute(sw, tmp, workers=workers, progress=_Quiet())
    wall = time.perf_counter() - t0
    rows = pq.read_table(tmp / "results.parquet").to_pylist()
    try:  # the sweep's figures through ftctrl.plotting (the defaults only)
        from ftctrl.plotting import PlottingUnavailable, plot_sweep

        if not overrides and name in ("compare", "robustness"):
            plot_sweep(tmp, ROOT / "docs" / "figures" / name)
    except (ImportError, PlottingUnavailable):
        pass
    shutil.rmtree(tmp, ignore_errors=True)
    return sw, rows, wall


def _med(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def compare(workers, overrides=None):
    sw, rows, wall = run_sweep("compare", workers, overrides)
    table = []
    for ctrl in ("anftsmc", "nftsmc", "defoort2016"):
        for case in ("case1", "case2", "case3"):
            for plant in ("ideal", "mujoco"):
                sel = [
                    r for r in rows if r["controller.name"] == ctrl and r["disturbance.preset"] == case and r["plant"] == plant
                ]
                settled = [r["settling_time"] for r in sel if r["status"] == "ok" and r["settling_time"] is not None]
                table.append([
                    ctrl, case, plant, len(sel), len(settled), sum(r["status"] != "ok" for r in sel), _med(settled),
                    _med([r["energy"] for r in sel]), _med([max(r["peak_u0"], r["peak_u1"]) for r in sel]),
                    _med([r["tv_u0"] + r["tv_u1"] for r in sel]),
                    _med([r.get("peak_torque") for r in sel]) if plant == "mujoco" else None,
                    _med([r.get("peak_slip_lateral") for r in sel]) if plant == "mujoco" else None,
                ])
    headers = ["controller", "case", "plant", "runs", "settled", "failed", "median settle [s]", "median energy",
               "median peak |u|", "median TV(u0)+TV(u1) /s", "median peak torque [N m]",
               "median peak lat. slip [m/s]"]
    reasons = Counter(r["failure"].split(":")[0] for r in rows if r["failure"])
    return sw, headers, table, wall, reasons


READINGS = {"servo_inverse": "(9); servo_inverse forces", "wheel_velocity_body": "body-speed errors"}


def compare_baselines(workers, overrides=None):
    """The baselines on the compare sweep's cases and initial conditions, under both disturbance readings."""
    sw, rows, wall = run_sweep("compare_baselines", workers, overrides)
    table = []
    for ctrl in dict.fromkeys(r["controller.name"] for r in rows):
        for case in ("case1", "case2", "case3"):
            for mapping, reading in READINGS.items():
                for plant in ("ideal", "mujoco"):
                    sel = [r for r in rows if r["controller.name"] == ctrl and r["disturbance.preset"] == case
                           and r["mujoco.disturbance_mapping"] == mapping and r["plant"] == plant]
                    ok = [r for r in sel if r["status"] == "ok"]
                    settled = [r["settling_time"] for r in ok if r["settling_time"] is not None]
                    why = Counter(r["failure"].split(":")[0] for r in sel if r["failure"])
                    table.append([
                        f"{ctrl}/{sel[0]['controller.preset']}" if sel else ctrl, case, reading, plant, len(sel), len(ok),
                        len(settled), _med(settled), _med([float(np.hypot(r["final.x"], r["final.y"])) for r in ok]),
                        _med([abs(float(wrap_angle(r["final.theta"]))) for r in ok]),
                        "; ".join(f"{k} ({v})" for k, v in sorted(why.items())) or "-",
                    ])
    headers = ["controller", "case", "disturbance", "plant", "runs", "completed", "settled", "median settle [s]",
               "median final distance [m]", "median final abs(theta) [rad], wrapped", "failures"]
    reasons = Counter(r["failure"].split(":")[0] for r in rows if r["failure"])
    return sw, headers, table, wall, reasons


def robustness(workers, overrides=None):
    sw, rows, wall = run_sweep("robustness", workers, overrides)
    ok = [r for r in rows if r["status"] == "ok"]
    settled = sorted(r["settling_time"] for r in ok if r["settling_time"] is not None)

    def pct(q):
        return float(np.percentile(settled, q)) if settled else None

    summary = [["runs", len(rows)], ["completed (no numerical failure)", len(ok)], ["settled within the horizon", len(settled)],
               ["success rate (settled)", len(settled) / len(rows)], ["settling time p10 [s]", pct(10)],
               ["settling time median [s]", pct(50)], ["settling time p90 [s]", pct(90)]]
    reasons = Counter(r["failure"].split(":")[0] for r in rows if r["failure"])
    by = []
    for key, edges in (("mujoco.friction", [0.3, 0.475, 0.65, 0.825, 1.0]), ("mujoco.payload_mass", [0, 7.5, 15, 22.5, 30]),
                       ("disturbance.D1.0.amplitude", [0.0, 0.02, 0.04, 0.06, 0.08])):
        for lo, hi in zip(edges[:-1], edges[1:]):
            sel = [r for r in rows if lo <= r[key] <= hi]
            succ = sum(1 for r in sel if r["status"] == "ok" and r["settling_time"] is not None)
            by.append([key, f"{lo:g}-{hi:g}", len(sel), succ / len(sel) if sel else None])
    return sw, summary, by, reasons, wall, rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a dotted scenario key for every run (repeatable); prints the tables, writes nothing")
    ap.add_argument("--only", action="append", choices=("compare", "compare_baselines", "robustness"), default=[],
                    help="run and write only this sweep's results and section (repeatable)")
    args = ap.parse_args()
    if args.set:
        over = parse_sets(args.set)
        sw, headers, table, wall, reasons = compare(args.workers, over)
        print(text_table(headers, table))
        print(f"failures: {dict(reasons)}; {len(sw.runs)} runs in {wall:.1f} s")
        sw, headers, table, wall, reasons = compare_baselines(args.workers, over)
        print(text_table(headers, table))
        print(f"failures: {dict(reasons)}; {len(sw.runs)} runs in {wall:.1f} s")
        sw, summary, by, reasons, wall, rows = robustness(args.workers, over)
        print(text_table(["quantity", "value"], summary))
        print(text_table(["parameter", "range", "runs", "success rate"], by))
        print(f"failures: {dict(reasons)}; {len(sw.runs)} runs in {wall:.1f} s; with {over} (nothing written)")
        return
    stamp = datetime.now(timezone.utc).isoformat(timespec="seconds")
    cmd = f"python benchmarks/suite.py --workers {args.workers}" + "".join(f" --only {o}" for o in args.only)
    res = ROOT / "benchmarks" / "results"
    res.mkdir(parents=True, exist_ok=True)
    run = set(args.only or ("compare", "compare_baselines", "robustness"))
    if "compare" in run:
        write_compare(args, cmd, stamp, res)
    if "compare_baselines" in run:
        write_compare_baselines(args, cmd, stamp, res)
    if "robustness" in run:
        write_robustness(args, cmd, stamp, res)
    print("wrote benchmarks/results/{" + ",".join(sorted(run)) + "}.json and docs/benchmarks.md")


def write_compare(args, cmd, stamp, res):
    sw, headers, table, wall, reasons = compare(args.workers)
    print(text_table(headers, table))
    print(f"failures: {dict(reasons)}; {len(sw.runs)} runs in {wall:.1f} s")
    (res / "compare.json").write_text(json.dumps({"command": cmd, "timestamp": stamp, "versions": versions(), "wall_s": wall,
                                                  "failures": dict(reasons), "rows": [dict(zip(headers, r)) for r in table]},
                                                 indent=2) + "\n")
    doc = ["# Controller comparison", "", "<!-- Generated by benchmarks/suite.py: do not edit by hand, rerun the script. -->", "",
           f"Command: `{cmd}`; {len(sw.runs)} runs x 2 plants in {wall:.1f} s; {stamp}.", "",
           "Sweep `benchmarks/sweeps/compare.yaml`: the paper presets of ANFTSMC, NFTSMC (d0 = 0.8, not printed) and Defoort "
           "on cases (42)-(44), 12 s at control_dt = 1e-3, from (1, 1, 0.46), (10, 10, 0.46) and (0.5, -0.5, -0.3); ideal = "
           "unicycle model (7), mujoco = the warehouse_amr robot. Medians over the three initial conditions; failed runs "
           "count in 'failed' and keep the metrics of their completed part.", "",
           markdown_table(headers, table), "", f"Failure reasons: {dict(reasons)}.", "",
           "![compare](figures/compare/success_bars.png)", ""]
    write_section("compare", "\n".join(doc).replace("# ", "## ", 1))


def write_compare_baselines(args, cmd, stamp, res):
    sw, headers, table, wall, reasons = compare_baselines(args.workers)
    print(text_table(headers, table))
    print(f"failures: {dict(reasons)}; {len(sw.runs)} runs in {wall:.1f} s")
    (res / "compare_baselines.json").write_text(json.dumps({
        "command": cmd, "timestamp": stamp, "versions": versions(), "wall_s": wall, "failures": dict(reasons),
        "rows": [dict(zip(headers, r)) for r in table]}, indent=2) + "\n")
    doc = ["### The baselines in the comparison", "", "<!-- Generated by benchmarks/suite.py: do not edit by hand, rerun the "
           "script. -->", "", f"Command: `{cmd}`; {len(sw.runs)} runs x 2 plants in {wall:.1f} s; {stamp}.", "",
           "Sweep `benchmarks/sweeps/compare_baselines.yaml`: the classical baselines, `aicardi1995/robot` (polar "
           "Lyapunov law in unicycle coordinates, inside the robot's wheel-speed envelope), the bounded baselines "
           "`aicardi1995_robust/robust` (the same law on a 10 ms low-passed pose, with a linear hold inside 4 mm of the "
           "goal: docs/interpretations.md B10) and `posq/robot` (Palmieri and Arras 2014, B9, inside the same "
           "envelope), and `astolfi1996/poles23` (discontinuous chained-form law), on the same cases, initial "
           "conditions, horizon and plants as the table "
           "above, under two readings of D0, D1: as printed in (9) with the `servo_inverse` chassis force and yaw torque "
           "on the robot (what the table above runs; the unicycle reading v + D0 / cos(theta) is singular at "
           "theta = pi/2, reported as 'disturbance singularity'), and as body-speed errors v + D0, omega + D1 on both "
           "plants (`ideal.disturbance_reading: body`, `mujoco.disturbance_mapping: wheel_velocity_body`). Only "
           "aicardi1995_robust's hold acts against a persistent disturbance near the goal (it leaves e_x = D0 / 15, "
           "phi = D1 / 25 1/s); the others settle (within 0.01 of the origin to the end) only where D0, D1 let them; "
           "the final distance and heading of the completed runs say how close each gets. Medians over the completed "
           "runs of the three initial conditions.", "",
           markdown_table(headers, table), "", f"Failure reasons: {dict(reasons)}.", ""]
    write_section("compare_baselines", "\n".join(doc))


def write_robustness(args, cmd, stamp, res):
    sw, summary, by, reasons, wall, rows = robustness(args.workers)
    print(text_table(["quantity", "value"], summary))
    print(text_table(["parameter", "range", "runs", "success rate"], by))
    print(f"failures: {dict(reasons)}; {len(sw.runs)} runs in {wall:.1f} s")
    (res / "robustness.json").write_text(json.dumps({"command": cmd, "timestamp": stamp, "versions": versions(), "wall_s": wall,
                                                     "summary": summary, "by_parameter": by, "failures": dict(reasons)},
                                                    indent=2) + "\n")
    fig = (ROOT / "docs" / "figures" / "robustness" / "settling_hist.png").exists()
    note = "<!-- Generated by benchmarks/suite.py: do not edit by hand, rerun the script. -->"
    doc = ["# Robustness Monte Carlo", "", note, "",
           f"Command: `{cmd}`; {len(sw.runs)} runs in {wall:.1f} s; {stamp}.", "",
           "Sweep `benchmarks/sweeps/robustness.yaml` on `robustness_base.yaml`: ANFTSMC `physics` preset on the MuJoCo "
           "robot from (1, 0.5, 0), 20 s at 1 ms, with D0 = A0 sin(t + phi0), D1 = A1 sin(t + phi1) (A0 <= 0.05, "
           "A1 <= 0.08, servo_inverse forces), friction 0.3-1.0, payload 0-30 kg, feedback noise up to 5 mm / 5 mrad. "
           "Success = no numerical failure and settled within 20 s (the unperturbed run settles at 11.5 s).", "",
           markdown_table(["quantity", "value"], summary), "",
           markdown_table(["parameter", "range", "runs", "success rate"], by), "",
           f"Failure reasons: {dict(reasons)}.", ""]
    if fig:
        doc += ["![robustness](figures/robustness/settling_hist.png)", ""]
    write_section("robustness", "\n".join(doc).replace("# ", "## ", 1))


if __name__ == "__main__":
    main()
