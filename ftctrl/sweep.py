"""Sweeps: many runs of one base scenario over axes, with resumable, atomic results.

A sweep file (YAML, loaded like a scenario, strictly)::

    name: fixed_time
    base: paper_case1_anftsmc        # a bundled scenario name or a path (relative to this file)
    set: {duration: 12.0}             # optional: dotted keys applied to every run
    plant: ideal                      # optional: override the base scenario's plant
    batch: 256                        # optional: max members of one batched run
    timeseries: false                 # optional: also write each run's time series (parquet)
    axes:                             # the runs are the product of the axes
      - grid: {controller.name: [anftsmc, defoort2016], disturbance.preset: [case1, case2]}
      - list: [{initial.x: 1.0}, {initial.x: 2.0}]
      - random: {n: 20, seed: 1, keys: {mujoco.friction: {uniform: [0.2, 1.0]}}}
      - initial: {radius: {logspace: [-2, 2, 9]}, directions: 8, seed: 3, theta: [-1.2, 1.2]}

``random`` draws each key independently from ``uniform: [lo, hi]``, ``loguniform: [lo, hi]``,
``normal: [mean, std]`` or ``choice: [...]``; ``initial`` places the robot at radius r (a list, or
``logspace: [e0, e1, n]`` for 10^e0 ... 10^e1) in ``directions`` seeded random directions, with
theta uniform in the given range, and labels the rows ``initial.radius`` / ``initial.direction``.

Results in DIR: ``runs/<run_id>.json`` per run (written atomically as runs finish; a rerun with
the same DIR skips runs already there with the same scenario hash), ``results.parquet`` (one row
per run and plant: run id, axis values, scenario hash, status, failure, every metric, final
state; rewritten atomically) and ``sweep.json`` (the sweep, its expansion, versions and plugins).

Runs on one plant that differ only in their initial pose, disturbance and (MuJoCo) the model
parameters of ``ftctrl.plants.mujoco.members.RULES`` are batched (at most ``batch`` members):
on the ideal plant one vectorised loop, on the MuJoCo plant ``mujoco.batch.Batch`` with a model
per member (not with raw ``mujoco.forces``), metrics streamed without a full log; all others
(``plant: both``, ``timeseries: true``) run one by one.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from . import limits as limits_mod
from . import outputs, plants
from . import scenario as scenario_mod
from .config import ConfigError, convert, convert_value, param, to_plain
from .progress import Progress
from .registration import Registry
from .scenario import PlantList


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


# --- the sweep file, typed (converted by ftctrl.config.convert like a scenario) --------------------


def _one_of(obj, key: str, names: tuple[str, ...]) -> str:
    """The single field of ``names`` that ``obj`` sets (ConfigError otherwise)."""
    given = [n for n in names if getattr(obj, n) is not None]
    if len(given) != 1:
        raise ConfigError(key, "a mapping with exactly one of " + ", ".join(names), {n: getattr(obj, n) for n in given})
    return given[0]


@dataclass(frozen=True)
class Distribution:
    """A ``random`` axis key: one of ``uniform: [lo, hi]`` (lo <= hi), ``loguniform: [lo, hi]``
    (0 < lo < hi), ``normal: [mean, std]`` (std >= 0) or ``choice: [...]``."""

    uniform: tuple[float, float] | None = param(None, "uniform on [lo, hi], lo <= hi")
    loguniform: tuple[float, float] | None = param(None, "log-uniform on [lo, hi], 0 < lo < hi")
    normal: tuple[float, float] | None = param(None, "normal with [mean, std], std >= 0")
    choice: tuple[Any, ...] | None = param(None, "a value drawn from the list")

    def __post_init__(self):
        kind = _one_of(self, "", ("uniform", "loguniform", "normal", "choice"))
        if kind == "uniform" and not (self.uniform[0] <= self.uniform[1] and math.isfinite(self.uniform[1] - self.uniform[0])):
            raise ConfigError("uniform", "[lo, hi] with lo <= hi (and hi - lo finite)", list(self.uniform))
        if kind == "loguniform" and not (0 < self.loguniform[0] < self.loguniform[1]):
            raise ConfigError("loguniform", "[lo, hi] with 0 < lo < hi", list(self.loguniform))
        if kind == "normal" and not self.normal[1] >= 0:
            raise ConfigError("normal", "[mean, std] with std >= 0", list(self.normal))
        if kind == "choice" and not self.choice:
            raise ConfigError("choice", "a non-empty list", [])

    def draw(self, rng: np.random.Generator, n: int) -> list:
        if self.choice is not None:
            return [self.choice[int(j)] for j in rng.integers(0, len(self.choice), n)]
        if self.uniform is not None:
            return rng.uniform(*self.uniform, n).tolist()
        if self.loguniform is not None:
            lo, hi = self.loguniform
            return np.exp(rng.uniform(math.log(lo), math.log(hi), n)).tolist()
        return rng.normal(*self.normal, n).tolist()


_AXES = Registry("sweep axis type", "@sweep.register_axis(replace=True)")


def register_axis(cls: type | None = None, *, replace: bool = False):
    """Class decorator: make ``cls`` usable as ``{cls.kind: ...}`` in a sweep's ``axes:``.

    ``cls`` is converted from the value of that key (a dataclass, or one with its own
    ``_from_mapping``) and gives ``size`` (how many values, without expanding them) and
    ``values()`` (``[(overrides, labels), ...]``). ``@register_axis`` refuses a kind another class
    holds (:class:`~ftctrl.registration.NameClash`); ``replace=True`` overrides it."""
    if cls is None:
        return lambda c: register_axis(c, replace=replace)
    if not getattr(cls, "kind", ""):
        raise ValueError(f"{cls.__name__} needs a non-empty class attribute 'kind' (and a one-line 'doc' for ftctrl keys)")
    return _AXES.add(cls.kind, cls, replace)


def axis_types() -> dict[str, type]:
    return _AXES.loaded()


@register_axis
@dataclass(frozen=True)
class GridAxis:
    """``grid:``: dotted key -> list of values; the runs are their product."""

    kind: ClassVar[str] = "grid"
    doc: ClassVar[str] = "dotted key -> list of values (their product)"
    keys: dict[str, tuple[Any, ...]] = field(default_factory=dict)

    @classmethod
    def _from_mapping(cls, data: Any, key: str) -> GridAxis:
        keys = convert_value(dict[str, tuple[Any, ...]], data, key)
        if not keys:
            raise ConfigError(key, "a non-empty mapping of dotted keys to lists of values", {})
        for k, v in keys.items():
            if not v:
                raise ConfigError(f"{key}.{k}", "a non-empty list of values", [])
        return cls(keys)

    @classmethod
    def _type_text(cls) -> str:
        return "dotted key -> list of values"

    def _to_mapping(self):
        return {k: list(v) for k, v in self.keys.items()}

    @property
    def size(self) -> int:
        return math.prod(len(v) for v in self.keys.values())

    def values(self) -> list[tuple[dict, dict]]:
        names = list(self.keys)
        return [(dict(zip(names, combo)), dict(zip(names, combo))) for combo in itertools.product(*self.keys.values())]


@register_axis
@dataclass(frozen=True)
class ListAxis:
    """``list:``: a list of ``{dotted key: value}`` mappings, one run each."""

    kind: ClassVar[str] = "list"
    doc: ClassVar[str] = "list of {dotted key: value}, one run each"
    items: tuple[dict[str, Any], ...] = ()

    @classmethod
    def _from_mapping(cls, data: Any, key: str) -> ListAxis:
        items = convert_value(tuple[dict[str, Any], ...], data, key)
        if not items:
            raise ConfigError(key, "a non-empty list of mappings (dotted key: value)", [])
        return cls(items)

    @classmethod
    def _type_text(cls) -> str:
        return "list of {dotted key: value}"

    def _to_mapping(self):
        return [dict(x) for x in self.items]

    @property
    def size(self) -> int:
        return len(self.items)

    def values(self) -> list[tuple[dict, dict]]:
        return [(dict(x), dict(x)) for x in self.items]


@register_axis
@dataclass(frozen=True)
class RandomAxis:
    """``random:``: ``n`` seeded draws of every key, each from its own distribution."""

    kind: ClassVar[str] = "random"
    doc: ClassVar[str] = "seeded random draws (random axis, below)"
    n: int = param(doc="number of draws", ge=1)
    keys: dict[str, Distribution] = param(doc="dotted scenario key -> distribution")
    seed: int = param(0, "seed of numpy.random.default_rng", ge=0)

    def __post_init__(self):
        if not self.keys:
            raise ConfigError("keys", "a non-empty mapping of dotted keys to distributions", {})

    @property
    def size(self) -> int:
        return self.n

    def values(self) -> list[tuple[dict, dict]]:
        rng = np.random.default_rng(self.seed)
        draws = {k: dist.draw(rng, self.n) for k, dist in self.keys.items()}
        return [({k: draws[k][j] for k in draws}, {k: draws[k][j] for k in draws}) for j in range(self.n)]


@dataclass(frozen=True)
class Radius:
    """``initial.radius``: a list of radii [m], or ``logspace: [e0, e1, n]`` for 10^e0 ... 10^e1."""

    values: tuple[float, ...] = ()
    logspace: tuple[float, float, int] | None = None

    @classmethod
    def _from_mapping(cls, data: Any, key: str) -> Radius:
        if isinstance(data, dict):
            extra = set(data) - {"logspace"}
            if extra or "logspace" not in data:
                raise ConfigError(key, "a list of positive numbers or {logspace: [e0, e1, n]}", data)
            ls = convert_value(tuple[float, float, int], data["logspace"], f"{key}.logspace")
            if ls[2] < 1:
                raise ConfigError(f"{key}.logspace", "[first exponent, last exponent, count >= 1]", list(data["logspace"]))
            return cls(logspace=ls)
        vals = convert_value(tuple[float, ...], data, key)
        if not vals or not all(v > 0 for v in vals):
            raise ConfigError(key, "a non-empty list of positive numbers or {logspace: [e0, e1, n]}", data)
        return cls(values=vals)

    @classmethod
    def _type_text(cls) -> str:
        return "a list of radii or {logspace: [e0, e1, n]}"

    def _to_mapping(self):
        return {"logspace": list(self.logspace)} if self.logspace is not None else list(self.values)

    @property
    def count(self) -> int:
        return int(self.logspace[2]) if self.logspace is not None else len(self.values)

    def radii(self) -> list[float]:
        if self.logspace is not None:
            return np.logspace(self.logspace[0], self.logspace[1], int(self.logspace[2])).tolist()
        return list(self.values)


@register_axis
@dataclass(frozen=True)
class InitialAxis:
    """``initial:``: the robot at radius r in ``directions`` seeded random directions, theta
    uniform in ``theta``; rows labelled ``initial.radius`` / ``initial.direction``."""

    kind: ClassVar[str] = "initial"
    doc: ClassVar[str] = "initial poses at radii in seeded directions (initial axis, below)"

    radius: Radius = param(doc="radii [m]: a list, or {logspace: [e0, e1, n]}")
    directions: int = param(1, "directions per radius", ge=1)
    seed: int = param(0, "seed of the directions and headings", ge=0)
    theta: tuple[float, float] = param((0.0, 0.0), "heading range [lo, hi] inside (-pi, pi] [rad] (inside (-pi/2, pi/2) "
                                                   "where the chained form is used: initial.theta)")

    def __post_init__(self):
        if not all(-math.pi < v <= math.pi for v in self.theta):
            raise ConfigError("theta", "[lo, hi] inside (-pi, pi]", list(self.theta))

    @property
    def size(self) -> int:
        return self.radius.count * self.directions

    def values(self) -> list[tuple[dict, dict]]:
        rng = np.random.default_rng(self.seed)
        phis = rng.uniform(-math.pi, math.pi, self.directions)
        ths = rng.uniform(float(self.theta[0]), float(self.theta[1]), self.directions)
        out = []
        for r in self.radius.radii():
            for j in range(self.directions):
                ov = {"initial.x": r * math.cos(phis[j]), "initial.y": r * math.sin(phis[j]), "initial.theta": float(ths[j])}
                out.append((ov, {"initial.radius": r, "initial.direction": j}))
        return out


@dataclass(frozen=True)
class Axis:
    """One axis of a sweep: a mapping with exactly one key, a registered axis type
    (:func:`register_axis`: ``grid``, ``list``, ``random``, ``initial`` built in)."""

    spec: Any = None

    @classmethod
    def _from_mapping(cls, data: Any, key: str) -> Axis:
        kinds = list(_AXES.loaded())  # in order of registration (the built-ins first)
        if not isinstance(data, dict) or len(data) != 1 or next(iter(data)) not in _AXES:
            given = {k: data[k] for k in data if k in kinds} if isinstance(data, dict) else data
            raise ConfigError(key, "a mapping with exactly one of " + ", ".join(kinds), given)
        ((kind, value),) = data.items()
        return cls(convert(_AXES.get(kind), value, f"{key}.{kind}" if key else kind))

    @classmethod
    def _type_text(cls) -> str:
        return "a mapping with one axis type"

    def _to_mapping(self):
        return {self.kind: to_plain(self.spec)}

    @property
    def kind(self) -> str:
        return self.spec.kind

    @property
    def size(self) -> int:
        """How many values the axis gives, without expanding it."""
        return self.spec.size

    def values(self) -> list[tuple[dict, dict]]:
        """``[(overrides, labels), ...]``."""
        return self.spec.values()


def axis_rows() -> list[tuple[str, str, str, str]]:
    """``ftctrl keys``'s rows for the axis types (key, type, default, doc)."""
    rows = []
    for kind, cls in _AXES.loaded().items():
        own = getattr(cls, "_type_text", None)
        rows.append((kind, own() if own is not None and "_type_text" in vars(cls) else "mapping", "",
                     getattr(cls, "doc", "") or (cls.__doc__ or "").strip().splitlines()[0]))
    return rows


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
    from .resources import resolve_scenario

    path = Path(path)
    source = str(path)
    data = scenario_mod.read_yaml(path, limits, what="sweep")
    if not isinstance(data, dict):
        raise ConfigError("", "a mapping at the top level", data, source=source)
    try:
        spec = convert(SweepSpec, data)
    except ConfigError as err:
        raise err.with_source(source) from None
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
    from . import runner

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


