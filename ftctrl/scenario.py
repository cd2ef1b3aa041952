"""Scenarios: YAML files converted strictly into frozen, typed objects.

A scenario is loaded with ``yaml.safe_load`` (a SafeLoader that also reads ``1e-4`` as a
float), command-line overrides (``--set a.b=value``) are applied to the parsed data, and
:func:`ftctrl.config.convert` builds a :class:`Scenario`. Every key not marked required has a
default; ``ftctrl keys`` (and docs/scenarios.md) lists them. Any problem is a
:class:`~ftctrl.config.ConfigError` naming the file, the key and what was expected.
"""

from __future__ import annotations

import contextvars
import hashlib
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from . import controllers
from . import limits as limits_mod
from .config import ConfigError, convert, param, path_keys, to_plain, unknown_key
from .disturbances import PRESETS, Disturbance, Term
from .plants.mujoco.config import MujocoSpec
from .timing import whole_multiple

SCHEMA_VERSION = 1


NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")
NAME_RULE = "a name of 1-100 letters, digits, '-', '_' or '.', starting with a letter or digit (it names a directory)"


def check_name(name, key: str = "name") -> str:
    """Scenario and sweep names name directories: no path separators, not '.' or '..', no
    leading dot, only ``[A-Za-z0-9_.-]``, at most 100 characters."""
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
        raise ConfigError(key, NAME_RULE, name)
    return name


@dataclass(frozen=True)
class Initial:
    """Initial pose of the robot (x, y in m; theta in rad, in (-pi, pi]; |theta| < pi/2 where the
    chained form is used, :func:`chained_form_use`)."""

    x: float = param(doc="initial x [m]")
    y: float = param(doc="initial y [m]")
    theta: float = param(doc="initial heading [rad] in (-pi, pi]; |theta| < pi/2 where the chained form (8) is used "
                             "(a chained controller, ideal.model: chained, or D0 read through 1/cos(theta))",
                         gt=-math.pi, le=math.pi)


# The robot envelope (wheel_radius, track, wheel_speed_limit) of the scenario being built, for the
# controllers' RobotScaled presets: a callable set by from_data (evaluated only when such a preset
# is used, so other scenarios never compile a model at load).
ROBOT_ENVELOPE: contextvars.ContextVar = contextvars.ContextVar("ftctrl_robot_envelope", default=None)


def default_envelope() -> dict[str, float]:
    """The envelope of the default robot (``mujoco.model``'s default), for a controller spec built
    outside a scenario."""
    from .plants.mujoco.entry import robot_envelope

    return robot_envelope({})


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
        preset = data.get("preset", ctrl.default_preset)
        if preset not in ctrl.presets:
            hint = (f" (a new {key}.name keeps the {key}.preset already given; set both, e.g. "
                    f"{key}={{name: {name}, preset: {ctrl.default_preset}}})") if "preset" in data else ""
            raise ConfigError(f"{key}.preset", f"a preset of {name}: " + ", ".join(sorted(ctrl.presets)) + hint, preset)
        gains_data = data.get("gains") or {}
        if not isinstance(gains_data, dict):
            raise ConfigError(f"{key}.gains", "a mapping of gain names to numbers", gains_data)
        preset_obj = ctrl.presets[preset]
        if isinstance(preset_obj, controllers.RobotScaled):  # scaled from the scenario's robot (from_data)
            provider = ROBOT_ENVELOPE.get()
            preset_obj = preset_obj(provider() if provider is not None else default_envelope())
        base = to_plain(preset_obj)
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
class ActuatorSpec:
    """``ideal.actuator``: a differential-drive actuator between the inputs and the unicycle (7),
    off by default: the body speeds are turned into wheel speed commands, saturated at
    ``wheel_speed_limit`` by the ``saturation`` rule (as the robot's inverse map does), and the
    body speeds follow them through first-order lags (the servos). Chained inputs are converted
    through (8) once per hold, at the heading at its start, as on the robot."""

    wheel_radius: float | None = param(None, "wheel radius [m] (needed by a wheel speed limit)", gt=0.0)
    track: float | None = param(None, "wheel separation [m] (needed by a wheel speed limit)", gt=0.0)
    wheel_speed_limit: float | None = param(None, "wheel speed limit [rad/s]; null: none", gt=0.0)
    saturation: Literal["scale", "omega_first", "v_first"] = param("omega_first", "how the wheel commands saturate")
    lag_v: float = param(0.0, "first-order time constant of the forward speed [s]; 0: none", ge=0.0)
    lag_omega: float = param(0.0, "first-order time constant of the turn rate [s]; 0: none", ge=0.0)

    def __post_init__(self):
        if self.wheel_speed_limit is not None and (self.wheel_radius is None or self.track is None):
            raise ConfigError("wheel_speed_limit", "!needs wheel_radius and track too (the wheel commands need the geometry)")

    @property
    def active(self) -> bool:
        return self.wheel_speed_limit is not None or self.lag_v > 0.0 or self.lag_omega > 0.0


