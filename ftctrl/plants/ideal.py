"""The ideal (kinematic) plants, integrated with fixed-step RK4 over each control hold.

Two models (``ideal.model`` in a scenario):

- ``chained`` (default): the chained form (9) as printed,
  ``dZ0 = U0 + D0,  dZ1 = U0 Z2,  dZ2 = U1 + D1``; x = Z0, y = Z1, theta = atan(Z2).
- ``unicycle``: the unicycle kinematics (7), ``dx = cos(theta) v, dy = sin(theta) v,
  dtheta = omega``, driven through the inverse of (8) with the disturbances entering the chained
  inputs as in (9): ``v = (U0 + D0) / cos(theta)``, ``omega = (U1 + D1) cos^2(theta)``. Here D0
  perturbs dy/dt as well (dZ1 = (U0 + D0) Z2), which the printed (9) omits (docs/interpretations.md, row 2).

Inputs are held in the controller's coordinates (``inputs``): a chained controller holds
``(U0, U1)`` as above; a unicycle controller holds ``(v, omega)``, with the disturbances of (9)
entering the same way, ``v + D0 / cos(theta)`` and ``omega + D1 cos^2(theta)`` (on the chained
model through ``theta = atan(Z2)``). The unicycle plant returns the pose ``(x, y, theta)``, the
chained plant ``(Z0, Z1, Z2)``.

The disturbance is sampled once, vectorised, at the RK4 stage times of every hold: t_k,
t_k + dt/2 and the left limit of t_k + dt (so piecewise-constant terms switch exactly at hold
boundaries). The map (8) is singular at |theta| = pi/2: a run fails within ``theta_margin`` of
it when the plant is the chained form or its inputs are chained (a unicycle plant driven in
``(v, omega)`` turns through pi/2 freely, unless a non-zero D0 has to enter through 1/cos(theta)).
A state beyond ``state_limit`` or a non-finite state raises :class:`RunFailure`.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from ..disturbances import Disturbance
from ..mathops import ARRAY, SCALAR, Ops
from . import PlantEntry, register
from .base import Plant, RunFailure, disturbance_singularity_reason, singularity_reason
from .inverse_map import chained_to_unicycle, wheel_commands

Model = Literal["chained", "unicycle"]


def chained_rhs(s, u0, u1, d0, d1, ops: Ops):
    """Eq. (9): ``s = (z0, z1, z2)``."""
    return (u0 + d0, u0 * s[2], u1 + d1)


def unicycle_rhs(s, u0, u1, d0, d1, ops: Ops):
    """Eq. (7) with ``v, omega`` from the inverse of (8): ``s = (x, y, theta)``."""
    c = ops.cos(s[2])
    v = (u0 + d0) / c  # (8): U0 = v cos(theta)
    omega = (u1 + d1) * c * c  # (8): U1 = omega sec^2(theta)
    return (c * v, ops.sin(s[2]) * v, omega)


def unicycle_vw_rhs(s, v, omega, d0, d1, ops: Ops):
    """Eq. (7) with held ``(v, omega)`` and the disturbances of (9) through (8)."""
    c = ops.cos(s[2])
    v = v + d0 / c
    return (c * v, ops.sin(s[2]) * v, omega + d1 * c * c)


def chained_vw_rhs(s, v, omega, d0, d1, ops: Ops):
    """Eq. (9) with held ``(v, omega)``: ``U0 = v cos(theta)``, ``U1 = omega sec^2(theta)``,
    ``theta = atan(Z2)`` (so ``cos(theta) = 1 / sqrt(1 + Z2^2)``)."""
    q = 1.0 + s[2] * s[2]
    u0 = v / ops.sqrt(q)  # (not q ** 0.5: pow on floats, sqrt on arrays)
    return (u0 + d0, u0 * s[2], omega * q + d1)


def unicycle_body_rhs(s, u0, u1, d0, d1, ops: Ops):
    """(7) with chained inputs through (8) and D0, D1 as body-speed errors (``disturbance_reading:
    body``): ``v = U0 / cos(theta) + D0``, ``omega = U1 cos^2(theta) + D1``."""
    c = ops.cos(s[2])
    v = u0 / c + d0
    return (c * v, ops.sin(s[2]) * v, u1 * c * c + d1)


def unicycle_vw_body_rhs(s, v, omega, d0, d1, ops: Ops):
    """(7) with held ``(v, omega)`` and D0, D1 as body-speed errors: ``v + D0``, ``omega + D1``."""
    v = v + d0
    return (ops.cos(s[2]) * v, ops.sin(s[2]) * v, omega + d1)


def rk4(f, s, h, u0, u1, da, dm, db, ops: Ops):
    """One classical RK4 step of ``ds/dt = f(s, u0, u1, D(t))`` with held ``u`` and ``D`` at the
    three stage times (``da`` at t, ``dm`` at t + h/2, ``db`` at t + h; pairs (D0, D1))."""
    hh = 0.5 * h
    k1 = f(s, u0, u1, da[0], da[1], ops)
    k2 = f((s[0] + hh * k1[0], s[1] + hh * k1[1], s[2] + hh * k1[2]), u0, u1, dm[0], dm[1], ops)
    k3 = f((s[0] + hh * k2[0], s[1] + hh * k2[1], s[2] + hh * k2[2]), u0, u1, dm[0], dm[1], ops)
    k4 = f((s[0] + h * k3[0], s[1] + h * k3[1], s[2] + h * k3[2]), u0, u1, db[0], db[1], ops)
    h6 = h / 6.0
    return (
        s[0] + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        s[1] + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
        s[2] + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
    )


def rk4_n(f, s, h, u0, u1, da, dm, db):
    """Classical RK4 for the actuated unicycle's five states ``(x, y, theta, v, omega)`` (floats),
    written out (no per-stage generators: the single run's hot path)."""
    hh = 0.5 * h
    s0, s1, s2, s3, s4 = s
    k1 = f(s, u0, u1, da[0], da[1])
    k2 = f((s0 + hh * k1[0], s1 + hh * k1[1], s2 + hh * k1[2], s3 + hh * k1[3], s4 + hh * k1[4]), u0, u1, dm[0], dm[1])
    k3 = f((s0 + hh * k2[0], s1 + hh * k2[1], s2 + hh * k2[2], s3 + hh * k2[3], s4 + hh * k2[4]), u0, u1, dm[0], dm[1])
    k4 = f((s0 + h * k3[0], s1 + h * k3[1], s2 + h * k3[2], s3 + h * k3[3], s4 + h * k3[4]), u0, u1, db[0], db[1])
    h6 = h / 6.0
    return (s0 + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]), s1 + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            s2 + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]), s3 + h6 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
            s4 + h6 * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4]))


