"""Assemble a run from a scenario: controller + plant + disturbance -> trajectory + metrics."""

from __future__ import annotations

from dataclasses import dataclass

from . import metrics
from .loop import Trajectory, simulate, simulate_batch
from .plants.ideal import IdealPlant, IdealPlantBatch
from .scenario import Scenario


@dataclass
class Run:
    """One finished (or failed) run: which plant, its trajectory and its metrics."""

    plant: str
    trajectory: Trajectory
    metrics: dict

    @property
    def status(self) -> str:
        return "ok" if self.trajectory.failure is None else "failed"


def make_ideal_plant(scn: Scenario) -> IdealPlant:
    return IdealPlant(
        scn.ideal.model,
        (scn.initial.x, scn.initial.y, scn.initial.theta),
        scn.disturbance.build(),
        scn.control_dt,
        scn.n_steps,
        theta_margin=scn.failure.theta_margin,
        state_limit=scn.failure.state_limit,
    )


def run_ideal(scn: Scenario) -> Run:
    """Run ``scn`` on the ideal plant (scalar fast path)."""
    controller = scn.controller.build()
    traj = simulate(controller, make_ideal_plant(scn), scn.n_steps)
    return Run("ideal", traj, _metrics(scn, traj, controller))


def run_ideal_batch(scn: Scenario, initials) -> list[Run]:
    """Run ``scn`` from several initial poses ``[(x, y, theta), ...]`` at once (batched path)."""
    controller = scn.controller.build()
    xs, ys, ths = zip(*initials)
    plant = IdealPlantBatch(
        scn.ideal.model,
        (xs, ys, ths),
        scn.disturbance.build(),
        scn.control_dt,
        scn.n_steps,
        theta_margin=scn.failure.theta_margin,
        state_limit=scn.failure.state_limit,
    )
    return [Run("ideal", tr, _metrics(scn, tr, controller)) for tr in simulate_batch(controller, plant, scn.n_steps)]


def _metrics(scn: Scenario, traj: Trajectory, controller) -> dict:
    return metrics.compute(
        traj,
        tolerance=scn.metrics.tolerance,
        sigma_tolerance=scn.metrics.sigma_tolerance,
        controller=controller,
        d_bounds=scn.disturbance.build().bounds(),
    )


PLANTS = {"ideal": run_ideal}


def run(scn: Scenario, plant: str | None = None) -> list[Run]:
    """Run a scenario on its plant (or ``plant``); returns one :class:`Run` per plant."""
    plant = plant or scn.plant
    if plant not in PLANTS:
        raise ValueError(f"unknown plant {plant!r}")
    return [PLANTS[plant](scn)]
