"""``ftctrl gap SCENARIO``: the reality gap, rung by rung, from the ideal model to the robot.

A *ladder* is an ordered list of *rungs*. Each rung is a plant and a set of scenario overrides
that adds one physical effect to the rung before it (overrides accumulate down the ladder unless
a rung says ``inherit: false``; ``reset`` restores keys to the base scenario's values). The
scenario's controller runs on every rung; each rung is compared with the one before it and with
the first, so the table says *which* effect changes the run, and by how much.

A ladder file (YAML, converted strictly like a scenario)::

    name: default
    description: ...
    rungs:
      - {name: ideal_chained, plant: ideal, set: {ideal.model: chained}, requires: chained}
      - {name: ideal_unicycle, plant: ideal, set: {ideal.model: unicycle}}
      - {name: mujoco, plant: mujoco, set: {mujoco.disturbance_mapping: wheel_velocity}}
      - {name: low_friction, plant: mujoco, set: {mujoco.friction: 0.3}}

A value ``"@robot.NAME"`` is the robot's own parameter, read from the scenario's compiled MuJoCo
model: ``wheel_radius`` [m], ``track`` [m], ``wheel_speed_limit`` [rad/s], ``torque_limit``
[N m], ``servo_lag_v`` and ``servo_lag_omega`` [s] (the servos' first-order time constants of the
forward speed and the turn rate; :func:`ftctrl.plants.mujoco.entry.robot_parameters`). The
default ladder is ``ftctrl/ladders/default.yaml``; its rungs are documented there.

What each rung changed from the rung before is listed key by key, each key in one effect group
(:data:`EFFECT_GROUPS`, :func:`changes`; ``rungs[i].changes`` in ``gap.json``), and every run has an
identity (:func:`run_identity`): two rungs (or two cases) whose runs are the same run are counted
once (``same_run_as``, the summary's ``distinct_runs``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Literal

from . import limits as limits_mod
from . import plants
from . import scenario as scenario_mod
from .config import ConfigError, convert, param, to_plain

LADDERS_DIR = Path(__file__).resolve().parent / "ladders"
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
    from .plants.mujoco import entry as mujoco_entry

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


# --- what each rung changes: effect groups --------------------------------------------------------

# Every scenario key belongs to one effect group (the longest prefix listed wins; a key listed nowhere
# forms the group of its top-level section, e.g. ``controller``). A rung of the default ladder changes
# exactly one group (tests/test_gap.py); :func:`changes` lists what it changed, key by key.
EFFECT_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("plant", ("plant", "ideal.model", "mujoco.model", "mujoco.robot", "mujoco.timestep", "mujoco.integrator",
               "mujoco.cone", "mujoco.impratio", "mujoco.noslip_iterations", "mujoco.settle_time")),
    ("wheel speed limit", ("ideal.actuator.wheel_speed_limit", "ideal.actuator.wheel_radius", "ideal.actuator.track",
                           "ideal.actuator.saturation", "mujoco.wheel_speed_limit", "mujoco.saturation")),
    ("torque limit", ("mujoco.torque_limit",)),
    ("lag", ("ideal.actuator.lag_v", "ideal.actuator.lag_omega", "mujoco.motor_lag")),
    ("servo gain", ("mujoco.servo_kv",)),
    ("acceleration limit", ("mujoco.rate_limit",)),
    ("friction", ("mujoco.friction",)),
    ("payload", ("mujoco.payload_mass",)),
    ("disturbance", ("disturbance",)),
    ("disturbance reading", ("ideal.disturbance_reading", "mujoco.disturbance_mapping")),
    ("external forces", ("mujoco.forces",)),
    ("feedback source", ("mujoco.feedback",)),
    ("noise", ("mujoco.noise",)),
    ("control step", ("control_dt",)),
    ("horizon", ("duration",)),
    ("initial state", ("initial",)),
    ("controller", ("controller",)),
    ("run checks", ("metrics", "failure")),
)
LABEL_KEYS = ("name", "description")  # change no run
def _plant_sections() -> dict[str, str]:
    """Each registered plant's own scenario section (``PlantEntry.section``: read by that plant only)."""
    from . import plants

    return {p: plants.get(p).section for p in plants.names() if plants.get(p).section}