def actuated_rhs(tau_v: float, tau_w: float, body: bool = False):
    """(7) driven by body speeds that follow the held commands ``(v_c, omega_c)`` through
    first-order lags: ``s = (x, y, theta, v, omega)``, ``dv/dt = (v_c - v) / tau_v`` (``tau = 0``:
    ``v = v_c``), with the disturbances of (9) entering as in :func:`unicycle_vw_rhs`."""

    def f(s, v_c, w_c, d0, d1):
        c, sn = math.cos(s[2]), math.sin(s[2])
        v = s[3] if tau_v > 0.0 else v_c
        w = s[4] if tau_w > 0.0 else w_c
        ve = v + d0 if body else v + d0 / c
        return (c * ve, sn * ve, w + (d1 if body else d1 * c * c), (v_c - s[3]) / tau_v if tau_v > 0.0 else 0.0,
                (w_c - s[4]) / tau_w if tau_w > 0.0 else 0.0)

    return f


def rk4_chained(s, h, u0, u1, da, dm, db):
    """Classical RK4 on (9), written out: (9) does not depend on z0, z1 and is linear in z2, so
    the four stages collapse to a few products (same result as :func:`rk4` up to rounding).
    Works on floats and arrays alike (no math functions)."""
    k1_2 = u1 + da[1]
    k2_2 = u1 + dm[1]  # = k3_2: the z2 rate does not depend on the state
    h6 = h / 6.0
    return (
        s[0] + h6 * (6.0 * u0 + da[0] + 4.0 * dm[0] + db[0]),
        s[1] + h6 * u0 * (6.0 * s[2] + h * (k1_2 + 2.0 * k2_2)),
        s[2] + h6 * (k1_2 + 4.0 * k2_2 + u1 + db[1]),
    )


