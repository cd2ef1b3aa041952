"""Throughput of the vector environment (``ftctrl.gym.vector``) against the batched MuJoCo plant
driven directly, in the same run.

A script, not a test (pytest never collects it). Run from the repository root:

    .venv/bin/python benchmarks/gym_vector.py            # 20 chunks of 50 steps per side and row
    .venv/bin/python benchmarks/gym_vector.py --quick    # 4 chunks

For each batch size N both sides step the same ``robot_clean`` episodes (public seeds 11 ..
11 + N - 1) for the same number of control steps with the same actions (a fixed arc, (v, omega) =
(0.2 m/s, 0.3 rad/s) for every member), on one ``mujoco.batch.Batch`` with one C thread:

- ``direct``: ``MujocoPlantBatch.step`` (what ``ftctrl bench`` runs its MuJoCo tasks on);
- ``vector env``: ``StabilizeVectorEnv.step`` (the plant's step plus the observation, the reward,
  the terminations and the info arrays).

The two sides alternate in chunks of 50 steps (20 chunks each). Each chunk is timed in CPU time of
this process (``time.process_time``: with one C thread, MuJoCo steps in the calling thread), not
wall time: on the shared 2-core machine (load average 8-9 while this was written) wall time mostly
measured the other jobs. Rates are env steps per CPU second (members x 50 / the fastest chunk; the
ratio of the median chunks is recorded too); the ratio is vector env /
direct (the issue's target: at least 0.7). Writes ``benchmarks/results/gym_vector.json``.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import statistics
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import mujoco
import numpy as np

from ftctrl import plants, runner
from ftctrl.gym.vector import StabilizeVectorEnv

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "results" / "gym_vector.json"
ACTION = (0.2, 0.3)


def direct_plant(env: StabilizeVectorEnv, seeds: list[int]):
    """The batched plant of the same episodes, built as the vector env builds it (one C thread)."""
    b = env.episodes
    eps, members = zip(*(b.episode(s) for s in seeds))
    initials = [(e.x, e.y, e.theta) for e in eps]
    dists = runner.disturbances(members[0], list(members), len(initials))
    (plant,) = plants.get("mujoco").build_batch(members[0], initials, dists, members=list(members), coordinates="unicycle",
                                                 nthread=1, split=False)
    plant.reset()
    return plant


def time_direct(plant, k0: int, steps: int) -> float:
    n = plant.batch
    alive = np.ones(n, dtype=bool)
    v, w = np.full(n, ACTION[0]), np.full(n, ACTION[1])
    t0 = time.process_time()
    for k in range(k0, k0 + steps):
        _, failed = plant.step(k, v, w, alive)
        alive &= ~failed
    return time.process_time() - t0


def time_vector(env: StabilizeVectorEnv, steps: int) -> float:
    a = np.tile(ACTION, (env.num_envs, 1))
    t0 = time.process_time()
    for _ in range(steps):
        env.step(a)
    return time.process_time() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    reps = 4 if args.quick else 20
    steps = 50  # per chunk: the two sides alternate chunk by chunk, so that load on the machine hits both alike
    rows = []
    for n in (16, 64, 256):
        env = StabilizeVectorEnv(num_envs=n, task="robot_clean", nthread=1)
        seeds = list(range(11, 11 + n))
        env.reset(seed=seeds)
        plant = direct_plant(env, seeds)
        time_vector(env, 10), time_direct(plant, 0, 10)  # warm-up
        k = 10
        t_d, t_v = [], []
        for _ in range(reps):
            gc.collect()
            t_d.append(time_direct(plant, k, steps))
            t_v.append(time_vector(env, steps))
            k += steps
        md, mv = min(t_d), min(t_v)
        rows.append({"num_envs": n, "steps": steps, "chunks": reps, "direct_best_s": md, "vector_best_s": mv,
                     "direct_steps_per_s": n * steps / md, "vector_steps_per_s": n * steps / mv, "ratio": md / mv,
                     "ratio_of_medians": statistics.median(t_d) / statistics.median(t_v),
                     "direct_all_s": t_d, "vector_all_s": t_v})
        env.close()
    print(f"{'N':>5} {'steps':>6} {'direct [steps/s]':>17} {'vector env [steps/s]':>21} {'ratio':>6}")
    for r in rows:
        print(f"{r['num_envs']:>5} {r['steps']:>6} {r['direct_steps_per_s']:>17,.0f} {r['vector_steps_per_s']:>21,.0f} "
              f"{r['ratio']:>6.2f}")
    doc = {"benchmark": "gym_vector", "command": " ".join([Path(sys.executable).name, *sys.argv]),
           "timestamp": datetime.now(timezone.utc).isoformat(timespec="seconds"), "cpu_count": os.cpu_count(),
           "python": platform.python_version(), "mujoco": mujoco.__version__, "numpy": np.__version__,
           "task": "robot_clean", "action": list(ACTION), "nthread": 1, "chunks": reps, "chunk_steps": steps, "rows": rows,
           "min_ratio": min(r["ratio"] for r in rows)}
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {OUT.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
