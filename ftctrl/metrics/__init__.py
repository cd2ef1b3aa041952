"""Run metrics, each defined once as an accumulator (and in docs/metrics.md).

Samples: the states at t_0 .. t_n (the n logged rows plus the final state), the inputs on
each hold [t_k, t_k + dt). Integrals use the left rectangle rule on the control grid, which is
exact for the held inputs.

A metric is an :class:`Accumulator`: built for a batch of runs, fed blocks of rows (shape (rows,
columns, batch), with a mask of the members alive at each row), asked for each member's result.
A single run is a batch of one fed one block (:func:`compute`); a batched sweep streams blocks
without a full log (:class:`BatchMetrics`, fed by :func:`ftctrl.loop.simulate_batch_metrics`).
An accumulator declares the columns it needs; it applies to a run that has them, so a physics
metric reads the plant's columns (``torque_l``, ``slip_lateral``, ...) and a chained-state metric
applies only to a controller in chained coordinates. Register a new one with :func:`register`.

The pure functions :func:`settling_time`, :func:`reaching_time`, :func:`integral_errors` and
:func:`total_variation_rate` are the reference definitions on whole signals, which the tests hold
the accumulators to.

Modules: :mod:`.base` (the reference functions, :class:`Accumulator`, :class:`Context`),
:mod:`.accumulators` (the built-in metrics), :mod:`.fixed_time` (the fixed-time bounds); here
the registry, :class:`BatchMetrics` and :func:`compute`.
"""

from __future__ import annotations

import math

import numpy as np

from ..loop import Trajectory
from ..mathops import wrap
from ..registration import Registry
from .accumulators import (  # noqa: F401
    FINAL_WINDOW_S,
    BodyInputs,
    Duration,
    FinalWindow,
    FixedTime,
    InputEffort,
    IntegralErrors,
    Physics,
    RateLimited,
    Saturation,
    Settling,
    SigmaReaching,
    Traction,
)
from .base import (  # noqa: F401
    Accumulator,
    Context,
    Pose,
    _last_true,
    integral_errors,
    reaching_time,
    settling_time,
    total_variation_rate,
)
from .fixed_time import fixed_time_metrics  # noqa: F401

_ACCUMULATORS = Registry("metric", "@metrics.register(replace=True)")
for _cls in (Settling, SigmaReaching, IntegralErrors, InputEffort, Duration, Physics, Saturation, FixedTime, Traction,
             RateLimited, BodyInputs, FinalWindow):
    _ACCUMULATORS.add(_cls.__name__, _cls)


def register(cls: type[Accumulator] | None = None, *, replace: bool = False):
    """Class decorator: every run whose columns satisfy ``cls.needs`` gets ``cls``'s keys.

    Registered by class name; ``@register`` refuses a name another class holds
    (:class:`~ftctrl.registration.NameClash`), ``@register(replace=True)`` overrides it."""
    if cls is None:
        return lambda c: register(c, replace=replace)
    return _ACCUMULATORS.add(cls.__name__, cls, replace)


def unregister(name: str) -> None:
    _ACCUMULATORS.remove(name)


def accumulators() -> list[type[Accumulator]]:
    """The registered accumulators, in order of registration (the built-ins first)."""
    return list(_ACCUMULATORS.loaded().values())


