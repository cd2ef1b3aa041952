"""The built-in accumulators, one metric family each (docs/metrics.md)."""

from __future__ import annotations

import math

import numpy as np

from ..mathops import wrap
from .base import Accumulator, _add_chunks, _add_sum, _chunk_sums, _last_outside, _last_true, _steps
from .fixed_time import fixed_time_metrics


def _abs_pose(pose) -> tuple:
    """``|x|, |y|, |theta|`` of a block's pose, computed once per block where the pose carries them
    (:class:`ftctrl.metrics.Pose`), else here."""
    a = getattr(pose, "abs", None)
    return a if a is not None else tuple(np.abs(v) for v in pose)


class Settling(Accumulator):
    """``settling_time``: the earliest sample time after which max(|x|, |y|, |theta|) of the true
    pose stays within ``tolerance`` to the end (:func:`settling_time`; ``None`` for a failed run
    or outside at the end); ``settling_time_x``, ``_y``, ``_theta``: each state alone."""

    def __init__(self, ctx):
        super().__init__(ctx)
        self.last_out = {k: np.full(ctx.batch, -1, dtype=np.int64) for k in ("x", "y", "theta")}

    def update(self, k0, block, alive, full, pose):
        tol = self.ctx.tolerance
        # the overall error is out of tolerance exactly when one state is, so its last
        # out-of-tolerance row is the latest of the three (taken in result())
        for key, a in zip(("x", "y", "theta"), _abs_pose(pose)):
            last = _last_outside(a, tol, k0) if full else _last_true(alive & ~(a <= tol), k0)
            self.last_out[key] = np.maximum(self.last_out[key], last)

    def result(self, b, final, failed, n_rows, m):
        tol, dt = self.ctx.tolerance, self.ctx.dt
        fx, fy, fth = abs(final["x"]), abs(final["y"]), abs(float(wrap(final["theta"])))
        fe = {"all": max(fx, fy, fth), "x": fx, "y": fy, "theta": fth}
        lo = self.last_out

        def settle(key):
            if failed or not (fe[key] <= tol):
                return None
            j = max(int(lo["x"][b]), int(lo["y"][b]), int(lo["theta"][b])) if key == "all" else int(lo[key][b])
            return 0.0 if j < 0 else (j + 1) * dt

        out = {"settling_time": settle("all")}
        for key in ("x", "y", "theta"):
            out[f"settling_time_{key}"] = settle(key)
        return out


class SigmaReaching(Accumulator):
    """``sigma_reaching_time``: :func:`reaching_time` of the sliding variable ``sigma``
    (controllers that log one): within ``sigma_tolerance`` to the end of the sliding phase."""

    needs = ("sigma",)

    def __init__(self, ctx):
        super().__init__(ctx)
        self.last_def = np.full(ctx.batch, -1, dtype=np.int64)
        self.last_out = np.full(ctx.batch, -1, dtype=np.int64)

    def update(self, k0, block, alive, full, pose):
        s = block[:, self.c["sigma"]]
        if full:
            self._update_full(k0, s)
            return
        self._update(k0, s, alive)

    def _update_full(self, k0, s):
        """Every member alive: those with sigma finite on every row (one ``max``) need no mask of
        the defined rows, those with it NaN on every row (one ``fmax``) nothing at all."""
        n, B = s.shape
        a = np.abs(s)
        mx = a.max(axis=0)
        defined = np.isfinite(mx)  # finite on every row of the block
        if defined.any():
            self.last_def[defined] = k0 + n - 1
            last = _last_outside(a[:, defined], self.ctx.sigma_tolerance, k0) if not defined.all() else \
                _last_outside(a, self.ctx.sigma_tolerance, k0)
            self.last_out[defined] = np.maximum(self.last_out[defined], last)
        rest = np.flatnonzero(~defined)
        if rest.size:
            part = a if rest.size == B else a[:, rest]
            rest = rest[~np.isnan(np.fmax.reduce(part, axis=0))]  # not NaN on every row
            if rest.size:
                self._update(k0, s[:, rest], None, rest)

    def _update(self, k0, s, alive, members=slice(None)):
        fin = np.isfinite(s)
        last_def = np.maximum(self.last_def[members], _last_true(fin if alive is None else alive & fin, k0))
        self.last_def[members] = last_def
        idx = (k0 + np.arange(s.shape[0]))[:, None]
        outside = ~(np.abs(s) <= self.ctx.sigma_tolerance) & (idx <= last_def[None, :])
        self.last_out[members] = np.maximum(self.last_out[members], _last_true(outside if alive is None else alive & outside, k0))

    def result(self, b, final, failed, n_rows, m):
        ld, lo = int(self.last_def[b]), int(self.last_out[b])
        return {"sigma_reaching_time": None if (ld < 0 or lo == ld) else (0.0 if lo < 0 else (lo + 1) * self.ctx.dt)}


