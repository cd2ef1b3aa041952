"""What every plant shares: the failure signal and the interface the loop drives.

A plant holds the physical state, accepts chained inputs ``(u0, u1)`` held constant over one
control interval (zero-order hold), and returns the chained state ``(z0, z1, z2)`` that the
controller sees. The loop (:mod:`ftctrl.loop`) never looks inside it.
"""

from __future__ import annotations

from dataclasses import dataclass, field


class RunFailure(Exception):
    """Numerical failure of a run (NaN, blow-up, singularity, simulator instability).

    Raised by a plant's ``step``; the loop turns it into a failed run with time and state.
    """

    def __init__(self, reason: str, state: dict[str, float]):
        super().__init__(reason)
        self.reason = reason
        self.state = state


@dataclass(frozen=True)
class Failure:
    """A failed run: ``reason``, the time ``t`` (s) it was detected and the state then."""

    reason: str
    t: float
    state: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"reason": self.reason, "t": self.t, "state": dict(self.state)}


class Plant:
    """Interface of a plant driven by :func:`ftctrl.loop.simulate`.

    Attributes:
        name: ``"ideal"`` or ``"mujoco"``; names the results sub-directory.
        dt: the control interval (s) over which inputs are held.
    """

    name: str = ""
    dt: float = 0.0

    def reset(self) -> tuple[float, float, float]:
        """Return to the initial state; return the chained state at t = 0."""
        raise NotImplementedError

    def step(self, k: int, u0: float, u1: float) -> tuple[float, float, float]:
        """Hold ``(u0, u1)`` over ``[k dt, (k+1) dt]``; return the chained state at the end.

        Raises :class:`RunFailure` when the new state is not usable.
        """
        raise NotImplementedError

    def columns(self, z, start: int, stop: int) -> dict:
        """Per-step columns the plant adds to the time series, for rows ``start .. stop - 1``.

        ``z`` holds the chained states the controller saw at those rows, shape (stop - start, 3).
        Called once at the end of a run for all rows, and during a run for each new chunk of
        rows when someone is streaming it (:func:`ftctrl.loop.simulate`'s ``observer``).
        """
        raise NotImplementedError