# the effects both plants express, as (group, key on the ideal plant, key on MuJoCo): compared across a plant step
CROSS_PLANT = (("wheel speed limit", "ideal.actuator.wheel_speed_limit", "mujoco.wheel_speed_limit"),
               ("lag", "ideal.actuator.lag_v, ideal.actuator.lag_omega", "mujoco servos (servo_lag_v, servo_lag_omega), "
                "mujoco.motor_lag"),
               ("disturbance reading", "ideal.disturbance_reading", "mujoco.disturbance_mapping"),
               ("feedback source", "(ideal: the true state)", "mujoco.feedback"),
               ("noise", "(ideal: none)", "mujoco.noise"),
               ("external forces", "(ideal: none)", "mujoco.forces"),
               ("acceleration limit", "(ideal: none)", "mujoco.rate_limit.mode"))
# MuJoCo's own parameters that the ideal plant has no model of: they come with the plant at a plant step
WITH_THE_PLANT = ("mujoco.torque_limit", "mujoco.friction", "mujoco.payload_mass", "mujoco.servo_kv")
# the reading of D0, D1 on either plant: (9) as printed, body-speed errors, forces, none
READING = {"chained": "as in (9)", "body": "body-speed errors", "wheel_velocity": "as in (9)", "servo_inverse": "forces",
           "none": "none", "wheel_velocity_body": "body-speed errors"}  # (the last: body's old name, still read)


def effect_group(key: str) -> str:
    """The effect group of a dotted scenario key (:data:`EFFECT_GROUPS`)."""
    best, n = key.split(".")[0], -1
    for group, prefixes in EFFECT_GROUPS:
        for p in prefixes:
            if (key == p or key.startswith(p + ".")) and len(p) > n:
                best, n = group, len(p)
    return best


def _flatten(data: Any, prefix: str = "") -> dict:
    if isinstance(data, dict) and data:
        out = {}
        for k, v in data.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: data}


def _on_plant(scn, plant: str) -> dict:
    """The scenario's data as a run on ``plant`` reads it: the labels and the other plants' sections
    left out, ``plant`` the rung's plant."""
    data = scn.to_dict()
    for k in LABEL_KEYS:
        data.pop(k, None)
    for p, section in _plant_sections().items():
        if p != plant:
            data.pop(section, None)
    data["plant"] = plant
    return data


def _relevant(scn, plant: str) -> dict:
    """The scenario's keys that can change a run on ``plant`` (flattened): the labels and the other
    plant's section left out, ``plant`` the rung's plant."""
    data = _on_plant(scn, plant)
    if plant == "ideal":  # with the defaults its plain form leaves out (an inactive actuator, the (9) reading)
        i = scn.ideal
        data["ideal"] = {"model": i.model, "disturbance_reading": i.disturbance_reading,
                         "actuator": {f.name: to_plain(getattr(i.actuator, f.name)) for f in fields(i.actuator)}}
    elif plant == "mujoco":
        data["mujoco"]["rate_limit"] = to_plain(scn.mujoco.rate_limit)
    return _flatten(data)


class _Effective:
    """MuJoCo keys whose null means "the robot's own value", made explicit (one model compile per
    distinct ``mujoco:`` section), so that a reset to null and ``@robot.NAME`` compare equal."""

    def __init__(self):
        self.cache: dict = {}

    def robot(self, scn) -> dict:
        key = json.dumps(scn.to_dict().get("mujoco"), sort_keys=True, default=str)
        if key not in self.cache:
            self.cache[key] = robot_parameters(scn)
        return self.cache[key]

    def flat(self, scn, plant: str) -> dict:
        flat = _relevant(scn, plant)
        if plant == "mujoco":
            rob = self.robot(scn)
            for k in ("wheel_speed_limit", "torque_limit"):
                if flat.get(f"mujoco.{k}") is None:
                    flat[f"mujoco.{k}"] = rob[k]
        return flat

    def cross(self, scn, plant: str) -> dict:
        """The effects of :data:`CROSS_PLANT` on ``plant``, comparable across plants."""
        if plant == "ideal":
            i = scn.ideal
            a = i.actuator
            reading = "chained" if i.model == "chained" else i.disturbance_reading
            return {"wheel speed limit": a.wheel_speed_limit, "lag": [a.lag_v, a.lag_omega, 0.0],
                    "disturbance reading": READING[reading], "feedback source": "ground_truth",
                    "noise": [0.0, 0.0], "external forces": [], "acceleration limit": "off"}
        m = scn.mujoco
        rob = self.robot(scn)
        return {"wheel speed limit": m.wheel_speed_limit if m.wheel_speed_limit is not None else rob["wheel_speed_limit"],
                "lag": [rob["servo_lag_v"], rob["servo_lag_omega"], m.motor_lag],
                "disturbance reading": READING[m.disturbance_mapping], "feedback source": m.feedback,
                "noise": [m.noise.position_std, m.noise.heading_std], "external forces": to_plain(m.forces),
                "acceleration limit": m.rate_limit.mode}


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or abs(a - b) <= 1e-12 * max(abs(a), abs(b))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


