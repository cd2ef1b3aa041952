"""Assemble a run from a scenario: controller + plant + disturbance -> trajectory + metrics.

Plants are found by name in the registry (:mod:`ftctrl.plants`); nothing here knows which
plants exist. A run on one plant is :func:`run_on`; a scenario on its plants (one, a list, or
``both``) is :func:`run`; many runs of one scenario that differ per member (initial pose,
disturbance, model parameters) are :func:`run_batch_metrics`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import metrics, plants
from .loop import BLOCK_ROWS, Trajectory, simulate, simulate_batch_metrics
from .mathops import wrap
from .scenario import Scenario


@dataclass
class Run:
    """One finished (or failed) run: which plant, its trajectory and its metrics."""

    plant: str
    trajectory: Trajectory
    metrics: dict

    @property
    def status(self) -> str:
        return "ok" if self.trajectory.failure is None else "failed"


def plants_of(scn: Scenario, plant: str | None = None) -> list[str]:
    """The plant names a run of ``scn`` uses (``plant`` overrides the scenario's; aliases expanded)."""
    try:
        return list(plants.expand(plant if plant is not None else scn.plant.names))
    except KeyError as err:
        raise ValueError(f"unknown plant {err.args[0]!r}") from None


def build_plant(scn: Scenario, name: str):
    """The plant ``name`` for one run of ``scn``, built (and so checked: a bad section raises
    ConfigError) in the coordinates of the scenario's controller."""
    coords = scn.controller.build().coordinates
    return plants.get(name).build(scn, coords)


def build_plants(scn: Scenario, plant: str | None = None) -> dict:
    """Every plant a run needs, built (and so checked) before anything runs: ``{name: plant}``."""
    return {name: build_plant(scn, name) for name in plants_of(scn, plant)}


def check(scn: Scenario, plant: str | None = None) -> dict:
    """Everything that can be checked without running (builds the plants); returns them."""
    return build_plants(scn, plant)


def run_on(scn: Scenario, name: str, plant=None, observer=None) -> Run:
    """Run ``scn`` on the plant ``name`` (built here unless given); ``observer`` sees blocks of
    rows live (e.g. a rerun recorder)."""
    controller = scn.controller.build()
    plant = plant if plant is not None else plants.get(name).build(scn, controller.coordinates)
    traj = simulate(controller, plant, scn.n_steps, observer=observer)
    return Run(name, traj, _metrics(scn, traj, controller, getattr(plant, "metric_constants", None)))


def run(scn: Scenario, plant: str | None = None, observers: dict | None = None, built: dict | None = None) -> list[Run]:
    """Run a scenario on its plants (or ``plant``); one :class:`Run` each, in order.

    Every plant is built first, so a bad section fails before anything runs. ``observers`` maps a
    plant name to a live observer of its rows.
    """
    built = built if built is not None else build_plants(scn, plant)
    observers = observers or {}
    return [run_on(scn, name, obj, observers.get(name)) for name, obj in built.items()]


def run_ideal(scn: Scenario, observer=None) -> Run:
    """:func:`run_on` the ideal plant."""
    return run_on(scn, "ideal", observer=observer)


def make_ideal_plant(scn: Scenario):
    return build_plant(scn, "ideal")


# --- batches -------------------------------------------------------------------------------------


def batchable(scn: Scenario, name: str | None = None) -> bool:
    """Whether runs of ``scn`` on plant ``name`` (default: its only plant) can go in a batch."""
    names = plants_of(scn, name)
    if len(names) != 1:
        return False
    entry = plants.get(names[0])
    return entry.build_batch is not None and entry.batchable(scn)


def disturbances(scn: Scenario, members, n: int) -> list:
    """One built disturbance per member (equal specs share one object, and so one sampling)."""
    specs = [m.disturbance for m in members] if members else [scn.disturbance] * n
    built: dict = {}
    for sp in specs:
        if sp not in built:
            built[sp] = sp.build()
    return [built[sp] for sp in specs]


def make_batch(scn: Scenario, name: str, initials, members=None, nthread: int = 0, **options) -> list:
    """The batched plant ``name`` for initial poses ``[(x, y, theta), ...]``: a list of groups
    (each a :class:`~ftctrl.plants.base.BatchPlant`, run in its own thread). ``members``: one
    scenario per pose, which may differ from ``scn`` in what the plant batches per member."""
    initials = list(initials)
    entry = plants.get(name)
    dists = disturbances(scn, members, len(initials))
    coords = scn.controller.build().coordinates
    return entry.build_batch(scn, initials, dists, members=members, coordinates=coords, nthread=nthread, **options)


POLL_S = 0.25  # s: how often the thread waiting for a threaded batch checks for an interrupt


def run_batch_metrics(scn: Scenario, name: str, initials, members=None, nthread: int = 0, block_rows: int = BLOCK_ROWS,
                      groups=None, **options) -> list[dict]:
    """Metrics and final states of ``scn`` on plant ``name`` from several initial poses, batched,
    without a full log: per member ``{"final", "failure", "metrics"}``, the metrics equal to
    :func:`run_on`'s for the same trajectory. ``groups``: what :func:`make_batch` returned (built
    outside, e.g. to time the run alone); several groups run in Python threads (a plant's
    batch may release the GIL while it steps). Results are in the order of ``initials``.
    An interrupt (``KeyboardInterrupt``, Ctrl-C) while the threads run stops every group at its
    next step and is raised once they have stopped (not after their whole episodes)."""
    groups = groups if groups is not None else make_batch(scn, name, initials, members, nthread, **options)
    if not isinstance(groups, list):
        groups = [groups]
    if len(groups) == 1:
        return _run_group(scn, groups[0], block_rows)
    import threading
    from concurrent.futures import ThreadPoolExecutor, wait

    stop = threading.Event()
    pool = ThreadPoolExecutor(max_workers=len(groups), thread_name_prefix="ftctrl-batch")
    try:
        futures = [pool.submit(_run_group, scn, g, block_rows, stop) for g in groups]
        pending = set(futures)
        while pending:  # woken every POLL_S: an interrupt lands here even if its signal reached another thread
            pending = wait(pending, timeout=POLL_S)[1]
        parts = [f.result() for f in futures]
    except BaseException:  # the main thread was interrupted (or a group failed): stop the others now
        stop.set()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)  # each group returns within one step once stop is set
    return [res for part in parts for res in part]


