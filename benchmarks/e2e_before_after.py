"""End-to-end ``ftctrl run`` of a 120 s MuJoCo scenario against raw ``mj_step``, for this checkout
and, optionally, a baseline interpreter with another ftctrl installed (e.g. an older commit's
venv), measured alternately in one session so that both see the same machine.

For each interpreter and control_dt (2 ms: 2 physics steps per control step; 1 ms: 1), a child
process times raw ``mj_step`` on the scenario's compiled scene (one call per step, the same
number of physics steps) and ``ftctrl.cli.main(["run", ...])`` in process (model build, run,
metrics and result files included; interpreter start and imports excluded), best of ``--reps``.
Two ratios: ``raw/run``, raw ``mj_step`` at rest (the robot standing still: the cheapest
physics) over the end-to-end time; and ``in mj_step``, the share of the end-to-end wall time
spent inside ``mj_step`` calls during the run itself (timed call by call in one more run): the
issue's measure ("of about 45 us per control step, two mj_step calls take 19 us").

    .venv/bin/python benchmarks/e2e_before_after.py [--baseline OTHER/.venv/bin/python] [--reps 3]

Prints a table and writes benchmarks/results/e2e_before_after.json and its section of
docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _docs import write_section  # noqa: E402

SCENARIO = "physics_low_friction"

CHILD = r"""
import json, sys, tempfile, time, contextlib, io, os
import mujoco
from ftctrl import cli, scenario
from ftctrl.resources import bundled_scenarios
name, dt, reps = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
path = bundled_scenarios()[name]
sets = ["--set", "duration=120", "--set", f"control_dt={dt}", "--set", "plant=mujoco", "--set", "mujoco.timestep=0.001"]
scn = scenario.load(path, [s for s in sets if s != "--set"])
model_path = scn.mujoco.model
try:
    from ftctrl.plants.mujoco.model import resolve_model_path
    model_path = str(resolve_model_path(model_path))
except Exception:
    pass
m = mujoco.MjModel.from_xml_path(model_path)
m.opt.timestep = 0.001
d = mujoco.MjData(m)
n_phys = int(round(120 / 0.001))
raw = []
for _ in range(reps):
    mujoco.mj_resetData(m, d)
    t0 = time.perf_counter()
    for _ in range(n_phys):
        mujoco.mj_step(m, d)
    raw.append(time.perf_counter() - t0)
e2e = []
for _ in range(reps):
    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(io.StringIO()):
        t0 = time.perf_counter()
        code = cli.main(["run", str(path), *sets, "--out", os.path.join(tmp, "o")])
        e2e.append(time.perf_counter() - t0)
# the same run once more with mj_step timed call by call: the share of the run spent in physics
inside = [0.0]
step = mujoco.mj_step
pc = time.perf_counter
def timed(*a, **k):
    t = pc()
    step(*a, **k)
    inside[0] += pc() - t
mujoco.mj_step = timed
with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(io.StringIO()):
    t0 = time.perf_counter()
    cli.main(["run", str(path), *sets, "--out", os.path.join(tmp, "o")])
    timed_wall = time.perf_counter() - t0
mujoco.mj_step = step
import importlib.metadata as md
print(json.dumps({"raw": raw, "e2e": e2e, "code": code, "in_mj_step": inside[0], "timed_wall": timed_wall,
                  "ftctrl": md.version("ftctrl"), "mujoco": mujoco.__version__}))
