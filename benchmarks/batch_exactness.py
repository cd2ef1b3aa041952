"""Whether a suite episode's result depends on how it is run: one by one (``ftctrl run``, the Gym env,
``ftctrl bench`` for a task it does not batch) or batched with 0, 1 or more other episodes, failing or not.

For the first ``--episodes`` dev episodes of each task, each episode is run (1) on its own
(``runner.run``: the scalar law, ``metrics.compute``), (2) as a batch of one, (3) in one batch
with the others and (4) in that batch with one more member that fails (the first episode pushed
off by a 1e8 step on D0 at a third of the horizon; "n/a" where that does not fail it) (``runner.run_batch_metrics``, one thread:
the vectorised law, the streamed metrics), and the final pose and the scored metrics are
compared bit for bit. ``law`` counts, on the single run's own trajectory, the control steps where
the controller's scalar law (Python floats) and its batched law (numpy arrays) give different
inputs for the same fed state (0 since both compute the same bits: ``mathops.Ops.power``, ``sqrt``,
``tanh``; before, Python's ``x ** 0.5`` and ``x ** 2.0`` called the C library's ``pow`` where
numpy's called ``sqrt`` and ``x * x``). The metric sums are one arithmetic on every path (per
member, chunks of 100 rows each summed pairwise, the chunk sums added in order:
``ftctrl.metrics.base._chunk_sums``).

Prints a table and writes benchmarks/results/batch_exactness.json. Run:
``.venv/bin/python benchmarks/batch_exactness.py [--quick]`` (``--quick``: 3 s episodes, 2 tasks).
Nothing here is timed.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ftctrl import runner  # noqa: E402
from ftctrl.bench import run as bench_run  # noqa: E402
from ftctrl.bench import suite  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "batch_exactness.json"
KEYS = ("settling_time", "final_window_error", "energy_body", "tv_body")
TASKS = ("ideal_clean", "robot_clean", "robot_body_disturbance", "robot_low_friction_payload")


def _same(a: dict, b: dict) -> bool:
    return all(a.get(k) == b.get(k) for k in KEYS)


def _law_steps(scn, traj) -> int:
    """Steps where the scalar and the batched law differ on the single run's fed states."""
    ctrl = scn.controller.build()
    z = [traj.columns[n] for n in ctrl.state_names]
    mem = [traj.columns[n] for n in ctrl.memory_names]
    t = traj.columns["t"]
    n = 0
    for k in range(len(t)):  # time-dependent laws: each row at its own t
        ua, ub, _, _ = ctrl.step(float(t[k]), (float(z[0][k]), float(z[1][k]), float(z[2][k])),
                                 tuple(float(m[k]) for m in mem), scn.control_dt)
        va, vb, _, _ = ctrl.step_batch(float(t[k]), tuple(np.array([c[k]]) for c in z),
                                       tuple(np.array([m[k]]) for m in mem), scn.control_dt)
        n += (ua != np.ravel(va)[0]) or (ub != np.ravel(vb)[0])
    return int(n)


def table(doc: dict) -> str:
    """The Markdown table docs/gym.md shows (tests/test_gym.py checks it is there, as written here)."""
    from ftctrl.tables import markdown_table

    head = ["controller", "task", "episodes", "single != batched", "single != batch of one", "batch of one != batched",
            "single != batched beside a failing mate", "final pose differs", "law: steps that differ"]
    body = [[f"`{r['controller']}`", f"`{r['task']}`", r["episodes"], r["single_vs_batch"], r["single_vs_alone"],
             r["alone_vs_batch"], "n/a" if r["single_vs_failing"] is None else r["single_vs_failing"], r["final_differs"],
             r["law_steps"]] for r in doc["rows"]]
    return markdown_table(head, body)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--episodes", type=int, default=4)
    ap.add_argument("--controllers", default="aicardi1995/robot,anftsmc/bench_tuned")
    args = ap.parse_args()
    s = suite.load("default")
    tasks = TASKS[:2] if args.quick else TASKS
    rows = []
    for ctrl in args.controllers.split(","):
        for name in tasks:
            task = next(t for t in s.tasks if t.name == name)
            spec = bench_run.controller_spec(ctrl)
            base, _ = bench_run.task_base(s, task, spec)
            extra = {"duration": 3.0} if args.quick else {}
            _, runnable, _, _ = bench_run.plan_task(s, task, spec, "dev", None)  # the controller's domain
            scns = [bench_run.episode_scenario(s, task, base, {**ov, **extra}) for _, ov in runnable[: args.episodes]]
            ics = [(c.initial.x, c.initial.y, c.initial.theta) for c in scns]
            plant = task.plant
            together = runner.run_batch_metrics(scns[0], plant, ics, members=scns, nthread=1)
            push = [{"type": "step", "amplitude": 1e8, "start": scns[0].duration / 3.0}]
            mate = bench_run.episode_scenario(s, task, base, {**runnable[0][1], **extra, "disturbance.D0": push})
            beside = runner.run_batch_metrics(scns[0], plant, [*ics, ics[0]], members=[*scns, mate], nthread=1)
            pushed_off = beside[-1]["failure"] is not None  # (not on the default suite's robot tasks)
            row = {"controller": ctrl, "task": name, "episodes": len(scns), "single_vs_batch": 0, "single_vs_alone": 0,
                   "alone_vs_batch": 0, "single_vs_failing": 0, "final_differs": 0, "law_steps": 0}
            for i, scn in enumerate(scns):
                one = runner.run(scn)[0]
                alone = runner.run_batch_metrics(scn, plant, [ics[i]], members=[scn], nthread=1)[0]
                m1, ma, mb = one.metrics, alone["metrics"], together[i]["metrics"]
                row["single_vs_batch"] += not _same(m1, mb)
                row["single_vs_alone"] += not _same(m1, ma)
                row["alone_vs_batch"] += not _same(ma, mb)
                if pushed_off:
                    row["single_vs_failing"] += not _same(m1, beside[i]["metrics"])
                row["final_differs"] += any(one.trajectory.final[k] != together[i]["final"][k] for k in ("x", "y", "theta"))
                row["law_steps"] += _law_steps(scn, one.trajectory)
            if not pushed_off:
                row["single_vs_failing"] = None
            rows.append(row)
            print(" ".join(f"{k}={v}" for k, v in row.items()), flush=True)
    doc = {"what": __doc__.splitlines()[0], "quick": args.quick, "keys_compared": KEYS, "rows": rows,
           "numpy": np.__version__}
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    print(table(doc))
    print(f"wrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
