"""Speed, side by side in one run: ideal plant (single, batched), physics (single, batched)
against raw ``mj_step`` on the same model and thread count, and a peer a user might otherwise
use, scipy's ``solve_ivp`` on the same closed loop.

Rows (12 s runs unless noted; "state-steps" = members x control steps):

- ftctrl ideal single: ``runner.run_ideal`` on paper_case1_anftsmc (control_dt 1e-4);
- ftctrl ideal batched: ``runner.run_ideal_batch_metrics`` with 1,000 members, streamed metrics,
  in one process and split over one process per CPU; and 2,000 members per process (3 s);
- scipy peers on the same closed loop (case 1, ANFTSMC paper gains, chained form): ``solve_ivp``
  RK45 (rtol 1e-3) with the law evaluated continuously over 6 s (past the T1 switch, where the
  sign terms force tiny steps; capped at 60 s of wall time), and ``solve_ivp`` called once per
  1e-4 s hold (the same zero-order hold as ftctrl) over 1 s; reported per simulated second;
- raw ``mj_step`` single thread, and ``mujoco.batch.Batch`` with nsim 1024 on all threads;
- ftctrl physics single (1 ms control = 1 physics step) and batched (nsim 1024, one group per
  thread, 1 s), plant build and settling excluded; the physics rows are measured interleaved rep
  by rep, after a warm-up, best of 3 (functions shared with benchmarks/physics_speed.py).

Run it on an otherwise idle machine: anything else running skews every ratio.

Writes benchmarks/results/speed.json and the ``speed`` section of docs/benchmarks.md.
Run: ``.venv/bin/python benchmarks/speed.py`` (scipy optional: ``pip install scipy``).
"""

from __future__ import annotations

import gc
import json
import math
import os
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _docs import write_section  # noqa: E402

from ftctrl import controllers, runner, scenario  # noqa: E402
from ftctrl.disturbances import PRESETS  # noqa: E402
from ftctrl.mathops import SCALAR  # noqa: E402
from ftctrl.results import versions  # noqa: E402
from ftctrl.tables import markdown_table, text_table  # noqa: E402

SCENE = ROOT / "models" / "warehouse_amr" / "scene.xml"


def best(fn, reps=3):
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        extra = fn()
        out.append(time.perf_counter() - t0)
    return min(out), extra


def scipy_rows(rows, ours_per_sim_s):
    try:
        from scipy.integrate import solve_ivp
    except ImportError:
        rows.append(["scipy solve_ivp (not installed)", "-", "-", "-", "-", "-"])
        return
    c = controllers.get("anftsmc")()
    dist = PRESETS["case1"]
    horizon = 1.0

    def d(t):
        a, b = dist(np.array([t]))
        return a[0], b[0]

    # (a) continuous closed loop: the law at every RHS evaluation (memory frozen at 0: no
    # adaptation), over 6 s so that the switch at T1 = 4 s and its chattering are included;
    # stopped after 60 s of wall time (then the row is a lower bound)
    nfev = [0]
    t_span = 6.0
    cap = 60.0
    start = [0.0]

    class _Cap(Exception):
        pass

    def rhs(t, z):
        nfev[0] += 1
        if nfev[0] % 1000 == 0 and time.perf_counter() - start[0] > cap:
            raise _Cap(t)
        u0, u1, _, _ = c.law(t, z[0], z[1], z[2], (0.0, 0.0, 0.0), 0.0, SCALAR)
        d0, d1 = d(t)
        return (u0 + d0, u0 * z[2], u1 + d1)

    start[0] = time.perf_counter()
    reached = t_span
    try:
        solve_ivp(rhs, (0.0, t_span), [1.0, 1.0, 0.5], method="RK45", rtol=1e-3)
    except _Cap as stop:
        reached = float(stop.args[0])
    wall = time.perf_counter() - start[0]
    label = f"{reached:.2f} s" + (" (stopped at the 60 s cap)" if reached < t_span else "")
    rows.append(["scipy solve_ivp RK45 rtol 1e-3, law inside the RHS", label, f"{nfev[0]:,} RHS evals", wall / reached,
                 None, (wall / reached) / ours_per_sim_s])

    # (b) the same zero-order hold as ftctrl: one solve_ivp per 1e-4 s hold
    dt = 1e-4

    def held(tt, s, u0, u1):
        d0, d1 = d(tt)
        return (u0 + d0, u0 * s[2], u1 + d1)

    def zoh():
        z = np.array([1.0, 1.0, 0.5])
        mem = c.initial_memory()
        for k in range(int(round(horizon / dt))):
            t = k * dt
            u0, u1, mem, _ = c.law(t, z[0], z[1], z[2], mem, dt, SCALAR)
            sol = solve_ivp(held, (t, t + dt), z, method="RK45", rtol=1e-6, args=(u0, u1))
            z = sol.y[:, -1]

    wall, _ = best(zoh, reps=1)
    rows.append(["scipy solve_ivp per 1e-4 s hold (ZOH, as ftctrl)", "1 s", "10,000 holds", wall / horizon, None,
                 (wall / horizon) / ours_per_sim_s])