def changes(rungs: list[ResolvedRung]) -> list[list[dict] | None]:
    """What each rung changed from the rung before that ran: ``[{"group", "key", "old", "new"}, ...]``
    per rung (None for the first rung that runs and for skipped rungs). Values are the effective
    ones (a MuJoCo limit left null is the robot's own); at a plant step the effects both plants
    express (:data:`CROSS_PLANT`) are compared, and the MuJoCo parameters the ideal plant has no
    model of are listed under the group ``plant`` (:data:`WITH_THE_PLANT`)."""
    eff = _Effective()
    out: list[list[dict] | None] = []
    prev = None
    for rr in rungs:
        if rr.scenario is None:
            out.append(None)
            continue
        if prev is None:
            out.append(None)
            prev = rr
            continue
        a_plant, b_plant = prev.rung.plant, rr.rung.plant
        fa, fb = eff.flat(prev.scenario, a_plant), eff.flat(rr.scenario, b_plant)
        items = []
        if a_plant == b_plant:
            for k in sorted(set(fa) | set(fb)):
                if not _same(fa.get(k), fb.get(k)):
                    items.append({"group": effect_group(k), "key": k, "old": fa.get(k), "new": fb.get(k)})
        else:
            own = {_plant_sections().get(a_plant), _plant_sections().get(b_plant)} - {None}
            for k in sorted(set(fa) | set(fb)):
                if k.split(".")[0] in own:
                    continue
                if not _same(fa.get(k), fb.get(k)):
                    items.append({"group": effect_group(k), "key": k, "old": fa.get(k), "new": fb.get(k)})
            ca, cb = eff.cross(prev.scenario, a_plant), eff.cross(rr.scenario, b_plant)
            for group, ideal_key, mj_key in CROSS_PLANT:
                if not _same(ca[group], cb[group]):
                    keys = (ideal_key, mj_key) if a_plant == "ideal" else (mj_key, ideal_key)
                    items.append({"group": group, "key": f"{keys[0]} -> {keys[1]}", "old": ca[group], "new": cb[group]})
            mj = rr if b_plant == "mujoco" else prev
            raw = _relevant(mj.scenario, "mujoco")
            for k in WITH_THE_PLANT:
                if k not in raw:
                    continue
                own = raw[k] is None or (k == "mujoco.payload_mass" and raw[k] == 0.0)  # the model's own value
                if own and k not in ("mujoco.torque_limit", "mujoco.friction"):
                    continue
                items.append({"group": "plant" if own else effect_group(k), "key": k, "old": fa.get(k), "new": fb.get(k),
                              "note": "not modelled on the ideal plant: the model's own value comes with the plant (null: "
                                      "the model's)" if own else "set away from the model's own value at the plant step"})
        out.append(items)
        prev = rr
    return out


