"""The reference metric functions on whole signals, the batch helpers, and the accumulator base
class (:class:`Accumulator`) with its :class:`Context`."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np


def settling_time(t: np.ndarray, e: np.ndarray, tol: float) -> float | None:
    """Earliest sample time after which ``|e|`` stays within ``tol`` to the end; ``None`` if the
    last sample is outside the band (never settled), ``t[0]`` if it never leaves it."""
    e = np.abs(np.asarray(e, dtype=float))
    outside = ~(e <= tol)  # NaN counts as outside
    if outside[-1]:
        return None
    idx = np.flatnonzero(outside)
    return float(t[0]) if idx.size == 0 else float(t[idx[-1] + 1])


def integral_errors(t: np.ndarray, states: np.ndarray, dt: float) -> dict[str, float]:
    """IAE = int sum|s_i| dt, ISE = int sum s_i^2 dt, ITAE = int t sum|s_i| dt over the rows.

    ``states`` has shape (n, 3): x [m], y [m], theta [rad], summed as they stand (the usual
    convention of this literature, units mixed).
    """
    a = np.abs(states).sum(axis=1)
    return {
        "iae": float(np.sum(a) * dt),
        "ise": float(np.sum((states**2).sum(axis=1)) * dt),
        "itae": float(np.sum(t * a) * dt),
    }


def total_variation_rate(u: np.ndarray, duration: float) -> float:
    """Chattering: ``sum_k |u[k+1] - u[k]|`` divided by the run's duration (units of u per s)."""
    if len(u) < 2 or duration <= 0:
        return 0.0
    return float(np.sum(np.abs(np.diff(u))) / duration)


def reaching_time(t: np.ndarray, sigma: np.ndarray, tol: float) -> float | None:
    """Earliest time after which ``|sigma| <= tol`` until the end of the sliding phase (where sigma
    is defined, i.e. not NaN); ``None`` if sigma is outside the band at the end of that phase."""
    defined = np.isfinite(sigma)
    if not defined.any():
        return None
    last = np.flatnonzero(defined)[-1]
    return settling_time(t[: last + 1], sigma[: last + 1], tol)


def _none_if_nan(v: float) -> float | None:
    return None if (v is None or not math.isfinite(v)) else float(v)


def _last_true(mask: np.ndarray, k0: int) -> np.ndarray:
    """Per column, the global row index (k0 + row) of the last True, or -1."""
    n = mask.shape[0]
    rev = np.argmax(mask[::-1], axis=0)
    return np.where(mask.any(axis=0), k0 + n - 1 - rev, -1)


def _last_outside(a: np.ndarray, tol: float, k0: int) -> np.ndarray:
    """``_last_true(~(a <= tol), k0)`` for ``a`` (rows, batch) of absolute values (NaN counts as
    outside), without a pass over the mask for members inside on every row (one ``max`` tells)
    or outside on the last (their last row is the answer)."""
    n, B = a.shape
    last = np.full(B, -1, dtype=np.int64)
    if n == 0:
        return last
    hit = ~(a.max(axis=0) <= tol)  # NaN propagates: outside
    if not hit.any():
        return last
    at_end = hit & ~(a[-1] <= tol)
    last[at_end] = k0 + n - 1
    rest = np.flatnonzero(hit & ~at_end)
    if rest.size:
        last[rest] = _last_true(~(a[:, rest] <= tol), k0)
    return last


SUM_ROWS = 100  # the rows of one chunk of a member's sums (ftctrl.loop.BLOCK_ROWS, the batch loop's block)