@dataclass(frozen=True)
class IdealSpec:
    """``ideal:``: the kinematic plant."""

    model: Literal["chained", "unicycle"] = param("chained", "chained form (9) as printed, or unicycle (7) via (8)")
    actuator: ActuatorSpec = param(ActuatorSpec(), "a wheel speed limit and servo lags on the unicycle (off by default)")
    disturbance_reading: Literal["chained", "body"] = param(
        "chained", "unicycle model: D0, D1 as in (9) (chained: v + D0 / cos(theta), omega + D1 cos^2(theta)) or as "
                   "body-speed errors (body: v + D0 [m/s], omega + D1 [rad/s], as mujoco.disturbance_mapping: body)")

    def __post_init__(self):
        if self.actuator.active and self.model != "unicycle":
            raise ConfigError("actuator", "!needs ideal.model: unicycle (the actuator drives the unicycle (7))")
        if self.disturbance_reading == "body" and self.model != "unicycle":
            raise ConfigError("disturbance_reading", "!body needs ideal.model: unicycle (the chained form has no body speeds)")

    def _to_mapping(self) -> dict:
        """Plain data; an inactive actuator and the default reading are left out, so the hashes of
        scenarios without them do not change."""
        out = {"model": self.model}
        if self.actuator != ActuatorSpec():
            out["actuator"] = to_plain(self.actuator)
        if self.disturbance_reading != "chained":
            out["disturbance_reading"] = self.disturbance_reading
        return out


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
class PlantList:
    """``plant:``: one registered plant name, ``both`` (= ``[ideal, mujoco]``), or a list of names
    (``[ideal, mujoco]``). Kept as written, so the scenario hash does not change with the form."""

    given: Any = "ideal"

    @classmethod
    def _from_mapping(cls, data: Any, key: str) -> PlantList:
        from . import plants

        items = data if isinstance(data, (list, tuple)) else [data]
        valid = [*plants.names(), *plants.ALIASES]
        if not items or not all(isinstance(x, str) for x in items):
            raise ConfigError(key, "a plant name or a list of plant names (" + ", ".join(valid) + ")", data)
        for x in items:
            if x not in valid:
                raise ConfigError(key, "one of " + ", ".join(repr(v) for v in valid) + " (or a list of them)", x)
        names = plants.expand(items)
        if len(set(names)) != len(names):
            raise ConfigError(key, "distinct plants (each names a results directory)", data)
        return cls(list(data) if isinstance(data, (list, tuple)) else data)

    @classmethod
    def _type_text(cls) -> str:
        return "a plant name or a list of them"

    def _to_mapping(self):
        return list(self.given) if isinstance(self.given, (list, tuple)) else self.given

    @property
    def names(self) -> tuple[str, ...]:
        from . import plants

        return plants.expand(self.given)

    def __str__(self) -> str:
        return self.given if isinstance(self.given, str) else ",".join(self.given)

    def __hash__(self) -> int:
        return hash(json.dumps(self._to_mapping()))

    def __eq__(self, other) -> bool:
        if isinstance(other, PlantList):
            return self._to_mapping() == other._to_mapping()
        return NotImplemented


