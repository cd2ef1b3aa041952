"""The ladder file (:class:`Ladder` of :class:`Rung`) and every rung's scenario (:func:`resolve`:
the base scenario, the rungs' accumulated overrides, ``@robot.NAME`` values)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from .. import limits as limits_mod
from .. import plants
from .. import scenario as scenario_mod
from ..config import ConfigError, convert, param

LADDERS_DIR = Path(__file__).resolve().parents[1] / "ladders"
ROBOT_PREFIX = "@robot."


@dataclass(frozen=True)
class Rung:
    """One rung of a ladder: a plant and the overrides that add one effect."""

    name: str = param(doc="rung name (a column of the table, a series of the recording)")
    plant: str = param(doc="a registered plant")
    doc: str = param("", "what this rung adds, in words")
    set: dict[str, Any] = field(default_factory=dict, metadata={"doc": "dotted scenario keys set on this rung"})
    reset: tuple[str, ...] = param((), "dotted keys restored to the base scenario's values")
    inherit: bool = param(True, "start from the rung before (false: from the base scenario)")
    requires: Literal["any", "chained", "unicycle"] = param("any", "only for controllers in these coordinates")

    def __post_init__(self):
        scenario_mod.check_name(self.name, "name")
        if self.plant not in plants.names():
            raise ConfigError("plant", "one of " + ", ".join(plants.names()), self.plant)


@dataclass(frozen=True)
class Ladder:
    """A ladder file."""

    name: str = param(doc="ladder name")
    rungs: tuple[Rung, ...] = param(doc="the rungs, from the ideal model towards the robot")
    description: str = param("", "free text")

    def __post_init__(self):
        scenario_mod.check_name(self.name, "name")
        if not self.rungs:
            raise ConfigError("rungs", "at least one rung", [])
        names = [r.name for r in self.rungs]
        if len(set(names)) != len(names):
            raise ConfigError("rungs", "distinct rung names", names)


def load_ladder(path: str | Path | None = None, limits: limits_mod.Limits = limits_mod.DEFAULT) -> tuple[Ladder, str]:
    """The ladder in ``path`` (default: the bundled default ladder); returns it and its source."""
    path = Path(path) if path is not None else LADDERS_DIR / "default.yaml"
    data = scenario_mod.read_yaml(path, limits, what="ladder")
    if not isinstance(data, dict):
        raise ConfigError("", "a mapping at the top level", data, source=str(path))
    try:
        return convert(Ladder, data), str(path)
    except ConfigError as err:
        raise err.with_source(str(path)) from None


# --- resolving the rungs -------------------------------------------------------------------------


def robot_parameters(scn) -> dict[str, float]:
    """The robot's own parameters (for ``@robot.NAME`` values), from the compiled model."""
    from ..plants.mujoco import entry as mujoco_entry

    return mujoco_entry.robot_parameters(scn)


def _get(data: dict, dotted: str):
    node: Any = data
    for part in dotted.split("."):
        if isinstance(node, dict) and part in node:
            node = node[part]
        else:
            return None, False
    return node, True


@dataclass
class ResolvedRung:
    rung: Rung
    overrides: dict  # dotted key -> value, everything applied on top of the base scenario
    scenario: Any  # the resolved Scenario, or None when the rung does not apply
    skipped: str | None = None  # why not, e.g. a unicycle controller on the chained-only rung


def resolve(base_data: dict, ladder: Ladder, source: str, overrides: list[str] | None = None) -> list[ResolvedRung]:
    """Every rung's scenario: the base scenario data (with the user's ``--set`` already applied),
    then the accumulated rung overrides, plant and ``@robot`` values resolved. Raises
    ConfigError naming the rung for a bad override."""
    base_scn = scenario_mod.from_data(base_data, source)
    coords = base_scn.controller.build().coordinates
    robot: dict | None = None
    acc: dict = {}
    out = []
    for i, rung in enumerate(ladder.rungs):
        acc = dict(acc) if rung.inherit else {}
        acc.update(rung.set)
        for key in rung.reset:
            val, present = _get(base_data, key)
            if present:
                acc[key] = val
            else:
                acc.pop(key, None)
                acc[key] = _Unset
        values = {}
        for k, v in acc.items():
            if isinstance(v, str) and v.startswith(ROBOT_PREFIX):
                if robot is None:
                    robot = robot_parameters(base_scn)
                name = v[len(ROBOT_PREFIX):]
                if name not in robot:
                    raise ConfigError(f"rungs.{i}.set.{k}", "one of " + ", ".join(ROBOT_PREFIX + n for n in robot), v,
                                      source=f"ladder {ladder.name}")
                v = robot[name]
            values[k] = v
        values["plant"] = rung.plant
        if rung.requires not in ("any", coords):
            out.append(ResolvedRung(rung, values, None, f"needs a {rung.requires} controller ({base_scn.controller.name} "
                                                        f"is {coords})"))
            continue
        data = json.loads(json.dumps(base_data))
        for k, v in values.items():
            if v is _Unset:
                _delete(data, k)
            else:
                scenario_mod.set_dotted(data, k, v, f"ladder rung {rung.name}")
        try:
            scn = scenario_mod.from_data(data, f"{source} (ladder rung {rung.name})")
        except ConfigError as err:
            raise ConfigError(err.key, err.expected, err.got, source=f"ladder rung {rung.name}") from None
        out.append(ResolvedRung(rung, {k: v for k, v in values.items() if v is not _Unset}, scn))
    return out


class _UnsetType:
    def __repr__(self) -> str:
        return "<unset>"


_Unset = _UnsetType()


def _delete(data: dict, dotted: str) -> None:
    parts = dotted.split(".")
    node: Any = data
    for part in parts[:-1]:
        node = node.get(part) if isinstance(node, dict) else None
        if node is None:
            return
    if isinstance(node, dict):
        node.pop(parts[-1], None)
