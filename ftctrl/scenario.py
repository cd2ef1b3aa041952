"""Scenarios: YAML files converted strictly into frozen, typed objects.

A scenario is loaded with ``yaml.safe_load`` (a SafeLoader that also reads ``1e-4`` as a
float), command-line overrides (``--set a.b=value``) are applied to the parsed data, and
:func:`ftctrl.config.convert` builds a :class:`Scenario`. Every key not marked required has a
default; ``ftctrl keys`` (and docs/scenarios.md) lists them. Any problem is a
:class:`~ftctrl.config.ConfigError` naming the file, the key and what was expected.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml

from . import controllers
from .config import ConfigError, convert, param, to_plain, unknown_key
from .disturbances import PRESETS, Disturbance, Term
from .plants.physics_config import MujocoSpec

SCHEMA_VERSION = 1


@dataclass(frozen=True)
class Initial:
    """Initial pose of the robot (x, y in m; theta in rad, |theta| < pi/2 for the map (8))."""

    x: float = param(doc="initial x [m]")
    y: float = param(doc="initial y [m]")
    theta: float = param(doc="initial heading [rad], |theta| < pi/2", gt=-math.pi / 2, lt=math.pi / 2)


@dataclass(frozen=True)
class ControllerSpec:
    """``controller:``: a registered controller, a preset and gain overrides."""

    name: str = "anftsmc"
    preset: str = "paper"
    gains: Any = None  # the controller's frozen Gains dataclass, preset + overrides

    @classmethod
    def _from_mapping(cls, data: Any, key: str) -> ControllerSpec:
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise ConfigError(key, "a mapping", data)
        unknown = set(data) - {"name", "preset", "gains"}
        if unknown:
            raise unknown_key(f"{key}.{sorted(unknown, key=str)[0]}", ("gains", "name", "preset"))
        name = data.get("name", "anftsmc")
        if name not in controllers.names():
            raise ConfigError(f"{key}.name", "one of " + ", ".join(controllers.names()), name)
        ctrl = controllers.get(name)
        preset = data.get("preset", "paper")
        if preset not in ctrl.presets:
            raise ConfigError(f"{key}.preset", f"a preset of {name}: " + ", ".join(sorted(ctrl.presets)), preset)
        gains_data = data.get("gains") or {}
        if not isinstance(gains_data, dict):
            raise ConfigError(f"{key}.gains", "a mapping of gain names to numbers", gains_data)
        base = to_plain(ctrl.presets[preset])
        gains = convert(ctrl.Gains, {**base, **gains_data}, f"{key}.gains")
        return cls(name=name, preset=preset, gains=gains)

    def _to_mapping(self) -> dict:
        return {"name": self.name, "preset": self.preset, "gains": to_plain(self.gains)}

    def build(self) -> controllers.Controller:
        return controllers.get(self.name)(self.gains)


@dataclass(frozen=True)
class DisturbanceSpec:
    """``disturbance:``: a preset of the paper's cases plus extra terms added per channel."""

    preset: Literal["none", "case1", "case2", "case3"] = param("none", "none, or the paper's (42), (43), (44)")
    D0: tuple[Term, ...] = param((), "extra terms added to D0 (list of {type: ..., ...})")
    D1: tuple[Term, ...] = param((), "extra terms added to D1 (list of {type: ..., ...})")

    def build(self) -> Disturbance:
        return PRESETS[self.preset].plus(Disturbance(self.D0, self.D1))


@dataclass(frozen=True)
class IdealSpec:
    """``ideal:``: the kinematic plant."""

    model: Literal["chained", "unicycle"] = param("chained", "chained form (9) as printed, or unicycle (7) via (8)")


@dataclass(frozen=True)
class MetricsSpec:
    """``metrics:``: tolerances of the settling and reaching times."""

    tolerance: float = param(0.01, "settling band on max(|x|, |y|, |theta|) [m, rad]", gt=0.0)
    sigma_tolerance: float = param(0.01, "reaching band on |sigma|", gt=0.0)


@dataclass(frozen=True)
class FailureSpec:
    """``failure:``: when a run counts as a numerical failure."""

    theta_margin: float = param(1e-3, "fail when |theta| >= pi/2 - theta_margin [rad]", gt=0.0, lt=1.0)
    state_limit: float = param(1e6, "fail when |x| or |y| exceeds this [m]", gt=0.0)