def sample_disturbance(disturbance: Disturbance | list[Disturbance], dt: float, n_steps: int):
    """Disturbance at the RK4 stage times of every hold.

    Returns ``(at, mid, end)``, each a pair ``(D0, D1)`` of arrays of shape (n_steps,) for one
    disturbance, or (n_steps, batch) for a list of disturbances (one per batch member).
    """
    k = np.arange(n_steps, dtype=float)
    t_at = k * dt
    t_mid = (k + 0.5) * dt
    t_end = (k + 1.0) * dt - 1e-9 * dt  # left limit of the hold's end
    if isinstance(disturbance, Disturbance):
        return tuple(disturbance(t) for t in (t_at, t_mid, t_end))
    out = []
    for t in (t_at, t_mid, t_end):
        seen: dict = {}  # members with equal disturbances (a sweep's cases) are sampled once
        pairs = [seen[d] if d in seen else seen.setdefault(d, d(t)) for d in disturbance]
        out.append((np.stack([p[0] for p in pairs], axis=1), np.stack([p[1] for p in pairs], axis=1)))
    return tuple(out)


class _IdealBase:
    """Settings shared by the single and the batched ideal plant."""

    name = "ideal"

    def _setup(self, model, dt, n_steps, theta_margin, state_limit, inputs, reading="chained"):
        if model not in ("chained", "unicycle"):
            raise ValueError(f"unknown ideal model {model!r}")
        if inputs not in ("chained", "unicycle"):
            raise ValueError(f"unknown input coordinates {inputs!r}")
        self.model = model
        self.state_coordinates = model
        self.input_coordinates = inputs
        self.dt = float(dt)
        self.n_steps = int(n_steps)
        self.theta_max = math.pi / 2 - theta_margin
        self.z2_max = math.tan(self.theta_max)
        self.state_limit = float(state_limit)
        # the heading limit: the chained plant (its Z2), or chained inputs through (8)
        self.check_theta = model == "chained" or inputs == "chained"
        self.body = reading == "body"
        if model == "chained":
            self.rhs = chained_rhs if inputs == "chained" else chained_vw_rhs
        elif self.body:
            self.rhs = unicycle_body_rhs if inputs == "chained" else unicycle_vw_body_rhs
        else:
            self.rhs = unicycle_rhs if inputs == "chained" else unicycle_vw_rhs

    def _d0_is_zero(self, *arrays) -> bool:
        return all(not np.any(a) for a in arrays)


