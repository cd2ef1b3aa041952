"""Plants: what the controller drives, found by name like the controllers.

Registered plants (``plant:`` in a scenario, one name or a list; ``both`` = ``[ideal, mujoco]``):

- ``ideal``: the kinematic plant (:mod:`ftctrl.plants.ideal`): the chained form (9) or the
  unicycle (7), ``ideal.model``; needs only numpy.
- ``mujoco``: the MuJoCo robot (the package :mod:`ftctrl.plants.mujoco`, the only one that
  imports mujoco), its settings under ``mujoco:``.

A plant is registered with a :class:`PlantEntry` (``plants.register(entry)``): how to build one
run's plant and a batch of them, its scenario section, its timing check (run when a scenario or
sweep is loaded, before anything is built), its plan (notes on what it chose itself and its
simulation steps per control step, applied by every command before it runs), what members of one
batch must share, its per-step columns, its note on a failed run and the robot a viewer draws;
nothing outside the entry names the plant. Adding a plant is one module that builds a :class:`~ftctrl.plants.base.Plant`
(and optionally a :class:`~ftctrl.plants.base.BatchPlant`) and calls :func:`register`.
The built-in entries are imported on first use, so ``import ftctrl`` does not import mujoco.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..registration import Registry
from .base import COORDINATES, BatchPlant, Coordinates, Failure, Plant, RunFailure

ALIASES: dict[str, tuple[str, ...]] = {"both": ("ideal", "mujoco")}


@dataclass(frozen=True)
class PlantPlan:
    """What a plant will do on one scenario, known before it runs (from the built plant or the
    scenario): the settings it chose itself (``notes``, one line each, printed by every command as
    ``note: ...``) and its simulation steps per control step, which count against ``--limit
    steps`` (``step_name``: what those steps are called; ``cheaper``: the setting that lowers them,
    for the message)."""

    steps_per_control: int = 1
    notes: tuple[str, ...] = ()
    step_name: str = "simulation steps"
    cheaper: str = "a coarser control_dt"


@dataclass(frozen=True)
class PlantEntry:
    """How ftctrl builds and checks one kind of plant: everything a command needs to know of it.

    Attributes:
        name: the name scenarios use (``plant: NAME``).
        doc: one line for ``ftctrl list`` and the docs.
        build: ``build(scn, coordinates) -> Plant``, the plant of one run, built (and so checked:
            raise :class:`~ftctrl.config.ConfigError` for a bad section) before anything runs;
            ``coordinates`` are the controller's.
        section: the scenario section holding its settings (``"ideal"``, ``"mujoco"``), or None.
        build_batch: ``build_batch(scn, initials, members, coordinates, nthread) -> list[BatchPlant]``
            (one or more groups, run in that many threads), or None when the plant has no batch.
        batchable: ``batchable(scn) -> bool``: whether a run of ``scn`` can go in a batch.
        batch_key: ``batch_key(scenario as plain data) -> plain data``: what the members of one
            batch must share (the scenario without the keys a batch holds per member).
        check: ``check(scn)``: the timing check, at load (e.g. control_dt a whole multiple of
            the physics timestep); raise ConfigError naming the key.
        plan: ``plan(scn, plant=None) -> PlantPlan``: its notes and steps per control step, from
            the built ``plant`` or (None) from the scenario alone; every command applies it before
            it runs (:func:`ftctrl.limits.check_run`). None: no notes, one step per control step.
        columns: the columns the plant adds to the time series (for the memory estimate and docs).
        columns_of: ``columns_of(scn) -> tuple``: the columns of a run of ``scn`` when they depend
            on the scenario (None: ``columns``).
        bytes_per_value: time-series memory per logged value (:mod:`ftctrl.limits`), None: the loop's.
        failure_note: ``failure_note(who, reason, t) -> str | None``: a ``note:`` line for a run
            that failed for a reason of the plant's own (None: no note).
        shape: ``shape(scn, plant=None, running=True) -> dict | None``: the robot a viewer draws
            (:class:`ftctrl.recording.scene.RobotShape`'s fields), from the built plant, the scenario
            (``running``: this plant runs it) or, when another plant runs it, the robot the
            scenario names in this plant's section (None: nothing to draw).
        listing: ``listing() -> str``: what ``ftctrl list`` shows of the plant's own (the
            bundled MuJoCo robots), or None.
    """

    name: str
    doc: str
    build: Callable[..., Plant]
    section: str | None = None
    build_batch: Callable[..., list] | None = None
    batchable: Callable[[Any], bool] = lambda scn: True
    batch_key: Callable[[dict], dict] = lambda data: data
    check: Callable[[Any], None] | None = None
    plan: Callable[..., PlantPlan] | None = None
    columns: tuple[str, ...] = ("x", "y", "theta", "D0", "D1")
    columns_of: Callable[[Any], tuple[str, ...]] | None = None
    bytes_per_value: float | None = None
    failure_note: Callable[..., str | None] | None = None
    shape: Callable[..., dict | None] | None = None
    listing: Callable[[], str] | None = None


_REGISTRY = Registry("plant", "plants.register(entry, replace=True)",
                     builtin={"ideal": "ftctrl.plants.ideal", "mujoco": "ftctrl.plants.mujoco.entry"})


def register(entry: PlantEntry, replace: bool = False) -> PlantEntry:
    """Make ``entry`` available to scenarios as ``plant: entry.name``.

    A name already registered by another entry (a built-in's too, imported here to compare) is
    refused (:class:`~ftctrl.registration.NameClash`) unless ``replace=True``."""
    if not entry.name or entry.name in ALIASES:
        raise ValueError(f"a plant needs a name other than {', '.join(ALIASES)}")
    return _REGISTRY.add(entry.name, entry, replace)


def unregister(name: str) -> None:
    _REGISTRY.remove(name)


def names() -> list[str]:
    """Registered plant names (built-ins first)."""
    return _REGISTRY.names()


def get(name: str) -> PlantEntry:
    return _REGISTRY.get(name)


def expand(given) -> tuple[str, ...]:
    """``"both"`` -> ("ideal", "mujoco"); ``"ideal"`` -> ("ideal",); a list as given (aliases
    expanded). Unknown names raise KeyError."""
    items = [given] if isinstance(given, str) else list(given)
    out: list[str] = []
    for item in items:
        for name in ALIASES.get(item, (item,)):
            if name not in names():
                raise KeyError(name)
            out.append(name)
    return tuple(out)


def plan_of(scn, name: str, plant=None) -> PlantPlan:
    """The :class:`PlantPlan` of ``scn`` on plant ``name`` (``plant``: the built one, if any)."""
    entry = get(name)
    return entry.plan(scn, plant) if entry.plan is not None else PlantPlan()


def failure_note(name: str, who: str, reason: str | None, t: float | None) -> str | None:
    """The plant's ``note:`` line for a run on it that failed for ``reason`` at ``t`` (or None)."""
    entry = get(name) if name in _REGISTRY else None
    return entry.failure_note(who, reason, t) if entry is not None and entry.failure_note is not None else None


def robot_shape(scn, running, built: dict | None = None) -> dict | None:
    """What a viewer draws of the robot of a run of ``scn`` on the plants ``running`` (``built``:
    those built, by name): the first running plant's shape, else the robot another registered
    plant's section names (an ideal run drawn as the scenario's MuJoCo robot), else None."""
    built = built or {}
    running = list(running)
    for name in running:
        entry = get(name)
        if entry.shape is not None:
            got = entry.shape(scn, built.get(name), True)
            if got is not None:
                return got
    for name in names():
        entry = get(name)
        if name not in running and entry.shape is not None:
            got = entry.shape(scn, None, False)
            if got is not None:
                return got
    return None


__all__ = ["ALIASES", "COORDINATES", "BatchPlant", "Coordinates", "Failure", "Plant", "PlantEntry", "PlantPlan",
           "RunFailure", "expand", "failure_note", "get", "names", "plan_of", "register", "robot_shape", "unregister"]
