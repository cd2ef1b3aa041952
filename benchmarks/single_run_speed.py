"""The speed of a single run and of the batched ideal plant, each as a ratio measured in one run.

Two comparisons (issue 22, section 3), every pair of sides interleaved rep by rep, best of
``--reps`` (3):

1. ``ftctrl run`` end to end against raw ``mj_step`` of the same scene while the robot drives.
   The run: ``cli.main(["run", SCENARIO, "--plant", "mujoco", ...])`` in this process (model
   build, settling, the run, metrics and result files written to a temporary ``--out``, no
   recording; the interpreter's start and imports excluded), for 60 s at control_dt = 2 ms (2
   physics steps per control step) and 1 ms (1 step). The paper preset (physics_case1_anftsmc)
   fails at the tan(theta) singularity after 9-15 s, so the main scenario is the Aicardi 1995
   baseline started 89 m from the goal (``initial.x = 80, initial.y = 40``), whose robot drives at
   its wheel-speed limit for about 50 s of the 60. Raw: ``mj_step(model, data)`` once per physics
   step (the same number of steps) on the run's own compiled model, ``ctrl`` held at the run's
   median driving wheel commands (``|wheel_cmd| > 1 rad/s``), from a reset and a 0.5 s settle.
   Also physics_case1_anftsmc itself (paper preset, case 1 wrench on the chassis), over the steps it
   runs before its failure, raw ``mj_step`` over the same number of steps.
2. The batched ideal plant (chained form (9), ANFTSMC paper gains, case 1 disturbance, 1,000
   members from random initial poses, 6 s at control_dt 1 ms: past the switch at T1 = 4 s):
   ``loop._batch_loop`` (controller ``step_batch``, ``IdealPlantBatch.step``, the row buffer, no
   metrics) and ``runner.run_ideal_batch_metrics`` (metrics streamed) against a numba-compiled
   per-member loop of the same law (here, written out in this file: a reference, not a second
   definition in the package) over the same steps with the same sampled disturbance. The numba
   loop's final states are compared with the numpy path's (``max |dz|``, after 6 s and after 3 s, before the
   switch: after T1 the sign() terms chatter and amplify rounding differences). Compile time excluded.
   ``numpy`` and ``metrics`` run with the law compiled (``ftctrl.compiled.batch``, ``FTCTRL_COMPILED=1``),
   ``numpy_python`` and ``metrics_python`` with the ARRAY law (``controller.step_batch``, ``=0``),
   interleaved; the first, untimed run compiles the law (or loads it from ftctrl's cache: ``compile_s``),
   and ``paths_equal`` says both gave the same final states and rows.

The run is measured on both per-step paths, interleaved: the compiled one (``ftctrl.compiled``,
the default where numba is installed; ``ratio``) and the Python one (``FTCTRL_COMPILED=0``;
``ratio_python``). The compile (or the load from ftctrl's cache) happens in the first, untimed run
of each case, and is reported (``compile_s``, ``compile_from``: cold, cache, or process for a module an earlier case loaded).

Every comparison is also given in CPU time (``time.process_time``: on a busy machine the wall
clock also counts the waits for a core), and the end-to-end one as the median of the per-rep
ratios (raw and run measured back to back) beside the ratio of the best times.

A "before" is measured by running this file from the older checkout (it imports the ftctrl beside
it) with ``--label before --results`` this checkout's results file.

Run: ``.venv/bin/python benchmarks/single_run_speed.py [--reps 3] [--label before] [--profile]``
(numba optional: ``pip install numba``). Prints a table and writes
benchmarks/results/single_run_speed.json (rows of every ``--label`` kept, the newest replacing
its own label's) and its section of docs/benchmarks.md (``render``; ``--render`` rewrites only the
section). ``--profile`` prints a cProfile of one 12 s run at 1:1 and of the batched loop;
``--only e2e|batch`` measures one comparison.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import json
import math
import os
import pstats
import statistics
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _docs import write_section  # noqa: E402

from ftctrl import cli, compiled, controllers, loop, runner, scenario  # noqa: E402
from ftctrl.disturbances import PRESETS  # noqa: E402
from ftctrl.plants.ideal import IdealPlantBatch  # noqa: E402
from ftctrl.resources import bundled_scenarios  # noqa: E402
from ftctrl.results import versions  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "single_run_speed.json"
DURATION = 60.0
DRIVE = ("baseline_aicardi1995", ("initial.x=80", "initial.y=40"))
PAPER = ("physics_case1_anftsmc", ())
RATIOS = ((2e-3, 2), (1e-3, 1))  # control_dt, physics steps per control step (the model's 1 ms timestep)
TARGETS = {2: 0.6, 1: 0.5}
BATCH_TARGET = 0.5  # the batched ideal plant with its metrics against the numba loop
BATCH, BATCH_STEPS, BATCH_DT = 1000, 6000, 1e-3


# --- 1. end to end against raw mj_step -------------------------------------------------------------
def _sets(name, extra, dt):
    return [f"duration={DURATION}", f"control_dt={dt}", *extra]


@contextlib.contextmanager
def per_step_path(python: bool):
    """The Python per-step path (``FTCTRL_COMPILED=0``) or the compiled one (``=1``) inside."""
    old = os.environ.get(compiled.ENV)
    os.environ[compiled.ENV] = "0" if python else "1"
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(compiled.ENV, None)
        else:
            os.environ[compiled.ENV] = old


def e2e(name, extra, dt, out, python=False):
    """Wall time of ``ftctrl run`` (in process), its exit code and the physics steps it ran."""
    argv = ["run", name, "--plant", "mujoco", "--out", out, "--quiet", "--overwrite"]
    for s in _sets(name, extra, dt):
        argv += ["--set", s]
    t0, c0 = time.perf_counter(), time.process_time()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()), per_step_path(python):
        code = cli.main(argv)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return wall, cpu, code


def run_facts(name, extra, dt):
    """One run through the library: rows run, failure, the median driving wheel commands, the
    model (the run's own, built from the scenario), the share of rows with the robot driving, and
    the compiled path's compile (or cache load) time: this run is its first in the process."""
    scn = scenario.load(bundled_scenarios()[name], ["plant=mujoco", *_sets(name, extra, dt)])
    plant = runner.build_plant(scn, "mujoco")
    seen = dict(compiled.stats["compile_s"])
    cached = compiled.cache_dir().exists() and any(compiled.cache_dir().glob("__pycache__/*.nbi"))
    with per_step_path(False):
        run = runner.run_on(scn, "mujoco", plant)
    new = {k: v for k, v in compiled.stats["compile_s"].items() if k not in seen}
    c = run.trajectory.columns
    wl, wr = c["wheel_cmd_l"], c["wheel_cmd_r"]
    driving = (np.abs(wl) > 1.0) | (np.abs(wr) > 1.0)
    ctrl = (float(np.median(wl[driving])), float(np.median(wr[driving]))) if driving.any() else (8.0, 10.0)
    fail = run.trajectory.failure
    return {"rows": run.trajectory.n_rows, "n_sub": plant.n_sub, "failed_at": None if fail is None else fail.t,
            "driving_share": float(driving.mean()), "ctrl": ctrl, "model": plant.model,
            "compiled": isinstance(plant._rows, np.ndarray), "compile_s": sum(new.values()) if new else None,
            # where the compiled module came from: compiled now, ftctrl's cache, or an earlier case of this run
            "compile_from": ("cache" if cached else "cold") if new else ("process" if isinstance(plant._rows, np.ndarray)
                                                                         else None)}


def raw_mj_step(model, ctrl, n):
    d = mujoco.MjData(model)
    mujoco.mj_resetData(model, d)
    mujoco.mj_step(model, d, nstep=int(round(0.5 / model.opt.timestep)))  # settle on the wheels
    d.ctrl[:2] = ctrl
    step = mujoco.mj_step
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n):
        step(model, d)
    return time.perf_counter() - t0, time.process_time() - c0


