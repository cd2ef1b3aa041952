"""Size and cost limits, checked before anything large is read, allocated or run.

Every command estimates what it is about to do from the resolved scenario or sweep (files read,
simulation steps, time-series memory, runs) and refuses, with the estimate in a one-line message
(exit 2), when an estimate exceeds its limit. The limits are defaults, not walls: raise one with
``--limit NAME=VALUE`` (repeatable). Names, defaults and meaning (README, "Limits"):

=============== ============ =============================================================
name            default      what it bounds
=============== ============ =============================================================
``file_size``   1 MiB        bytes of one YAML file (scenario or sweep), before it is parsed
``yaml_nodes``  100,000      values in one YAML document, aliases expanded
``steps``       2e7          simulation steps of one run on one plant (a plant's own steps, e.g. physics steps)
``memory``      4 GiB        estimated time-series memory of one run (every plant), or of one
                             batch of a sweep
``runs``        100,000      runs of one sweep, counted before the axes are expanded
``sweep_steps`` 2e10         simulation steps of a whole sweep
``terms``       1,000        disturbance and force terms of one scenario
=============== ============ =============================================================
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass

from .config import ConfigError

GIB = 1024**3
MIB = 1024**2

# Bytes per logged value of the scalar loop (rows are Python tuples of floats, then numpy
# columns): the traced peak (tracemalloc) is 834 B per row of 15 values on the ideal plant, so 72 B
# per value bounds it from above (by 1.3x). A plant that logs more compactly says so in its entry
# (``PlantEntry.bytes_per_value``: MuJoCo, whose plant keeps its sensors in numpy, 0.95-1.0 kB per
# row of 31 values, 48 B per value, by 1.3-1.6x); tests/test_limits.py checks the bound against
# traced runs.
BYTES_PER_VALUE = 72
LOOP_COLUMNS = 6  # t, the fed state (3), the inputs (2); then signals, memory and the plant's columns


@dataclass(frozen=True)
class Limits:
    """The limits of one command (defaults in the module docstring)."""

    file_size: float = 1 * MIB
    yaml_nodes: float = 100_000
    steps: float = 2e7
    memory: float = 4 * GIB
    runs: float = 100_000
    sweep_steps: float = 2e10
    terms: float = 1_000

    def flag(self, name: str) -> str:
        return f"--limit {name}=N"


DEFAULT = Limits()
_UNITS = {"": 1, "b": 1, "k": 1e3, "kb": 1e3, "kib": 1024, "m": 1e6, "mb": 1e6, "mib": MIB, "g": 1e9, "gb": 1e9,
          "gib": GIB, "t": 1e12, "tb": 1e12, "tib": 1024**4}


def parse(texts: list[str], base: Limits = DEFAULT) -> Limits:
    """``["steps=1e8", "memory=16GiB"]`` -> a :class:`Limits` (ConfigError naming the flag)."""
    names = [f.name for f in dataclasses.fields(Limits)]
    values = {}
    for text in texts or ():
        name, eq, raw = text.partition("=")
        name = name.strip()
        if not eq or name not in names:
            raise ConfigError(f"--limit {text}", "NAME=VALUE with NAME one of " + ", ".join(names))
        m = re.fullmatch(r"\s*([0-9.eE+_]+)\s*([A-Za-z]*)\s*", raw)
        unit = (m.group(2).lower() if m else "")
        try:
            value = float(m.group(1).replace("_", "")) * _UNITS[unit] if m else None
        except (ValueError, KeyError):
            value = None
        if value is None or not value > 0 or value == float("inf"):
            raise ConfigError(f"--limit {text}", "a positive number (bytes may carry a unit: 500MB, 8GiB)")
        values[name] = value
    return dataclasses.replace(base, **values)


def human_bytes(n: float) -> str:
    for unit, size in (("TiB", 1024**4), ("GiB", GIB), ("MiB", MIB), ("KiB", 1024)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def columns(scn, plant: str) -> int:
    """Time-series columns of ``scn`` on ``plant`` (the loop's, the controller's, the plant's)."""
    from . import controllers, plants

    ctrl = controllers.get(scn.controller.name)
    entry = plants.get(plant)
    own = entry.columns_of(scn) if entry.columns_of is not None else entry.columns  # may depend on the scenario
    return LOOP_COLUMNS + len(ctrl.signal_names) + len(ctrl.memory_names) + len(own)


def timeseries_bytes(scn, plants: list[str]) -> float:
    """Estimated memory of the in-memory time series of one run of ``scn`` on ``plants``."""
    from . import plants as registry

    return float(sum(scn.n_steps * columns(scn, p) * (registry.get(p).bytes_per_value or BYTES_PER_VALUE)
                     for p in plants))


def n_terms(scn) -> int:
    """Disturbance terms of ``scn``, with those of every plant section that holds terms of its own
    (a section's ``n_terms()``: e.g. the raw forces of ``mujoco:``)."""
    d = scn.disturbance
    own = 0
    for f in dataclasses.fields(scn):
        count = getattr(getattr(scn, f.name), "n_terms", None)
        own += count() if callable(count) else 0
    return len(d.D0) + len(d.D1) + own


def check_run(scn, plants: list[str], limits: Limits = DEFAULT, timeseries: bool = True, built: dict | None = None
              ) -> list[str]:
    """Refuse a run whose steps (each plant's simulation steps included: its plan's steps per
    control step), time-series memory or term count exceed ``limits``, before anything runs
    (``built``: the plants already built, by name; the others are planned from the scenario).
    Raises :class:`ConfigError` with the estimate; returns the plants' notes (``note:`` lines'
    text, each once)."""
    from . import plants as registry

    steps = scn.n_steps
    dt = f"{scn.duration:.3g} s at control_dt {scn.control_dt:g} is {steps:.3g} steps"
    if steps > limits.steps:
        raise ConfigError("duration", f"!{dt}; the limit is {limits.steps:.3g} steps per run "
                          f"(raise it with {limits.flag('steps')}, or use a shorter duration or a coarser control_dt)")
    notes: list[str] = []
    for name in plants:
        plan = registry.plan_of(scn, name, (built or {}).get(name))
        check_plant_steps(scn, plan, limits)
        notes += [n for n in plan.notes if n not in notes]
    if timeseries:
        mem = timeseries_bytes(scn, plants)
        if mem > limits.memory:
            raise ConfigError("duration", f"!{dt} and about {human_bytes(mem)} of time series; the limit is "
                              f"{human_bytes(limits.memory)} (raise it with --limit memory=BYTES, or use a shorter "
                              "duration or a coarser control_dt)")
    terms = n_terms(scn)
    if terms > limits.terms:
        raise ConfigError("disturbance", f"!{terms} disturbance and force terms; the limit is {limits.terms:.0f} "
                          f"(raise it with {limits.flag('terms')})")
    return notes


def check_plant_steps(scn, plan, limits: Limits = DEFAULT) -> None:
    """Refuse a run whose plant steps (control steps x the plan's steps per control step, e.g.
    MuJoCo's physics steps) exceed ``limits.steps``."""
    n = plan.steps_per_control
    steps = scn.n_steps * n
    if n > 1 and steps > limits.steps:
        raise ConfigError("duration", f"!{scn.duration:.3g} s at {n} {plan.step_name} per control step "
                          f"is {steps:.3g} {plan.step_name}; the limit is {limits.steps:.3g} per run (raise it with "
                          f"{limits.flag('steps')}, or use a shorter duration or {plan.cheaper})")


def count_nodes(data, limit: float) -> int:
    """Values in parsed YAML, aliases expanded (a shared list counts each time it is used);
    stops counting past ``limit``. Returns the count (> limit means too many)."""
    n = 0
    stack = [data]
    while stack:
        node = stack.pop()
        n += 1
        if n > limit:
            return n
        if isinstance(node, dict):
            stack.extend(node.keys())
            stack.extend(node.values())
        elif isinstance(node, (list, tuple)):
            stack.extend(node)
    return n