@dataclass(frozen=True)
class Scenario:
    """One benchmark scenario (the top level of a scenario YAML file)."""

    name: str = param(doc="scenario name (names the default output directory)")
    duration: float = param(doc="simulated time [s]", gt=0.0)
    control_dt: float = param(doc="controller sample time / zero-order-hold interval [s]", gt=0.0)
    initial: Initial = param(doc="initial pose")
    description: str = param("", "free text")
    plant: Literal["ideal", "mujoco", "both"] = param("ideal", "which plant runs the scenario (both: ideal and mujoco)")
    controller: ControllerSpec = field(default_factory=ControllerSpec, metadata={"doc": "controller, preset, gains"})
    disturbance: DisturbanceSpec = param(DisturbanceSpec(), "D0(t), D1(t) of (9)")
    ideal: IdealSpec = param(IdealSpec(), "ideal plant settings")
    metrics: MetricsSpec = param(MetricsSpec(), "metric settings")
    failure: FailureSpec = param(FailureSpec(), "numerical-failure settings")
    mujoco: MujocoSpec = param(MujocoSpec(), "physics plant settings (plant: mujoco or both)")

    def __post_init__(self):
        if not self.name or not all(c.isalnum() or c in "-_." for c in self.name):
            raise ConfigError("name", "a non-empty name of letters, digits, '-', '_' or '.'", self.name)
        n = self.duration / self.control_dt
        if abs(n - round(n)) > 1e-6 * max(1.0, n) or round(n) < 1:
            raise ConfigError("duration", f"a whole multiple of control_dt = {self.control_dt:g}", self.duration)

    @property
    def n_steps(self) -> int:
        return int(round(self.duration / self.control_dt))

    def to_dict(self) -> dict:
        return to_plain(self)

    def hash(self) -> str:
        """SHA-256 of the resolved scenario (canonical JSON), first 16 hex digits."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]


# --- loading -------------------------------------------------------------------------------------


class _Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that also reads ``1e-4`` as a float (YAML 1.2; PyYAML's 1.1 rules
    read it as a string). Nothing else changes: no tags, no object construction."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def safe_load(text: str):
    """``yaml.safe_load`` with YAML 1.2 exponent floats (see :class:`_Loader`)."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML file with ``yaml.safe_load``; errors name the file (and line)."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError("", "an existing scenario file", str(path), source=str(path)) from None
    except OSError as err:
        raise ConfigError("", f"a readable file ({err.strerror})", source=str(path)) from None
    try:
        return safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "<parse>"
        problem = getattr(err, "problem", None) or "valid YAML"
        raise ConfigError(where, f"valid YAML ({problem})", source=str(path)) from None


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"a.b.c=value"`` -> (["a", "b", "c"], value parsed by ``yaml.safe_load``)."""
    if "=" not in text:
        raise ConfigError(text, "KEY.PATH=VALUE", source="--set")
    key, _, raw = text.partition("=")
    parts = key.strip().split(".")
    if not all(parts):
        raise ConfigError(key, "a dotted key path like controller.gains.K2", source="--set")
    try:
        value = safe_load(raw) if raw.strip() else None
    except yaml.YAMLError:
        raise ConfigError(key, "a YAML scalar, list or mapping after '='", raw, source="--set") from None
    return parts, value


def apply_overrides(data: Any, overrides: list[str]) -> Any:
    """Apply ``--set`` overrides to parsed scenario data (returns a new structure)."""
    data = json.loads(json.dumps(data)) if data is not None else {}
    for text in overrides:
        parts, value = parse_override(text)
        node = data
        for i, part in enumerate(parts[:-1]):
            sub = _child(node, part, ".".join(parts[: i + 1]))
            if sub is None:
                sub = {}
                _set(node, part, sub, ".".join(parts[: i + 1]))
            node = sub
        _set(node, parts[-1], value, ".".join(parts))
    return data


def _child(node, part, key):
    if isinstance(node, dict):
        return node.get(part)
    if isinstance(node, list):
        if not part.isdigit() or int(part) >= len(node):
            raise ConfigError(key, f"a list index below {len(node)}", part, source="--set")
        return node[int(part)]
    raise ConfigError(key, "a path into a mapping or list", source="--set")


def _set(node, part, value, key):
    if isinstance(node, dict):
        node[part] = value
    elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
        node[int(part)] = value
    else:
        raise ConfigError(key, "a path into a mapping or list", source="--set")


def from_data(data: Any, source: str = "<data>") -> Scenario:
    """Build a :class:`Scenario` from parsed data; errors carry ``source``."""
    if not isinstance(data, dict):
        raise ConfigError("", "a mapping at the top level", data, source=source)
    try:
        return convert(Scenario, data)
    except ConfigError as err:
        raise err.with_source(source) from None


def load(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Load, override and validate a scenario file."""
    data = read_yaml(path)
    if overrides:
        if not isinstance(data, dict):
            raise ConfigError("", "a mapping at the top level", data, source=str(path))
        data = apply_overrides(data, overrides)
    return from_data(data, str(path))
