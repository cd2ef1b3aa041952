"""A scored suite: a versioned YAML file of tasks (``ftctrl/suites/default.yaml`` bundled).

A suite file::

    name: default
    version: "1.0"
    commitment: 5d41...        # SHA-256 (hex) of the maintainers' test salt: published, the salt is not
    dev_seeds: [1, 2, 3]       # the public episodes of every task
    test_episodes: 20          # held-out episodes per task (seeds from the salt, see seeds.py)
    weights: {time: 0.4, bound: 0.3, effort: 0.15, chattering: 0.15}
    tasks:
      - name: ideal_clean
        tier: 1
        why: "the easy tier: every sound controller passes it"
        base: baseline_aicardi1995   # a scenario (bundled name or a path relative to the suite file)
        plant: ideal
        set: {ideal.model: unicycle, disturbance.preset: none}
        horizon: 30.0                # [s]
        tolerance: 0.02              # [m, rad]: settled when max(|x|, |y|, |theta|) stays within it
        v_max: 1.0                   # [m/s] for T_ref; null: the robot's wheel speed limit x radius
        start: {radius: [0.5, 2.0], heading: [-1.2, 1.2]}
        random: {mujoco.friction: {uniform: [0.5, 1.0]}}

Every key is checked strictly (unknown keys, wrong types, out-of-range values are one-line errors
naming the file and the key). :func:`manifest` gives what two results must share to be compared:
the suite's version and the SHA-256 of the suite file and of every scenario and model file its
tasks read.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import limits as limits_mod
from .. import scenario as scenario_mod
from ..config import ConfigError, param
from ..sweep import Distribution
from ..yamlio import read_typed

SUITES_DIR = Path(__file__).resolve().parents[1] / "suites"


@dataclass(frozen=True)
class Start:
    """``start:``: the initial pose, drawn per episode: the distance to the goal uniform in
    ``radius`` [m], its direction uniform in (-pi, pi], the heading uniform in ``heading`` [rad]."""

    radius: tuple[float, float] = param(doc="[lo, hi] distance to the goal [m], 0 < lo <= hi")
    heading: tuple[float, float] = param((-math.pi, math.pi), "[lo, hi] initial heading inside [-pi, pi] [rad]")

    def __post_init__(self):
        lo, hi = self.radius
        if not (0 < lo <= hi):
            raise ConfigError("radius", "[lo, hi] with 0 < lo <= hi", list(self.radius))
        a, b = self.heading
        if not (-math.pi <= a <= b <= math.pi):
            raise ConfigError("heading", "[lo, hi] with -pi <= lo <= hi <= pi", list(self.heading))


@dataclass(frozen=True)
class Weights:
    """``weights:`` of the composite score (success x the weighted mean of these); each >= 0."""

    time: float = param(0.4, "weight of the settling-time score", ge=0.0)
    bound: float = param(0.3, "weight of the ultimate-bound score", ge=0.0)
    effort: float = param(0.15, "weight of the effort score", ge=0.0)
    chattering: float = param(0.15, "weight of the chattering score", ge=0.0)

    def __post_init__(self):
        if self.time + self.bound + self.effort + self.chattering <= 0:
            raise ConfigError("", "weights with a positive sum", [self.time, self.bound, self.effort, self.chattering])


@dataclass(frozen=True)
class Task:
    """One task of a suite: a base scenario, a plant, seeded distributions, a horizon and a tolerance."""

    name: str = param(doc="task name (letters, digits, -, _, .)")
    why: str = param(doc="why the task is in the suite")
    base: str = param(doc="the base scenario: a bundled name or a path relative to the suite file")
    start: Start = param(doc="the initial pose distribution")
    tier: int = param(1, "difficulty tier (1 easiest)", ge=1, le=9)
    stress: bool = param(False, "a labelled stress tier: reported, not passed by design")
    plant: str = param("ideal", "the plant (ideal or mujoco)")
    set: dict[str, Any] = field(default_factory=dict, metadata={"doc": "dotted scenario keys applied to every episode"})
    horizon: float = param(30.0, "episode length [s]", gt=0.0)
    tolerance: float = param(0.02, "settling band on max(|x|, |y|, |theta|) [m, rad]", gt=0.0)
    v_max: float | None = param(None, "speed for T_ref = r / v_max [m/s]; null: the robot's wheel speed limit x radius",
                                gt=0.0)
    effort_ref: float = param(2.0, "effort reference: int (v^2 + omega^2) dt against effort_ref x r x v_max", gt=0.0)
    chattering_ref: float = param(5.0, "chattering reference: total variation rate of (v, omega) [1/s^2]", gt=0.0)
    random: dict[str, Distribution] = field(default_factory=dict,
                                            metadata={"doc": "dotted scenario key -> distribution, drawn per episode"})

    def __post_init__(self):
        scenario_mod.check_name(self.name, "name")
        if self.plant not in ("ideal", "mujoco"):
            raise ConfigError("plant", "one of ideal, mujoco", self.plant)
        if self.v_max is None and self.plant != "mujoco":
            raise ConfigError("v_max", "a speed [m/s] (only a mujoco task reads it from the robot)", None)


@dataclass(frozen=True)
class SuiteSpec:
    """The top level of a suite file (``ftctrl keys`` lists every key)."""

    name: str = param(doc="suite name")
    version: str = param(doc="suite version: results are comparable only within one version")
    tasks: tuple[Task, ...] = param(doc="the tasks")
    description: str = param("", "free text")
    commitment: str = param("", "SHA-256 (hex) of the maintainers' test salt; empty: no held-out split")
    dev_seeds: tuple[int, ...] = param((1, 2, 3, 4, 5, 6, 7, 8), "the public episodes of every task")
    test_episodes: int = param(20, "held-out episodes per task", ge=1, le=10_000)
    control_dt: float = param(1.0e-3, "control interval of every episode [s]", gt=0.0)
    weights: Weights = param(Weights(), "weights of the composite score")

    def __post_init__(self):
        scenario_mod.check_name(self.name, "name")
        if self.commitment and not re.fullmatch(r"[0-9a-f]{64}", self.commitment):
            raise ConfigError("commitment", "64 lowercase hex digits (SHA-256 of the salt), or empty", self.commitment)
        if not self.tasks:
            raise ConfigError("tasks", "at least one task", [])
        names = [t.name for t in self.tasks]
        if len(set(names)) != len(names):
            raise ConfigError("tasks", "distinct task names", names)
        if not self.dev_seeds or len(set(self.dev_seeds)) != len(self.dev_seeds) or min(self.dev_seeds) < 0:
            raise ConfigError("dev_seeds", "a non-empty list of distinct non-negative integers", list(self.dev_seeds))


@dataclass(frozen=True)
class Suite:
    """A loaded suite: its spec, the file it came from, each task's base scenario file."""

    spec: SuiteSpec
    source: str
    bases: dict[str, str]  # task name -> base scenario path

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def tasks(self) -> tuple[Task, ...]:
        return self.spec.tasks


