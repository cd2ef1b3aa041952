"""Policies for ``ftctrl.gym``: any callable from an observation to an action, loaded from
``MODULE:CALLABLE`` or ``FILE.py:CALLABLE`` (``ftctrl bench run --policy``), and a built-in
controller driven as a policy (:class:`ControllerPolicy`).

A policy is called with each observation (``(x, y, theta)``, float64) and returns ``(v, omega)``.
An object with a ``reset()`` method is reset before every episode (a policy with memory).
"""

from __future__ import annotations

import importlib

import numpy as np

from .. import plugins as plugins_mod
from ..config import ConfigError


def load_policy(spec: str):
    """``(policy, record)`` for ``MODULE:CALLABLE`` or ``FILE.py:CALLABLE``; the record (for
    ``bench.json``) holds the spec, the module, its file and the file's SHA-256. A bad spec is a
    one-line :class:`ConfigError` naming ``--policy``."""
    where, sep, attr = spec.rpartition(":")
    if not sep or not where or not attr:
        raise ConfigError("--policy", "MODULE:CALLABLE or FILE.py:CALLABLE", spec, source="command line")
    key = plugins_mod.normalize(where)
    try:
        if plugins_mod.is_file_spec(where):
            from pathlib import Path

            path = Path(key)
            if not path.is_file():
                raise ConfigError(f"--policy {spec}", f"!{'not a file' if path.exists() else 'no such file'} ({path})",
                                  source="command line")
            module = plugins_mod._import_file(path)
        else:
            module = importlib.import_module(where)
    except ConfigError:
        raise
    except (Exception, SystemExit) as err:
        raise ConfigError(f"--policy {spec}", f"!failed to import ({plugins_mod._reason(err)})",
                          source="command line") from None
    obj = module
    for part in attr.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            raise ConfigError(f"--policy {spec}", f"!{module.__name__} has no {attr!r}", source="command line")
    if not callable(obj):
        raise ConfigError(f"--policy {spec}", f"!{attr} is not callable (an observation -> action function)",
                          source="command line")
    rec = plugins_mod._file_record(module)
    return obj, {"spec": key + ":" + attr, "callable": attr, **rec}


class ControllerPolicy:
    """A built-in unicycle controller (``NAME[/PRESET]``) as a policy on an env: at each
    ``reset()`` it builds the controller the bench builds for the env's episode (the episode's
    scenario with that controller section), then steps it at t = k control_dt on each observation.
    Only unicycle controllers: their output is the env's action as it is."""

    def __init__(self, env, controller: str):
        from ..bench.run import controller_spec

        self.env = env.unwrapped
        self.spec = controller_spec(controller)
        from .. import controllers

        if controllers.get(self.spec["name"]).coordinates != "unicycle":
            raise ValueError(f"{self.spec['name']} is a chained-form law: its (u0, u1) are not the env's (v, omega)")
        self.controller = None

    def reset(self):
        from ..bench import run as bench_run

        e = self.env
        b = e.episodes
        ep = e.ep if hasattr(e, "ep") else e.eps[0]  # a vector env: its members share the task's controller
        scn = bench_run.episode_scenario(b.suite, b.task, b.base, {**b.common, "controller": dict(self.spec),
                                                                   **ep.overrides()})
        self.controller = scn.controller.build()
        self.memory = self.controller.initial_memory()
        self.dt = scn.control_dt
        self.k = 0

    def __call__(self, obs):
        obs = np.asarray(obs, dtype=np.float64)
        t = self.k * self.dt
        self.k += 1
        if obs.ndim == 2:  # a vector env's (N, 3) observations: the batched law, as the bench's batched loop runs it
            if self.k == 1:
                self.memory = tuple(np.full(obs.shape[0], m, dtype=float) for m in self.memory)
            u0, u1, self.memory, _ = self.controller.step_batch(t, (obs[:, 0], obs[:, 1], obs[:, 2]), self.memory, self.dt)
            n = obs.shape[0]
            return np.stack([np.broadcast_to(u0, (n,)), np.broadcast_to(u1, (n,))], axis=1).astype(np.float64)
        z = (float(obs[0]), float(obs[1]), float(obs[2]))
        u0, u1, self.memory, _ = self.controller.step(t, z, self.memory, self.dt)
        return np.array([u0, u1], dtype=np.float64)


def rollout(env, policy, seed: int | None = None, options: dict | None = None) -> tuple[dict | None, dict]:
    """One episode of ``policy`` on ``env`` from ``reset(seed=seed)``: (the bench record of the
    episode or None when it ended as an early success, a summary: steps, return)."""
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(policy, "reset"):
        policy.reset()
    total, n = 0.0, 0
    while True:
        obs, r, terminated, truncated, info = env.step(policy(obs))
        total += r
        n += 1
        if terminated or truncated:
            return info.get("bench"), {"steps": n, "return": total}