class BatchMetrics:
    """Every applicable accumulator of a batch of runs, streamed without a full log.

    :func:`ftctrl.loop.simulate_batch_metrics` feeds it blocks of rows, shape (rows, columns,
    batch), with a mask of the members alive at each row; :meth:`result` gives, per member, the
    same dict as :func:`compute` on that member's trajectory (tests check it). The state errors
    are on the true pose: columns ``x, y, theta`` where the plant adds them (physics with noisy
    or odometry feedback), else the fed state (through (8) for a chained controller).
    """

    def __init__(self, batch, names, dt, n_steps, tolerance=0.01, sigma_tolerance=0.01, controller=None, d_bounds=None,
                 constants=None):
        self.ctx = Context(batch, tuple(names), dt, n_steps, tolerance, sigma_tolerance, controller, d_bounds, constants)
        self.B = batch
        self.col = self.ctx.col
        self.accs = [cls(self.ctx) for cls in accumulators() if cls.applies(self.ctx)]
        self.rows = np.zeros(batch, dtype=np.int64)
        coords = getattr(controller, "coordinates", "chained")
        self.state_names = tuple(controller.state_names) if controller is not None else ("z0", "z1", "z2")
        self.pose_from_state = not all(k in self.col for k in ("x", "y", "theta"))
        self.chained = coords == "chained"
        self.memory_names = tuple(controller.memory_names) if controller is not None else ()
        self.last_row = np.full((4 + len(self.memory_names), batch), np.nan)

    def _pose(self, block):
        c = self.col
        if not self.pose_from_state:  # the true pose, where the plant logs it (noise, odometry)
            return Pose((block[:, c["x"]], block[:, c["y"]], wrap(block[:, c["theta"]])))
        s0, s1, s2 = (block[:, c[n]] for n in self.state_names)
        return Pose((s0, s1, (np.arctan(s2) if self.chained else wrap(s2))))

    def update(self, k0: int, block: np.ndarray, alive: np.ndarray) -> None:
        """Rows k0 .. k0 + len(block) - 1; ``alive`` (rows, batch) marks rows that exist."""
        full = bool(alive.all())  # the common block: every member alive on every row, no masking
        pose = self._pose(block)
        for acc in self.accs:
            acc.update(k0, block, alive, full, pose)
        self.rows += block.shape[0] if full else alive.sum(axis=0)
        self._keep_last(k0, block, alive, full)

    def _keep_last(self, k0, block, alive, full) -> None:
        """The last logged row of every member still in this block: its state is the last good one."""
        c = self.col
        cols = [c["t"], *(c[n] for n in self.state_names), *(c[m] for m in self.memory_names)]
        if full:
            self.last_row[:] = block[-1, cols]
            return
        last = _last_true(alive, k0)
        hit = last >= 0
        if hit.any():
            r = (last - k0)[hit]
            members = np.flatnonzero(hit)
            for i, ci in enumerate(cols):
                self.last_row[i, hit] = block[r, ci, members]

    def last_state(self, b: int):
        """``(state, memory, t)`` at the last logged row of member ``b`` (for a failed member)."""
        v = self.last_row[:, b]
        return (float(v[1]), float(v[2]), float(v[3])), tuple(float(x) for x in v[4:]), float(v[0])

    def result(self, b: int, final: dict, failed: bool) -> dict:
        """Metrics of member ``b``; ``final`` holds its final state (``t``, the state, ``x, y, theta``)."""
        n = int(self.rows[b])
        m: dict = {}
        for acc in self.accs:
            m.update(acc.result(b, final, failed, n, m))
        return m


class _ColumnBlock:
    """A one-member block ``(rows, columns, 1)`` over a trajectory's columns without copying them
    into one array (what :func:`compute` feeds the accumulators): ``block[:, j]`` is column j as
    (rows, 1), ``block[r, j]`` its row r as (1,), ``block[r, [j, ...]]`` those columns' row r."""

    def __init__(self, cols: list, n: int):
        self.cols = [np.asarray(v, dtype=float) for v in cols]
        self.shape = (n, len(cols), 1)

    def __getitem__(self, key):
        rows, col = key
        if isinstance(col, (list, tuple)):
            return np.array([[self.cols[j][rows]] for j in col])
        v = self.cols[col][rows]
        return v[:, None] if np.ndim(v) == 1 else np.array([v])


def compute(
    traj: Trajectory,
    tolerance: float = 0.01,
    sigma_tolerance: float = 0.01,
    controller=None,
    d_bounds: tuple[float, float] | None = None,
    constants: dict | None = None,
) -> dict:
    """All metrics of one run (the accumulators on a batch of one, fed the whole trajectory as
    one block), as a flat dict of floats / None (JSON-ready). Keys and definitions: the
    accumulators' docstrings and docs/metrics.md. ``d_bounds``: bounds on |D0|, |D1| for the
    fixed-time bound; unbounded terms (noise) use the sampled maximum of the logged D0, D1.
    ``constants``: the plant's ``metric_constants`` (e.g. the traction the wheels carry)."""
    c = traj.columns
    names = tuple(c)
    n = traj.n_rows
    if d_bounds is None or not all(math.isfinite(b) for b in d_bounds):
        d_bounds = (
            float(np.max(np.abs(c["D0"]))) if n and "D0" in c else 0.0,
            float(np.max(np.abs(c["D1"]))) if n and "D1" in c else 0.0,
        )
    acc = BatchMetrics(1, names, traj.dt, traj.n_steps, tolerance, sigma_tolerance, controller, d_bounds, constants)
    if n:
        acc.update(0, _ColumnBlock([c[k] for k in names], n), np.ones((n, 1), dtype=bool))
    return acc.result(0, traj.final, traj.failure is not None)