def end_to_end_rows(reps):
    rows = []
    cases = [(DRIVE, dt, n) for dt, n in RATIOS] + [(PAPER, dt, n) for dt, n in RATIOS]
    facts = {c: run_facts(c[0][0], c[0][1], c[1]) for c in cases}
    times = {c: {"raw": [], "run": [], "raw_cpu": [], "run_cpu": [], "py": [], "py_cpu": []} for c in cases}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(reps):
            for c in cases:  # interleaved: raw, run, raw, run ...
                (name, extra), dt, n_sub = c
                f = facts[c]
                wall, cpu = raw_mj_step(f["model"], f["ctrl"], f["rows"] * f["n_sub"])
                times[c]["raw"].append(wall)
                times[c]["raw_cpu"].append(cpu)
                wall, cpu, code = e2e(name, extra, dt, os.path.join(tmp, "o"))
                times[c]["run"].append(wall)
                times[c]["run_cpu"].append(cpu)
                f["exit"] = code
                wall, cpu, code = e2e(name, extra, dt, os.path.join(tmp, "o"), python=True)  # the Python per-step path
                times[c]["py"].append(wall)
                times[c]["py_cpu"].append(cpu)
                assert code == f["exit"]
    for c in cases:
        (name, extra), dt, n_sub = c
        f, t = facts[c], times[c]
        raw, run = min(t["raw"]), min(t["run"])
        rows.append({"scenario": name, "sets": _sets(name, extra, dt), "control_dt": dt, "physics_steps_per_control": n_sub,
                     "rows": f["rows"], "failed_at": f["failed_at"], "exit": f["exit"], "driving_share": f["driving_share"],
                     "raw_ctrl": list(f["ctrl"]), "raw_s": raw, "run_s": run, "ratio": raw / run,
                     "ratio_cpu": min(t["raw_cpu"]) / min(t["run_cpu"]),
                     "ratio_paired_median": statistics.median(a / b for a, b in zip(t["raw"], t["run"])),
                     "target": TARGETS[n_sub] if (name, extra) == DRIVE else None, "raw_all": t["raw"], "run_all": t["run"],
                     "raw_cpu_all": t["raw_cpu"], "run_cpu_all": t["run_cpu"],
                     # the compiled path (ratio above; compile_s: its first run, excluded) and the Python one
                     "compiled": f["compiled"], "compile_s": f["compile_s"], "compile_from": f["compile_from"],
                     "run_python_s": min(t["py"]), "ratio_python": raw / min(t["py"]),
                     "ratio_python_cpu": min(t["raw_cpu"]) / min(t["py_cpu"]), "run_python_all": t["py"],
                     "run_python_cpu_all": t["py_cpu"]})
    return rows


