"""Closed-loop physics speed against MuJoCo's own stepping speed, on the same machine in one run.

Measures, for the bundled scene (models/warehouse_amr/scene.xml, 1 ms timestep):

- raw ``mj_step``: one Python call per step, and ``mj_step(nstep=12000)`` in one call;
- the closed loop of ``ftctrl`` (controller + inverse map + force disturbance + recording +
  feedback), ``runner.run_on`` on a 12 s run at control_dt = 1 ms (one physics step per
  control step), without and with the paper's disturbance (case 1) and with odometry feedback;
- batched, at nsim 256, 1024 and 2048 on all CPUs, against threads x raw single-thread ``mj_step``
  (the issue's reference) measured in the same block: ``mujoco.batch.Batch.step`` alone, one
  process per CPU each running raw ``mj_step`` at the same time (what the cores give together),
  and the batched closed loop (``MujocoPlantBatch``, controller vectorised over the members,
  metrics streamed) in both thread layouts of ``runner.run_batch_metrics``; and with a
  compiled model per member (``Batch.set_models``) against one shared model;
- end to end: ``ftctrl run`` (``cli.main`` in this process: model build, settling, the run,
  metrics, results written to a temporary directory) of ``physics_low_friction`` on the MuJoCo
  plant for 120 s at control_dt = 2 ms (2 physics steps per control step) and 1 ms (1 step),
  against raw ``mj_step`` measured in the same block (targets: at least 0.6 and 0.5), and the same
  as ``python -m ftctrl`` (the interpreter's start and imports included);
- where the rest goes: a cProfile of one closed-loop run (top functions by own time).

Writes benchmarks/results/physics_speed.json and the section of docs/benchmarks.md.
Run: ``.venv/bin/python benchmarks/physics_speed.py [--quick]``.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import json
import os
import pstats
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import mujoco

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _docs import write_section  # noqa: E402

from ftctrl import cli, runner, scenario  # noqa: E402
from ftctrl.results import versions  # noqa: E402
from ftctrl.tables import markdown_table, text_table  # noqa: E402

SCENE = ROOT / "models" / "warehouse_amr" / "scene.xml"
N = 12000


def _raw(reps, step):
    """Best-of-``reps`` timings of ``step(model, data)`` from a reset robot driving an arc."""
    m = mujoco.MjModel.from_xml_path(str(SCENE))
    d = mujoco.MjData(m)
    times = []
    for _ in range(reps):
        mujoco.mj_resetData(m, d)
        d.ctrl[:] = [8.0, 10.0]
        t0 = time.perf_counter()
        step(m, d)
        times.append(time.perf_counter() - t0)
    return times


def raw_per_call(reps):
    def step(m, d):
        for _ in range(N):
            mujoco.mj_step(m, d)

    return _raw(reps, step)


def raw_nstep(reps):
    return _raw(reps, lambda m, d: mujoco.mj_step(m, d, nstep=N))


def closed_loop(reps, overrides):
    scn = scenario.load(ROOT / "scenarios" / "physics_case1_anftsmc.yaml", ["plant=mujoco", *overrides])
    times, status = [], None
    for _ in range(reps):
        plant = runner.build_plant(scn, "mujoco")  # model build and settling excluded
        t0 = time.perf_counter()
        run = runner.run_on(scn, "mujoco", plant)
        times.append(time.perf_counter() - t0)
        status = run.status
        n = run.trajectory.n_rows
    return times, status, n, plant.n_sub


# end to end: (label, control_dt [s]) of a 120 s physics_low_friction run on the MuJoCo plant
E2E_SECONDS = 120.0
E2E = (("2 physics steps per control step", 2e-3), ("1 physics step per control step", 1e-3))
E2E_TARGETS = {2e-3: 0.6, 1e-3: 0.5}


def end_to_end(control_dt: float, out: str, duration: float = E2E_SECONDS, process: bool = False) -> tuple[float, int]:
    """Wall time of one ``ftctrl run physics_low_friction --plant mujoco`` for ``duration`` s at
    ``control_dt`` (``cli.main`` in this process, stdout discarded; ``process``: ``python -m
    ftctrl`` in a new interpreter, its start and imports included), and its physics steps."""
    argv = ["run", "physics_low_friction", "--plant", "mujoco", "--set", f"duration={duration}", "--set",
            f"control_dt={control_dt}", "--out", out, "--quiet", "--overwrite"]
    t0 = time.perf_counter()
    if process:
        code = subprocess.run([sys.executable, "-m", "ftctrl", *argv], capture_output=True, cwd=ROOT).returncode
    else:
        with contextlib.redirect_stdout(io.StringIO()):
            code = cli.main(argv)
    wall = time.perf_counter() - t0
    if code != 0:
        raise RuntimeError(f"ftctrl {' '.join(argv)} exited {code}")
    return wall, int(round(duration / 1e-3))  # the model's timestep is 1 ms


def end_to_end_block(reps: int, duration: float = E2E_SECONDS) -> list[list]:
    """Raw single-thread ``mj_step`` and the end-to-end runs interleaved rep by rep, best of each."""
    out = tempfile.mkdtemp(prefix="ftctrl-physics-speed-")
    end_to_end(E2E[0][1], out, duration=5.0)  # warm: imports, the model file
    cases = [(dt, False) for _, dt in E2E] + [(dt, True) for _, dt in E2E]
    raw, walls = [], {case: [] for case in cases}
    steps = {}
    for _ in range(reps):
        raw.append(min(raw_per_call(1)))
        for case in cases:
            w, steps[case[0]] = end_to_end(case[0], out, duration, process=case[1])
            walls[case].append(w)
    raw_rate = N / min(raw)
    rows = [["raw mj_step, one call per step (end-to-end block)", "-", N, min(raw), statistics.median(raw), raw_rate, 1.0]]
    # (main() rescales every ratio to the run's fastest raw rate)
    labels = dict((dt, label) for label, dt in E2E)
    for dt, process in cases:
        rate = steps[dt] / min(walls[dt, process])
        how = "python -m ftctrl, the interpreter's start and imports included" if process else "in process"
        what = f"ftctrl run end to end ({how}), {duration:g} s at control_dt = {dt * 1e3:g} ms ({labels[dt]})"
        rows.append([what, "ok", steps[dt], min(walls[dt, process]), statistics.median(walls[dt, process]), rate,
                     rate / raw_rate])
    return rows


def end_to_end_line(rows) -> str:
    parts = []
    e2e = [r for r in rows if r[0].startswith("ftctrl run end to end")]
    extra = min(r[3] for r in e2e if "python -m" in r[0]) - min(r[3] for r in e2e if "(in process)" in r[0])
    for _, dt in E2E:
        key = f"control_dt = {dt * 1e3:g} ms"
        r = next(r for r in rows if r[0].startswith("ftctrl run end to end (in process)") and key in r[0])
        target = E2E_TARGETS[dt]
        verdict = "met" if r[6] >= target else "not met"
        parts.append(f"{r[6]:.3f} at control_dt = {dt * 1e3:g} ms (target >= {target}: **{verdict}**)")
    return ("End to end (`ftctrl run physics_low_friction --plant mujoco --set duration=120`, in process: model build, "
            "settling, the run, metrics and the results written), against the fastest raw single-thread `mj_step` of the run: "
            + "; ".join(parts) + f". The rows with `python -m ftctrl` add the interpreter's start and imports ({extra:.2f} s "
            "more here), which no per-step work wins back.")


def batch_raw(nsim, nthread, nstep=1000):
    """One timing of ``mujoco.batch.Batch.step(nstep=1)`` x ``nstep`` (robots driving arcs)."""
    import mujoco.batch

    m = mujoco.MjModel.from_xml_path(str(SCENE))
    b = mujoco.batch.Batch(m, nsim, nthread=nthread, persistent=nthread != 1)
    b.bind("ctrl")[:] = [8.0, 10.0]
    b.step(nstep=100)
    t0 = time.perf_counter()
    for _ in range(nstep):
        b.step(nstep=1)
    return time.perf_counter() - t0, nsim * nstep


def batch_scenario(duration=1.0):
    return scenario.load(ROOT / "scenarios" / "physics_low_friction.yaml",
                         ["plant=mujoco", f"duration={duration}", "mujoco.friction=1.0"])


def batch_closed_loop(nsim, nthread, split):
    """One timing of ``runner.run_batch_metrics`` (build and settling excluded)."""
    scn = batch_scenario()
    rng = __import__("numpy").random.default_rng(5)
    ics = [(1.0 + 0.5 * rng.uniform(), 0.5 * rng.uniform(-1, 1), 0.2 * rng.uniform(-1, 1)) for _ in range(nsim)]
    plant = runner.make_batch(scn, "mujoco", ics, nthread=nthread, split=split)
    t0 = time.perf_counter()
    out = runner.run_batch_metrics(scn, "mujoco", ics, groups=plant)
    wall = time.perf_counter() - t0
    return wall, nsim * scn.n_steps, all(r["failure"] is None for r in out)


def per_member_models(nsim, nthread, reps=2):
    """The batched closed loop with a compiled model per member (friction and payload drawn per
    member, ``Batch.set_models``) against the same members on one shared model, interleaved;
    returns (shared best, per-member best, per-member build time) [s]."""
    import numpy as np

    rng = np.random.default_rng(6)
    ics = [(1.0 + 0.5 * rng.uniform(), 0.5 * rng.uniform(-1, 1), 0.2 * rng.uniform(-1, 1)) for _ in range(nsim)]
    f = ROOT / "scenarios" / "physics_low_friction.yaml"
    base = scenario.load(f, ["plant=mujoco", "duration=1.0", "mujoco.friction=1.0", "mujoco.payload_mass=5.0"])
    members = [scenario.load(f, ["plant=mujoco", "duration=1.0", f"mujoco.friction={rng.uniform(0.4, 1.0)}",
                                 f"mujoco.payload_mass={rng.uniform(1.0, 20.0)}"]) for _ in range(nsim)]
    shared, own, build = [], [], []
    for _ in range(reps):
        for out, mem in ((shared, None), (own, members)):
            t0 = time.perf_counter()
            plant = runner.make_batch(base, "mujoco", ics, nthread=nthread, members=mem)
            if mem is not None:
                build.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            runner.run_batch_metrics(base, "mujoco", ics, groups=plant, members=mem)
            out.append(time.perf_counter() - t0)
            del plant
    return min(shared), min(own), min(build)


def _raw_rate(_=None):
    """Raw single-thread ``mj_step`` steps/s in this process (for the concurrent-processes row)."""
    return N / min(raw_per_call(1))


def batched_block(nsim, threads, reps, pool):
    """Raw single-thread ``mj_step``, ``threads`` processes running raw ``mj_step`` at the same
    time (what this machine's cores give together), raw ``Batch`` and both batched closed loops,
    interleaved rep by rep (this machine's speed drifts by tens of percent within a minute),
    best of each; ratios against this block's raw best (main() then rescales every batched row
    to the run's fastest raw rate)."""
    t = {"raw": [], "batch": [], "split": [], "one": []}
    conc = []
    ok = {"split": True, "one": True}
    steps = {}
    for _ in range(reps):
        t["raw"].append(min(raw_per_call(1)))
        conc.append(sum(pool.map(_raw_rate, range(threads))))
        t["batch"].append(batch_raw(nsim, threads)[0])
        steps["batch"] = nsim * 1000
        for key, split in (("split", True), ("one", False)):
            w, n, good = batch_closed_loop(nsim, threads, split)
            t[key].append(w)
            steps[key] = n
            ok[key] &= good
    raw_rate = N / min(t["raw"])
    ref = threads * raw_rate
    rows = [["raw mj_step, one call per step (this block)", "-", N, min(t["raw"]), statistics.median(t["raw"]),
             raw_rate, 1.0]]
    rows.append([f"{threads} processes, raw mj_step each, at the same time (the cores' ceiling)", "-", threads * N, None, None,
                 max(conc), max(conc) / ref])
    labels = {
        "batch": f"raw mujoco.batch.Batch.step, nsim {nsim}, {threads} threads",
        "split": f"batched closed loop, nsim {nsim}: {threads} groups in {threads} Python threads (default)",
        "one": f"batched closed loop, nsim {nsim}: one Batch, {threads} C threads (split=False)",
    }
    for key, label in labels.items():
        status = "-" if key == "batch" else ("ok" if ok[key] else "failed")
        rate = steps[key] / min(t[key])
        rows.append([label, status, steps[key], min(t[key]), statistics.median(t[key]), rate, rate / ref])
    return rows


def target_line(rows) -> str:
    """The issue's target (batched closed loop >= 80 % of threads x raw), from the table."""
    split = [r for r in rows if "Python threads (default)" in r[0]]
    ceiling = [r for r in rows if "the cores' ceiling" in r[0]]
    raw_b = [r for r in rows if r[0].startswith("raw mujoco.batch.Batch.step")]
    best = max(split, key=lambda r: r[6])
    verdict = "met" if best[6] >= 0.8 else "not met"
    return (f"Target: batched physics >= 0.8 x (threads x raw single-thread mj_step), the reference being the fastest raw "
            f"single-thread rate measured anywhere in this run (conservative). Best batched closed loop: "
            f"{best[6]:.3f} ({best[0].split(':')[0].replace('batched closed loop, ', '')}): **{verdict}** in this run "
            f"(all sizes, split layout: {', '.join(f'{r[6]:.3f}' for r in split)}). "
            f"For scale, in the same blocks: raw `Batch.step` alone {', '.join(f'{r[6]:.3f}' for r in raw_b)}, and "
            f"independent processes stepping raw at the same time {', '.join(f'{r[6]:.3f}' for r in ceiling)} (nsim 256, "
            "1024, 2048 blocks), the most this VM's cores gave together in each block (it drifts from run to run). "
            "The split layout (default) runs one group's controller while the other group's physics steps (mujoco.batch "
            "releases the GIL); one `Batch` with C threads leaves both cores idle while the controller runs.")


def profile_top(overrides, k=12):
    scn = scenario.load(ROOT / "scenarios" / "physics_case1_anftsmc.yaml", ["plant=mujoco", *overrides])
    plant = runner.build_plant(scn, "mujoco")
    prof = cProfile.Profile()
    prof.enable()
    runner.run_on(scn, "mujoco", plant)
    prof.disable()
    st = pstats.Stats(prof)
    total = sum(v[2] for v in st.stats.values())
    rows = []
    for (fn, line, name), (_, nc, tt, _, _) in sorted(st.stats.items(), key=lambda kv: -kv[1][2])[:k]:
        rows.append([f"{Path(fn).name}:{line} {name}", nc, round(tt, 4), f"{100 * tt / total:.1f} %"])
    return rows, total


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    reps = 2 if args.quick else 5
    t_start = time.perf_counter()
    rows = []
    variants = [
        ("closed loop, case 1 (paper preset, servo_inverse forces)", []),
        ("closed loop, no disturbance", ["disturbance.preset=none"]),
        ("closed loop, odometry feedback", ["mujoco.feedback=odometry"]),
        (
            "closed loop, no disturbance, control_dt = 2 ms (2 physics steps per control step)",
            ["disturbance.preset=none", "control_dt=2.0e-3"],
        ),
    ]
    raw_per_call(2)  # warm-up: the first second of stepping on this machine runs slow
    # interleaved rep by rep (raw, raw nstep, each closed loop), best of each
    raw, rn, loops = [], [], {label: [] for label, _ in variants}
    info = {}
    for _ in range(reps):
        raw += raw_per_call(1)
        rn += raw_nstep(1)
        for label, over in variants:
            times, status, n, n_sub = closed_loop(1, over)
            loops[label] += times
            info[label] = (status, n * n_sub)
    raw_best = min(raw)
    rows.append(["raw mj_step, one call per step", "-", N, raw_best, statistics.median(raw), N / raw_best, 1.0])
    rows.append(["raw mj_step(nstep=12000)", "-", N, min(rn), statistics.median(rn), N / min(rn), raw_best / min(rn)])
    for label, _ in variants:
        status, phys_steps = info[label]
        times = loops[label]
        rows.append([label, status, phys_steps, min(times), statistics.median(times), phys_steps / min(times),
                     (phys_steps / min(times)) / (N / raw_best)])
    rows.extend(end_to_end_block(max(2, reps - 2)))
    threads = os.cpu_count() or 1
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=threads) as pool:
        list(pool.map(_raw_rate, range(threads)))  # warm the workers
        for nsim in (256, 1024, 2048):
            rows.extend(batched_block(nsim, threads, max(2, reps - 2), pool))
        w_shared, w_own, w_build = per_member_models(1024, threads)
        for label, w in (("one shared model (friction 1, payload 5 kg)", w_shared),
                         (f"a model per member (friction, payload drawn; build {w_build:.1f} s excluded)", w_own)):
            rows.append([f"batched closed loop, nsim 1024, {label}", "-", 1024 * 1000, w, None, 1024 * 1000 / w, None])
    # one reference for every batched row, the conservative one: the fastest raw single-thread
    # mj_step rate measured anywhere in this run (a block whose raw rep ran slow would inflate
    # its ratios)
    first = next(i for i, r in enumerate(rows) if "(this block)" in r[0])
    raw_ref = max(r[5] for r in rows if r[0].startswith("raw mj_step, one call per step"))
    for i, r in enumerate(rows):
        single = i < first or "(this block)" in r[0]
        r[6] = r[5] / (raw_ref if single else threads * raw_ref)
    prof_rows, prof_total = profile_top([])
    wall = time.perf_counter() - t_start
    headers = [
        "what",
        "run status",
        "physics steps",
        "best [s]",
        "median [s]",
        "physics steps/s (best)",
        "speed / fastest raw per-call of the run (batched rows: / threads x that)",
    ]
    print(text_table(headers, rows))
    print()
    print(f"cProfile of one closed-loop run (total own time {prof_total:.3f} s, profiler overhead included):")
    print(text_table(["function", "calls", "own time [s]", "share"], prof_rows))
    out = {
        "command": "python benchmarks/physics_speed.py" + (" --quick" if args.quick else ""),
        "timestamp": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "cpu_count": os.cpu_count(),
        "versions": versions(),
        "rows": [dict(zip(headers, r)) for r in rows],
        "profile": [dict(zip(["function", "calls", "own time [s]", "share"], r)) for r in prof_rows],
        "wall_s": wall,
    }
    res = ROOT / "benchmarks" / "results"
    res.mkdir(parents=True, exist_ok=True)
    (res / "physics_speed.json").write_text(json.dumps(out, indent=2) + "\n")
    doc = [
        "# Physics speed",
        "",
        "<!-- Generated by benchmarks/physics_speed.py: do not edit by hand, rerun the script. -->",
        "",
        f"Command: `{out['command']}` (from the repository root). Run at {out['timestamp']}, "
        f"{os.cpu_count()} CPUs, mujoco {out['versions']['mujoco']}, total {wall:.1f} s.",
        "",
        "Scene: models/warehouse_amr/scene.xml, 1 ms timestep, 12 s (12,000 steps); closed loop at control_dt = 1 ms, "
        "so one physics step per control step (the worst case for Python overhead). Model build and settling excluded, "
        "except in the end-to-end rows (`ftctrl run` of a 120 s scenario: all a user waits for but the interpreter's start).",
        "",
        markdown_table(headers, rows),
        "",
        target_line(rows),
        "",
        end_to_end_line(rows),
        "",
        "Where the closed loop's time goes (cProfile, own time, top functions):",
        "",
        markdown_table(["function", "calls", "own time [s]", "share"], prof_rows),
        "",
    ]
    write_section("physics_speed", "\n".join(doc).replace("# ", "## ", 1))
    print(f"\nwrote benchmarks/results/physics_speed.json and docs/benchmarks.md ({wall:.1f} s)")


if __name__ == "__main__":
    main()