class IdealPlant(_IdealBase, Plant):
    """Kinematic plant (chained form or unicycle) for a single run (Python-float fast path).

    Args:
        model: ``"chained"`` or ``"unicycle"``.
        initial: ``(x, y, theta)`` in m, m, rad, with |theta| < pi/2.
        disturbance: D0, D1 signals.
        dt: control interval (s); n_steps: number of holds.
        theta_margin: fail when |theta| >= pi/2 - theta_margin (rad), where (8) applies.
        state_limit: fail when |x| or |y| exceeds it (m).
        inputs: the controller's coordinates, ``"chained"`` (held U0, U1) or ``"unicycle"``
            (held v, omega).
    """

    def __init__(
        self,
        model: Model,
        initial: tuple[float, float, float],
        disturbance: Disturbance,
        dt: float,
        n_steps: int,
        theta_margin: float = 1e-3,
        state_limit: float = 1e6,
        inputs: str = "chained",
        actuator=None,
        reading: str = "chained",
    ):
        self._setup(model, dt, n_steps, theta_margin, state_limit, inputs, reading)
        self.initial = tuple(float(v) for v in initial)
        self._actuator(actuator)
        at, mid, end = sample_disturbance(disturbance, dt, n_steps)
        self.D_at = at  # (D0, D1) at t_k, logged
        # lists of (D0, D1) pairs: indexing Python lists is the fast path for scalar runs
        self._da = list(zip(at[0].tolist(), at[1].tolist()))
        self._dm = list(zip(mid[0].tolist(), mid[1].tolist()))
        self._db = list(zip(end[0].tolist(), end[1].tolist()))
        # a unicycle plant in (v, omega) meets 1/cos(theta) only through a non-zero D0
        self._d0_singular = not self.check_theta and not self.body and not self._d0_is_zero(at[0], mid[0], end[0])
        self.reset()

    def _actuator(self, spec) -> None:
        """``ideal.actuator`` (:class:`ftctrl.scenario.ActuatorSpec`): wheel speed commands and
        lags between the held inputs and (7); off (``None`` or inactive): the plain plant."""
        self.act = spec if (spec is not None and spec.active) else None
        if self.act is None:
            return
        if self.model != "unicycle":
            raise ValueError("an actuator needs the unicycle model")
        from .inverse_map import DiffDrive

        a = self.act
        w_max = a.wheel_speed_limit if a.wheel_speed_limit is not None else math.inf
        self.drive = DiffDrive(a.wheel_radius or 1.0, a.track or 1.0, w_max, a.saturation)
        self._act_rhs = actuated_rhs(a.lag_v, a.lag_omega, self.body)
        self.columns_extra = ("v_cmd", "omega_cmd", "wheel_cmd_l", "wheel_cmd_r", "saturated", "v", "omega")

    def _to_internal(self, x, y, theta):
        return (x, y, math.tan(theta)) if self.model == "chained" else (x, y, theta)

    def reset(self):
        self._s = self._to_internal(*self.initial)
        if self.act is not None:
            self._s = (*self._s, 0.0, 0.0)  # at rest
            self._rows: list[tuple] = []
        return self._s[:3]

    def _step_actuated(self, k, a, b):
        s = self._s
        if self.input_coordinates == "chained":  # (8) inverted once per hold, at its start (as on the robot)
            v_c, w_c = chained_to_unicycle(SCALAR, a, b, s[2])
        else:
            v_c, w_c = a, b
        act = self.act
        if act.wheel_speed_limit is not None:
            wl, wr, sat = wheel_commands(SCALAR, v_c, w_c, self.drive)
            R, L = self.drive.radius, self.drive.track
            v_s, w_s = 0.5 * R * (wl + wr), R * (wr - wl) / L
        else:
            wl = wr = math.nan
            sat, v_s, w_s = False, v_c, w_c
        self._rows.append((v_c, w_c, wl, wr, 1.0 if sat else 0.0,
                           s[3] if act.lag_v > 0.0 else v_s, s[4] if act.lag_omega > 0.0 else w_s))
        return rk4_n(self._act_rhs, s, self.dt, v_s, w_s, self._da[k], self._dm[k], self._db[k])

    def step(self, k, u0, u1):
        if self.act is not None:
            s = self._step_actuated(k, u0, u1)
        elif self.rhs is chained_rhs:
            s = rk4_chained(self._s, self.dt, u0, u1, self._da[k], self._dm[k], self._db[k])
        else:
            s = rk4(self.rhs, self._s, self.dt, u0, u1, self._da[k], self._dm[k], self._db[k], SCALAR)
        lim = self.state_limit
        if self.model == "chained":
            ok = abs(s[0]) <= lim and abs(s[1]) <= lim and abs(s[2]) <= self.z2_max
        elif self.check_theta or self._d0_singular:
            ok = abs(s[0]) <= lim and abs(s[1]) <= lim and abs(s[2]) <= self.theta_max
        else:
            ok = abs(s[0]) <= lim and abs(s[1]) <= lim and math.isfinite(s[2])
        if not ok:
            raise RunFailure(_reason(s, self.model, lim, self.theta_max, self.z2_max, self._d0_singular),
                             _state(s[:3], self.model))
        self._s = s
        return s if self.act is None else s[:3]

    def columns(self, states, start, stop):
        out = {**pose_columns(states, self.input_coordinates), "D0": self.D_at[0][start:stop], "D1": self.D_at[1][start:stop]}
        if self.act is not None:
            rows = np.array(self._rows[start:stop], dtype=float).reshape(-1, len(self.columns_extra))
            out.update({n: rows[:, i].copy() for i, n in enumerate(self.columns_extra)})
        return out

    def final_pose(self) -> dict[str, float]:
        s = self._s
        th = math.atan(s[2]) if self.model == "chained" else s[2]
        return {"x": float(s[0]), "y": float(s[1]), "theta": float(th)}