class IntegralErrors(Accumulator):
    """``iae``, ``ise``, ``itae``: :func:`integral_errors` of the true pose over the rows."""

    needs = ("t",)

    def __init__(self, ctx):
        super().__init__(ctx)
        self.sums = {k: np.zeros(ctx.batch) for k in ("a", "a2", "ta")}

    def update(self, k0, block, alive, full, pose):
        px, py, th = pose
        ax, ay, ath = _abs_pose(pose)
        a = ax + ay
        a += ath  # |x| + |y| + |theta|
        sm, m = self.sums, (None if full else alive)  # per member, in chunks (base._chunk_sums): one arithmetic
        sm["a"] = _add_sum(sm["a"], a, k0, m)
        sq, tmp = px * px, py * py
        sq += tmp
        sq += np.multiply(th, th, out=tmp)  # x^2 + y^2 + theta^2
        sm["a2"] = _add_sum(sm["a2"], sq, k0, m)
        sm["ta"] = _add_sum(sm["ta"], np.multiply(block[:, self.c["t"]], a, out=a), k0, m)

    def result(self, b, final, failed, n_rows, m):
        dt, sm = self.ctx.dt, self.sums
        return {"iae": float(sm["a"][b] * dt), "ise": float(sm["a2"][b] * dt), "itae": float(sm["ta"][b] * dt)}


class InputEffort(Accumulator):
    """Per input ``u`` of the controller (``u0, u1``, or ``v_cmd, omega_cmd`` for a unicycle
    controller): ``energy_<u>`` = int u^2 dt, ``peak_<u>`` = max |u|, ``tv_<u>`` = chattering
    (:func:`total_variation_rate`); ``energy``: the sum over the inputs."""

    def __init__(self, ctx):
        super().__init__(ctx)
        ctrl = ctx.controller
        self.inputs = tuple(ctrl.input_names) if ctrl is not None else ("u0", "u1")
        z = np.zeros(ctx.batch)
        self.energy = [z.copy() for _ in self.inputs]
        self.peak = [z.copy() for _ in self.inputs]
        self.tv = [z.copy() for _ in self.inputs]
        self.prev = self.prev_alive = None

    @classmethod
    def applies(cls, ctx):
        ctrl = ctx.controller
        return all(n in ctx.names for n in (ctrl.input_names if ctrl is not None else ("u0", "u1")))

    def update(self, k0, block, alive, full, pose):
        us = [block[:, self.c[n]] for n in self.inputs]
        m = None if full else alive
        for i, u in enumerate(us):
            self.energy[i] = _add_sum(self.energy[i], u * u, k0, m)
            if full:
                self.peak[i] = np.maximum(self.peak[i], np.maximum(u.max(axis=0), -u.min(axis=0)))
            else:
                self.peak[i] = np.maximum(self.peak[i], np.where(alive, np.abs(u), 0.0).max(axis=0))
            d, kd, md = _steps(u, None if self.prev is None else self.prev[i], k0, alive, self.prev_alive, full)
            self.tv[i] = _add_sum(self.tv[i], d, kd, md)  # the steps from the row before the block on
        self.prev = [u[-1].copy() for u in us]
        self.prev_alive = alive[-1].copy()

    def result(self, b, final, failed, n_rows, m):
        dt = self.ctx.dt
        out: dict = {}
        for i, name in enumerate(self.inputs):
            out[f"energy_{name}"] = float(self.energy[i][b] * dt)
        out["energy"] = sum(out[f"energy_{name}"] for name in self.inputs)
        duration = n_rows * dt
        for i, name in enumerate(self.inputs):
            out[f"peak_{name}"] = float(self.peak[i][b]) if n_rows else None
        for i, name in enumerate(self.inputs):
            out[f"tv_{name}"] = float(self.tv[i][b] / duration) if n_rows > 1 else 0.0
        return out


