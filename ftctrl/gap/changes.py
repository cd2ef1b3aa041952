"""What each rung changes from the rung before (effect groups, key by key: :func:`changes`), and
which runs are the same run (:func:`run_identity`)."""

from __future__ import annotations

import json
from dataclasses import fields
from typing import Any

from ..config import to_plain
from .ladder import ResolvedRung, robot_parameters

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
    from .. import plants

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