# --- 2. batched ideal plant against a numba per-member loop ------------------------------------------
def batch_setup():
    rng = np.random.default_rng(7)
    r, p, th = 10 ** rng.uniform(-1, 1, BATCH), rng.uniform(-math.pi, math.pi, BATCH), rng.uniform(-1.2, 1.2, BATCH)
    initial = (r * np.cos(p), r * np.sin(p), th)
    c = controllers.get("anftsmc")()
    dist = PRESETS["case1"]

    def plant():
        return IdealPlantBatch("chained", initial, dist, BATCH_DT, BATCH_STEPS)

    return c, plant, initial


def numpy_batch(c, make):
    p = make()
    z, mem, fails, rows_of = loop._batch_loop(c, p, BATCH_STEPS, loop.BLOCK_ROWS, lambda k0, r, a: None)
    return z, rows_of


def metrics_batch(initial):
    scn = scenario.load(ROOT / "scenarios" / "paper_case1_anftsmc.yaml",
                        [f"duration={BATCH_STEPS * BATCH_DT}", f"control_dt={BATCH_DT}"])
    ics = list(zip(*(v.tolist() for v in initial)))
    return runner.run_ideal_batch_metrics(scn, ics)


def numba_loop():
    """The per-member ANFTSMC + RK4 loop on (9), compiled (None without numba). The same
    expressions as controllers/anftsmc.py, nftsmc.py (sliding_u1, fixed_time_u0) and
    plants/ideal.py (rk4_chained, the failure check), written out for numba."""
    try:
        import numba
    except ImportError:
        return None

    @numba.njit(cache=False, fastmath=False)
    def sgn(x):
        return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)

    @numba.njit(cache=False, fastmath=False)
    def run(z0, z1, z2, da0, da1, dm0, dm1, db0, db1, n, h, gains, z2_max, lim):
        A0, T1, al1, al2, c0, c1, c2, h1, h2, a, b, be1, be2, K2, mu0, mu1, mu2 = gains
        B = z0.shape[0]
        rows = np.full(B, n)
        out = np.empty((3, B))
        for i in range(B):
            x0, x1, x2 = z0[i], z1[i], z2[i]
            e0 = e1 = e2 = 0.0
            for k in range(n):
                t = k * h
                if t <= T1:
                    az1, az2 = abs(x1), abs(x2)
                    sigma = x1 + b * (az1 ** be2 * sgn(x1)) + a * (abs(A0 * x2) ** be1 * sgn(A0 * x2))
                    ueq = -(1.0 / (be1 * a)) * az2 ** (2.0 - be1) * (1.0 + be2 * b * az1 ** (be2 - 1.0)) * sgn(x2)
                    ueq = ueq * abs(A0) ** (1.0 - be1)
                    usw = -h1 * sigma - (e0 + e1 * az1 + e2 * az2 + h2) * sgn(sigma)
                    usw = usw * (1.0 if A0 > 0.0 else -1.0)
                    u1 = usw + ueq
                    u0 = A0
                    kA = abs(A0) ** be1
                    w = abs(sigma) * az2 ** (be1 - 1.0) * kA
                    e0, e1, e2 = e0 + h * mu0 * w, e1 + h * mu1 * w * az1, e2 + h * mu2 * abs(sigma) * az2 ** be1 * kA
                else:
                    u0 = -c0 * (abs(x0) ** al1 * sgn(x0)) - c1 * (abs(x0) ** al2 * sgn(x0)) - c2 * sgn(x0)
                    u1 = -K2 * sgn(x2)
                k1 = u1 + da1[k]
                k2 = u1 + dm1[k]
                h6 = h / 6.0
                y0 = x0 + h6 * (6.0 * u0 + da0[k] + 4.0 * dm0[k] + db0[k])
                y1 = x1 + h6 * u0 * (6.0 * x2 + h * (k1 + 2.0 * k2))
                y2 = x2 + h6 * (k1 + 4.0 * k2 + u1 + db1[k])
                if not (abs(y0) <= lim and abs(y1) <= lim and abs(y2) <= z2_max):
                    rows[i] = k + 1
                    break
                x0, x1, x2 = y0, y1, y2
            out[0, i], out[1, i], out[2, i] = x0, x1, x2
        return out, rows

    return run