class IdealPlantBatch(_IdealBase):
    """Kinematic plant for a batch of runs: every state is an array of shape (batch,).

    Same arguments as :class:`IdealPlant`, but ``initial`` holds three arrays of shape (batch,)
    and ``disturbance`` may be one :class:`Disturbance` for all or a list, one per member.
    ``step`` returns the new chained state and a boolean mask of members that failed this step;
    the caller decides what to do with them.
    """

    metric_columns: tuple[str, ...] = ()
    step_columns: tuple[str, ...] = ()

    def __init__(self, model, initial, disturbance, dt, n_steps, theta_margin=1e-3, state_limit=1e6, inputs="chained",
                 reading="chained"):
        self._setup(model, dt, n_steps, theta_margin, state_limit, inputs, reading)
        # (9) written out (rk4_chained) takes an input the same for every member as the float itself:
        # the same arithmetic per member, fewer array operations (ftctrl.loop._batch_loop)
        self.float_inputs = self.rhs is chained_rhs
        x, y, th = (np.asarray(v, dtype=float) for v in initial)
        self.batch = x.shape[0]
        self._initial = (x, y, np.tan(th) if model == "chained" else th)
        self.D_at, self.D_mid, self.D_end = sample_disturbance(disturbance, dt, n_steps)
        self._d0_singular = (not self.check_theta and not self.body
                             and not self._d0_is_zero(self.D_at[0], self.D_mid[0], self.D_end[0]))
        if self._d0_singular and self.D_at[0].ndim == 2:  # members with their own D0: per member, as each alone
            self._d0_singular = np.array([not self._d0_is_zero(*(d[0][:, i] for d in (self.D_at, self.D_mid, self.D_end)))
                                          for i in range(self.batch)])
        if isinstance(disturbance, Disturbance):
            self.d_bounds = sampled_bounds(disturbance, self.D_at[0], self.D_at[1])
        else:  # per member, for the metrics
            self.d_bounds = [sampled_bounds(d, self.D_at[0][:, i], self.D_at[1][:, i]) for i, d in enumerate(disturbance)]
        self._ended: dict[int, tuple] = {}  # failed member -> its last good state
        self._none_failed = np.zeros(self.batch, dtype=bool)  # step's mask when no member failed (read only)
        self._none_failed.flags.writeable = False
        self.reset()

    def reset(self):
        self._s = tuple(v.copy() for v in self._initial)
        self._ended = {}
        return self._s

    def metric_values(self) -> tuple:
        return ()

    def step_values(self) -> tuple:
        return ()

    def true_final(self, i: int) -> dict[str, float]:
        """The pose of member ``i`` when it ended: after the last step, or its last good state."""
        s = self._ended[i] if i in self._ended else tuple(float(v[i]) for v in self._s)
        return {"x": s[0], "y": s[1], "theta": math.atan(s[2]) if self.model == "chained" else s[2]}

    def step(self, k, u0, u1, alive):
        """Advance every member; returns (z, failed_now), failed_now among ``alive`` only.

        A member that fails is parked at the origin (its state at failure is kept for
        :meth:`failure_state`): it goes on being integrated, finite and ignored, so the common
        step needs no masking however many members have failed. Nothing reads a failed
        member's state after its failure (the loops stop logging it)."""
        da = (self.D_at[0][k], self.D_at[1][k])
        dm = (self.D_mid[0][k], self.D_mid[1][k])
        db = (self.D_end[0][k], self.D_end[1][k])
        if self.rhs is chained_rhs:
            s = rk4_chained(self._s, self.dt, u0, u1, da, dm, db)
        else:
            s = rk4(self.rhs, self._s, self.dt, u0, u1, da, dm, db, ARRAY)
        lim = self.state_limit
        a0, a1 = np.abs(s[0]), np.abs(s[1])
        d0s = self._d0_singular  # bool, or per member
        if self.model == "chained" or self.check_theta or np.all(d0s):
            amax = self.z2_max if self.model == "chained" else self.theta_max
            a2 = np.abs(s[2])
            # the common case, every member inside (a NaN fails every comparison, as below): three
            # reductions instead of the element-wise masks
            if a0.max() <= lim and a1.max() <= lim and a2.max() <= amax:
                self._s = s
                return s, self._none_failed
            ok = (a0 <= lim) & (a1 <= lim) & (a2 <= amax)
        else:
            ok = (a0 <= lim) & (a1 <= lim) & np.isfinite(s[2])
            if np.any(d0s):  # the heading limit only where the member's own D0 makes it singular
                ok &= ~d0s | (np.abs(s[2]) <= self.theta_max)
        if ok.all():  # the common case
            failed_now = ~ok
        else:
            failed_now = alive & ~ok
            if failed_now.any():
                self._bad = tuple(np.where(failed_now, v, np.nan) for v in s)
                for i in np.flatnonzero(failed_now):
                    self._ended[int(i)] = tuple(float(v[i]) for v in self._s)
            s = tuple(np.where(ok, v, 0.0) for v in s)  # park the failed (and any parked) members
        self._s = s
        return s, failed_now

    def columns(self, states, start: int, stop: int, member: int) -> dict:
        """Per-step columns of batch member ``member`` (see :meth:`Plant.columns`)."""
        d0, d1 = (d[start:stop, member] if d.ndim == 2 else d[start:stop] for d in self.D_at)
        return {**pose_columns(states, self.input_coordinates), "D0": d0, "D1": d1}

    def failure_state(self, i: int) -> tuple[str, dict]:
        """Reason and state of member ``i`` that failed in the last ``step``."""
        s = tuple(float(v[i]) for v in self._bad)
        d0s = self._d0_singular
        d0s = bool(d0s[i]) if isinstance(d0s, np.ndarray) else d0s
        return (_reason(s, self.model, self.state_limit, self.theta_max, self.z2_max, d0s),
                _state(s, self.model))