def _value_text(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "null" if v is None else str(v)


def changes_text(items: list[dict] | None) -> str:
    """One rung's changes in words: ``disturbance reading: mujoco.disturbance_mapping wheel_velocity -> servo_inverse``."""
    if not items:
        return ""
    parts = []
    for g in groups_of(items):
        sel = [c for c in items if c["group"] == g]
        main = [c for c in sel if "note" not in c]
        extra = [c for c in sel if "note" in c]
        text = ", ".join(f"{c['key']} {_value_text(c['old'])} -> {_value_text(c['new'])}" for c in main)
        if extra:
            text += ("; " if text else "") + "with it " + ", ".join(f"{c['key']} = {_value_text(c['new'])}" for c in extra)
        parts.append(f"{g}: {text}")
    return "; ".join(parts)


def groups_of(items: list[dict] | None) -> list[str]:
    """The effect groups a rung changed (:func:`changes`), in order of first appearance."""
    return list(dict.fromkeys(c["group"] for c in items or []))


def one_effect_problems(rungs: list[ResolvedRung]) -> list[str]:
    """One line per rung that does not change exactly one effect group from the rung before."""
    out = []
    for rr, items in zip(rungs, changes(rungs)):
        if items is None:
            continue
        g = groups_of(items)
        if len(g) != 1:
            out.append(f"rung {rr.rung.name} changes {len(g)} effect groups ({', '.join(g) or 'none'})")
    return out


# --- identical runs ------------------------------------------------------------------------------


def run_identity(scn, plant: str) -> str:
    """Two runs with the same identity are the same run (same plant, inputs, controller and
    disturbance): the resolved scenario's hash without what does not change the run: the labels
    (name, description), the other plant's section, the disturbance where it does not reach the
    plant (``mujoco.disturbance_mapping: none`` without raw forces reads none of it) and the noise
    seed where there is no noise. First 16 hex digits of SHA-256, as :meth:`Scenario.hash`."""
    import hashlib

    data = _on_plant(scn, plant)
    if plant == "mujoco":
        m = data["mujoco"]
        if m.get("disturbance_mapping") == "none":
            data.pop("disturbance", None)
        noise = m.get("noise") or {}
        if not noise.get("position_std") and not noise.get("heading_std"):
            noise.pop("seed", None)
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def distinct(ids: list[str | None]) -> int:
    """How many distinct runs a list of run identities holds (None: a run of its own)."""
    return len({i for i in ids if i is not None}) + sum(1 for i in ids if i is None)


# --- running -------------------------------------------------------------------------------------

ROW_KEYS = ("rung", "plant", "status", "failure", "failure_t", "settling_time", "dev_prev_max_position",
            "dev_prev_mean_position", "dev_prev_max_heading", "dev_first_max_position", "dev_first_mean_position",
            "dev_first_max_heading", "peak_slip_lateral", "peak_slip_long", "saturation_fraction", "traction_force_ratio",
            "traction_torque_ratio", "traction_force_ratio_nominal", "traction_torque_ratio_nominal", "run_id",
            "same_run_as")


def run_ladder(rungs: list[ResolvedRung], observers: dict | None = None) -> tuple[list[dict], dict, dict]:
    """Run every rung that applies (one at a time, each with its time series); returns the table
    rows (one per rung, :data:`ROW_KEYS`), the runs by rung name and the summary."""
    from . import runner

    observers = observers or {}
    runs: dict = {}
    rows = []
    first = prev = None
    for rr in rungs:
        row = {k: None for k in ROW_KEYS}
        row.update(rung=rr.rung.name, plant=rr.rung.plant, status="skipped" if rr.skipped else None)
        if rr.skipped:
            row["failure"] = rr.skipped
            rows.append(row)
            continue
        run = runner.run_on(rr.scenario, rr.rung.plant, observer=observers.get(rr.rung.name))
        runs[rr.rung.name] = run
        row["run_id"] = run_identity(rr.scenario, rr.rung.plant)
        row["same_run_as"] = next((r["rung"] for r in rows if r["run_id"] == row["run_id"]), None)
        fl = run.trajectory.failure
        m = run.metrics
        row.update(status=run.status, failure=None if fl is None else fl.reason, failure_t=None if fl is None else fl.t,
                   settling_time=m.get("settling_time"), peak_slip_lateral=m.get("peak_slip_lateral"),
                   peak_slip_long=m.get("peak_slip_long"), saturation_fraction=m.get("saturation_fraction"),
                   traction_force_ratio=m.get("traction_force_ratio"), traction_torque_ratio=m.get("traction_torque_ratio"),
                   traction_force_ratio_nominal=m.get("traction_force_ratio_nominal"),
                   traction_torque_ratio_nominal=m.get("traction_torque_ratio_nominal"))
        for tag, other in (("prev", prev), ("first", first)):
            if other is not None:
                c = runner.comparison(other, run)
                row[f"dev_{tag}_max_position"] = c["max_position_deviation"]
                row[f"dev_{tag}_mean_position"] = c.get("mean_position_deviation")
                row[f"dev_{tag}_max_heading"] = c["max_heading_deviation"]
        first = first or run
        prev = run
        rows.append(row)
    return rows, runs, summarize(rows)


def summarize(rows: list[dict]) -> dict:
    """The first rung that fails, the rung with the largest deviation jump, and one line saying so."""
    ran = [r for r in rows if r["status"] in ("ok", "failed")]
    first_fail = next((r for r in ran if r["status"] == "failed"), None)
    jumps = [r for r in ran if r["dev_prev_max_position"] is not None]
    jump = max(jumps, key=lambda r: r["dev_prev_max_position"]) if jumps else None
    parts = []
    if first_fail is not None:
        parts.append(f"the first rung that fails is {first_fail['rung']} ({first_fail['failure']} at t = "
                     f"{first_fail['failure_t']:.3g} s)")
    else:
        parts.append("every rung completes")
    if jump is not None:
        parts.append(f"the largest jump is at {jump['rung']} ({jump['dev_prev_max_position']:.3g} m of position "
                     f"deviation from the rung before)")
    same = [r for r in ran if r.get("same_run_as")]
    if same:
        parts.append(f"{len(ran) - len(same)} distinct runs of {len(ran)} (" + ", ".join(
            f"{r['rung']} is the run of {r['same_run_as']}" for r in same) + ")")
    return {"first_failing_rung": first_fail["rung"] if first_fail else None,
            "runs": len(ran), "distinct_runs": len(ran) - len(same),
            "largest_jump_rung": jump["rung"] if jump else None,
            "largest_jump_m": jump["dev_prev_max_position"] if jump else None,
            "line": "; ".join(parts) + "."}


def table(rows: list[dict]) -> str:
    """The rungs' table as ``ftctrl gap`` prints it: the failure time in its own column, the
    failure (or skip) reason whole, last."""
    from .tables import text_table

    hdr = ["rung", "plant", "status", "failed at[s]", "settle[s]", "dev-prev max[m]", "dev-first max[m]",
           "heading-prev[rad]", "slip lat[m/s]", "sat share", "traction F@0", "traction M@0", "failure"]
    body = []
    for r in rows:
        fail = r["failure"] or ""
        if r.get("same_run_as"):
            fail = f"same run as {r['same_run_as']}" + (f"; {fail}" if fail else "")
        body.append([r["rung"], r["plant"], r["status"], r["failure_t"] if r["status"] == "failed" else None,
                     r["settling_time"], r["dev_prev_max_position"], r["dev_first_max_position"], r["dev_prev_max_heading"],
                     r["peak_slip_lateral"], r["saturation_fraction"], r["traction_force_ratio_nominal"],
                     r["traction_torque_ratio_nominal"], fail])
    return "\n".join(line.rstrip() for line in text_table(hdr, body).splitlines())  # the last column unpadded


# --- writing -------------------------------------------------------------------------------------

FILES = ("gap.json", "gap.parquet")


def file_names(rungs: list[ResolvedRung]) -> list[str]:
    """What :func:`write` puts in the output directory (``gap.json`` last)."""
    return [f"rungs/{r.rung.name}/timeseries.parquet" for r in rungs if r.scenario is not None] + ["gap.parquet", "gap.json"]


def write(od, scn, ladder: Ladder, ladder_source: str, rungs: list[ResolvedRung], rows: list[dict], runs: dict,
          summary: dict) -> None:
    """``gap.json`` (the scenario, the ladder, every rung's overrides and results, the summary,
    versions, plugins), ``gap.parquet`` (one row per rung) and ``rungs/<rung>/timeseries.parquet``, staged
    in the output directory ``od`` (:mod:`ftctrl.outputs`) and moved into place, ``gap.json`` last."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from .results import _clean, plugin_records, timeseries_table, versions

    stage = od.stage()
    for name, run in runs.items():
        (stage / "rungs" / name).mkdir(parents=True, exist_ok=True)
        pq.write_table(timeseries_table(run), stage / "rungs" / name / "timeseries.parquet", use_dictionary=False)
    cols = {k: [r[k] for r in rows] for k in ROW_KEYS}
    pq.write_table(pa.table({k: pa.array([_clean(v) for v in vals]) for k, vals in cols.items()}), stage / "gap.parquet")
    doc = {
        "ftctrl_gap": 1,
        "scenario_name": scn.name,
        "scenario_hash": scn.hash(),
        "scenario": scn.to_dict(),
        "ladder": {"name": ladder.name, "source": ladder_source, "description": ladder.description},
        "effect_groups": [[g, list(p)] for g, p in EFFECT_GROUPS],
        "rungs": [{"name": r.rung.name, "plant": r.rung.plant, "doc": r.rung.doc, "overrides": r.overrides,
                   "skipped": r.skipped, "scenario_hash": r.scenario.hash() if r.scenario is not None else None,
                   "changes": ch, "groups": groups_of(ch) if ch is not None else None,
                   "result": row, "metrics": runs[r.rung.name].metrics if r.rung.name in runs else None}
                  for r, row, ch in zip(rungs, rows, changes(rungs))],
        "summary": summary,
        "versions": versions(),
        "plugins": plugin_records(),
    }
    (stage / "gap.json").write_text(json.dumps(_clean(doc), indent=1) + "\n")
    od.commit(stage, last="gap.json")


__all__ = ["EFFECT_GROUPS", "FILES", "Ladder", "ROW_KEYS", "ResolvedRung", "Rung", "changes", "changes_text", "distinct",
           "effect_group", "groups_of", "load_ladder", "one_effect_problems", "resolve", "run_identity", "run_ladder",
           "summarize", "table", "write"]