def numba_call(fn, c, make):
    p = make()
    g = c.gains
    gains = (g.A0, g.T1, g.alpha1, g.alpha2, g.c0, g.c1, g.c2, g.h1, g.h2, g.a, g.b, g.beta1, g.beta2, g.K2, g.mu0, g.mu1,
             g.mu2)
    assert g.boundary_layer == 0.0 and (g.d0_hat0, g.d1_hat0, g.d2_hat0) == (0.0, 0.0, 0.0)
    z = p.reset()
    d = [np.ascontiguousarray(a) for pair in (p.D_at, p.D_mid, p.D_end) for a in pair]
    return fn(z[0], z[1], z[2], *d, BATCH_STEPS, BATCH_DT, gains, p.z2_max, p.state_limit)


def batch_rows(reps):
    global BATCH_STEPS  # set to 3,000 for the agreement check before T1, then back
    c, make, initial = batch_setup()
    fn = numba_loop()
    if fn is not None:
        numba_call(fn, c, make)  # compile
    seen = dict(compiled.stats["compile_s"])
    cached = compiled.cache_dir().exists() and any(compiled.cache_dir().glob("__pycache__/*.nbi"))
    with per_step_path(False):
        numpy_batch(c, make)  # the compiled law's compile (or load from ftctrl's cache), untimed
    new = {k: v for k, v in compiled.stats["compile_s"].items() if k not in seen}
    # numpy, metrics: the compiled law (FTCTRL_COMPILED=1, the default from 1e7 member-steps where numba is
    # installed); *_python: the ARRAY law (controller.step_batch, FTCTRL_COMPILED=0)
    times = {"numpy": [], "metrics": [], "numpy_python": [], "metrics_python": [], "numba": []}
    cpu = {k: [] for k in times}

    def timed(key, fn_, *args):
        t0, c0 = time.perf_counter(), time.process_time()
        with per_step_path(key.endswith("_python")):
            out = fn_(*args)
        times[key].append(time.perf_counter() - t0)
        cpu[key].append(time.process_time() - c0)
        return out

    for _ in range(reps):
        z_np, rows_np = timed("numpy", numpy_batch, c, make)
        timed("metrics", metrics_batch, initial)
        z_py, rows_py = timed("numpy_python", numpy_batch, c, make)
        timed("metrics_python", metrics_batch, initial)
        if fn is not None:
            z_nb, rows_nb = timed("numba", numba_call, fn, c, make)
    steps = BATCH * BATCH_STEPS
    out = {"members": BATCH, "steps": BATCH_STEPS, "control_dt": BATCH_DT, "state_steps": steps, "times": times,
           "cpu_times": cpu, "compiled_law": bool(new), "compile_s": sum(new.values()) if new else None,
           "compile_from": ("cache" if cached else "cold") if new else None,
           "paths_equal": bool(np.array_equal(rows_np, rows_py)
                               and all(np.asarray(a).tobytes() == np.asarray(b).tobytes() for a, b in zip(z_np, z_py)))}
    for k, v in times.items():
        if v:
            out[f"{k}_s"] = min(v)
            out[f"{k}_state_steps_per_s"] = steps / min(v)
    if fn is not None:
        ok = rows_np == BATCH_STEPS
        out["members_failed"] = int((~ok).sum())
        out["rows_equal"] = bool(np.array_equal(rows_np, rows_nb))
        out["max_abs_dz_final"] = float(max(np.max(np.abs(np.asarray(a)[ok] - b[ok])) for a, b in zip(z_np, z_nb)))
        out["numpy_over_numba"] = out["numba_s"] / out["numpy_s"]
        # the same law before the switch (3 s < T1 = 4 s), where no sign() chattering amplifies rounding
        full, BATCH_STEPS = BATCH_STEPS, 3000
        try:
            (za, _), (zb, _) = numpy_batch(c, make), numba_call(fn, c, make)
        finally:
            BATCH_STEPS = full
        out["max_abs_dz_at_3s"] = float(max(np.max(np.abs(np.asarray(a) - b)) for a, b in zip(za, zb)))
        out["metrics_over_numba"] = out["numba_s"] / out["metrics_s"]
        out["numpy_over_numba_cpu"] = min(cpu["numba"]) / min(cpu["numpy"])
        out["metrics_over_numba_cpu"] = min(cpu["numba"]) / min(cpu["metrics"])
        for k in ("numpy", "metrics"):
            out[f"{k}_python_over_numba"] = out["numba_s"] / out[f"{k}_python_s"]
            out[f"{k}_python_over_numba_cpu"] = min(cpu["numba"]) / min(cpu[f"{k}_python"])
    return out


