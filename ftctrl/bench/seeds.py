"""Episodes of a task: public ``dev`` seeds and held-out ``test`` seeds, and what each seed draws.

- ``dev``: the suite's public list ``dev_seeds``; episode ``i`` of task ``T`` uses the integer
  ``sha256("<version>|<T>|dev|<seed>")[:8]`` (so tasks sharing a seed list draw different states).
- ``test``: episode ``i`` uses ``HMAC-SHA256(salt, "<version>|<T>|<i>")[:8]`` with the salt given at
  evaluation time (``--salt-file``), never stored. The suite publishes ``commitment`` =
  SHA-256(salt); a salt whose hash differs is refused, and results record the commitment. Without
  the salt nobody can compute a test episode, so a leaderboard keeps the test set held out while
  the code is open.

Each episode's integer seeds one ``numpy.random.default_rng``, which draws, in this order: the
distance r, its direction phi (uniform in (-pi, pi]), the heading, then every ``random`` key in
sorted order. The robot starts at (r cos phi, r sin phi, heading), the goal at the origin.
"""

from __future__ import annotations

import hashlib
import hmac
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import ConfigError
from .suite import Suite, Task

SPLITS = ("dev", "test")


@dataclass(frozen=True)
class Episode:
    """One episode: its task, split, index in the split, the start (x, y, theta) [m, m, rad], its
    distance r [m] and the drawn values of the task's ``random`` keys."""

    task: str
    split: str
    index: int
    x: float
    y: float
    theta: float
    r: float
    drawn: dict

    def overrides(self) -> dict:
        return {"initial.x": self.x, "initial.y": self.y, "initial.theta": self.theta, **self.drawn}


def read_salt(path: str | Path | None, suite: Suite) -> bytes:
    """The test salt from ``path`` (its bytes, a trailing newline removed), checked against the
    suite's commitment."""
    if path is None:
        raise ConfigError("--split test", "!needs the held-out salt: pass --salt-file FILE (the maintainers hold it)",
                          source="command line")
    try:
        salt = Path(path).read_bytes().rstrip(b"\n")
    except OSError as err:
        raise ConfigError(f"--salt-file {path}", f"!cannot be read ({err.strerror})", source="command line") from None
    if not salt:
        raise ConfigError(f"--salt-file {path}", "!is empty", source="command line")
    if not suite.spec.commitment:
        raise ConfigError("commitment", "!the suite publishes no commitment, so it has no held-out split",
                          source=suite.source)
    if hashlib.sha256(salt).hexdigest() != suite.spec.commitment:
        raise ConfigError(f"--salt-file {path}", f"!does not match the suite's commitment {suite.spec.commitment[:12]}...",
                          source="command line")
    return salt


def seed_of(suite: Suite, task: Task, split: str, index: int, salt: bytes | None = None) -> int:
    """The integer that seeds episode ``index`` of ``task`` (module docstring)."""
    v = suite.spec.version
    if split == "dev":
        return public_seed(suite, task, suite.spec.dev_seeds[index])
    if split == "test":
        if salt is None:
            raise ValueError("a test seed needs the salt")
        digest = hmac.new(salt, f"{v}|{task.name}|{index}".encode(), hashlib.sha256).digest()
    else:
        raise ValueError(f"unknown split {split!r}")
    return int.from_bytes(digest[:8], "big")


def public_seed(suite: Suite, task: Task, seed: int) -> int:
    """The integer a public seed (a ``dev_seeds`` entry, or any seed ``ftctrl.gym`` is reset
    with) draws ``task``'s episode from: ``sha256("<version>|<T>|dev|<seed>")[:8]``."""
    digest = hashlib.sha256(f"{suite.spec.version}|{task.name}|dev|{seed}".encode()).digest()
    return int.from_bytes(digest[:8], "big")


def n_episodes(suite: Suite, split: str) -> int:
    return len(suite.spec.dev_seeds) if split == "dev" else suite.spec.test_episodes


def episode(suite: Suite, task: Task, split: str, index: int, salt: bytes | None = None) -> Episode:
    """Draw episode ``index`` of ``task`` (module docstring: the order of the draws)."""
    return episode_of_seed(task, seed_of(suite, task, split, index, salt), split, index)


def episode_of_seed(task: Task, seed: int, split: str = "", index: int = -1) -> Episode:
    """The episode an integer ``seed`` draws for ``task`` (module docstring: the order of the
    draws); :func:`episode` with the seed of ``(split, index)``, ``ftctrl.gym`` with any seed."""
    rng = np.random.default_rng(seed)
    r = float(rng.uniform(*task.start.radius))
    phi = float(rng.uniform(-math.pi, math.pi))
    theta = float(rng.uniform(*task.start.heading))
    drawn = {k: _plain(task.random[k].draw(rng, 1)[0]) for k in sorted(task.random)}
    return Episode(task.name, split, index, r * math.cos(phi), r * math.sin(phi), theta, r, drawn)


def episodes(suite: Suite, task: Task, split: str, salt: bytes | None = None) -> list[Episode]:
    return [episode(suite, task, split, i, salt) for i in range(n_episodes(suite, split))]


def _plain(v):
    return v.item() if hasattr(v, "item") else v
