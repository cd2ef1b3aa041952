"""Run metrics, each defined in its docstring (and in docs/metrics.md).

Samples: the states at t_0 .. t_n (the n logged rows plus the final state), the inputs on
each hold [t_k, t_k + dt). Integrals use the left rectangle rule on the control grid, which is
exact for the held inputs.
"""

from __future__ import annotations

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
    out: dict[str, float | None | bool] = {}
    T1 = controller.switch_time
    if T1 is None:
        return out
    c = traj.columns
    k = int(np.searchsorted(c["t"], T1, side="right"))  # first row after the switch
    if k < traj.n_rows:
        z0_T1, z1_T1, z2_T1 = (float(c[n][k]) for n in ("z0", "z1", "z2"))
        out["z12_at_T1"] = max(abs(z1_T1), abs(z2_T1))
    else:
        z0_T1 = None
        out["z12_at_T1"] = None
    comp = controller.z0_comparison()
    if comp is None or not controller.claims_fixed_time:
        return out
    terms, k_sign = comp
    if d_bounds is None or not all(math.isfinite(b) for b in d_bounds):
        d0_bar = float(np.max(np.abs(c["D0"]))) if traj.n_rows else 0.0
        d1_bar = float(np.max(np.abs(c["D1"]))) if traj.n_rows else 0.0
    else:
        d0_bar, d1_bar = d_bounds
    out["d0_bar"] = d0_bar
    out["d1_bar"] = d1_bar
    bound = theory.comparison_bound(terms, k_sign, d0_bar)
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