# --- execution -----------------------------------------------------------------------------------


def plan(sweep: Sweep, todo: list[RunSpec]) -> list[list[RunSpec]]:
    """Group runs into tasks. Batchable runs on one plant that differ only in what a batch can
    hold per member (initial pose, disturbance; on the MuJoCo plant also the model parameters
    in ``ftctrl.plants.mujoco.members.RULES``) share a batch of at most ``sweep.batch`` members."""
    from . import runner

    groups: dict[str, list[RunSpec]] = {}
    singles = []
    for r in todo:
        if not sweep.timeseries and runner.batchable(r.scenario):
            groups.setdefault(_batch_key(r.scenario), []).append(r)
        else:
            singles.append([r])
    tasks = []
    for members in groups.values():
        if len(members) < sweep.min_batch:  # a group this small is cheaper one by one
            singles += [[r] for r in members]
            continue
        for i in range(0, len(members), sweep.batch):
            tasks.append(members[i : i + sweep.batch])
    return tasks + singles


def spread(tasks: list[list[RunSpec]], workers: int) -> list[list[RunSpec]]:
    """Halve the largest batches until there are at least ``workers`` tasks (so every worker
    gets one); the members and their order within the sweep are unchanged."""
    tasks = list(tasks)
    while len(tasks) < workers:
        i = max(range(len(tasks)), key=lambda j: len(tasks[j]), default=None)
        if i is None or len(tasks[i]) < 2:
            break
        t = tasks.pop(i)
        h = len(t) // 2
        tasks[i:i] = [t[:h], t[h:]]
    return tasks