@dataclass(frozen=True)
class Scenario:
    """One benchmark scenario (the top level of a scenario YAML file)."""

    name: str = param(doc="scenario name (names the default output directory)")
    duration: float = param(doc="simulated time [s]", gt=0.0)
    control_dt: float = param(doc="controller sample time / zero-order-hold interval [s]", gt=0.0)
    initial: Initial = param(doc="initial pose")
    description: str = param("", "free text")
    plant: PlantList = param(PlantList("ideal"), "which plant(s) run the scenario: a name, a list, or both (= [ideal, mujoco])")
    controller: ControllerSpec = field(default_factory=ControllerSpec, metadata={"doc": "controller, preset, gains"})
    disturbance: DisturbanceSpec = param(DisturbanceSpec(), "D0(t), D1(t) of (9)")
    ideal: IdealSpec = param(IdealSpec(), "ideal plant settings")
    metrics: MetricsSpec = param(MetricsSpec(), "metric settings")
    failure: FailureSpec = param(FailureSpec(), "numerical-failure settings")
    mujoco: MujocoSpec = param(MujocoSpec(), "physics plant settings (plant: mujoco or both)")

    def __post_init__(self):
        from . import plants

        check_name(self.name, "name")
        lim = self.failure.state_limit
        for key in ("x", "y"):  # a start beyond the limit would fail at t = 0 (or overflow on the way)
            v = getattr(self.initial, key)
            if not abs(v) <= lim:
                raise ConfigError(f"initial.{key}", f"a finite number with |initial.{key}| <= failure.state_limit = {lim:g} m",
                                  v)
        use = chained_form_use(self)
        if use is not None and not abs(self.initial.theta) < math.pi / 2:
            raise ConfigError("initial.theta", f"|theta| < pi/2 ({use}: the map (8) is singular at pi/2; a unicycle "
                              "controller on a unicycle plant runs from any heading in (-pi, pi])", self.initial.theta)
        for name in self.plant.names:  # each plant's timing check, at load
            entry = plants.get(name)
            if entry.check is not None:
                entry.check(self)
        n = self.duration / self.control_dt
        if whole_multiple(self.duration, self.control_dt) is None:
            raise ConfigError("duration", f"a whole multiple of control_dt = {self.control_dt:g} ({self.duration:g} s is "
                              f"{n:.6g} steps)", self.duration)

    @property
    def n_steps(self) -> int:
        return int(round(self.duration / self.control_dt))

    def to_dict(self) -> dict:
        return to_plain(self)

    def hash(self) -> str:
        """SHA-256 of the resolved scenario (canonical JSON), first 16 hex digits."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def chained_form_use(scn: Scenario) -> str | None:
    """Why the run of ``scn`` goes through the chained form (8), whose tan(theta) limits the heading to
    |theta| < pi/2, or None when it does not (then any heading in (-pi, pi] is a valid start):

    - a chained controller (its state ``z2 = tan(theta)``);
    - the chained ideal plant (``ideal.model: chained``, ``theta = atan(z2)``);
    - a non-zero D0 read as in (9), through ``1/cos(theta)``: on the ideal unicycle plant with
      ``ideal.disturbance_reading: chained``; on the robot with ``mujoco.disturbance_mapping:
      wheel_velocity`` (``v + D0 / cos(theta)``) or ``servo_inverse`` (the chassis force
      ``b_v D0 / cos(theta)`` along the heading, whose sideways part is ``tan(theta)`` times it).
      ``body`` and ``none`` do not (D1 enters as ``D1 cos^2(theta)``, nowhere singular);
    - a plant registered by a plug-in (ftctrl cannot tell what it does with the heading)."""
    ctrl = controllers.get(scn.controller.name)
    if ctrl.coordinates == "chained":
        return f"controller {scn.controller.name} is in chained coordinates"
    d0 = scn.disturbance.build().bounds()[0] > 0.0
    for name in scn.plant.names:
        if name == "ideal":
            if scn.ideal.model == "chained":
                return "ideal.model: chained"
            if d0 and scn.ideal.disturbance_reading == "chained":
                return "D0 enters through 1/cos(theta) with ideal.disturbance_reading: chained"
        elif name == "mujoco":
            if d0 and scn.mujoco.disturbance_mapping in ("wheel_velocity", "servo_inverse"):
                return f"D0 enters through 1/cos(theta) with mujoco.disturbance_mapping: {scn.mujoco.disturbance_mapping}"
        else:
            return f"plant {name} (a plug-in)"
    return None


# --- loading -------------------------------------------------------------------------------------


# the strict YAML reading lives in ftctrl.yamlio (the scenario, sweep, ladder, suite and robot
# files all read through it); these names stay importable from here
from .yamlio import DuplicateKey, parse_text, read_yaml, safe_load  # noqa: E402,F401


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"a.b.c=value"`` -> (["a", "b", "c"], value parsed by ``yaml.safe_load``)."""
    src = f"--set {text}"
    if "=" not in text:
        raise ConfigError("", "!expected KEY.PATH=VALUE", source=src)
    key, _, raw = text.partition("=")
    parts = key.strip().split(".")
    if not all(parts):
        raise ConfigError(key, "a dotted key path like controller.gains.K2", source=src)
    try:
        value = parse_text(raw, src) if raw.strip() else None
    except ConfigError:
        raise ConfigError(key, "a YAML scalar, list or mapping after '='", raw, source=src) from None
    return parts, value