def resolve(arg: str | None) -> Path:
    """A suite path, or the name of a bundled suite (``default``)."""
    arg = arg or "default"
    p = Path(arg)
    if p.exists() or "/" in arg or arg.endswith((".yaml", ".yml")):
        return p
    bundled = {q.stem: q for q in sorted(SUITES_DIR.glob("*.yaml"))}
    if arg in bundled:
        return bundled[arg]
    raise ConfigError("--suite", f"!{arg!r} is neither a file nor a bundled suite ({', '.join(bundled) or 'none'})",
                      source="command line")


def load(arg: str | None = None, limits: limits_mod.Limits = limits_mod.DEFAULT) -> Suite:
    """Load and check a suite: its keys, and every task's base scenario with the task applied."""
    from ..resources import resolve_scenario

    path = resolve(arg)
    source = str(path)
    if not path.is_file():
        raise ConfigError("", "an existing suite file", str(path), source="--suite")
    spec, _ = read_typed(path, SuiteSpec, limits, "suite")
    bases = {}
    for i, task in enumerate(spec.tasks):
        steps = task.horizon / spec.control_dt  # checked here, before any output is claimed
        if steps > limits.steps:
            raise ConfigError(f"tasks.{i}.horizon", f"!{task.horizon:g} s at control_dt {spec.control_dt:g} is "
                              f"{steps:.3g} steps per episode; the limit is {limits.steps:.3g} steps per run",
                              source=source)
        base = Path(task.base)
        base = base if base.is_absolute() else path.parent / base
        if not base.exists():
            base = resolve_scenario(task.base, key=f"tasks.{i}.base", source=source)
        if not base.exists():
            raise ConfigError(f"tasks.{i}.base", "an existing scenario file or a bundled scenario name", task.base,
                              source=source)
        bases[task.name] = str(base)
    return Suite(spec, source, bases)


def _sha(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def manifest(suite: Suite) -> dict:
    """What a result was run on: the suite's name, version and commitment, the SHA-256 of the suite
    file, of every task's base scenario and of the model files of its MuJoCo tasks. Two results
    are comparable only when their manifests are equal."""
    from ..resources import data_dir

    files = {"suite": {"path": Path(suite.source).name, "sha256": _sha(suite.source)}}
    for t in suite.tasks:
        files[f"scenario:{t.name}"] = {"path": Path(suite.bases[t.name]).name, "sha256": _sha(suite.bases[t.name])}
    models = {}
    if any(t.plant == "mujoco" for t in suite.tasks):
        root = data_dir("models")
        for p in sorted(root.rglob("*.xml")):
            models[p.relative_to(root).as_posix()] = _sha(p)
    files["models"] = models
    return {"suite": suite.name, "version": suite.spec.version, "commitment": suite.spec.commitment, "files": files,
            "sha256": hashlib.sha256(repr(sorted(_flat(files))).encode()).hexdigest()}


def _flat(d: dict, prefix: str = "") -> list[tuple[str, str]]:
    out = []
    for k, v in d.items():
        if isinstance(v, dict):
            out += _flat(v, f"{prefix}{k}/")
        else:
            out.append((f"{prefix}{k}", str(v)))
    return out