def _batch_key(scn) -> str:
    """What members of one batch share: the scenario without its per-member parts (the initial
    pose, the name, the disturbance, and what the plant's entry holds per member)."""
    from . import plants

    (name,) = scn.plant.names
    data = {k: v for k, v in scn.to_dict().items() if k not in ("initial", "name", "disturbance")}
    return json.dumps(plants.get(name).batch_key(data), sort_keys=True, default=str)


def run_task(members: list[RunSpec], out_dir: str | None = None, timeseries: bool = False, nthread: int = 0,
             plugins: tuple[str, ...] = ()) -> list[dict]:
    """Run one task (a batch, or a single run); returns one record per run. Pure: usable from
    any worker process (Dask, a process pool), which first imports ``plugins`` (normalised specs,
    see :mod:`ftctrl.plugins`). Batches of physics runs use ``nthread`` threads. With
    ``timeseries``, each run's time series go to ``out_dir/runs/<id>/<plant>.parquet``, where
    ``out_dir`` is a staging directory of the output (:meth:`ftctrl.outputs.OutputDir.stage`):
    the record's ``_files`` lists them for :func:`execute` to move into place with its checks."""
    from . import runner
    from .plugins import load_all

    load_all(plugins)

    scns = [r.scenario for r in members]
    records = []
    if not timeseries and runner.batchable(scns[0]) and len(members) > 1:  # one run: the single path is faster
        (plant,) = scns[0].plant.names
        initials = [(s.initial.x, s.initial.y, s.initial.theta) for s in scns]
        results = runner.run_batch_metrics(scns[0], plant, initials, members=scns, nthread=nthread)
        for r, res in zip(members, results):
            records.append(_record(r, [dict(res, plant=plant)], None))
        return records
    (r,), (scn,) = members, scns
    runs = runner.run(scn)
    rows = [{"plant": x.plant, "final": x.trajectory.final, "failure": x.trajectory.failure, "metrics": x.metrics} for x in runs]
    comparison = runner.comparisons(runs).get("comparison")
    files = []
    if timeseries and out_dir is not None:
        import pyarrow.parquet as pq

        from .results import timeseries_table

        d = Path(out_dir) / "runs" / r.run_id  # a staging directory: the parent moves them into place
        d.mkdir(parents=True, exist_ok=True)
        for x in runs:
            pq.write_table(timeseries_table(x), d / f"{x.plant}.parquet", use_dictionary=False)
            files.append(f"runs/{r.run_id}/{x.plant}.parquet")
    records.append(_record(r, rows, comparison))
    if files:
        records[-1]["_files"] = files  # staged time series, for the parent to move in
    return records