class Duration(Accumulator):
    """``duration_simulated``: the time reached (shorter than ``duration`` for a failed run)."""

    def result(self, b, final, failed, n_rows, m):
        return {"duration_simulated": float(final["t"])}


class Saturation(Accumulator):
    """``time_in_saturation``: the time the wheel commands were saturated [s] (the robot's inverse
    map, or the ideal plant's actuator); ``saturation_fraction``: that share of the run."""

    needs = ("saturated",)

    def __init__(self, ctx):
        super().__init__(ctx)
        self.sat = np.zeros(ctx.batch)

    def update(self, k0, block, alive, full, pose):
        v = block[:, self.c["saturated"]]
        self.sat = _add_sum(self.sat, v, k0, None if full else alive)

    def result(self, b, final, failed, n_rows, m):
        if not n_rows:
            return {}
        return {"time_in_saturation": float(self.sat[b] * self.ctx.dt), "saturation_fraction": float(self.sat[b] / n_rows)}


class Physics(Accumulator):
    """Physics metrics, from the MuJoCo plant's columns:

    - ``peak_torque``: max |wheel torque| [N m];
    - ``peak_slip_lateral``, ``rms_slip_lateral``: lateral velocity at the axle midpoint [m/s];
    - ``peak_slip_long``: max |rim speed - ground speed| over both wheels [m/s].
    """

    needs = ("torque_l", "torque_r", "slip_lateral", "slip_long_l", "slip_long_r")

    def __init__(self, ctx):
        super().__init__(ctx)
        z = np.zeros(ctx.batch)
        self.peak_torque, self.peak_lat, self.lat2, self.peak_long = z.copy(), z.copy(), z.copy(), z.copy()

    def update(self, k0, block, alive, full, pose):
        c = self.c

        def col(name):
            v = np.abs(block[:, c[name]])
            return v if full else np.where(alive, v, 0.0)

        self.peak_torque = np.maximum(self.peak_torque, np.maximum(col("torque_l").max(axis=0), col("torque_r").max(axis=0)))
        lat = col("slip_lateral")
        self.peak_lat = np.maximum(self.peak_lat, lat.max(axis=0))
        self.lat2 = _add_sum(self.lat2, lat * lat, k0, None if full else alive)
        self.peak_long = np.maximum(self.peak_long, np.maximum(col("slip_long_l").max(axis=0), col("slip_long_r").max(axis=0)))

    def result(self, b, final, failed, n_rows, m):
        if not n_rows:
            return {}
        return {
            "peak_torque": float(self.peak_torque[b]),
            "peak_slip_lateral": float(self.peak_lat[b]),
            "rms_slip_lateral": float(np.sqrt(self.lat2[b] / n_rows)),
            "peak_slip_long": float(self.peak_long[b]),
        }


class _Peaks(Accumulator):
    """The peak of each of :attr:`needs` over the alive rows, per member."""

    def __init__(self, ctx):
        super().__init__(ctx)
        self.peak = {n: np.zeros(ctx.batch) for n in self.needs}

    def update(self, k0, block, alive, full, pose):
        for n in self.needs:
            v = np.abs(block[:, self.c[n]])
            self.peak[n] = np.maximum(self.peak[n], (v if full else np.where(alive, v, 0.0)).max(axis=0))


