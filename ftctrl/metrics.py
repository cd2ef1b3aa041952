"""Run metrics, each defined in its docstring (and in docs/metrics.md).

Samples: the states at t_0 .. t_n (the n logged rows plus the final state), the inputs on
each hold [t_k, t_k + dt). Integrals use the left rectangle rule on the control grid, which is
exact for the held inputs.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from . import theory
from .loop import Trajectory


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


def physics_metrics(c: dict, dt: float) -> dict[str, float | None]:
    """Physics-only metrics (MuJoCo plant):

    - ``peak_torque``: max |wheel torque| [N m]; ``time_in_saturation``: time the inverse map
      saturated the wheel commands [s] (``saturation_fraction`` of the run);
    - ``peak_slip_lateral``, ``rms_slip_lateral``: lateral velocity at the axle midpoint [m/s];
    - ``peak_slip_long``: max |rim speed - ground speed| over both wheels [m/s].
    """
    n = len(c["t"])
    if n == 0:
        return {}
    lat = c["slip_lateral"]
    return {
        "peak_torque": float(max(np.max(np.abs(c["torque_l"])), np.max(np.abs(c["torque_r"])))),
        "time_in_saturation": float(np.sum(c["saturated"]) * dt),
        "saturation_fraction": float(np.mean(c["saturated"])),
        "peak_slip_lateral": float(np.max(np.abs(lat))),
        "rms_slip_lateral": float(np.sqrt(np.mean(lat**2))),
        "peak_slip_long": float(max(np.max(np.abs(c["slip_long_l"])), np.max(np.abs(c["slip_long_r"])))),
    }


def _none_if_nan(v: float) -> float | None:
    return None if (v is None or not math.isfinite(v)) else float(v)


def compute(
    traj: Trajectory,
    tolerance: float = 0.01,
    sigma_tolerance: float = 0.01,
    controller=None,
    d_bounds: tuple[float, float] | None = None,
) -> dict:
    """All metrics of one run, as a flat dict of floats / None (JSON-ready).

    Keys (times in s):

    - ``settling_time``: :func:`settling_time` of max(|x|, |y|, |theta|) with ``tolerance``;
      ``None`` for a failed run. ``settling_time_x``, ``_y``, ``_theta``: the same per state.
    - ``sigma_reaching_time``: :func:`reaching_time` of the sliding variable (controllers with one).
    - ``iae``, ``ise``, ``itae``: :func:`integral_errors`.
    - ``energy``: int (u0^2 + u1^2) dt; ``energy_u0``, ``energy_u1`` per input.
    - ``peak_u0``, ``peak_u1``: max |u|. ``tv_u0``, ``tv_u1``: :func:`total_variation_rate`.
    - ``z12_at_T1``: max(|Z1|, |Z2|) at the switch (Theorem 3 assumes 0).
    - ``fixed_time_bound``: T1 + T_z0(inf) of :mod:`ftctrl.theory`, with ``d0_bar`` the bound on
      |D0|; ``fixed_time_bound_from_state``: T1 + T_z0(|Z0(T1)|); ``polyakov_bound``: T1 + the
      closed form for (10); ``settling_over_bound``: measured / ``fixed_time_bound``;
      ``bound_conditions_met``: Z1, Z2 within ``tolerance`` at T1, post-switch Z2 gain > sup|D1|,
      sign gain of the Z0 law >= sup|D0|.
    """
    c = traj.columns
    t = traj.times()
    n = traj.n_rows
    dt = traj.dt
    x, y, th = traj.samples("x"), traj.samples("y"), traj.samples("theta")
    ok = traj.failure is None
    e = np.maximum(np.maximum(np.abs(x), np.abs(y)), np.abs(th))
    m: dict[str, float | None | bool] = {}
    m["settling_time"] = settling_time(t, e, tolerance) if ok else None
    for name, s in (("x", x), ("y", y), ("theta", th)):
        m[f"settling_time_{name}"] = settling_time(t, s, tolerance) if ok else None
    if "sigma" in c:
        m["sigma_reaching_time"] = reaching_time(c["t"], c["sigma"], sigma_tolerance)
    states = np.column_stack([c["x"], c["y"], c["theta"]]) if n else np.zeros((0, 3))
    m.update(integral_errors(c["t"], states, dt))
    u0, u1 = c["u0"], c["u1"]
    m["energy_u0"] = float(np.sum(u0**2) * dt)
    m["energy_u1"] = float(np.sum(u1**2) * dt)
    m["energy"] = m["energy_u0"] + m["energy_u1"]
    m["peak_u0"] = float(np.max(np.abs(u0))) if n else None
    m["peak_u1"] = float(np.max(np.abs(u1))) if n else None
    duration = n * dt
    m["tv_u0"] = total_variation_rate(u0, duration)
    m["tv_u1"] = total_variation_rate(u1, duration)
    m["duration_simulated"] = float(t[-1])
    if "torque_l" in c:
        m.update(physics_metrics(c, dt))
    if controller is not None:
        m.update(_fixed_time(traj, controller, tolerance, d_bounds, m["settling_time"]))
    return m


def _fixed_time(traj, controller, tolerance, d_bounds, settling) -> dict:
    T1 = controller.switch_time
    if T1 is None:
        return {}
    c = traj.columns
    k = int(np.searchsorted(c["t"], T1, side="right"))  # first row after the switch
    z_T1 = tuple(float(c[n][k]) for n in ("z0", "z1", "z2")) if k < traj.n_rows else None
    if d_bounds is None or not all(math.isfinite(b) for b in d_bounds):
        d_bounds = (
            float(np.max(np.abs(c["D0"]))) if traj.n_rows else 0.0,
            float(np.max(np.abs(c["D1"]))) if traj.n_rows else 0.0,
        )
    return fixed_time_metrics(controller, z_T1, tolerance, d_bounds, settling)


@functools.lru_cache(maxsize=256)
def _worst_case_bound(terms, k_sign, d0_bar) -> float:
    return theory.comparison_bound(terms, k_sign, d0_bar)


def fixed_time_metrics(controller, z_T1, tolerance, d_bounds, settling) -> dict:
    """The fixed-time keys of :func:`compute` from the chained state at the first row after T1
    (``z_T1``, or ``None`` if the run ended before it) and the disturbance bounds."""
    out: dict[str, float | None | bool] = {}
    T1 = controller.switch_time
    if T1 is None:
        return out
    if z_T1 is not None:
        z0_T1, z1_T1, z2_T1 = z_T1
        out["z12_at_T1"] = max(abs(z1_T1), abs(z2_T1))
    else:
        z0_T1 = None
        out["z12_at_T1"] = None
    comp = controller.z0_comparison()
    if comp is None or not controller.claims_fixed_time:
        return out
    terms, k_sign = comp
    d0_bar, d1_bar = d_bounds
    out["d0_bar"] = d0_bar
    out["d1_bar"] = d1_bar
    bound = _worst_case_bound(tuple(terms), k_sign, d0_bar)
    out["fixed_time_bound"] = _none_if_nan(T1 + bound)
    if z0_T1 is not None:
        out["fixed_time_bound_from_state"] = _none_if_nan(T1 + theory.comparison_bound(terms, k_sign, d0_bar, abs(z0_T1)))
    if len(terms) == 2 and terms[0][1] > 1.0 > terms[1][1] > 0.0:
        out["polyakov_bound"] = T1 + theory.polyakov_bound(terms[0][0], terms[0][1], terms[1][0], terms[1][1])
    hold_gain = controller.z2_hold_gain()
    out["bound_conditions_met"] = bool(
        out.get("z12_at_T1") is not None
        and out["z12_at_T1"] <= tolerance
        and hold_gain is not None
        and hold_gain > d1_bar
        and k_sign >= d0_bar
    )
    fb = out["fixed_time_bound"]
    out["settling_over_bound"] = (settling / fb) if (settling is not None and fb) else None
    return out


def _last_true(mask: np.ndarray, k0: int) -> np.ndarray:
    """Per column, the global row index (k0 + row) of the last True, or -1."""
    n = mask.shape[0]
    rev = np.argmax(mask[::-1], axis=0)
    return np.where(mask.any(axis=0), k0 + n - 1 - rev, -1)


class BatchMetrics:
    """Streaming form of :func:`compute` for a batch of runs, without a full log.

    :func:`ftctrl.loop.simulate_batch_metrics` feeds it blocks of rows, shape (rows, columns,
    batch), with a mask of the members alive at each row; :meth:`result` gives, per member, the
    same dict as :func:`compute` on that member's trajectory (tests check it). The state errors
    are on the true pose: columns ``x, y, theta`` where the plant adds them (physics with noisy
    or odometry feedback), else the chained state the controller saw.
    """

    def __init__(self, batch, names, dt, n_steps, tolerance=0.01, sigma_tolerance=0.01, controller=None, d_bounds=None):
        self.B, self.dt, self.n_steps = batch, dt, n_steps
        self.col = {n: i for i, n in enumerate(names)}
        self.tol, self.sig_tol = tolerance, sigma_tolerance
        self.controller, self.d_bounds = controller, d_bounds
        B = batch
        self.last_out = {k: np.full(B, -1, dtype=np.int64) for k in ("x", "y", "theta")}
        self.has_sigma = "sigma" in self.col
        self.has_pose = all(k in self.col for k in ("x", "y", "theta"))
        self.sig_last_def = np.full(B, -1, dtype=np.int64)
        self.sig_last_out = np.full(B, -1, dtype=np.int64)
        zero = np.zeros(B)
        self.sums = {k: zero.copy() for k in ("a", "a2", "ta", "e0", "e1", "tv0", "tv1")}
        self.peak0, self.peak1 = zero.copy(), zero.copy()
        self.prev_u = None
        self.rows = np.zeros(B, dtype=np.int64)
        self.memory_names = tuple(controller.memory_names) if controller is not None else ()
        self.last_row = np.full((4 + len(self.memory_names), B), np.nan)
        T1 = controller.switch_time if controller is not None else None
        self.k_T1 = int(np.searchsorted(np.arange(n_steps) * dt, T1, side="right")) if T1 is not None else None
        self.z_T1 = np.full((3, B), np.nan)

    def update(self, k0: int, block: np.ndarray, alive: np.ndarray) -> None:
        """Rows k0 .. k0 + len(block) - 1; ``alive`` (rows, batch) marks rows that exist."""
        c = self.col
        n = block.shape[0]
        full = bool(alive.all())  # the common block: every member alive on every row, no masking
        z0, z1, z2 = block[:, c["z0"]], block[:, c["z1"]], block[:, c["z2"]]
        if self.has_pose:  # the true pose, where the controller sees something else (noise, odometry)
            px, py, th = block[:, c["x"]], block[:, c["y"]], block[:, c["theta"]]
        else:
            px, py, th = z0, z1, np.arctan(z2)
        ax, ay, ath = np.abs(px), np.abs(py), np.abs(th)
        # the overall error max(|x|, |y|, |theta|) is out of tolerance exactly when one of them is,
        # so its last out-of-tolerance row is the latest of the three (taken in result())
        for key, v in (("x", ax), ("y", ay), ("theta", ath)):
            out = ~(v <= self.tol)
            self.last_out[key] = np.maximum(self.last_out[key], _last_true(out if full else alive & out, k0))
        if self.has_sigma:
            s = block[:, c["sigma"]]
            fin = np.isfinite(s)
            self.sig_last_def = np.maximum(self.sig_last_def, _last_true(fin if full else alive & fin, k0))
            idx = (k0 + np.arange(n))[:, None]
            outside = ~(np.abs(s) <= self.sig_tol) & (idx <= self.sig_last_def[None, :])
            self.sig_last_out = np.maximum(self.sig_last_out, _last_true(outside if full else alive & outside, k0))
        t = block[:, c["t"]]
        u0, u1 = block[:, c["u0"]], block[:, c["u1"]]
        sm = self.sums
        a = ax + ay + ath
        if full:
            sm["a"] += a.sum(axis=0)
            sm["a2"] += np.einsum("ij,ij->j", px, px) + np.einsum("ij,ij->j", py, py) + np.einsum("ij,ij->j", th, th)
            sm["ta"] += np.einsum("ij,ij->j", t, a)
            sm["e0"] += np.einsum("ij,ij->j", u0, u0)
            sm["e1"] += np.einsum("ij,ij->j", u1, u1)
            self.peak0 = np.maximum(self.peak0, np.maximum(u0.max(axis=0), -u0.min(axis=0)))
            self.peak1 = np.maximum(self.peak1, np.maximum(u1.max(axis=0), -u1.min(axis=0)))
            for key, u in (("tv0", u0), ("tv1", u1)):
                sm[key] += np.abs(np.diff(u, axis=0)).sum(axis=0)
        else:
            a = np.where(alive, a, 0.0)
            sm["a"] += a.sum(axis=0)
            sm["a2"] += np.where(alive, px * px + py * py + th * th, 0.0).sum(axis=0)
            sm["ta"] += (t * a).sum(axis=0)
            sm["e0"] += np.where(alive, u0 * u0, 0.0).sum(axis=0)
            sm["e1"] += np.where(alive, u1 * u1, 0.0).sum(axis=0)
            self.peak0 = np.maximum(self.peak0, np.where(alive, np.abs(u0), 0.0).max(axis=0))
            self.peak1 = np.maximum(self.peak1, np.where(alive, np.abs(u1), 0.0).max(axis=0))
            both = alive[1:] & alive[:-1]
            for key, u in (("tv0", u0), ("tv1", u1)):
                sm[key] += np.where(both, np.abs(u[1:] - u[:-1]), 0.0).sum(axis=0)
        if self.prev_u is not None:  # across the block boundary
            for key, u in (("tv0", u0), ("tv1", u1)):
                sm[key] += np.where(self.prev_alive & alive[0], np.abs(u[0] - self.prev_u[key]), 0.0)
        self.prev_u = {"tv0": u0[-1].copy(), "tv1": u1[-1].copy()}
        self.prev_alive = alive[-1].copy()
        self.rows += n if full else alive.sum(axis=0)
        # last logged row of every member still in this block: its state is the last good one
        mem_cols = [c[m] for m in self.memory_names]
        if full:
            last_row = block[-1]
            self.last_row[0] = last_row[c["t"]]
            self.last_row[1], self.last_row[2], self.last_row[3] = last_row[c["z0"]], last_row[c["z1"]], last_row[c["z2"]]
            for i, mc in enumerate(mem_cols):
                self.last_row[4 + i] = last_row[mc]
        else:
            last = _last_true(alive, k0)
            hit = last >= 0
            if hit.any():
                r = (last - k0)[hit]
                cols = np.flatnonzero(hit)
                self.last_row[0, hit] = block[r, c["t"], cols]
                self.last_row[1, hit] = z0[r, cols]
                self.last_row[2, hit] = z1[r, cols]
                self.last_row[3, hit] = z2[r, cols]
                for i, mc in enumerate(mem_cols):
                    self.last_row[4 + i, hit] = block[r, mc, cols]
        if self.k_T1 is not None and k0 <= self.k_T1 < k0 + n:
            r = self.k_T1 - k0
            self.z_T1 = np.where(alive[r], np.stack([z0[r], z1[r], z2[r]]), np.nan)

    def last_state(self, b: int):
        """``(z, memory, t)`` at the last logged row of member ``b`` (for a failed member)."""
        v = self.last_row[:, b]
        return (float(v[1]), float(v[2]), float(v[3])), tuple(float(x) for x in v[4:]), float(v[0])

    def result(self, b: int, final: dict, failed: bool) -> dict:
        """Metrics of member ``b``; ``final`` holds its final state (``t, z0, z1, z2, x, y, theta``)."""
        dt = self.dt
        n = int(self.rows[b])
        ok = not failed
        fx, fy, fth = abs(final["x"]), abs(final["y"]), abs(final["theta"])
        fe = {"all": max(fx, fy, fth), "x": fx, "y": fy, "theta": fth}

        def settle(key):
            if not ok or not (fe[key] <= self.tol):
                return None
            lo = self.last_out
            j = max(int(lo["x"][b]), int(lo["y"][b]), int(lo["theta"][b])) if key == "all" else int(lo[key][b])
            return 0.0 if j < 0 else (j + 1) * dt

        m: dict[str, float | None | bool] = {"settling_time": settle("all")}
        for key in ("x", "y", "theta"):
            m[f"settling_time_{key}"] = settle(key)
        if self.has_sigma:
            ld, lo = int(self.sig_last_def[b]), int(self.sig_last_out[b])
            m["sigma_reaching_time"] = None if (ld < 0 or lo == ld) else (0.0 if lo < 0 else (lo + 1) * dt)
        sm = self.sums
        m["iae"] = float(sm["a"][b] * dt)
        m["ise"] = float(sm["a2"][b] * dt)
        m["itae"] = float(sm["ta"][b] * dt)
        m["energy_u0"] = float(sm["e0"][b] * dt)
        m["energy_u1"] = float(sm["e1"][b] * dt)
        m["energy"] = m["energy_u0"] + m["energy_u1"]
        m["peak_u0"] = float(self.peak0[b]) if n else None
        m["peak_u1"] = float(self.peak1[b]) if n else None
        duration = n * dt
        m["tv_u0"] = float(sm["tv0"][b] / duration) if n > 1 else 0.0
        m["tv_u1"] = float(sm["tv1"][b] / duration) if n > 1 else 0.0
        m["duration_simulated"] = float(final["t"])
        if self.controller is not None:
            zt = self.z_T1[:, b]
            z_T1 = tuple(float(v) for v in zt) if np.all(np.isfinite(zt)) and self.k_T1 is not None and self.k_T1 < n else None
            bounds = self.d_bounds[b] if isinstance(self.d_bounds, list) else self.d_bounds  # per member, or one for all
            m.update(fixed_time_metrics(self.controller, z_T1, self.tol, bounds, m["settling_time"]))
        return m
