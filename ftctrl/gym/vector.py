"""``ftctrl/Stabilize-v0`` as a vector environment on the batched MuJoCo plant (``mujoco.batch``).

``gymnasium.make_vec("ftctrl/Stabilize-v0", num_envs=N, vectorization_mode="vector_entry_point",
task=...)`` gives :class:`StabilizeVectorEnv`: N episodes of one MuJoCo task stepped together by
:class:`ftctrl.plants.mujoco.batch.MujocoPlantBatch` (the plant ``ftctrl bench`` runs its MuJoCo
tasks on), one ``mujoco.batch.Batch`` with ``nthread`` C threads. Spaces, reward and the per-step
terms are :class:`~ftctrl.gym.env.StabilizeEnv`'s, batched.

The members start and end together (``autoreset_mode`` DISABLED): every episode of a task has the
same horizon, and the batch is rebuilt for the next N episodes by ``reset()``. A member that fails
is parked by the plant: it reports ``terminated`` from then on, with reward 0 and its last
observation, until the horizon; ``reset`` with a partial ``reset_mask`` is refused.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from .. import plants, runner
from ..loop import state_map
from ..plants.base import Failure
from .env import EpisodeBuilder


def tolerance_array(x: np.ndarray, upper: float, margin: float, value_at_margin: float = 0.1) -> np.ndarray:
    """:func:`ftctrl.bench.scores.tolerance` with bounds [0, upper] on an array (0 where not finite)."""
    c = -math.log(value_at_margin) / (margin * margin)  # exp(-0.5 (d scale)^2) with d = (x - upper) / margin
    d = np.maximum(x - upper, 0.0)
    out = np.exp(-c * d * d)
    return out if np.isfinite(x).all() else np.where(np.isfinite(x), out, 0.0)


class StabilizeVectorEnv(VectorEnv):
    """N episodes of one MuJoCo task on one batched plant (module docstring)."""

    metadata = {"autoreset_mode": AutoresetMode.DISABLED, "render_modes": []}

    def __init__(self, num_envs: int = 8, task: str = "robot_clean", suite="default", nthread: int = 0, **kwargs):
        if kwargs.get("render_mode") is not None:
            raise ValueError("the vector env does not render (use the single env, render_mode='rgb_array')")
        self.episodes = b = EpisodeBuilder(task, suite)
        if b.task.plant != "mujoco":
            raise ValueError(f"task {task!r} runs on the {b.task.plant} plant; the vector env is for MuJoCo tasks")
        self.task = b.task
        self.num_envs = int(num_envs)
        self.nthread = int(nthread)
        self.dt = b.dt
        _, scn = b.episode(b.suite.spec.dev_seeds[0])
        v, w = b.action_bounds(scn)
        self.single_action_space = spaces.Box(np.array([-v, -w]), np.array([v, w]), dtype=np.float64)
        lim = scn.failure.state_limit
        self.single_observation_space = spaces.Box(-lim, lim, shape=(3,), dtype=np.float64)
        self.action_space = spaces.Box(np.tile([-v, -w], (self.num_envs, 1)), np.tile([v, w], (self.num_envs, 1)),
                                       dtype=np.float64)
        self.observation_space = spaces.Box(-lim, lim, shape=(self.num_envs, 3), dtype=np.float64)
        self.n_steps = scn.n_steps
        self.margin = self.task.start.radius[1]
        self.plant = None

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        mask = (options or {}).get("reset_mask")
        if mask is not None and not np.all(mask):
            raise ValueError("the batch resets all its members together (every episode has the task's horizon)")
        if isinstance(seed, int):
            self._np_random, _ = __import__("gymnasium").utils.seeding.np_random(seed)
            seeds = [seed + i for i in range(self.num_envs)]
        elif seed is not None:
            seeds = [int(s) for s in seed]
        else:
            seeds = [int(self.np_random.integers(0, 2**31 - 1)) for _ in range(self.num_envs)]
        b = self.episodes
        eps, members = zip(*(b.episode(s) for s in seeds))
        scn = members[0]
        initials = [(e.x, e.y, e.theta) for e in eps]
        dists = runner.disturbances(scn, list(members), len(initials))
        (self.plant,) = plants.get("mujoco").build_batch(scn, initials, dists, members=list(members), coordinates="unicycle",
                                                          nthread=self.nthread, split=False)
        self._feed = state_map(self.plant.state_coordinates, "unicycle")
        z = self.plant.reset()
        self._z = np.stack(self._feed(z) if self._feed else z, axis=1)
        self._ones = np.ones(self.num_envs, dtype=bool)
        self.seeds, self.eps = seeds, eps
        self._alive = np.ones(self.num_envs, dtype=bool)
        self.failures: list[Failure | None] = [None] * self.num_envs
        self._k = 0
        return self._z.copy(), {"seed": np.array(seeds), "_seed": np.ones(self.num_envs, dtype=bool)}

    def step(self, actions):
        if self.plant is None or self._k >= self.n_steps:
            raise RuntimeError("call reset() (the batch's episodes have ended)")
        a = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 2)
        k = self._k
        alive = self._alive
        z, failed_now = self.plant.step(k, a[:, 0].copy(), a[:, 1].copy(), alive)
        if self._feed is not None:
            z = self._feed(z)
        if failed_now.any():
            for i in np.flatnonzero(failed_now):
                reason, state = self.plant.failure_state(i)
                self.failures[i] = Failure(reason, (k + 1) * self.dt, state)
            alive = self._alive = alive & ~failed_now
            for j in range(3):  # a parked member keeps its last observation
                self._z[:, j] = np.where(alive, z[j], self._z[:, j])
        else:
            for j in range(3):
                self._z[:, j] = z[j]
        self._k = k + 1
        x, y, th = self.plant.metric_values()  # the true pose after the step (theta from atan2: in (-pi, pi])
        e = np.maximum(np.maximum(np.abs(x), np.abs(y)), np.abs(th))
        reward = tolerance_array(e, self.task.tolerance, self.margin)
        if not alive.all():
            reward = np.where(alive, reward, 0.0)
        terminated = ~alive
        truncated = alive if self._k >= self.n_steps else np.zeros(self.num_envs, dtype=bool)
        info = {"error": e, "_error": self._ones, "within_tolerance": e <= self.task.tolerance,
                "_within_tolerance": self._ones}
        return self._z.copy(), reward, terminated, truncated, info

    def close_extras(self, **kwargs):
        self.plant = None