# --- docs/benchmarks.md ---------------------------------------------------------------------------
def _yes(ok: bool) -> str:
    return "yes" if ok else "no"


def render(record) -> str:
    """The docs section from the results file: every label's ratios, one table for each comparison."""
    runs = record["runs"]
    md = ["## Speed of a single run (issue 22, section 3)", "",
          "Written by `benchmarks/single_run_speed.py` from benchmarks/results/single_run_speed.json (do not edit by "
          "hand). Every ratio is measured within one run of the script, its two sides interleaved rep by rep, best of "
          "the reps; `before` and `after` are two runs (the older checkout's ftctrl, then this one's). wall: ratio of "
          "the best wall times; cpu: of the best CPU times (`time.process_time`, less sensitive to a loaded machine); "
          "paired: median of the per-rep wall ratios.", "",
          "### `ftctrl run` end to end against raw `mj_step` of the same scene, the robot driving", "",
          "In process: model build, settling, the 60 s run, metrics and result files (no recording); raw: `mj_step` "
          "once per physics step, the same number of steps, on the run's compiled model with `ctrl` held at the run's "
          "median driving wheel commands.", "",
          "| label | scenario | physics steps per control step | rows | failed at [s] | raw [s] | run [s] | wall | cpu "
          "| paired | target | met (wall, cpu) |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        for e in r.get("end_to_end", []):
            fa = "-" if e["failed_at"] is None else f"{e['failed_at']:.2f}"
            tg = "-" if e["target"] is None else f"{e['target']:.1f}"
            met = "-" if e["target"] is None else ", ".join(_yes(e[k] >= e["target"]) for k in ("ratio", "ratio_cpu"))
            md.append(f"| {r['label']} | {e['scenario']} | {e['physics_steps_per_control']} | {e['rows']} | {fa} | "
                      f"{e['raw_s']:.3f} | {e['run_s']:.3f} | {e['ratio']:.3f} | {e['ratio_cpu']:.3f} | "
                      f"{e['ratio_paired_median']:.3f} | {tg} | {met} |")
    py = [(r, e) for r in runs for e in r.get("end_to_end", []) if "ratio_python" in e]
    if py:  # (results before the compiled path have one path only)
        md += ["", "The same runs on the Python per-step path (`FTCTRL_COMPILED=0`); the table above is the default "
               "path, compiled (`ftctrl.compiled`) where numba is installed. compile: the first, untimed run's compile "
               "(cold) or load from ftctrl's cache.", "",
               "| label | scenario | physics steps per control step | compiled | compile [s] | Python run [s] | wall | cpu |",
               "|---|---|---|---|---|---|---|---|"]
        for r, e in py:
            cs = ("-" if e["compile_s"] is None else f"{e['compile_s']:.2f}") + (
                f" ({e['compile_from']})" if e.get("compile_from") else "")
            md.append(f"| {r['label']} | {e['scenario']} | {e['physics_steps_per_control']} | {_yes(e['compiled'])} | "
                      f"{cs} | {e['run_python_s']:.3f} | {e['ratio_python']:.3f} | {e['ratio_python_cpu']:.3f} |")
    md += ["", "### The batched ideal plant against a numba per-member loop of the same law", "",
           f"ANFTSMC paper gains on (9), case 1 disturbance, {BATCH:,} members from random initial poses, "
           f"{BATCH_STEPS:,} steps of {BATCH_DT:g} s (past the switch at T1 = 4 s); numpy: `loop._batch_loop` alone; "
           "with metrics: `runner.run_ideal_batch_metrics` (scenario, plant and every metric streamed); numba: the "
           "law and RK4 written out in the script (a reference, not a second definition in the package). "
           f"Target: at least {BATCH_TARGET}.", "",
           "| label | numpy [s] | with metrics [s] | numba [s] | numpy / numba wall | cpu | with metrics / numba wall "
           "| cpu | met with metrics (wall, cpu) | max abs dz, numpy vs numba |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        b = r.get("batched_ideal")
        if b and "numpy_over_numba" in b:
            md.append(f"| {r['label']} | {b['numpy_s']:.3f} | {b['metrics_s']:.3f} | {b['numba_s']:.3f} | "
                      f"{b['numpy_over_numba']:.3f} | {b['numpy_over_numba_cpu']:.3f} | {b['metrics_over_numba']:.3f} | "
                      f"{b['metrics_over_numba_cpu']:.3f} | {_yes(b['metrics_over_numba'] >= BATCH_TARGET)}, "
                      f"{_yes(b['metrics_over_numba_cpu'] >= BATCH_TARGET)} | {b['max_abs_dz_final']:.3g} |")
    py = [(r, r["batched_ideal"]) for r in runs if "numpy_python_over_numba" in r.get("batched_ideal", {})]
    if py:  # (results before the compiled batch law have the ARRAY law only)
        md += ["", "The table above: the law compiled (`ftctrl.compiled.batch`, `FTCTRL_COMPILED=1`); below, the same "
               "loops with the ARRAY law (`controller.step_batch`, `FTCTRL_COMPILED=0`). compile: the first, untimed "
               "run's compile (cold) or load from ftctrl's cache.", "",
               "| label | compiled | compile [s] | numpy [s] | with metrics [s] | numpy / numba wall | cpu "
               "| with metrics / numba wall | cpu | same rows and states |", "|---|---|---|---|---|---|---|---|---|---|"]
        for r, b in py:
            cs = ("-" if b["compile_s"] is None else f"{b['compile_s']:.2f}") + (
                f" ({b['compile_from']})" if b.get("compile_from") else "")
            md.append(f"| {r['label']} | {_yes(b['compiled_law'])} | {cs} | {b['numpy_python_s']:.3f} | "
                      f"{b['metrics_python_s']:.3f} | {b['numpy_python_over_numba']:.3f} | "
                      f"{b['numpy_python_over_numba_cpu']:.3f} | {b['metrics_python_over_numba']:.3f} | "
                      f"{b['metrics_python_over_numba_cpu']:.3f} | {_yes(b['paths_equal'])} |")
    md += ["", "Runs: " + "; ".join(f"{r['label']}: `{r['command']}` at {r['run_at']}, {r['wall_s']:.0f} s, "
                                    f"{r['cpus']} CPUs, ftctrl {r['versions']['ftctrl']}" for r in runs) + "."]
    return "\n".join(md)


# --- profile ----------------------------------------------------------------------------------------
def profile():
    scn = scenario.load(bundled_scenarios()[DRIVE[0]], ["plant=mujoco", "duration=12", "control_dt=0.001", *DRIVE[1]])
    plant = runner.build_plant(scn, "mujoco")
    pr = cProfile.Profile()
    pr.enable()
    runner.run_on(scn, "mujoco", plant)
    pr.disable()
    print("== cProfile: one 12 s MuJoCo run at 1 physics step per control step (run_mujoco, build excluded)")
    pstats.Stats(pr).sort_stats("tottime").print_stats(18)
    c, make, _ = batch_setup()
    pr = cProfile.Profile()
    pr.enable()
    numpy_batch(c, make)
    pr.disable()
    print("== cProfile: the batched ideal loop (1,000 members, 6,000 steps)")
    pstats.Stats(pr).sort_stats("tottime").print_stats(18)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--results", type=Path, default=RESULTS, help="the results file (default: %(default)s)")
    ap.add_argument("--label", default="after", help="names this measurement in the results file (e.g. before)")
    ap.add_argument("--profile", action="store_true", help="print cProfile tables instead of measuring")
    ap.add_argument("--only", choices=("e2e", "batch"), help="measure one comparison only")
    ap.add_argument("--render", action="store_true", help="only rewrite the docs section from the results file")
    args = ap.parse_args()
    if args.profile:
        profile()
        return 0
    if args.render:
        write_section("single_run_speed", render(json.loads(args.results.read_text())))
        return 0
    t_start = time.perf_counter()
    res = {"label": args.label, "reps": args.reps}
    if args.only != "batch":
        res["end_to_end"] = end_to_end_rows(args.reps)
    if args.only != "e2e":
        res["batched_ideal"] = batch_rows(args.reps)
    res.update({"wall_s": time.perf_counter() - t_start, "cpus": os.cpu_count(), "versions": versions(),
                "command": "python benchmarks/single_run_speed.py" + (f" --label {args.label}" if args.label != "after" else "")
                + (f" --reps {args.reps}" if args.reps != 3 else "") + (f" --only {args.only}" if args.only else ""),
                "run_at": datetime.now(timezone.utc).isoformat(timespec="seconds")})
    print(f"{'scenario':<24} {'ctrl_dt':>7} {'phys/ctrl':>9} {'rows':>6} {'failed at':>9} {'drive':>5} {'raw [s]':>7} "
          f"{'run [s]':>7} {'raw/run':>7} {'cpu':>6} {'paired':>6} {'target':>6}")
    for r in res.get("end_to_end", []):
        fa = "-" if r["failed_at"] is None else f"{r['failed_at']:.2f}"
        tg = "-" if r["target"] is None else f"{r['target']:.1f}"
        print(f"{r['scenario']:<24} {r['control_dt']:>7g} {r['physics_steps_per_control']:>9d} {r['rows']:>6d} {fa:>9} "
              f"{r['driving_share']:>5.2f} {r['raw_s']:>7.3f} {r['run_s']:>7.3f} {r['ratio']:>7.3f} {r['ratio_cpu']:>6.3f} "
              f"{r['ratio_paired_median']:>6.3f} {tg:>6}")
        if "ratio_python" in r:
            cs = "-" if r["compile_s"] is None else f"{r['compile_s']:.2f} s"
            cs += f" ({r['compile_from']})" if r["compile_from"] else ""
            print(f"{'':<24} compiled path: {r['compiled']}, compile {cs}; Python path: run {r['run_python_s']:.3f} s, "
                  f"raw/run {r['ratio_python']:.3f}, cpu {r['ratio_python_cpu']:.3f}")
    b = res.get("batched_ideal")
    if b:
        print(f"batched ideal, {b['members']} members x {b['steps']} steps:")
        for k in ("numpy", "metrics", "numpy_python", "metrics_python", "numba"):
            if f"{k}_s" in b:
                print(f"  {k:<8} {b[k + '_s']:.3f} s  {b[k + '_state_steps_per_s'] / 1e6:.2f} M state-steps/s")
        if "numpy_over_numba" in b:
            print(f"  numpy loop / numba: {b['numpy_over_numba']:.3f}; with metrics / numba: {b['metrics_over_numba']:.3f}; "
                  f"max |dz| final {b['max_abs_dz_final']:.3g} (at 3 s, before T1: {b['max_abs_dz_at_3s']:.3g}), rows equal "
                  f"{b['rows_equal']}, failed {b['members_failed']}")
            print(f"  in CPU time: numpy loop / numba {b['numpy_over_numba_cpu']:.3f}; with metrics / numba "
                  f"{b['metrics_over_numba_cpu']:.3f}")
            cs = "-" if b["compile_s"] is None else f"{b['compile_s']:.2f} s ({b['compile_from']})"
            print(f"  compiled law: {b['compiled_law']}, compile {cs}; the ARRAY law (FTCTRL_COMPILED=0): numpy loop / "
                  f"numba {b['numpy_python_over_numba']:.3f} (cpu {b['numpy_python_over_numba_cpu']:.3f}), with metrics / "
                  f"numba {b['metrics_python_over_numba']:.3f} (cpu {b['metrics_python_over_numba_cpu']:.3f}); the same "
                  f"rows and final states: {b['paths_equal']}")
    old = json.loads(args.results.read_text()) if args.results.exists() else {"runs": []}
    old["runs"] = [r for r in old["runs"] if r["label"] != args.label] + [res]
    args.results.write_text(json.dumps(old, indent=1) + "\n")
    write_section("single_run_speed", render(old))  # (the docs beside this file: an older checkout's own)
    print(f"wrote {args.results} ({res['wall_s']:.0f} s) and its section of docs/benchmarks.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