def _run_group(scn: Scenario, plant, block_rows: int, stop=None) -> list[dict]:
    from .loop import log_names

    controller = scn.controller.build()
    names = (*log_names(controller), *plant.metric_columns, *plant.step_columns)
    acc = metrics.BatchMetrics(plant.batch, names, scn.control_dt, scn.n_steps, scn.metrics.tolerance,
                               scn.metrics.sigma_tolerance, controller, plant.d_bounds, getattr(plant, "metric_constants", None))
    out = simulate_batch_metrics(controller, plant, scn.n_steps, acc, block_rows, stop)
    for i, res in enumerate(out):
        res["final"].update(plant.true_final(i))
    return out


def run_ideal_batch_metrics(scn: Scenario, initials, block_rows: int = BLOCK_ROWS, members=None) -> list[dict]:
    return run_batch_metrics(scn, "ideal", initials, members, block_rows=block_rows)


# --- metrics and comparisons ---------------------------------------------------------------------


def _metrics(scn: Scenario, traj: Trajectory, controller, constants: dict | None = None) -> dict:
    return metrics.compute(
        traj,
        tolerance=scn.metrics.tolerance,
        sigma_tolerance=scn.metrics.sigma_tolerance,
        controller=controller,
        d_bounds=scn.disturbance.build().bounds(),
        constants=constants,
    )


def comparison(a: Run, b: Run) -> dict:
    """Run ``b`` against run ``a`` (e.g. one plant against another) over their common rows: position
    [m] and heading [rad] deviations, settling-time difference (b - a, s; null if either never
    settles). The settling times are keyed by plant name."""
    ca, cb = a.trajectory.columns, b.trajectory.columns
    n = min(len(ca["t"]), len(cb["t"]))
    if n == 0:
        return {"max_position_deviation": None, "max_heading_deviation": None, "settling_time_difference": None}
    dx = ca["x"][:n] - cb["x"][:n]
    dy = ca["y"][:n] - cb["y"][:n]
    pos = np.hypot(dx, dy)
    dth = wrap(ca["theta"][:n] - cb["theta"][:n])
    sa, sb = a.metrics.get("settling_time"), b.metrics.get("settling_time")
    return {
        "max_position_deviation": float(np.max(pos)),
        "mean_position_deviation": float(np.mean(pos)),
        "final_position_deviation": float(
            math.hypot(a.trajectory.final["x"] - b.trajectory.final["x"], a.trajectory.final["y"] - b.trajectory.final["y"])
        ),
        "max_heading_deviation": float(np.max(np.abs(dth))),
        f"settling_time_{a.plant}": sa,
        f"settling_time_{b.plant}": sb,
        "settling_time_difference": (sb - sa) if (sa is not None and sb is not None) else None,
        "compared_rows": int(n),
    }


def comparisons(runs: list[Run]) -> dict:
    """The ``comparison`` block of ``summary.json`` for runs on several plants: ``comparison``
    (the second plant against the first, as for ``plant: both``) and, for three or more,
    ``comparisons``: each plant against the one before it and against the first."""
    if len(runs) < 2:
        return {}
    out: dict = {"comparison": comparison(runs[0], runs[1])}
    if len(runs) > 2:
        out["comparisons"] = [
            {"from": a.plant, "to": b.plant, **comparison(a, b)}
            for i, b in enumerate(runs[1:], start=1)
            for a in ({runs[i - 1].plant: runs[i - 1], runs[0].plant: runs[0]}.values())
        ]
    return out
