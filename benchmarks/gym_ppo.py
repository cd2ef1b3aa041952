"""A short PPO training run on ``ftctrl/Stabilize-v0`` (ideal_clean), scored by the suite.

Not a test, not in CI: a few minutes of stable-baselines3 PPO on CPU, reported as what it is: a
short, untuned training run showing that the environment trains with a maintained RL library and
that the trained policy goes on the board like any other. Run from the repository root (needs
``pip install stable-baselines3``, which pulls torch):

    .venv/bin/python benchmarks/gym_ppo.py --timesteps 20000

The policy decides every ``HOLD`` = 50 control steps (50 ms; the suite's control_dt is 1 ms) and
holds its action in between (:class:`Hold`), with actions scaled from [-1, 1] to the env's box.
The same holding policy is then scored on the dev split of ideal_clean through
:func:`ftctrl.bench.policy.policy_tasks` (the suite's episodes and scores). Writes
``benchmarks/results/gym_ppo.json``.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import gymnasium as gym
import numpy as np

import ftctrl.gym  # noqa: F401
from ftctrl.bench import policy as bench_policy
from ftctrl.bench import suite as suite_mod
from ftctrl.gym import StabilizeEnv

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "results" / "gym_ppo.json"
HOLD = 50
TASK = "ideal_clean"


class Hold(gym.Wrapper):
    """One decision per HOLD control steps, the action in [-1, 1]^2 scaled to the env's box; the
    reward summed over the hold."""

    def __init__(self, env):
        super().__init__(env)
        self.scale = env.action_space.high.copy()
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=np.float64), -1, 1) * self.scale
        total = 0.0
        for _ in range(HOLD):
            obs, r, te, tr, info = self.env.step(a)
            total += r
            if te or tr:
                break
        return obs, total / HOLD, te, tr, info


class HeldPolicy:
    """The trained model as an observation -> action policy for the bench: it decides every HOLD
    steps and holds the action in between (reset before every episode)."""

    def __init__(self, model, scale):
        self.model, self.scale = model, scale
        self.reset()

    def reset(self):
        self.k, self.a = 0, None

    def __call__(self, obs):
        if self.k % HOLD == 0:
            act, _ = self.model.predict(np.asarray(obs, dtype=np.float32), deterministic=True)
            self.a = np.clip(act, -1, 1).astype(np.float64) * self.scale
        self.k += 1
        return self.a


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=20000, help="PPO decisions (each HOLD control steps)")
    args = ap.parse_args(argv)
    import stable_baselines3
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    env = Hold(StabilizeEnv(TASK))
    model = PPO("MlpPolicy", env, seed=0, n_steps=1024, batch_size=256, verbose=0, device="cpu")
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps)
    train_s = time.perf_counter() - t0
    suite = suite_mod.load("default")
    task = next(t for t in suite.tasks if t.name == TASK)
    t0 = time.perf_counter()
    recs = bench_policy.policy_tasks(suite, HeldPolicy(model, env.scale), "dev", None, tasks=[task.name])
    eval_s = time.perf_counter() - t0
    mean = float(np.mean([r["composite"] for r in recs]))
    succ = int(sum(r["success"] for r in recs))
    print(f"PPO ({args.timesteps} decisions = {args.timesteps * HOLD} control steps, {train_s:.0f} s of training): "
          f"{TASK} dev split: {succ}/{len(recs)} settled, mean composite {mean:.3f}")
    doc = {"benchmark": "gym_ppo", "what": "a short, untuned stable-baselines3 PPO run (not a tuned RL result)",
           "command": " ".join([Path(sys.executable).name, *sys.argv]),
           "timestamp": datetime.now(timezone.utc).isoformat(timespec="seconds"), "python": platform.python_version(),
           "stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__, "task": TASK, "hold": HOLD,
           "timesteps": args.timesteps, "control_steps": args.timesteps * HOLD, "train_s": train_s, "eval_s": eval_s,
           "successes": succ, "episodes": len(recs), "composite_mean": mean,
           "episodes_detail": [{k: r[k] for k in ("index", "status", "success", "composite", "final_window_error")}
                               for r in recs]}
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {OUT.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
