"""The fixed-time metrics: the settling bounds implied by the gains, checked against the run."""

from __future__ import annotations

import functools

from .. import theory
from .base import _none_if_nan

# --- fixed-time bounds ---------------------------------------------------------------------------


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
        out["fixed_time_bound_from_state"] = _none_if_nan(T1 + theory.comparison_bound_from(terms, k_sign, d0_bar, abs(z0_T1)))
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
