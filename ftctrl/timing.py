"""Whole multiples of a time step, with one tolerance for every check in ftctrl (the scenario's
duration against ``control_dt``, ``control_dt`` against a physics timestep)."""

from __future__ import annotations

# relative tolerance of a whole multiple: 1e-9 of the ratio (floats such as 0.01 / 0.002 =
# 5.000000000000001 pass; a real remainder, at least one step in 1e9, does not)
WHOLE_TOLERANCE = 1e-9


def whole_multiple(total: float, step: float) -> int | None:
    """``total / step`` as an int when it is a whole number of at least 1 (within
    :data:`WHOLE_TOLERANCE`), else None."""
    n = total / step
    k = round(n)
    if k >= 1 and abs(n - k) <= WHOLE_TOLERANCE * max(1.0, abs(n)):
        return int(k)
    return None