"""


def measure(python: str, dt: float, reps: int) -> dict:
    out = subprocess.run([python, "-c", CHILD, SCENARIO, str(dt), str(reps)], capture_output=True, text=True, cwd=ROOT,
                         check=False)
    if out.returncode != 0:
        raise SystemExit(f"{python}: {out.stderr.strip().splitlines()[-1] if out.stderr else out.returncode}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", help="another interpreter with an ftctrl installed (e.g. an older commit's venv)")
    ap.add_argument("--baseline-label", default="baseline")
    ap.add_argument("--label", default="this checkout")
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args()
    pythons = [(args.label, sys.executable)] + ([(args.baseline_label, args.baseline)] if args.baseline else [])
    t_start = time.perf_counter()
    rows = []
    for dt in (0.002, 0.001):
        for label, py in pythons:  # alternately, for each control_dt
            r = measure(py, dt, args.reps)
            raw, e2e = min(r["raw"]), min(r["e2e"])
            rows.append({"version": label, "ftctrl": r["ftctrl"], "control_dt": dt,
                         "physics_steps_per_control": round(dt / 0.001), "exit": r["code"], "raw_mj_step_s": raw,
                         "end_to_end_s": e2e, "ratio": raw / e2e,
                         "share_in_mj_step": r["in_mj_step"] / r["timed_wall"]})
    wall = time.perf_counter() - t_start
    hdr = (f"{'version':<18} {'control_dt':>10} {'steps/ctrl':>10} {'raw [s]':>8} {'run [s]':>8} {'raw/run':>8} "
           f"{'in mj_step':>10}")
    print(hdr)
    for r in rows:
        print(f"{r['version']:<18} {r['control_dt']:>10g} {r['physics_steps_per_control']:>10d} {r['raw_mj_step_s']:>8.3f} "
              f"{r['end_to_end_s']:>8.3f} {r['ratio']:>8.3f} {r['share_in_mj_step']:>10.3f}")
    out = {"scenario": SCENARIO, "duration": 120.0, "reps": args.reps, "rows": rows, "wall_s": wall,
           "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
           "command": "python benchmarks/e2e_before_after.py" + (" --baseline ..." if args.baseline else ""),
           "run_at": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    (ROOT / "benchmarks" / "results" / "e2e_before_after.json").write_text(json.dumps(out, indent=1) + "\n")
    md = ["## End to end against raw mj_step, before and after", "",
          "<!-- Generated by benchmarks/e2e_before_after.py: do not edit by hand, rerun the script. -->", "",
          f"Command: `{out['command']}`; the run command on {SCENARIO} for 120 s on the MuJoCo plant (1 ms physics), "
          f"in process (model build, run, metrics and result files; not the interpreter's start), best of {args.reps}; "
          f"{os.cpu_count()} CPUs; run at {out['run_at']}, {wall:.0f} s. `raw/run`: raw `mj_step` of the same scene "
          "at rest (the cheapest physics) over the run; `in mj_step`: the share of the run's wall time inside its "
          "`mj_step` calls (timed call by call in one more run). The versions ran alternately in one session.", "",
          "| version | ftctrl | control_dt [s] | physics steps per control step | raw [s] | run [s] | raw/run | in mj_step |",
          "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['version']} | {r['ftctrl']} | {r['control_dt']:g} | {r['physics_steps_per_control']} | "
                  f"{r['raw_mj_step_s']:.3f} | {r['end_to_end_s']:.3f} | {r['ratio']:.3f} | {r['share_in_mj_step']:.3f} |")
    by = {(r["version"], r["physics_steps_per_control"]): r for r in rows}
    for label, _ in pythons:
        two, one = by.get((label, 2)), by.get((label, 1))
        if two and one:
            md += ["", f"{label}: in mj_step {two['share_in_mj_step']:.2f} at 2 physics steps per control step (target "
                   f">= 0.6: {'met' if two['share_in_mj_step'] >= 0.6 else 'not met'}) and {one['share_in_mj_step']:.2f} "
                   f"at 1 (target >= 0.5: {'met' if one['share_in_mj_step'] >= 0.5 else 'not met'}); against raw mj_step "
                   f"at rest {two['ratio']:.2f} and {one['ratio']:.2f}."]
    write_section("e2e_before_after", "\n".join(md))
    print(f"wrote benchmarks/results/e2e_before_after.json and docs/benchmarks.md ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