def set_dotted(data: dict, dotted: str, value: Any, source: str) -> None:
    """Set ``a.b.c`` on plain data in place; missing or null mappings on the way are created,
    digits index into lists (``disturbance.D0.0.phase``). The one dotted-key setter of ftctrl
    (``--set`` and sweep axes)."""
    parts = str(dotted).split(".")
    node = data
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        here = ".".join(parts[: i + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ConfigError(here, f"a list index below {len(node)}", part, source=source)
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                if node.get(part) is None:
                    node[part] = {}
                node = node[part]
        else:
            raise ConfigError(here, "a path into mappings or lists", source=source)


PATH_KEYS: tuple[str, ...] = ()  # filled below: the scenario keys that hold file paths


def resolve_path(value: Any, base_dir: Path) -> Any:
    """A relative path from a file: against that file's directory; when nothing is there, a
    bundled robot's name (:mod:`ftctrl.robots`) or a ``models/...`` name of the bundled models
    stays as written (so the scenario hash of the
    bundled scenarios does not depend on where ftctrl is installed)."""
    if not isinstance(value, str) or not value or os.path.isabs(value):
        return value
    cand = Path(base_dir) / value
    from . import robots
    from .resources import data_dir

    if robots.is_name(value) and not cand.is_file():  # a bundled robot chosen by name (mujoco.model: turtlebot3_burger)
        return value
    if cand.exists():
        return os.path.abspath(cand)

    parts = Path(value).parts
    if parts and parts[0] == "models" and data_dir("models").joinpath(*parts[1:]).exists():
        return value
    return os.path.abspath(cand)


def resolve_paths(data: Any, base_dir: Path) -> Any:
    """Resolve every path-valued key of plain scenario data against ``base_dir`` (in place)."""
    if not isinstance(data, dict):
        return data
    for dotted in PATH_KEYS:
        node = data
        parts = dotted.split(".")
        for part in parts[:-1]:
            node = node.get(part) if isinstance(node, dict) else None
        if isinstance(node, dict) and parts[-1] in node:
            node[parts[-1]] = resolve_path(node[parts[-1]], base_dir)
    return data


def apply_overrides(data: Any, overrides: list[str], base_dir: Path | None = None) -> Any:
    """Apply ``--set`` overrides to parsed scenario data (returns a new structure); path values
    are resolved against ``base_dir`` (default: the working directory)."""
    data = json.loads(json.dumps(data)) if data is not None else {}
    for text in overrides:
        parts, value = parse_override(text)
        dotted = ".".join(parts)
        if dotted in PATH_KEYS:
            value = resolve_path(value, base_dir or Path.cwd())
        set_dotted(data, dotted, value, f"--set {text}")
    return data


def _override_of(key: str, overrides: list[str]) -> str | None:
    """The ``--set`` (the last one) that set ``key`` or a mapping above or below it."""
    for text in reversed(overrides or ()):
        k = text.partition("=")[0].strip()
        if key and (key == k or key.startswith(k + ".") or k.startswith(key + ".")):
            return text
    return None


def from_data(data: Any, source: str = "<data>", base_dir: Path | None = None) -> Scenario:
    """Build a :class:`Scenario` from parsed data; errors carry ``source``. Relative paths
    (``mujoco.model``) are resolved against ``base_dir`` when given."""
    if not isinstance(data, dict):
        raise ConfigError("", "a mapping at the top level", data, source=source)
    if base_dir is not None:
        data = resolve_paths(json.loads(json.dumps(data)), base_dir)

    def envelope():
        from .plants.mujoco.entry import robot_envelope

        return robot_envelope(data.get("mujoco"))

    token = ROBOT_ENVELOPE.set(envelope)
    try:
        return convert(Scenario, data)
    except ConfigError as err:
        raise err.with_source(source) from None
    finally:
        ROBOT_ENVELOPE.reset(token)


def load_data(path: str | Path, overrides: list[str] | None = None, limits: limits_mod.Limits = limits_mod.DEFAULT) -> dict:
    """A scenario file's plain data with its paths resolved and ``overrides`` applied (not yet
    converted: :func:`load` does that; the gap ladder applies its rungs to it first)."""
    path = Path(path)
    data = read_yaml(path, limits)
    if not isinstance(data, dict):
        raise ConfigError("", "a mapping at the top level", data, source=str(path))
    data = resolve_paths(data, path.parent)
    if overrides:
        data = apply_overrides(data, overrides)
    return data


def load(path: str | Path, overrides: list[str] | None = None, limits: limits_mod.Limits = limits_mod.DEFAULT) -> Scenario:
    """Load, override and validate a scenario file. Relative paths in the file are resolved
    against the file's directory, those in ``overrides`` against the working directory; an
    error caused by an override names that ``--set``."""
    path = Path(path)
    data = load_data(path, overrides, limits)
    try:
        return from_data(data, str(path))
    except ConfigError as err:
        ov = _override_of(err.key, overrides or [])
        if ov is not None:
            raise err.with_source(f"--set {ov}") from None
        raise


def warnings(scn: Scenario) -> list[str]:
    """Settings that are valid but probably not meant (one line each, printed as ``warning:``)."""
    out = []
    T1 = getattr(scn.controller.gains, "T1", None)
    if T1 is not None and T1 >= scn.duration:
        out.append(f"controller.gains.T1: {T1:g} s is not before the end of the run (duration {scn.duration:g} s); "
                   "the switch at T1 never happens")
    if getattr(scn.mujoco, "_old_mapping", False):
        out.append("mujoco.disturbance_mapping: wheel_velocity_body is the old name of body (the same body-speed reading, "
                   "as ideal.disturbance_reading: body); write body")
    return out


PATH_KEYS = tuple(path_keys(Scenario))