def _record(r: RunSpec, rows: list[dict], comparison) -> dict:
    from .results import _clean

    out = []
    for row in rows:
        f = row["failure"]
        out.append({
            "plant": row["plant"],
            "status": "ok" if f is None else "failed",
            "failure": None if f is None else f.reason,
            "failure_t": None if f is None else f.t,
            "metrics": row["metrics"],
            "final": row["final"],
        })
    return _clean({"run_id": r.run_id, "index": r.index, "labels": r.labels, "overrides": r.overrides,
                   "scenario_hash": r.scenario_hash, "rows": out, "comparison": comparison})


SWEEP_FILES = ("sweep.json", "results.parquet")


def existing(out_dir: Path, sweep: Sweep) -> set[str]:
    """Run ids already finished in ``out_dir`` with the same resolved scenario."""
    done = set()
    d = out_dir / "runs"
    if not d.is_dir():
        return done
    by_id = {r.run_id: r for r in sweep.runs}
    for p in d.glob("*.json"):
        try:
            rec = json.loads(p.read_text())
        except (OSError, ValueError):
            continue  # a torn file cannot exist (atomic writes), but be safe
        r = by_id.get(rec.get("run_id"))
        if r is not None and rec.get("scenario_hash") == r.scenario_hash:
            done.add(r.run_id)
    return done