def sampled_bounds(dist: Disturbance, d0, d1) -> tuple[float, float]:
    """The disturbance's bounds; for unbounded terms (noise) the sampled maximum."""
    b = dist.bounds()
    if not all(math.isfinite(v) for v in b):
        b = (float(np.max(np.abs(d0))), float(np.max(np.abs(d1))))
    return b


def pose_columns(states, coordinates: str) -> dict[str, np.ndarray]:
    """``x, y, theta`` from the states a controller saw: chained ``(Z0, Z1, Z2)`` through (8)
    (``theta = atan(Z2)``), or the pose itself."""
    states = np.asarray(states)
    th = np.arctan(states[:, 2]) if coordinates == "chained" else states[:, 2]
    return {"x": states[:, 0], "y": states[:, 1], "theta": th}


def _state(s, model) -> dict[str, float]:
    if model == "chained":
        return {"x": s[0], "y": s[1], "theta": math.atan(s[2]) if s[2] == s[2] else s[2], "z2": s[2]}
    return {"x": s[0], "y": s[1], "theta": s[2], "z2": math.tan(s[2]) if math.isfinite(s[2]) else s[2]}


def _reason(s, model, lim, theta_max, z2_max, d0_singular=False) -> str:
    if not all(math.isfinite(v) for v in s):
        return "non-finite state (NaN or inf)"
    if abs(s[0]) > lim or abs(s[1]) > lim:
        return f"state blow-up: |x| or |y| > state_limit = {lim:g} m"
    if d0_singular:
        return disturbance_singularity_reason(theta_max, "perturbs dx/dt and enters the unicycle plant as D0 / cos(theta)")
    return singularity_reason(theta_max)


# --- registry entry ------------------------------------------------------------------------------


def build(scn, coordinates: str = "chained") -> IdealPlant:
    """The ideal plant of one run of ``scn`` (``ideal.model``, ``ideal.actuator``), in the
    controller's coordinates."""
    return IdealPlant(scn.ideal.model, (scn.initial.x, scn.initial.y, scn.initial.theta), scn.disturbance.build(),
                      scn.control_dt, scn.n_steps, theta_margin=scn.failure.theta_margin,
                      state_limit=scn.failure.state_limit, inputs=coordinates, actuator=scn.ideal.actuator,
                      reading=scn.ideal.disturbance_reading)


def build_batch(scn, initials, dists, members=None, coordinates: str = "chained", nthread: int = 0) -> list[IdealPlantBatch]:
    """One batched ideal plant for the initial poses ``[(x, y, theta), ...]``; ``dists`` one
    disturbance per member (equal ones may be the same object: then it is sampled once)."""
    xs, ys, ths = zip(*initials)
    dist = dists[0] if all(d is dists[0] for d in dists) else list(dists)
    return [IdealPlantBatch(scn.ideal.model, (xs, ys, ths), dist, scn.control_dt, scn.n_steps,
                            theta_margin=scn.failure.theta_margin, state_limit=scn.failure.state_limit,
                            inputs=coordinates, reading=scn.ideal.disturbance_reading)]


def _batch_key(data: dict) -> dict:
    return {k: v for k, v in data.items() if k != "mujoco"}  # the ideal plant does not read it


ENTRY = register(
    PlantEntry(
        name="ideal",
        doc="the kinematic model: the chained form (9) or the unicycle (7), ideal.model",
        build=build,
        section="ideal",
        build_batch=build_batch,
        batchable=lambda scn: not scn.ideal.actuator.active,  # the actuated plant runs one by one
        batch_key=_batch_key,
    )
)
