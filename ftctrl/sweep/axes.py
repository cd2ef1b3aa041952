"""The axes of a sweep file: the registry of axis types (``@register_axis``) and the built-in
types ``grid``, ``list``, ``random`` and ``initial``."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ..config import ConfigError, convert, convert_value, param, to_plain
from ..registration import Registry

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
