"""How long the default scored suite takes for one controller, and what one episode costs against
a single ``ftctrl run`` of a comparable episode, for the costliest controllers (issue 19, section 5).

For each controller, interleaved rep by rep (best of ``--repeats``):

- raw single-thread ``mj_step`` of the warehouse AMR (one call per step, a reset robot driving an
  arc, as benchmarks/physics_speed.py), steps/s, just before and just after the suite (their mean
  scales the suite's time): the machine's speed, so that a reader can scale;
- one episode alone: the controller's first dev episode of ``robot_clean`` that runs its whole
  horizon (the AMR, 20 s at 1 ms, 20,000 control steps) run as ``ftctrl run FILE --plant mujoco`` in a new interpreter
  (start and imports included, what a user waits for), and in process (``runner.run``);
- the suite: ``ftctrl bench run CONTROLLER --suite default --workers W`` on the dev split
  (``bench.run``, end to end in process: planning, every task's sweep, scoring, statistics, the
  files written).

Writes benchmarks/results/bench_suite.json and its section of docs/benchmarks.md (``--print-only``:
neither; ``--quick``: one controller, the first two dev seeds of each task, printed only;
``--render-only``: the section again from the results file). Run:
``.venv/bin/python benchmarks/bench_suite.py [--workers 2] [--repeats 1] [--quick] [--render-only]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import mujoco
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _docs import write_section  # noqa: E402

from ftctrl import runner  # noqa: E402
from ftctrl.bench import run as bench_run  # noqa: E402
from ftctrl.bench import seeds, suite  # noqa: E402
from ftctrl.results import versions  # noqa: E402
from ftctrl.tables import markdown_table, text_table  # noqa: E402

CONTROLLERS = ("posq/robot", "aicardi1995_robust/robust_wide", "anftsmc/bench_tuned", "aicardi1995/robot_goal")
SCENE = ROOT / "models" / "warehouse_amr" / "scene.xml"
N_RAW = 30000  # 0.2-0.5 s: a sample long enough not to be one lucky slice of a shared CPU
REFERENCE_RATE = 66_000.0  # raw mj_step/s of the slow machine the target is stated for
TARGET_S = 120.0  # the suite for one controller at that rate (issue 19, section 5)
SINGLE_TASK = "robot_clean"


def raw_rate() -> float:
    """Raw single-thread ``mj_step`` steps/s (one Python call per step)."""
    m = mujoco.MjModel.from_xml_path(str(SCENE))
    d = mujoco.MjData(m)
    mujoco.mj_resetData(m, d)
    d.ctrl[:] = [8.0, 10.0]
    t0 = time.perf_counter()
    for _ in range(N_RAW):
        mujoco.mj_step(m, d)
    return N_RAW / (time.perf_counter() - t0)


def single_episode(s, ctrl_arg: str, tmp: Path):
    """The controller's first dev episode of :data:`SINGLE_TASK` that runs the whole horizon (one
    that fails early would cost less than an episode does), else its longest: its scenario,
    written to a file for ``ftctrl run``."""
    ctrl = bench_run.controller_spec(ctrl_arg)
    task = next(t for t in s.tasks if t.name == SINGLE_TASK)
    base, _ = bench_run.task_base(s, task, ctrl)
    _, runnable, _, _ = bench_run.plan_task(s, task, ctrl, "dev", None)
    longest = None
    for ep, ov in runnable:
        scn = bench_run.episode_scenario(s, task, base, ov)
        (r,) = runner.run(scn)
        rows = r.trajectory.n_rows
        if longest is None or rows > longest[0]:
            longest = (rows, ep, scn)
        if r.trajectory.failure is None:
            break
    _, ep, scn = longest
    f = tmp / f"episode-{ctrl['name']}-{ctrl['preset']}.yaml"
    f.write_text(yaml.safe_dump(scn.to_dict(), sort_keys=False))
    return scn, f, ep.index


def time_cli(f: Path, out: Path) -> float:
    t0 = time.perf_counter()
    code = subprocess.run([sys.executable, "-m", "ftctrl", "run", str(f), "--plant", "mujoco", "--out", str(out),
                           "--quiet", "--overwrite"], capture_output=True, cwd=ROOT).returncode
    wall = time.perf_counter() - t0
    if code not in (0, 1):  # 1: the run failed (the episode did, e.g. at the tan(theta) singularity), files written
        raise RuntimeError(f"ftctrl run {f} exited {code}")
    return wall


def measure(s, ctrl_arg: str, workers: int, repeats: int, limit: int | None, tmp: Path) -> dict:
    scn, f, index = single_episode(s, ctrl_arg, tmp)
    raws, clis, inproc, walls = [], [], [], []
    doc = None
    for rep in range(repeats):
        before = raw_rate()
        clis.append(time_cli(f, tmp / "single"))
        t0 = time.perf_counter()
        runner.run(scn)
        inproc.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        doc = bench_run.run(s, ctrl_arg, out=tmp / f"bench-{rep}", workers=workers, quiet=True, overwrite=True,
                            limit=limit)
        walls.append(time.perf_counter() - t0)
        raws.append((before, raw_rate()))  # just before and just after the suite: the machine's speed around it
    eps = doc["episodes"]
    n_eps, n_run = len(eps), sum(1 for e in eps if not str(e["failure"] or "").startswith("outside"))
    best = min(range(repeats), key=lambda i: walls[i])
    wall, rate = walls[best], sum(raws[best]) / 2  # the fastest suite, at the mean rate around it
    per_ep = wall / n_eps
    return {"controller": ctrl_arg, "episodes": n_eps, "episodes_run": n_run, "wall_s": wall, "walls_s": walls,
            "per_episode_s": per_ep, "single_task": SINGLE_TASK, "single_index": index,
            "single_cli_s": min(clis), "single_in_process_s": min(inproc),
            "per_episode_vs_cli": per_ep / min(clis), "per_episode_vs_in_process": per_ep / min(inproc),
            "raw_mj_step_per_s": rate, "raw_rates": raws,
            "wall_at_reference_s": wall * rate / REFERENCE_RATE}


def render(res: dict) -> str:
    """The docs/benchmarks.md section of a results file (the test checks it against the file)."""
    head = ["controller", "episodes (run)", "suite [s]", "per episode [s]", "one single run [s]",
            "per episode / one run", "one run in process [s]", "raw mj_step [k/s]",
            f"suite at {REFERENCE_RATE / 1000:.0f} k/s [s]"]
    rows = [[r["controller"], f"{r['episodes']} ({r['episodes_run']})", f"{r['wall_s']:.1f}", f"{r['per_episode_s']:.2f}",
             f"{r['single_cli_s']:.2f}", f"{r['per_episode_vs_cli']:.2f}", f"{r['single_in_process_s']:.2f}",
             f"{r['raw_mj_step_per_s'] / 1000:.0f}", f"{r['wall_at_reference_s']:.0f}"] for r in res["rows"]]
    worst = max(r["wall_at_reference_s"] for r in res["rows"])
    lo, hi = (f(r["per_episode_vs_in_process"] for r in res["rows"]) for f in (min, max))
    return "\n".join([
        "## The scored suite's run time", "",
        f"Written by `benchmarks/bench_suite.py` ({res['generated']}, {res['cpus']} CPUs, machine shared with other "
        f"work: read the ratios): the bench run command for each controller on the default suite's dev split with "
        f"{res['workers']} workers, end to end in process, best of {res['repeats']}; the default suite has "
        f"{res['rows'][0]['episodes']} dev episodes (10 tasks x 8 seeds; an episode outside a controller's domain, "
        "e.g. a chained-form law from |theta0| >= pi/2, is scored 0, not run: in brackets the episodes run). Each task "
        "is one sweep whose episodes share one batch "
        "(MuJoCo tasks: `mujoco.batch`, `robot_pushes` included; the ideal tasks' 8 episodes run one by one, "
        "cheaper below 16), the tasks side by side in the worker processes. One single run is the controller's first "
        f"`{SINGLE_TASK}` episode that runs its whole horizon, alone through the run command in a new interpreter "
        "(20 s at 1 ms on the AMR, start and imports included), raw mj_step the AMR's single-thread rate, both "
        "measured in the same run, interleaved.", "",
        markdown_table(head, rows), "",
        f"The last column scales the suite's time to a machine whose raw mj_step runs at {REFERENCE_RATE / 1000:.0f} k/s "
        f"(suite x rate / {REFERENCE_RATE / 1000:.0f} k/s, the rate the mean of one sample just before and one just after "
        f"the suite; the target: at most {TARGET_S:.0f} s); its largest here is "
        f"{worst:.0f} s. Against one run in process (no interpreter start, no imports) an episode of the suite costs "
        f"{lo:.1f}-{hi:.1f}x with 2 workers: at 8 members a batch step's Python, per member, costs about what a single "
        "run's scalar step does, so what the suite saves over 80 separate commands is mostly their start-up and "
        "imports. Numbers: `benchmarks/results/bench_suite.json`."])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", nargs="+", default=list(CONTROLLERS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--quick", action="store_true", help="one controller, two dev seeds per task; printed only")
    ap.add_argument("--print-only", action="store_true")
    ap.add_argument("--render-only", action="store_true", help="rewrite the docs section from the committed results file")
    args = ap.parse_args()
    if args.render_only:
        write_section("bench_suite", render(json.loads((ROOT / "benchmarks" / "results" / "bench_suite.json").read_text())))
        return
    s = suite.load("default")
    controllers, limit = (args.controllers[:1], 2) if args.quick else (args.controllers, None)
    rows = []
    with tempfile.TemporaryDirectory(prefix="ftctrl-bench-suite-") as tmp:
        for c in controllers:
            rows.append(measure(s, c, args.workers, args.repeats, limit, Path(tmp)))
            r = rows[-1]
            print(f"{c}: {r['episodes']} episodes in {r['wall_s']:.1f} s, {r['per_episode_s']:.2f} s each; one ftctrl run "
                  f"{r['single_cli_s']:.2f} s ({r['single_in_process_s']:.2f} s in process); raw mj_step "
                  f"{r['raw_mj_step_per_s']:.0f}/s; at 66 k/s: {r['wall_at_reference_s']:.0f} s", flush=True)
    res = {"benchmark": "bench_suite", "command": "python benchmarks/bench_suite.py", "versions": versions(),
           "generated": f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC", "cpus": os.cpu_count(),
           "workers": args.workers, "repeats": args.repeats, "suite_episodes": seeds.n_episodes(s, "dev") * len(s.tasks),
           "reference_rate": REFERENCE_RATE, "target_s": TARGET_S, "rows": rows}
    print(text_table(["controller", "episodes", "suite [s]", "per episode [s]", "ftctrl run [s]", "ratio", "mj_step/s",
                      "at 66 k/s [s]"],
                     [[r["controller"], r["episodes"], f"{r['wall_s']:.1f}", f"{r['per_episode_s']:.2f}",
                       f"{r['single_cli_s']:.2f}", f"{r['per_episode_vs_cli']:.2f}", f"{r['raw_mj_step_per_s']:.0f}",
                       f"{r['wall_at_reference_s']:.0f}"] for r in rows]))
    if args.print_only or args.quick:
        return
    (ROOT / "benchmarks" / "results" / "bench_suite.json").write_text(json.dumps(res, indent=1) + "\n")
    write_section("bench_suite", render(res))


if __name__ == "__main__":
    main()