def execute(sweep: Sweep, out_dir: str | Path, executor: str = "local", workers: int = 1, scheduler: str | None = None,
            progress=None, stop_after: int | None = None, observer=None, plugins: tuple[str, ...] = (),
            od: outputs.OutputDir | None = None, overwrite: bool = False, quiet: bool = False) -> dict:
    """Run the sweep's unfinished runs, write their records, then ``results.parquet``.

    ``observer(records)`` (e.g. :class:`ftctrl.recording.SweepRecorder.add`) sees the records
    already in ``out_dir`` first, then each chunk as it finishes. ``stop_after`` (tests) stops
    after that many tasks, as an interruption would. ``plugins`` (absolute file paths or module
    names) are imported by every worker before its task. ``progress``: an object with
    ``advance(n_runs, n_failed)`` and ``finish()``, by default a display on stderr
    (:class:`ftctrl.progress.Progress`; none with ``quiet``). A run that failed on a MuJoCo
    warning gets a one-line note on stderr.
    ``od``: the output directory claimed before (:func:`ftctrl.outputs.claim`, kind ``sweep``);
    otherwise ``out_dir`` is claimed here (``overwrite`` as ``--overwrite``).
    Returns counts: total, skipped (already done), ran, failed_runs (newly failed), failed_total
    (runs of the sweep that failed, resumed ones included), rows.
    """
    if od is None:
        od = outputs.claim(out_dir, "sweep", overwrite, names=SWEEP_FILES)
    with od:  # released here when claimed here (re-entrant when the caller holds it)
        return _execute(sweep, od, executor, workers, scheduler, progress, stop_after, observer, plugins, quiet)


