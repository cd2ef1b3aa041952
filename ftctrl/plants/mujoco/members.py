"""What the members of one MuJoCo batch may vary: one rule table (no MuJoCo import).

As MuJoCo Playground's ``domain_randomize`` returns the model together with the fields that vary
per member, :data:`RULES` names each ``mujoco:`` key a member may set on its own and how the
batch holds it; every other key is shared by the whole batch. :func:`shared` (the typed section)
and :func:`shared_data` (the plain one, for the sweep's grouping) keep what members must share;
:func:`varying` returns the keys that do vary across given members, with their values.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .config import MujocoSpec


@dataclass(frozen=True)
class MemberRule:
    """How a batch holds a key that varies per member.

    Attributes:
        how: ``"field"``: a per-simulation field of one shared compiled model (``Batch.expand``,
            no model copy); ``"model"``: a compiled model per distinct value (``Batch.set_models``,
            the same layout); ``"plant"``: applied by the plant per member (no model change).
        doc: what varies in MuJoCo's terms.
        keep: what of the value members must still share (a layout change: a payload adds a
            geom, so whether there is one; the columns a run logs: pushes or raw forces add the
            traction ratios, so whether there are any), or None: nothing.
    """

    how: str
    doc: str
    keep: Callable[[Any], Any] | None = None


def _on(pushes) -> bool:
    """Whether a ``mujoco.pushes`` value (typed, plain data or absent) pushes at all."""
    if isinstance(pushes, dict):
        return float(pushes.get("fraction", 0.0) or 0.0) > 0.0
    return bool(pushes is not None and pushes.on)


RULES: dict[str, MemberRule] = {
    "friction": MemberRule("field", "geom_friction of the wheel geoms (one model for all members when only it differs)"),
    "payload_mass": MemberRule("model", "body_mass of the payload; whether there is a payload (mass > 0) is shared",
                               keep=lambda v: 1.0 if (v or 0.0) > 0 else 0.0),
    "servo_kv": MemberRule("model", "actuator gain and bias of the wheel servos"),
    "torque_limit": MemberRule("model", "actuator forcerange"),
    "wheel_speed_limit": MemberRule("model", "actuator ctrlrange"),
    "impratio": MemberRule("model", "opt.impratio"),
    "noise": MemberRule("plant", "the feedback noise, drawn per member with its own seed"),
    "pushes": MemberRule("plant", "xfrc_applied per member: each member's own pushes (its seed: its times and directions; "
                         "its friction and mass: the force); whether there are pushes is shared", keep=_on),
    "forces": MemberRule("plant", "xfrc_applied per member: each member's own raw forces; whether there are any is "
                         "shared", keep=lambda v: bool(v)),
}


_DEFAULTS = {f.name: f.default for f in dataclasses.fields(MujocoSpec) if f.name in RULES}


def shared(cfg: MujocoSpec) -> MujocoSpec:
    """``cfg`` with every per-member key at its default (or its kept part): equal for all members
    of one batch."""
    return dataclasses.replace(cfg, **{k: (r.keep(getattr(cfg, k)) if r.keep else _DEFAULTS[k]) for k, r in RULES.items()})


def shared_data(section: dict | None) -> dict:
    """:func:`shared` of a ``mujoco:`` section as plain data (a scenario's ``to_dict()``)."""
    out = dict(section or {})
    for k, r in RULES.items():
        if r.keep is not None:
            out[k] = r.keep(out.get(k, _DEFAULTS[k]))
        else:
            out.pop(k, None)
    return out


def model_part(cfg: MujocoSpec) -> MujocoSpec:
    """``cfg`` with every key the plant applies per member (:data:`RULES`, how ``"plant"``) at its
    default: what the compiled model depends on (members equal in it share one model)."""
    return dataclasses.replace(cfg, **{k: _DEFAULTS[k] for k, r in RULES.items() if r.how == "plant"})


def varying(cfgs: list[MujocoSpec]) -> dict[str, list]:
    """The keys of :data:`RULES` whose values differ across ``cfgs``, with each member's value."""
    return {k: [getattr(c, k) for c in cfgs] for k in RULES if len({getattr(c, k) for c in cfgs}) > 1}


def differs(cfgs: list[MujocoSpec]) -> list[str]:
    """The ``mujoco:`` keys outside :data:`RULES` in which ``cfgs`` differ (a batch refuses them)."""
    first = cfgs[0]
    return [f.name for f in dataclasses.fields(MujocoSpec) if f.name not in RULES
            and any(getattr(c, f.name) != getattr(first, f.name) for c in cfgs[1:])]
