"""The typed sweep file, its runs and its loading (every run's scenario checked before anything
runs)."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import limits as limits_mod
from .. import scenario as scenario_mod
from ..config import ConfigError, param
from ..scenario import PlantList
from ..yamlio import read_typed
from .axes import Axis


class RunSpec:
    """One member of a sweep: its overrides (dotted key -> value), the labels for its row, and
    its resolved :class:`~ftctrl.scenario.Scenario` (converted once, when the sweep is loaded).

    Pickled (for a worker process) as plain data: the worker converts it again on first use of
    :attr:`scenario`, after importing the sweep's plugins (their classes cannot be unpickled
    before that).
    """

    __slots__ = ("index", "run_id", "overrides", "labels", "plain", "scenario_hash", "_scenario")

    def __init__(self, index: int, run_id: str, overrides: dict, labels: dict, scenario=None, scenario_hash: str = "",
                 plain: dict | None = None):
        self.index, self.run_id, self.overrides, self.labels = index, run_id, overrides, labels
        self._scenario = scenario
        self.plain = plain if plain is not None else scenario.to_dict()
        self.scenario_hash = scenario_hash or (scenario.hash() if scenario is not None else "")

    @property
    def scenario(self) -> scenario_mod.Scenario:
        if self._scenario is None:
            self._scenario = scenario_mod.from_data(self.plain)
        return self._scenario

    def __reduce__(self):
        return (RunSpec, (self.index, self.run_id, self.overrides, self.labels, None, self.scenario_hash, self.plain))

    def __repr__(self) -> str:
        return f"RunSpec({self.index}, {self.run_id}, {self.labels})"


@dataclass(frozen=True)
class Sweep:
    name: str
    source: str
    base_path: str
    runs: tuple
    plant: str | None
    batch: int
    timeseries: bool
    spec: dict = field(hash=False)
    min_batch: int = 1
    notes: tuple[str, ...] = ()  # the plants' notes on what they chose themselves (each once), for note: lines


@dataclass(frozen=True)
class SweepSpec:
    """The top level of a sweep file (``ftctrl keys`` lists every key)."""

    name: str = param(doc="sweep name (names the default output directory)")
    base: str = param(doc="the base scenario: a path (relative to this file) or a bundled scenario name")
    description: str = param("", "free text")
    set: dict[str, Any] = field(default_factory=dict, metadata={"doc": "dotted keys applied to every run"})
    plant: PlantList | None = param(None, "override the base scenario's plant(s)")
    batch: int = param(256, "max members of one batched run", ge=1)
    min_batch: int = param(1, "a group of fewer batchable runs runs them one by one (a small batch can cost more)", ge=1)
    timeseries: bool = param(False, "also write each run's time series (runs/<id>/<plant>.parquet; no batching)")
    axes: tuple[Axis, ...] = param((), "the runs are the product of the axes")

    def __post_init__(self):
        scenario_mod.check_name(self.name, "name")
        if not self.base:
            raise ConfigError("base", "a scenario path or bundled scenario name", self.base)


def apply_values(data: dict, values: dict, source: str) -> dict:
    """Set dotted keys on plain scenario data (a deep copy); digits index into lists
    (``disturbance.D0.0.phase``), as ``--set`` does (:func:`ftctrl.scenario.set_dotted`)."""
    data = json.loads(json.dumps(data))
    for dotted, value in values.items():
        scenario_mod.set_dotted(data, dotted, value, source)
    return data


def run_id_of(overrides: dict) -> str:
    return hashlib.sha256(json.dumps(overrides, sort_keys=True, default=float).encode()).hexdigest()[:16]


def load(path: str | Path, limits: limits_mod.Limits = limits_mod.DEFAULT) -> Sweep:
    """Load, expand and validate a sweep file; every run's scenario is checked before anything
    runs, and the sweep's size and cost against ``limits`` before its axes are expanded.
    Relative paths in the base scenario are resolved against the base file, those in the
    sweep's ``set`` and axes against the sweep file."""
    from ..resources import resolve_scenario

    path = Path(path)
    source = str(path)
    spec, data = read_typed(path, SweepSpec, limits, "sweep")
    name, common, batch, timeseries = spec.name, dict(spec.set), spec.batch, spec.timeseries
    plant = spec.plant._to_mapping() if spec.plant is not None else None
    base = spec.base
    base_path = Path(base) if Path(base).is_absolute() else path.parent / base
    if not base_path.exists():
        base_path = resolve_scenario(base, key="base", source=source)
    if not Path(base_path).exists():
        raise ConfigError("base", "an existing scenario file or a bundled scenario name", base, source=source)
    base_data = scenario_mod.read_yaml(base_path, limits)
    if isinstance(base_data, dict):
        base_data = scenario_mod.resolve_paths(base_data, Path(base_path).parent)
    sizes = [ax.size for ax in spec.axes]
    n_runs = math.prod(sizes)
    if n_runs > limits.runs:
        detail = " x ".join(str(n) for n in sizes)
        raise ConfigError("axes", f"!the axes give {n_runs:.3g} runs ({detail}); the limit is {limits.runs:.3g} runs per "
                          "sweep (raise it with --limit runs=N)", source=source)
    expanded = [ax.values() for ax in spec.axes]
    from .. import runner

    runs = []
    notes: list[str] = []
    total_steps = 0
    combos = itertools.product(*expanded) if expanded else [()]
    for index, combo in enumerate(combos):
        overrides, labels = dict(common), {}
        for ov, lab in combo:
            overrides.update(ov)
            labels.update(lab)
        if plant is not None:
            overrides["plant"] = plant
        for k in scenario_mod.PATH_KEYS:
            if k in overrides:
                overrides[k] = scenario_mod.resolve_path(overrides[k], path.parent)
        try:
            resolved = scenario_mod.from_data(apply_values(base_data, overrides, source), source)
            got = limits_mod.check_run(resolved, runner.plants_of(resolved), limits, timeseries=bool(timeseries))
            notes += [n for n in got if n not in notes]
        except ConfigError as err:
            where = f" (sweep run {index}: {_short(labels)})"
            expected = err.expected + where if not err.expected.startswith("!") else err.expected + where
            raise ConfigError(err.key, expected, err.got, source=source) from None
        runs.append(RunSpec(index, run_id_of(overrides), overrides, labels, resolved))
        total_steps += resolved.n_steps * len(runner.plants_of(resolved))
        if total_steps > limits.sweep_steps:
            raise ConfigError("axes", f"!{n_runs} runs of about {resolved.n_steps:.3g} steps each are more than the limit of "
                              f"{limits.sweep_steps:.3g} simulation steps per sweep (raise it with --limit sweep_steps=N)",
                              source=source)
    if not runs:
        raise ConfigError("axes", "axes that produce at least one run", source=source)
    return Sweep(name, source, str(base_path), tuple(runs), plant, batch, timeseries, data, spec.min_batch, tuple(notes))


def _short(labels: dict) -> str:
    text = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in labels.items())
    return text if len(text) < 80 else text[:77] + "..."