def _execute(sweep, od, executor, workers, scheduler, progress, stop_after, observer, plugins, quiet) -> dict:
    out_dir = od.path
    od.make_dirs("runs")  # refused when runs/ is a link or not a directory: nothing is read through it
    done = existing(out_dir, sweep)
    todo = [r for r in sweep.runs if r.run_id not in done]
    tasks = spread(plan(sweep, todo), workers if (executor == "dask" or workers > 1) else 1)
    own = progress is None
    progress = progress or _Progress(sweep, len(done), quiet)
    od.write_file("sweep.json", json.dumps(_sweep_meta(sweep), indent=1).encode())
    stage = od.stage() if sweep.timeseries else None
    n_failed = 0
    if observer is not None and done:
        observer([json.loads((out_dir / "runs" / f"{r.run_id}.json").read_text()) for r in sweep.runs if r.run_id in done])

    def handle(records):
        nonlocal n_failed
        for rec in records:
            files = rec.pop("_files", [])
            if files:
                od.put(stage, files, lazy=True)
            od.write_file(f"runs/{rec['run_id']}.json", json.dumps(rec, indent=1).encode(), lazy=True)
            n_failed += any(row["status"] != "ok" for row in rec["rows"])
            for row in rec["rows"]:
                note = plants.failure_note(row["plant"], f"run {rec['index']} ({row['plant']})", row["failure"],
                                           row["failure_t"])
                if note and hasattr(progress, "note"):
                    progress.note(note)  # above the status line
                elif note:
                    print(note, file=sys.stderr)
        progress.advance(len(records), n_failed)
        if observer is not None:
            observer(records)

    target = str(stage) if stage is not None else None
    try:
        if own:
            progress.__enter__()  # the loop reports the simulated time of a batch in this process
        if executor == "dask":
            _execute_dask(tasks, target, sweep.timeseries, workers, scheduler, handle, stop_after, tuple(plugins))
        elif workers > 1:
            from concurrent.futures import ProcessPoolExecutor, as_completed

            with ProcessPoolExecutor(max_workers=workers) as pool:
                futs = [pool.submit(run_task, t, target, sweep.timeseries, 1, tuple(plugins)) for t in tasks[:stop_after]]
                for fut in as_completed(futs):
                    handle(fut.result())
        else:
            for t in tasks[:stop_after]:
                handle(run_task(t, target, sweep.timeseries, plugins=tuple(plugins)))
    finally:
        if own:
            progress.finish()
        if stage is not None:
            od.drop(stage)
    table, failed_total = write_table(out_dir, sweep, od)
    return {"total": len(sweep.runs), "skipped": len(done), "ran": len(todo) if stop_after is None else None,
            "failed_runs": n_failed, "failed_total": failed_total, "rows": table}