class Traction(_Peaks):
    """What the disturbance wrench (or raw ``mujoco.forces``) asks of the wheels, from the MuJoCo
    plant's ``traction_force_ratio`` and ``traction_torque_ratio`` columns (|horizontal chassis
    force| / (mu N), |yaw torque| / (mu N L / 2) at each step; N the wheels' normal load):

    - ``traction_force_ratio``, ``traction_torque_ratio``: their peaks over the run (above 1 the
      wheels cannot hold the robot; ``servo_inverse``'s force grows as 1 / cos(theta) near the
      singularity, so a run that ends there peaks high);
    - ``traction_force_ratio_nominal``, ``traction_torque_ratio_nominal`` (``servo_inverse``): the
      same at heading 0 over the whole horizon, what the disturbance asks whatever the controller
      does (the force's least over the heading; the torque's most);
    - the plant's constants: ``traction_normal_load`` [N], ``traction_mu``,
      ``traction_available_force`` [N], ``traction_available_torque`` [N m], and the peak demands
      ``traction_peak_force`` [N], ``traction_peak_torque`` [N m].
    """

    needs = ("traction_force_ratio", "traction_torque_ratio")

    def result(self, b, final, failed, n_rows, m):
        if not n_rows:
            return {}
        f, t = float(self.peak["traction_force_ratio"][b]), float(self.peak["traction_torque_ratio"][b])
        out = {"traction_force_ratio": f, "traction_torque_ratio": t}
        c = self.ctx.constants_of(b)
        for k in ("traction_force_ratio_nominal", "traction_torque_ratio_nominal", "traction_normal_load", "traction_mu",
                  "traction_available_force", "traction_available_torque"):
            if k in c:
                out[k] = float(c[k])
        if "traction_available_force" in c:
            out["traction_peak_force"] = f * float(c["traction_available_force"])
            out["traction_peak_torque"] = t * float(c["traction_available_torque"])
        return out


class RateLimited(Accumulator):
    """``time_rate_limited`` [s] and ``rate_limited_fraction``: how long ``mujoco.rate_limit``
    changed the wheel set-points (its ``rate_limited`` column); ``rate_limit_accel`` [rad/s^2]:
    the limit (the plant's constant)."""

    needs = ("rate_limited",)

    def __init__(self, ctx):
        super().__init__(ctx)
        self.n = np.zeros(ctx.batch)

    def update(self, k0, block, alive, full, pose):
        v = block[:, self.c["rate_limited"]]
        self.n = _add_sum(self.n, v, k0, None if full else alive)

    def result(self, b, final, failed, n_rows, m):
        if not n_rows:
            return {}
        out = {"time_rate_limited": float(self.n[b] * self.ctx.dt), "rate_limited_fraction": float(self.n[b] / n_rows)}
        a = self.ctx.constants_of(b).get("rate_limit_accel")
        if a is not None:
            out["rate_limit_accel"] = float(a)
        return out


class FixedTime(Accumulator):
    """The fixed-time keys (controllers with a switch time T1, in chained coordinates):
    ``z12_at_T1`` = max(|Z1|, |Z2|) at the first row after T1 (Theorem 3 assumes 0) and the
    bounds of :func:`fixed_time_metrics`."""

    needs = ("t", "z0", "z1", "z2")

    @classmethod
    def applies(cls, ctx):
        ctrl = ctx.controller
        return super().applies(ctx) and ctrl is not None and ctrl.switch_time is not None

    def __init__(self, ctx):
        super().__init__(ctx)
        T1 = ctx.controller.switch_time
        self.k_T1 = int(np.searchsorted(np.arange(ctx.n_steps) * ctx.dt, T1, side="right"))
        self.z_T1 = np.full((3, ctx.batch), np.nan)

    def update(self, k0, block, alive, full, pose):
        n = block.shape[0]
        if k0 <= self.k_T1 < k0 + n:
            r = self.k_T1 - k0
            c = self.c
            z = np.stack([block[r, c["z0"]], block[r, c["z1"]], block[r, c["z2"]]])
            self.z_T1 = np.where(alive[r], z, np.nan)

    def result(self, b, final, failed, n_rows, m):
        zt = tuple(float(v) for v in self.z_T1[:, b])
        z_T1 = zt if all(map(math.isfinite, zt)) and self.k_T1 < n_rows else None
        return fixed_time_metrics(self.ctx.controller, z_T1, self.ctx.tolerance, self.ctx.bounds_of(b), m["settling_time"])


