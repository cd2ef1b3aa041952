"""What every plant shares: the failure signal, the coordinates, and the interfaces the loop drives.

A plant holds the physical state and accepts inputs held constant over one control interval
(zero-order hold). Two sets of coordinates exist (the paper's eq. (8) maps one to the other):

- ``chained``: state ``(z0, z1, z2)`` and inputs ``(u0, u1)`` of eq. (9);
- ``unicycle``: pose ``(x, y, theta)`` and inputs ``(v, omega)`` of eq. (7).

A plant *returns* its state in its own :attr:`Plant.state_coordinates` (the chained ideal
plant: ``z``; the unicycle and MuJoCo plants: the pose the controller is fed, e.g. odometry) and
*accepts* inputs in the controller's coordinates (``input_coordinates``, fixed when the plant is
built), so the hold means what the controller means: a chained controller holds ``(u0, u1)``, a
unicycle controller holds ``(v, omega)``. The loop (:mod:`ftctrl.loop`) converts the returned
state to the controller's coordinates and never looks inside the plant.

:class:`Plant` is the single-run interface (Python floats), :class:`BatchPlant` the batched one
(arrays of shape (batch,)). Both are :class:`typing.Protocol` classes listing every member the
loop, the runner and the metrics use; ``tests/test_plants_registry.py`` checks every registered
plant against them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Protocol, runtime_checkable

import numpy as np

Coordinates = Literal["chained", "unicycle"]
COORDINATES: tuple[str, ...] = ("chained", "unicycle")


class RunFailure(Exception):
    """Numerical failure of a run (NaN, blow-up, singularity, simulator instability).

    Raised by a plant's ``step`` (or by the loop's map (8) for a chained controller); the loop
    turns it into a failed run with time and state.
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


@runtime_checkable
class Plant(Protocol):
    """A plant for one run, driven by :func:`ftctrl.loop.simulate`.

    Attributes:
        name: the registered plant name (names the results sub-directory).
        dt: the control interval (s) over which inputs are held.
        state_coordinates: what :meth:`reset` and :meth:`step` return (``chained`` or ``unicycle``).
        input_coordinates: what :meth:`step` accepts (the controller's coordinates).
    """

    name: str
    dt: float
    state_coordinates: str
    input_coordinates: str

    def reset(self) -> tuple[float, float, float]:
        """Return to the initial state; return the state the controller is fed at t = 0."""
        ...

    def step(self, k: int, a: float, b: float) -> tuple[float, float, float]:
        """Hold the inputs ``(a, b)`` over ``[k dt, (k+1) dt]``; return the fed state at the end.

        Raises :class:`RunFailure` when the new state is not usable.
        """
        ...

    def columns(self, states, start: int, stop: int) -> dict[str, np.ndarray]:
        """Per-step columns the plant adds to the time series (at least the true pose ``x, y,
        theta`` and ``D0, D1``), for rows ``start .. stop - 1``. ``states`` holds the states the
        controller was fed at those rows, shape (stop - start, 3), in its coordinates."""
        ...

    def final_pose(self) -> dict[str, float]:
        """The true pose after the last completed step: ``{"x", "y", "theta"}``."""
        ...


@runtime_checkable
class BatchPlant(Protocol):
    """A plant for a batch of runs (every state an array of shape (batch,)), driven by
    :func:`ftctrl.loop.simulate_batch` and :func:`ftctrl.loop.simulate_batch_metrics`.

    ``step`` returns the new fed state and a boolean mask of the members (among ``alive``) that
    failed in it; a failed member is parked (finite, ignored) so later steps need no masking.
    ``metric_columns`` name extra per-row columns for the metrics (e.g. the true pose when the
    controller is fed odometry), produced by ``metric_values()`` before each step;
    ``step_columns`` name per-row columns the step itself produces (e.g. wheel torques and
    whether the wheel commands saturated), read by ``step_values()`` right after it. The
    metrics read both (:mod:`ftctrl.metrics`); nothing is computed inside the plant. A plant with
    ``float_inputs = True`` is given an input the law returns as one float for every member (e.g.
    A0 before T1) as that float, not as an array of it.
    """

    name: str
    dt: float
    batch: int
    state_coordinates: str
    input_coordinates: str
    metric_columns: tuple[str, ...]
    step_columns: tuple[str, ...]

    def reset(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def step(self, k: int, a, b, alive: np.ndarray) -> tuple[tuple, np.ndarray]: ...

    def metric_values(self) -> tuple[np.ndarray, ...]: ...

    def step_values(self) -> tuple[np.ndarray, ...]: ...

    def failure_state(self, i: int) -> tuple[str, dict]: ...

    def true_final(self, i: int) -> dict[str, float]: ...

    # optional, for the full-log :func:`ftctrl.loop.simulate_batch` (the ideal batch has it):
    # columns(states, start, stop, member) -> dict of the member's per-step columns


def singularity_reason(theta_max: float) -> str:
    """The failure reason of the map (8) near |theta| = pi/2 (one wording for every plant)."""
    return f"tan(theta) singularity: |theta| > pi/2 - theta_margin = {theta_max:.6g} rad (map (8) is singular at pi/2)"


def disturbance_singularity_reason(theta_max: float, where: str) -> str:
    """The failure reason of a run whose disturbance D0 enters a unicycle as D0 / cos(theta) past
    ``theta_max`` (``where``: how it enters, the plant's own words), in the one wording of
    :func:`singularity_reason`."""
    return f"disturbance singularity: |theta| > pi/2 - theta_margin = {theta_max:.6g} rad, where D0 of (9) {where}"
