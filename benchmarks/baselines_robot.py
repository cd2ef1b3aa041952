"""The classical baselines on the robot: aicardi1995 in the robustness Monte Carlo
(benchmarks/sweeps/robustness_aicardi.yaml, 200 seeded draws of disturbance, friction, payload
and feedback noise on the MuJoCo robot, D0 and D1 as body-speed errors of the wheels), and the
ablations that say why it does or does not settle: the pure law (preset ``robot``) and the law
with a goal zone (``robot_goal``), each with everything on, without feedback noise, and without
the disturbance; and the same start on the ideal unicycle plant. The chained-form baseline
astolfi1996 (``poles23``) runs the same draws, with everything on and with neither the noise nor
the disturbance, and on the ideal unicycle plant. The bounded baselines aicardi1995_robust
(``robust``: a pose filter and a goal-hold region) and posq (``robot``) run them with everything
on (aicardi1995_robust also with D0, D1 as ``servo_inverse`` forces) and on the ideal unicycle.

Writes benchmarks/results/baselines_robot.json and the ``baselines_robot`` section of
docs/benchmarks.md. About 6 minutes on 2 fast cores for the first 12 variants, 15-20 minutes per
200 robot runs on a loaded 2-core VM; ``--only LABEL`` reruns the variants whose label starts with
LABEL and keeps the other rows (each row records its command).

    .venv/bin/python benchmarks/baselines_robot.py [--workers 2] [--n 200] [--only LABEL ...]
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _docs import write_section  # noqa: E402

from ftctrl import sweep  # noqa: E402
from ftctrl.mathops import wrap as wrap_angle  # noqa: E402
from ftctrl.results import versions  # noqa: E402
from ftctrl.tables import fmt, markdown_table  # noqa: E402

SWEEP = ROOT / "benchmarks" / "sweeps" / "robustness_aicardi.yaml"
NOISE = ("mujoco.noise.position_std", "mujoco.noise.heading_std")
DIST = ("disturbance.D0.0.amplitude", "disturbance.D1.0.amplitude")
A, S, R, P = "aicardi1995", "astolfi1996", "aicardi1995_robust", "posq"
SERVO = {"mujoco.disturbance_mapping": "servo_inverse"}  # the bundled physics scenarios' mapping (forces on the chassis)
VARIANTS = [  # label, controller, preset, keys fixed at 0 (dropped from the draws), plant[, extra keys set]
    ("aicardi1995/robot, everything on", A, "robot", (), "mujoco"),
    ("aicardi1995/robot, no feedback noise", A, "robot", NOISE, "mujoco"),
    ("aicardi1995/robot, no disturbance", A, "robot", DIST, "mujoco"),
    ("aicardi1995/robot_goal, everything on", A, "robot_goal", (), "mujoco"),
    ("aicardi1995/robot_goal, no feedback noise", A, "robot_goal", NOISE, "mujoco"),
    ("aicardi1995/robot_goal, no disturbance", A, "robot_goal", DIST, "mujoco"),
    ("aicardi1995/robot_goal, no noise, no disturbance", A, "robot_goal", NOISE + DIST, "mujoco"),
    ("aicardi1995/robot, ideal unicycle plant (same draws, D0, D1 as body-speed errors)", A, "robot", (), "ideal"),
    ("aicardi1995/robot_goal, ideal unicycle plant (same draws)", A, "robot_goal", (), "ideal"),
    # the chained-form baseline on the same draws (no wheel-speed envelope: its inputs are saturated by the robot)
    ("astolfi1996/poles23, everything on", S, "poles23", (), "mujoco"),
    ("astolfi1996/poles23, no noise, no disturbance", S, "poles23", NOISE + DIST, "mujoco"),
    ("astolfi1996/poles23, ideal unicycle plant (same draws)", S, "poles23", (), "ideal"),
    # the bounded baselines: aicardi1995_robust (pose filter + goal-hold region) and POSQ, with D0, D1 as
    # body-speed errors (the sweep's wheel_velocity_body) and, side by side, as servo_inverse forces
    ("aicardi1995_robust/robust, everything on", R, "robust", (), "mujoco"),
    ("aicardi1995_robust/robust, everything on, servo_inverse forces", R, "robust", (), "mujoco", SERVO),
    ("aicardi1995_robust/robust, ideal unicycle plant (same draws)", R, "robust", (), "ideal"),
    ("aicardi1995_robust/robust_wide, everything on", R, "robust_wide", (), "mujoco"),
    ("aicardi1995_robust/robust_wide, everything on, servo_inverse forces", R, "robust_wide", (), "mujoco", SERVO),
    ("posq/robot, everything on", P, "robot", (), "mujoco"),
    ("posq/robot, ideal unicycle plant (same draws)", P, "robot", (), "ideal"),
]


def variant_file(tmp: Path, i: int, controller: str, preset: str, zero: tuple, plant: str, n: int, extra=None) -> Path:
    d = yaml.safe_load(SWEEP.read_text())
    d["name"] = f"robustness_aicardi_{i}"
    d["base"] = str(SWEEP.parent / d["base"])
    d["set"] = {**d["set"], "controller": {"name": controller, "preset": preset}}
    if plant == "ideal":
        d["set"].update({"plant": "ideal", "ideal.model": "unicycle", "ideal.disturbance_reading": "body"})
        for k in list(d["axes"][0]["random"]["keys"]):
            if k.startswith("mujoco."):
                d["axes"][0]["random"]["keys"].pop(k)
    keys = d["axes"][0]["random"]["keys"]
    for k in zero:
        keys.pop(k, None)
        d["set"][k] = 0.0
    d["set"].update(extra or {})
    d["axes"][0]["random"]["n"] = n
    p = tmp / f"v{i}.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


class _Quiet:
    def advance(self, n, failed):
        pass

    def finish(self):
        pass


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--from-results", action="store_true", help="rewrite the docs section and figure from the results file")
    ap.add_argument("--only", action="append", default=[], metavar="LABEL",
                    help="run only the variants whose label starts with LABEL (repeatable) and keep the other rows of the "
                         "results file (each row records its command and time)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows, raw = [], {}
    if args.from_results:
        saved = json.loads((ROOT / "benchmarks" / "results" / "baselines_robot.json").read_text())
        rows = saved["rows"]
        return write(rows, saved["wall_s"], args, saved["timestamp"])
    saved_rows = {}
    if args.only:
        saved = json.loads((ROOT / "benchmarks" / "results" / "baselines_robot.json").read_text())
        for r in saved["rows"]:  # rows written before rows kept their own command: the file's
            r.setdefault("command", f"python benchmarks/baselines_robot.py --workers 2 --n {r['runs']}")
            r.setdefault("timestamp", saved["timestamp"])
        saved_rows = {r["variant"]: r for r in saved["rows"]}
    stamp = datetime.now(timezone.utc).isoformat(timespec="seconds")
    command = (f"python benchmarks/baselines_robot.py --workers {args.workers} --n {args.n}"
               + "".join(f" --only {shlex.quote(o)}" for o in args.only))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for i, (label, controller, preset, zero, plant, *extra) in enumerate(VARIANTS):
            if args.only and not any(label.startswith(o) for o in args.only):
                if label in saved_rows:
                    rows.append(saved_rows[label])
                continue
            sw = sweep.load(variant_file(tmp, i, controller, preset, zero, plant, args.n, *extra))
            out = tmp / f"o{i}"
            t1 = time.perf_counter()
            sweep.execute(sw, out, workers=args.workers, progress=_Quiet())
            res = pq.read_table(out / "results.parquet").to_pylist()
            settled = [r["settling_time"] for r in res if r["settling_time"] is not None]
            th = np.abs(wrap_angle(np.array([r["final.theta"] for r in res])))  # wrapped to (-pi, pi]
            pos = np.array([max(abs(r["final.x"]), abs(r["final.y"])) for r in res])
            row = {"variant": label, "runs": len(res), "completed": sum(r["status"] == "ok" for r in res),
                   "settled": len(settled), "settled_share": len(settled) / len(res),
                   "median_settling_s": float(np.median(settled)) if settled else None,
                   "final_heading_median": float(np.median(th)), "final_heading_p90": float(np.percentile(th, 90)),
                   "final_position_median": float(np.median(pos)), "final_position_p90": float(np.percentile(pos, 90)),
                   "wall_s": time.perf_counter() - t1, "command": command, "timestamp": stamp}
            rows.append(row)
            raw[label] = row
            print(f"{label}: {row['settled']}/{row['runs']} settled, {row['completed']} completed, final |theta| median "
                  f"{row['final_heading_median']:.3g}, position median {row['final_position_median']:.3g} m")
    wall = time.perf_counter() - t0
    return write(rows, wall, args, stamp)


def _count(items) -> dict:
    out: dict = {}
    for it in items:
        out[it] = out.get(it, 0) + 1
    return out


def write(rows: list[dict], wall: float, args, stamp: str) -> int:
    table = markdown_table(
        ["variant", "runs", "completed", "settled", "median settling [s]", "final abs theta (wrapped) median / p90 [rad]",
         "final position error median / p90 [m]"],
        [[r["variant"], r["runs"], r["completed"], r["settled"], fmt(r["median_settling_s"]),
          f"{r['final_heading_median']:.3g} / {r['final_heading_p90']:.3g}",
          f"{r['final_position_median']:.3g} / {r['final_position_p90']:.3g}"] for r in rows])
    md = ["## The baselines on the robot: the robustness Monte Carlo", "",
          "<!-- Generated by benchmarks/baselines_robot.py: do not edit by hand, rerun the script. -->", "",
          "Command: " + "; ".join(f"`{c}` ({t}, {n} rows)" for (c, t), n in _count(
              (r.get("command", "python benchmarks/baselines_robot.py"), r.get("timestamp", stamp)) for r in rows).items())
          + f"; the last took {wall:.0f} s. The draws of "
          "benchmarks/sweeps/robustness_aicardi.yaml (D0 amplitude 0-0.05 m/s and D1 0-0.08 rad/s as body-speed errors of "
          "the wheels, friction 0.3-1.0, payload 0-30 kg, feedback noise 0-5 mm / 0-5 mrad; 20 s from (1, 0.5, 0)); "
          "settled = within 0.01 m and 0.01 rad to the end. 'no feedback noise' / 'no disturbance' fix those draws at 0. "
          "astolfi1996/poles23 is the chained-form baseline on the same draws. aicardi1995_robust/robust is aicardi1995's "
          "robot law on a 10 ms low-passed pose with a linear hold inside 4 mm of the goal (docs/interpretations.md B10; "
          "its gains checked on 20 draws of seed 12, not on these of seed 11); posq/robot is POSQ (Palmieri and Arras "
          "2014, B9) inside the same wheel envelope. 'servo_inverse forces': D0, D1 as the chassis force and yaw torque "
          "of the bundled physics scenarios instead of body-speed errors (what they ask of the traction: "
          "docs/metrics.md). Final headings are wrapped to (-pi, pi].",
          "", table, ""]
    try:
        from ftctrl.plotting import PlottingUnavailable, plot_shares

        fig = plot_shares([r["variant"] for r in rows], [r["settled_share"] for r in rows],
                          "the baselines in the robustness Monte Carlo (200 draws): settled share", ROOT / "docs" / "figures" /
                          "baselines_robot" / "settled.png", target=0.95)
        md += [f"![settled share per variant](figures/baselines_robot/{fig.name})", ""]
    except (ImportError, PlottingUnavailable):
        pass
    write_section("baselines_robot", "\n".join(md))
    out = {"rows": rows, "wall_s": wall, "versions": versions(), "command": "python benchmarks/baselines_robot.py",
           "timestamp": stamp}
    (ROOT / "benchmarks" / "results" / "baselines_robot.json").write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote benchmarks/results/baselines_robot.json and docs/benchmarks.md ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