def _pairwise(x: np.ndarray) -> np.ndarray:
    """The sum over axis -2 of ``x`` (..., n, batch), ``n <= 128``, in the order of numpy's
    pairwise sum along a contiguous axis (what ``np.sum`` of one member's chunk adds): fewer than 8
    rows one after another; else 8 running sums ``r_j`` of the rows j, j + 8, ... up to the last
    multiple of 8, then ``((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))``, then the remaining
    rows one by one; all from the reduction's start 0.0. Written on whole rows of the batch (every
    member at once, in the rows' own layout: no transposed copy); tests/test_chunk_sums.py holds it
    to ``np.sum``."""
    n = x.shape[-2]
    if n < 8:
        res = x[..., 0, :] + 0.0
        for i in range(1, n):
            res += x[..., i, :]
        return res
    top = n - n % 8
    # the running sums: numpy's add.reduce over a leading axis adds its rows in order, as r_j += x[i + j]
    r = x[..., :top, :].reshape(*x.shape[:-2], top // 8, 8, x.shape[-1]).sum(axis=-3)
    r = r[..., 0::2, :] + r[..., 1::2, :]  # r0 + r1, r2 + r3, r4 + r5, r6 + r7
    r = r[..., 0::2, :] + r[..., 1::2, :]
    res = r[..., 0, :] + r[..., 1, :]
    for i in range(top, n):
        res += x[..., i, :]
    res += 0.0  # the start of the reduction (-0.0 + 0.0 is 0.0, as in np.sum)
    return res


def _chunk_sums(v: np.ndarray, k0: int, alive: np.ndarray | None = None) -> np.ndarray:
    """Per member, the sum of each chunk of rows of ``v`` (rows, batch), row ``i`` being row
    ``k0 + i`` of the run; chunks of :data:`SUM_ROWS` rows aligned at row 0 of the run (the first
    and last may be partial). Returns (chunks, batch).

    One arithmetic for every path: each chunk is that member's values alone, summed as numpy's
    pairwise sum of a contiguous row (:func:`_pairwise`), so a member's chunk sums depend on
    nothing but its own values: not on the batch size, nor on how its run is split into blocks (at
    multiples of SUM_ROWS), nor on its batch-mates. With ``alive`` (rows, batch), over each
    member's alive rows only (0.0 for a chunk without any): a member that fails sums the rows it
    ran, as its run alone does."""
    n, B = v.shape
    first = min(n, -k0 % SUM_ROWS)  # rows before the first chunk boundary
    m = (n - first) // SUM_ROWS
    end = first + m * SUM_ROWS
    parts = []
    if first:
        parts.append(_pairwise(v[:first])[None])
    if m:
        parts.append(_pairwise(v[first:end].reshape(m, SUM_ROWS, B)))
    if end < n:
        parts.append(_pairwise(v[end:])[None])
    out = parts[0] if len(parts) == 1 else (np.concatenate(parts) if parts else np.empty((0, B)))
    if alive is not None:
        members = np.flatnonzero(~alive.all(axis=0))  # members not alive on every row
        if members.size:
            edges = [0, *([first] if first else []), *range(first + SUM_ROWS, end + 1, SUM_ROWS)]
            edges += [n] if edges[-1] < n else []
            for j in members:
                for c, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
                    out[c, j] = v[lo:hi, j][alive[lo:hi, j]].sum()
    return out


def _add_chunks(total: np.ndarray, chunks: np.ndarray) -> np.ndarray:
    """``total`` (batch,) plus each member's chunk sums (chunks, batch), added one chunk at a time
    in order (the same additions whether the chunks come in one block or in many)."""
    if chunks.shape[0] == 1:
        return total + chunks[0]
    return np.cumsum(np.concatenate([total[None], chunks]), axis=0)[-1]  # (sequential: accumulate)


def _add_sum(total: np.ndarray, v: np.ndarray, k0: int, alive: np.ndarray | None = None) -> np.ndarray:
    """``total`` plus each member's sum of ``v`` (rows, batch) over the block (:func:`_chunk_sums`)."""
    return _add_chunks(total, _chunk_sums(v, k0, alive))


def _steps(u: np.ndarray, prev, k0: int, alive: np.ndarray, prev_alive, full: bool = False):
    """``|u[k] - u[k-1]|`` for the block's rows k (rows k0 ..), the first against ``prev`` (the row
    before the block; none for the run's first block): ``(steps, k0 of the steps, their mask)``,
    the mask (both rows alive) None where all are (``full``: every member alive on every row of
    the block)."""
    if prev is None:
        both = None if full else alive[1:] & alive[:-1]
        d, k = np.abs(np.diff(u, axis=0)), k0 + 1
    else:
        d = np.empty(u.shape)
        np.subtract(u[1:], u[:-1], out=d[1:])
        np.subtract(u[0], prev, out=d[0])
        np.abs(d, out=d)
        k = k0
        if full and prev_alive.all():
            both = None
        else:
            both = np.empty(alive.shape, dtype=bool)
            np.logical_and(alive[1:], alive[:-1], out=both[1:])
            np.logical_and(alive[0], prev_alive, out=both[0])
    return d, k, (None if both is None or both.all() else both)


class Pose(tuple):
    """The true ``(x, y, theta)`` of a block, each (rows, batch), that computes ``abs`` (their
    absolute values, shared by the accumulators) once, on first use."""

    @functools.cached_property
    def abs(self) -> tuple:
        return tuple(np.abs(v) for v in self)


@dataclass(frozen=True)
class Context:
    """What every accumulator of one batch shares: ``batch`` members, the column ``names`` of
    the rows (index in ``col``), the control interval ``dt`` [s], ``n_steps``, the tolerances,
    the controller (its coordinates, switch time and bounds), the disturbance bounds (one
    pair, or a list of pairs, one per member) and the plant's constants (``metric_constants``:
    one dict, or a list of dicts, one per member; e.g. the traction the wheels carry)."""

    batch: int
    names: tuple[str, ...]
    dt: float
    n_steps: int
    tolerance: float = 0.01
    sigma_tolerance: float = 0.01
    controller: object = None
    d_bounds: object = None
    constants: object = None

    @property
    def col(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.names)}

    def bounds_of(self, b: int):
        return self.d_bounds[b] if isinstance(self.d_bounds, list) else self.d_bounds

    def constants_of(self, b: int) -> dict:
        c = self.constants
        return (c[b] if isinstance(c, list) else c) or {}


class Accumulator:
    """One metric (or a family computed together), streamed over blocks of rows.

    Subclasses set :attr:`needs` (columns that must be present for the metric to apply) and
    implement :meth:`update` and :meth:`result`. ``full`` in :meth:`update` says every member
    is alive on every row of the block (no masking needed: the common, fast case).
    """

    needs: tuple[str, ...] = ()

    @classmethod
    def applies(cls, ctx: Context) -> bool:
        return all(n in ctx.names for n in cls.needs)

    def __init__(self, ctx: Context):
        self.ctx = ctx
        self.c = ctx.col

    def update(self, k0: int, block: np.ndarray, alive: np.ndarray, full: bool, pose) -> None:
        """Rows ``k0 .. k0 + len(block) - 1``; ``pose`` is the true ``(x, y, theta)`` of the block,
        each (rows, batch)."""

    def result(self, b: int, final: dict, failed: bool, n_rows: int, m: dict) -> dict:
        """Member ``b``'s keys; ``final`` holds its final state, ``m`` the keys of the
        accumulators before this one (e.g. the settling time for the fixed-time ratio)."""
        return {}
