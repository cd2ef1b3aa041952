"""The sampled-data loop: one place where a controller drives a plant.

Every ``dt`` the controller reads the chained state and returns ``(u0, u1)``; the plant holds
them constant (zero-order hold) over the interval. Both plants are driven by this loop, so an
ideal-versus-physics comparison differs only in the plant.

Time-series layout: one row per control step k = 0 .. n-1, with the state at t_k, the inputs
applied on [t_k, t_k + dt), the controller's signals at t_k and its memory at t_k. The state
after the last step is ``Trajectory.final``. A failed run keeps the rows before the failure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import progress
from .compiled.batch import batch_law
from .controllers.base import Controller
from .mathops import SCALAR
from .plants.base import Failure, Plant, RunFailure


class BatchStopped(Exception):
    """A batched run given up at a step because its ``stop`` event was set (an interrupt in the
    thread that waits for it): no result."""


@dataclass
class Trajectory:
    """Result of one run.

    Attributes:
        columns: name -> array of shape (n_rows,): ``t, z0, z1, z2, u0, u1``, the controller's
            signals and memory, then the plant's columns (``x, y, theta, D0, D1`` ...).
        final: the state after the last completed step (``t, z0, z1, z2``, memory, ``x, y,
            theta``).
        failure: ``None`` for a completed run.
        dt: control interval (s); n_steps: steps requested.
    """

    columns: dict[str, np.ndarray]
    final: dict[str, float]
    failure: Failure | None
    dt: float
    n_steps: int
    controller: str = ""
    plant: str = ""
    signal_names: tuple[str, ...] = ()
    memory_names: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.failure is None

    @property
    def n_rows(self) -> int:
        return len(self.columns["t"])

    def samples(self, name: str) -> np.ndarray:
        """Column ``name`` with the final value appended (n_rows + 1 samples), for states."""
        return np.append(self.columns[name], self.final[name])

    def times(self) -> np.ndarray:
        return np.append(self.columns["t"], self.final["t"])


def log_names(controller: Controller) -> tuple[str, ...]:
    """The loop's columns: ``t``, the state the controller was fed, its inputs (both named by
    its coordinates: ``z0, z1, z2, u0, u1`` or ``x_fb, y_fb, theta_fb, v_cmd, omega_cmd``), its
    signals and its memory."""
    return ("t", *controller.state_names, *controller.input_names, *controller.signal_names, *controller.memory_names)


def _pose_to_chained(s):
    """(8): ``(x, y, theta) -> (Z0, Z1, Z2) = (x, y, tan(theta))``; floats or arrays."""
    return (s[0], s[1], np.tan(s[2]) if isinstance(s[2], np.ndarray) else math.tan(s[2]))


def _chained_to_pose(s):
    """The inverse of (8) on the state: ``theta = atan(Z2)``; floats or arrays."""
    return (s[0], s[1], np.arctan(s[2]) if isinstance(s[2], np.ndarray) else math.atan(s[2]))


def state_map(plant_coordinates: str, controller_coordinates: str):
    """The conversion of a plant's state into the controller's coordinates (None: the same)."""
    if plant_coordinates == controller_coordinates:
        return None
    return _pose_to_chained if controller_coordinates == "chained" else _chained_to_pose


# rows per block of the streamed batch loop: (rows x columns x batch) float64 stays near the
# L2 cache for batches of ~1,000 (1,000 rows made every metrics pass memory-bound, ~25 %
# slower end to end: benchmarks/ideal_speed.py)
BLOCK_ROWS = 100
# steps between two reports to a progress display (ftctrl.progress) in the scalar loop: about
# 10 ms of the ideal plant, 50 ms of the physics plant
PROGRESS_STEPS = 1000

def simulate(controller: Controller, plant: Plant, n_steps: int, observer=None, chunk: int = 10000) -> Trajectory:
    """Run ``controller`` on ``plant`` for ``n_steps`` holds of ``plant.dt`` (scalar fast path).

    ``observer``, if given, is called during the run with each new block of rows (a dict of
    column arrays, every ``chunk`` steps and once more at the end), e.g. to stream to a viewer;
    an observer's own ``chunk`` attribute overrides ``chunk`` (0: one call with every row, at the end).
    An active :class:`ftctrl.progress.Progress` is told the simulated time every
    :data:`PROGRESS_STEPS` steps.
    """
    dt = plant.dt
    feed = state_map(plant.state_coordinates, controller.coordinates)
    if observer is None and feed is None and type(controller).step is Controller.step:
        done = _simulate_compiled(controller, plant, n_steps)
        if done is not None:
            return done
    z = plant.reset()
    if feed is not None:
        z = feed(z)
    mem = controller.initial_memory()
    names = log_names(controller)
    ncol = len(names)
    rows: list[float] = []  # flat, ncol floats a row: list.extend of the row's tuple keeps no tuple per step
    log_row = rows.extend
    if type(controller).step is Controller.step:  # the default scalar path: the law itself, one call less per step
        law = controller.law
    else:  # a controller with its own scalar step

        def law(t, z0, z1, z2, mem, dt, ops, step=controller.step):
            return step(t, (z0, z1, z2), mem, dt)
    step_p = plant.step
    failure = None
    k = 0
    emitted = 0
    blocks: list[np.ndarray] = []  # rows already converted for the observer, reused at the end
    emitted_cols: list[dict] = []  # the plant's columns of each block the observer saw
    if observer is not None:  # an observer may ask for its own chunk; 0: every row once, at the end
        chunk = getattr(observer, "chunk", chunk) or max(n_steps, 1)
    block = chunk if observer is not None else max(n_steps, 1)
    tick = progress.ticker()
    if tick is not None:
        block = min(block, PROGRESS_STEPS)
    try:
        for start in range(0, n_steps, block):
            stop = min(start + block, n_steps)
            for k in range(start, stop):
                t = k * dt
                z0, z1, z2 = z
                u0, u1, mem_next, sig = law(t, z0, z1, z2, mem, dt, SCALAR)
                log_row((t, z0, z1, z2, u0, u1, *sig, *mem))
                z = step_p(k, u0, u1)
                if feed is not None:
                    z = feed(z)
                mem = mem_next
            if observer is not None and len(rows) // ncol - emitted >= chunk:
                emitted = _emit(observer, rows, emitted, len(rows) // ncol, names, plant, blocks, emitted_cols)
            if tick is not None:
                tick((stop - start) * dt)
    except RunFailure as err:
        failure = Failure(err.reason, (k + 1) * dt, err.state)
    except ArithmeticError as err:  # e.g. float overflow inside the control law
        failure = Failure(f"arithmetic error in the controller: {err}", k * dt, dict(zip(controller.state_names, z)))
        del rows[k * ncol :]
    n_rows = len(rows) // ncol
    if observer is not None and emitted < n_rows:
        _emit(observer, rows, emitted, n_rows, names, plant, blocks, emitted_cols)
    if blocks:
        data = np.concatenate(blocks)[:n_rows] if len(blocks) > 1 else blocks[0][:n_rows]
    else:
        data = np.array(rows, dtype=float).reshape(n_rows, ncol)
    if failure is None or not n_rows:
        zf, memf, tf = z, mem, n_steps * dt
    else:
        zf, memf, tf = None, None, None  # the last logged row holds the last good state
    if len(blocks) == 1 and len(blocks[0]) == n_rows:
        plant_cols = emitted_cols[0]  # the observer's one block: the same columns, not computed twice
    else:
        plant_cols = plant.columns(data[:, 1:4], 0, n_rows)
    return _assemble(controller, plant, names, data, plant_cols, failure, dt, n_steps, zf, memf, tf)


def _simulate_compiled(controller: Controller, plant: Plant, n_steps: int) -> Trajectory | None:
    """:func:`simulate` through the plant's compiled per-step path (:mod:`ftctrl.compiled`), where
    the plant offers one for this run (``plant.compiled_runner``), else ``None``. The same rows,
    final state and failure as the Python loop; ``None`` also where the compiled run gave up (the
    Python loop then runs from the reset). A progress display is told between blocks of
    :data:`PROGRESS_STEPS` steps, as the Python loop tells it."""
    offer = getattr(plant, "compiled_runner", None)
    run = offer(controller, n_steps) if offer is not None else None
    if run is None:
        return None
    dt = plant.dt
    tick = progress.ticker()
    block = PROGRESS_STEPS if tick is not None else n_steps
    failure = None
    for start in range(0, n_steps, block):
        stop = min(start + block, n_steps)
        out = run.run(start, stop)
        if out is None:
            return None
        k, err = out
        if err is not None:
            failure = Failure(err.reason, (k + 1) * dt, err.state)
            break
        if tick is not None:
            tick((stop - start) * dt)
    n_rows = n_steps if failure is None else k + 1
    data, z, mem = run.result(n_rows)
    zf, memf, tf = (z, mem, n_steps * dt) if failure is None else (None, None, None)
    plant_cols = plant.columns(data[:, 1:4], 0, n_rows)
    return _assemble(controller, plant, log_names(controller), data, plant_cols, failure, dt, n_steps, zf, memf, tf)


def _assemble(controller, plant, names, data, plant_cols, failure, dt, n_steps, zf=None, memf=None, tf=None,
              pose=None) -> Trajectory:
    """A :class:`Trajectory` from logged rows ``data`` (n_rows, ncol); ``zf, memf, tf`` give the
    state after the last step, or ``None`` to take the last row (a failed run)."""
    columns = {name: data[:, i].copy() for i, name in enumerate(names)}
    if zf is None:
        last = data[-1]
        zf, memf, tf = tuple(last[1:4]), tuple(last[6 + len(controller.signal_names) :]), float(last[0])
    final = {"t": float(tf), **{n: float(v) for n, v in zip(controller.state_names, zf)}}
    final.update({m: float(v) for m, v in zip(controller.memory_names, memf)})
    columns.update(plant_cols)
    final.update(pose if pose is not None else plant.final_pose())
    return Trajectory(
        columns,
        final,
        failure,
        dt,
        n_steps,
        controller=controller.name,
        plant=plant.name,
        signal_names=controller.signal_names,
        memory_names=controller.memory_names,
    )


def _emit(observer, rows, start, stop, names, plant, blocks, emitted_cols) -> int:
    if stop <= start:
        return start
    ncol = len(names)
    block = rows if start == 0 and stop * ncol == len(rows) else rows[start * ncol : stop * ncol]  # all: no copy
    data = np.array(block, dtype=float).reshape(stop - start, ncol)
    blocks.append(data)
    cols = {name: data[:, i] for i, name in enumerate(names)}
    plant_cols = plant.columns(data[:, 1:4], start, stop)
    emitted_cols.append(plant_cols)
    cols.update(plant_cols)
    observer(cols)
    return stop




class _Constants:
    """A law's constant input (a float, e.g. A0 before T1) as an array for every member: one
    read-only array while the law returns the same object (the gain itself), else a new one."""

    def __init__(self, batch: int):
        self.batch = batch
        self.keys: list = [None, None]
        self.arrays: list = [None, None]

    def __call__(self, i: int, u):
        if isinstance(u, np.ndarray):
            return u
        if u is not self.keys[i]:
            a = np.full(self.batch, u)
            a.flags.writeable = False
            self.keys[i], self.arrays[i] = u, a
        return self.arrays[i]


def _record_failures(plant, failed_now, failures, rows_of, k, dt) -> None:
    """The members that failed in step ``k``: their failure (reason, time, state) and rows."""
    for i in np.flatnonzero(failed_now):
        reason, state = plant.failure_state(i)
        failures[i] = Failure(reason, (k + 1) * dt, state)
        rows_of[i] = k + 1


def _batch_loop(controller: Controller, plant, n_steps: int, block_rows: int, flush, stop=None):
    """The batched sampled-data loop. Rows are written into a (block_rows, ncol, batch) buffer
    that ``flush(k0, rows, alive)`` receives whenever it fills (and at the end); ``alive``
    (rows, batch) marks the members that were running at each row. ``stop``: a
    ``threading.Event``; once it is set the loop raises :class:`BatchStopped` at its next step."""
    dt = plant.dt
    B = plant.batch
    feed = state_map(plant.state_coordinates, controller.coordinates)
    z = plant.reset()
    if feed is not None:
        z = feed(z)
    mem = tuple(np.full(B, m, dtype=float) for m in controller.initial_memory())
    n_sig, n_mem = len(controller.signal_names), len(controller.memory_names)
    # a plant whose controller sees something other than the true pose (noise, odometry) adds
    # the true pose as columns for the metrics (``metric_columns``, ``metric_values()``)
    extra = tuple(plant.metric_columns)
    after = tuple(plant.step_columns)  # columns the plant produces in the step (e.g. torques, saturation)
    k_after = 6 + n_sig + n_mem + len(extra)
    ncol = k_after + len(after)
    block_rows = max(1, min(block_rows, n_steps))
    # the rows (block_rows, ncol, batch), a view of column-major storage: a block's column (what a metric
    # reads) is one contiguous (rows, batch) array, on which numpy's arithmetic is ~3x faster than on a strided one
    buf = np.empty((ncol, block_rows, B)).transpose(1, 0, 2)
    alive_buf = np.empty((block_rows, B), dtype=bool)
    alive = np.ones(B, dtype=bool)
    rows_of = np.full(B, n_steps, dtype=np.int64)
    failures: list[Failure | None] = [None] * B
    mem0 = controller.initial_memory()
    k0 = 0
    k = -1
    tick = progress.ticker()  # an active progress display: told each block's simulated time
    none_left = B == 0
    as_array, floats = _Constants(B), getattr(plant, "float_inputs", False)
    law = batch_law(controller, B, n_steps, floats)  # controller.step_batch, or its compiled member loop (ftctrl.compiled)
    with np.errstate(all="ignore"):
        for k in range(n_steps):
            t = k * dt
            if stop is not None and stop.is_set():  # another thread was interrupted (run_batch_metrics)
                raise BatchStopped(f"stopped at step {k} of {n_steps}")
            u0, u1, mem_next, sig = law(t, z, mem, dt)
            if not floats:  # a constant input (e.g. A0 before T1) for every member
                u0, u1 = as_array(0, u0), as_array(1, u1)
            j = k - k0
            row = buf[j]
            alive_buf[j] = alive
            row[0] = t
            row[1], row[2], row[3] = z
            row[4], row[5] = u0, u1
            for i, s in enumerate(sig):
                row[6 + i] = s
            for i, m in enumerate(mem):
                row[6 + n_sig + i] = m
            if extra:
                for i, v in enumerate(plant.metric_values()):
                    row[6 + n_sig + n_mem + i] = v
            z, failed_now = plant.step(k, u0, u1, alive)
            if after:
                for i, v in enumerate(plant.step_values()):
                    row[k_after + i] = v
            if feed is not None:
                z = feed(z)
            if np.logical_or.reduce(failed_now):  # (any(): the same, without its Python wrapper)
                _record_failures(plant, failed_now, failures, rows_of, k, dt)
                alive &= ~failed_now
                # the plant parks a failed member at the origin; restart its memory too, so it
                # stays finite and ignored without masking every later step
                mem_next = tuple(np.where(failed_now, m0, mn) for m0, mn in zip(mem0, mem_next))
                none_left = not alive.any()  # (alive changes only here)
            mem = mem_next
            if j == block_rows - 1:
                flush(k0, buf[: j + 1], alive_buf[: j + 1])
                k0 = k + 1
                if tick is not None:
                    tick(block_rows * dt * B)
            if none_left:
                break
        if k0 <= k:  # rows k0 .. k written, not yet flushed
            flush(k0, buf[: k - k0 + 1], alive_buf[: k - k0 + 1])
    return z, mem, failures, rows_of


def simulate_batch(controller: Controller, plant, n_steps: int) -> list[Trajectory]:
    """Run ``controller`` on a batched plant (e.g. :class:`~ftctrl.plants.ideal.IdealPlantBatch`).

    All members share the time grid; each fails independently (it then stops being logged).
    Returns one :class:`Trajectory` per member, equal to what :func:`simulate` gives for that
    member alone (the tests check this). Keeps the full log:
    for many long runs use :func:`simulate_batch_metrics`.
    """
    dt = plant.dt
    B = plant.batch
    logs = []
    final_z, mem, failures, rows_of = _batch_loop(controller, plant, n_steps, n_steps, lambda k0, r, a: logs.append(r))
    log = logs[0] if logs else np.empty((0, 6, B))
    names = (*log_names(controller), *plant.metric_columns, *plant.step_columns)
    out = []
    for b in range(B):
        n_rows = int(rows_of[b])
        data = log[:n_rows, :, b]
        if failures[b] is None:
            zf = tuple(float(v[b]) for v in final_z)
            memf = tuple(float(m[b]) for m in mem)
            tf = n_steps * dt
        else:
            zf = memf = tf = None
        plant_cols = plant.columns(data[:, 1:4], 0, n_rows, b)
        out.append(_assemble(controller, plant, names, data, plant_cols, failures[b], dt, n_steps, zf, memf, tf,
                             pose=plant.true_final(b)))
    return out


def simulate_batch_metrics(controller: Controller, plant, n_steps: int, metrics, block_rows: int = BLOCK_ROWS,
                           stop=None) -> list[dict]:
    """Like :func:`simulate_batch` but without a full log: rows stream into ``metrics``
    (a :class:`ftctrl.metrics.BatchMetrics`) block by block, so thousands of long runs fit in
    memory. Returns per member ``{"final": ..., "failure": Failure | None, "metrics": ...}``.
    ``stop``: a ``threading.Event`` that ends the run early (:class:`BatchStopped`) once set.
    """
    dt = plant.dt
    final_z, mem, failures, rows_of = _batch_loop(controller, plant, n_steps, block_rows, metrics.update, stop)
    out = []
    for b in range(plant.batch):
        if failures[b] is None:
            zf = tuple(float(v[b]) for v in final_z)
            memf = tuple(float(m[b]) for m in mem)
            tf = n_steps * dt
        else:
            zf, memf, tf = metrics.last_state(b)
        final = {"t": float(tf), **dict(zip(controller.state_names, zf))}
        final.update({m: float(v) for m, v in zip(controller.memory_names, memf)})
        pose = zf if controller.coordinates == "unicycle" else _chained_to_pose(zf)
        final.update({"x": pose[0], "y": pose[1], "theta": float(pose[2])})
        if failures[b] is None:  # the plant's true pose (physics: not the feedback)
            final.update(plant.true_final(b))
        out.append({"final": final, "failure": failures[b], "metrics": metrics.result(b, final, failures[b] is not None)})
    return out