# the metrics every run gets, in this order (their keys in this order in summary.json)
class BodyInputs(Accumulator):
    """The body speeds the controller asked for, the same quantity for every controller (what
    ``ftctrl bench`` scores effort and chattering on): a chained controller's inputs through (8)
    at its own fed heading, v = u0 sqrt(1 + z2^2), omega = u1 / (1 + z2^2) (also where the MuJoCo
    plant logs its ``v_cmd, omega_cmd``: a streamed batch has no such columns, and one formula
    keeps a run's numbers the same on every path), else a unicycle controller's ``v_cmd, omega_cmd``.
    ``energy_body`` = int (v^2 + omega^2) dt [m^2/s + rad^2/s], ``tv_body`` = (TV(v) + TV(omega)) /
    duration [m/s^2 + rad/s^2] (:func:`total_variation_rate`)."""

    @classmethod
    def applies(cls, ctx):
        return all(n in ctx.names for n in ("v_cmd", "omega_cmd")) or all(n in ctx.names for n in ("u0", "u1", "z2"))

    def __init__(self, ctx):
        super().__init__(ctx)
        self.logged = not all(n in ctx.names for n in ("u0", "u1", "z2"))
        z = np.zeros(ctx.batch)
        self.energy, self.tv = z.copy(), z.copy()
        self.prev, self.prev_alive = (None, None), None

    def _speeds(self, block):
        c = self.c
        if self.logged:
            return block[:, c["v_cmd"]], block[:, c["omega_cmd"]]
        q = block[:, c["z2"]] ** 2
        q += 1.0  # 1 + z2^2 = sec^2(theta) at the fed heading, (8)
        v = np.sqrt(q)
        v *= block[:, c["u0"]]
        return v, np.divide(block[:, c["u1"]], q, out=q)

    def update(self, k0, block, alive, full, pose):
        v, w = self._speeds(block)
        m = None if full else alive  # per member, in chunks (base._chunk_sums); v and w apart, added chunk by chunk
        sq = v * v
        ev = _chunk_sums(sq, k0, m)
        self.energy = _add_chunks(self.energy, ev + _chunk_sums(np.multiply(w, w, out=sq), k0, m))
        dv, kd, md = _steps(v, self.prev[0], k0, alive, self.prev_alive, full)
        dw, _, _ = _steps(w, self.prev[1], k0, alive, self.prev_alive, full)
        self.tv = _add_chunks(self.tv, _chunk_sums(dv, kd, md) + _chunk_sums(dw, kd, md))
        self.prev = (v[-1].copy(), w[-1].copy())
        self.prev_alive = alive[-1].copy()

    def result(self, b, final, failed, n_rows, m):
        dt = self.ctx.dt
        return {"energy_body": float(self.energy[b] * dt),
                "tv_body": float(self.tv[b] / (n_rows * dt)) if n_rows > 1 else 0.0}


FINAL_WINDOW_S = 1.0  # the window of final_window_error [s]


class FinalWindow(Accumulator):
    """``final_window_error``: max(|x|, |y|, |theta|) of the true pose (theta wrapped to (-pi, pi])
    over the last :data:`FINAL_WINDOW_S` of the run's rows and its final state: the ultimate
    bound ``ftctrl bench`` scores. ``None`` for a failed run."""

    def __init__(self, ctx):
        super().__init__(ctx)
        self.k_from = max(0, ctx.n_steps - int(round(FINAL_WINDOW_S / ctx.dt)))
        self.peak = np.zeros(ctx.batch)

    def update(self, k0, block, alive, full, pose):
        n = block.shape[0]
        if k0 + n <= self.k_from:
            return
        r0 = max(0, self.k_from - k0)
        ax, ay, ath = _abs_pose(pose)
        e = np.maximum(np.maximum(ax[r0:], ay[r0:]), ath[r0:])
        if not full:
            e = np.where(alive[r0:], e, 0.0)
        self.peak = np.maximum(self.peak, np.where(np.isfinite(e), e, np.inf).max(axis=0))

    def result(self, b, final, failed, n_rows, m):
        if failed:
            return {"final_window_error": None}
        fe = max(abs(final["x"]), abs(final["y"]), abs(float(wrap(final["theta"]))))
        return {"final_window_error": float(max(self.peak[b], fe))}