def _warm(_):
    import ftctrl.runner  # noqa: F401

    return 0


def _batch_chunk(path, ics, overrides=()):
    return len(runner.run_ideal_batch_metrics(scenario.load(path, list(overrides)), ics))


def main():
    t_start = time.perf_counter()
    threads = os.cpu_count() or 1
    rows = []
    scn = scenario.load(ROOT / "scenarios" / "paper_case1_anftsmc.yaml")
    w, _ = best(lambda: runner.run_ideal(scn))
    ours = w / scn.duration
    rows.append(["ftctrl ideal single (run_ideal, metrics included)", "12 s", "120,000 steps", ours, 120000 / w, 1.0])
    rng = np.random.default_rng(1)
    radii, phis, ths = 10 ** rng.uniform(-2, 2, 1000), rng.uniform(-math.pi, math.pi, 1000), rng.uniform(-1.2, 1.2, 1000)
    ics = [(float(r * math.cos(p)), float(r * math.sin(p)), float(t)) for r, p, t in zip(radii, phis, ths)]
    w, _ = best(lambda: runner.run_ideal_batch_metrics(scn, ics[:1000]), reps=1)
    rows.append(["ftctrl ideal batched, 1,000 members, 1 process", "12 s", "120M state-steps", w / scn.duration,
                 1000 * 120000 / w, (w / scn.duration) / ours])

    # physics: raw single-thread mj_step, raw Batch and the batched closed loop interleaved rep by
    # rep after a warm-up (this machine's speed drifts by tens of percent within a minute), best
    # of each; the single closed loop likewise
    import physics_speed as ps

    n = ps.N
    nsim = 1024
    pscn = scenario.load(ROOT / "scenarios" / "physics_low_friction.yaml", ["plant=mujoco", "mujoco.friction=1.0"])
    ps.raw_per_call(2)
    t_raw, t_braw, t_single, t_batch = [], [], [], []
    for _ in range(3):
        t_raw += ps.raw_per_call(1)
        plant = runner.build_plant(pscn, "mujoco")  # build and settling excluded
        t0 = time.perf_counter()
        runner.run_on(pscn, "mujoco", plant)
        t_single.append(time.perf_counter() - t0)
        t_braw.append(ps.batch_raw(nsim, threads)[0])
        w, bsteps, _ = ps.batch_closed_loop(nsim, threads, split=True)
        t_batch.append(w)
        gc.collect()
    w_raw, w_braw = min(t_raw), min(t_braw)
    rows.append(["raw mj_step, 1 thread", "12 s", "12,000 steps", w_raw / 12.0, n / w_raw, None])
    rows.append([f"raw mujoco.batch.Batch, nsim {nsim}, {threads} threads", "1 s", f"{nsim * 1000:,} steps", None,
                 nsim * 1000 / w_braw, None])
    w = min(t_single)
    rows.append(["ftctrl physics single (1 physics step per control step)", "12 s", "12,000 steps", w / 12.0, 12000 / w,
                 None])
    rows.append([f"ftctrl physics batched, nsim {nsim}, {threads} groups in {threads} threads", "1 s", f"{bsteps:,} steps",
                 None, bsteps / min(t_batch), None])
    # the same 1,000 members split over one worker process per CPU (a warm pool: spawn excluded)
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=threads) as pool:
        list(pool.map(_warm, range(threads)))
        chunks = [ics[i::threads] for i in range(threads)]
        t0 = time.perf_counter()
        list(pool.map(_batch_chunk, [str(ROOT / "scenarios" / "paper_case1_anftsmc.yaml")] * threads, chunks))
        w = time.perf_counter() - t0
        rows.append([f"ftctrl ideal batched, 1,000 members, {threads} processes", "12 s", "120M state-steps",
                     w / scn.duration, 1000 * 120000 / w, (w / scn.duration) / ours])
        # larger batches amortise numpy's per-call cost: 2,000 members per process, 3 s horizon
        big = 2000 * threads
        rb, pb, tb = 10 ** rng.uniform(-2, 2, big), rng.uniform(-math.pi, math.pi, big), rng.uniform(-1.2, 1.2, big)
        bics = [(float(r * math.cos(p)), float(r * math.sin(p)), float(t)) for r, p, t in zip(rb, pb, tb)]
        chunks = [bics[i::threads] for i in range(threads)]
        t0 = time.perf_counter()
        list(pool.map(_batch_chunk, [str(ROOT / "scenarios" / "paper_case1_anftsmc.yaml")] * threads, chunks,
                      [["duration=3.0"]] * threads))
        w = time.perf_counter() - t0
        label = f"ftctrl ideal batched, {big:,} members (2,000 per process), {threads} processes"
        rows.append([label, "3 s", f"{big * 30000 / 1e6:.0f}M state-steps", w / 3.0, big * 30000 / w, (w / 3.0) / ours])
    scipy_rows(rows, ours)  # last: importing and running scipy slowed later threaded runs in the same process
    headers = ["what", "horizon", "work", "wall per simulated s [s]", "(state-)steps/s", "wall / ftctrl ideal single"]
    print(text_table(headers, rows))
    phys_single = next(r[4] for r in rows if r[0].startswith("ftctrl physics single"))
    phys_batch = next(r[4] for r in rows if r[0].startswith("ftctrl physics batched"))
    ideal_batch = next(r[4] for r in rows if r[0].startswith("ftctrl ideal batched"))
    ideal_batch_pp = next(r[4] for r in rows if r[0].startswith("ftctrl ideal batched, 1,000") and "processes" in r[0])
    ideal_batch_big = next(r[4] for r in rows if "per process" in r[0])
    ratios = {
        "physics single / raw mj_step": phys_single / (n / w_raw),
        f"physics batched / ({threads} x raw mj_step)": phys_batch / (threads * n / w_raw),
        f"raw Batch / ({threads} x raw mj_step)": (nsim * 1000 / w_braw) / (threads * n / w_raw),
        "ideal batched state-steps/s (1 process), millions": ideal_batch / 1e6,
        f"ideal batched state-steps/s ({threads} processes), millions": ideal_batch_pp / 1e6,
        f"ideal batched state-steps/s ({threads} processes x 2,000 members), millions": ideal_batch_big / 1e6,
    }
    for k, v in ratios.items():
        print(f"{k}: {v:.3f}")
    wall = time.perf_counter() - t_start
    stamp = datetime.now(timezone.utc).isoformat(timespec="seconds")
    out = {"command": "python benchmarks/speed.py", "timestamp": stamp, "cpu_count": threads, "versions": versions(),
           "rows": [dict(zip(headers, r)) for r in rows], "ratios": ratios, "wall_s": wall}
    (ROOT / "benchmarks" / "results").mkdir(parents=True, exist_ok=True)
    (ROOT / "benchmarks" / "results" / "speed.json").write_text(json.dumps(out, indent=2) + "\n")
    md = [f"## speed\n\nCommand: `{out['command']}`; {stamp}; {threads} CPUs; total {wall:.0f} s. The scipy peers run 1 s of "
          "simulated time and are reported per simulated second.\n", markdown_table(headers, rows), "",
          markdown_table(["ratio", "value"], [[k, v] for k, v in ratios.items()])]
    write_section("speed", "\n".join(md))
    print(f"wrote benchmarks/results/speed.json and docs/benchmarks.md ({wall:.0f} s)")


if __name__ == "__main__":
    main()