def _execute_dask(tasks, out_dir, timeseries, workers, scheduler, handle, stop_after, plugins=()):
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ConfigError("--executor", "dask with the 'distributed' package installed (pip install 'ftctrl[dask]')",
                          source="command line") from None
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
        client = Client(cluster)
    try:
        futs = [client.submit(run_task, t, str(out_dir), timeseries, 1, plugins, pure=False) for t in tasks[:stop_after]]
        for fut in as_completed(futs):
            handle(fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _sweep_meta(sweep: Sweep) -> dict:
    from .results import plugin_records, versions

    return {"name": sweep.name, "source": sweep.source, "base": sweep.base_path, "spec": sweep.spec,
            "n_runs": len(sweep.runs), "versions": versions(), "plugins": plugin_records(),
            "runs": [{"index": r.index, "run_id": r.run_id, "labels": r.labels} for r in sweep.runs]}


def write_table(out_dir: Path, sweep: Sweep, od: outputs.OutputDir | None = None) -> tuple[int, int]:
    """Assemble ``results.parquet`` (atomic; through ``od`` when given) from the finished runs, in
    sweep order. Returns (rows, runs with a failed row)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = []
    n_failed = 0
    for r in sweep.runs:
        p = out_dir / "runs" / f"{r.run_id}.json"
        if not p.exists():
            continue
        rec = json.loads(p.read_text())
        n_failed += any(row["status"] != "ok" for row in rec["rows"])
        for row in rec["rows"]:
            flat = {"run_id": rec["run_id"], "index": rec["index"], "scenario_hash": rec["scenario_hash"]}
            flat.update({k: _scalar(v) for k, v in rec["labels"].items()})
            flat.update(
                {"plant": row["plant"], "status": row["status"], "failure": row["failure"], "failure_t": row["failure_t"]}
            )
            flat.update({k: _scalar(v) for k, v in row["metrics"].items()})
            flat.update({f"final.{k}": v for k, v in row["final"].items()})
            for k, v in (rec.get("comparison") or {}).items():
                flat[f"comparison.{k}"] = v
            rows.append(flat)
    cols: dict[str, list] = {}
    for i, row in enumerate(rows):
        for k in row:
            cols.setdefault(k, [None] * i)
        for k in cols:
            cols[k].append(row.get(k))
    table = pa.table({k: pa.array(v) for k, v in cols.items()}) if rows else pa.table({"run_id": pa.array([], pa.string())})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    if od is not None:
        od.write_file("results.parquet", sink.getvalue().to_pybytes())
    else:
        outputs.write_bytes(Path(out_dir) / "results.parquet", sink.getvalue().to_pybytes())
    return table.num_rows, n_failed


def _scalar(v):
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return v


class _Progress(Progress):
    """The sweep's display: runs done, failed, ETA. Work is counted in simulated seconds of runs
    (a run on ``both`` plants counts twice), so that within a batch the loop's blocks move it."""

    def __init__(self, sweep: Sweep, done: int, quiet: bool = False, stream=None):
        self.n_runs, self.done = len(sweep.runs), done
        per_run = [r.scenario.duration * len(r.scenario.plant.names) for r in sweep.runs]
        self.weight = sum(per_run) / len(per_run)  # one run's share (runs finish in any order)
        super().__init__(f"ftctrl sweep {sweep.name}", sum(per_run), stream, quiet)
        self.stage(f"runs {done}/{self.n_runs}, 0 failed", done=done * self.weight, resumed=True)
        if done:
            self.message(f"sweep: resuming, {done}/{self.n_runs} runs already done")

    def advance(self, n: int, failed: int) -> None:
        self.done += n
        self.stage(f"runs {self.done}/{self.n_runs}, {failed} failed", done=self.done * self.weight)

    def finish(self) -> None:
        self.close()
