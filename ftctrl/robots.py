"""The bundled robots: ``models/NAME/scene.xml``, chosen by name as ``mujoco.model: NAME`` (a path
still works), and their named variants, ``mujoco.model: NAME:VARIANT``.

A variant is a set of ``mujoco.*`` model settings (``servo_kv``, ``torque_limit``,
``wheel_speed_limit``) listed in ``models/NAME/variants.yaml``; it fills the settings a scenario
leaves null, so an explicit ``mujoco.*`` value still wins. Nothing here imports mujoco: the key
numbers of ``ftctrl list`` come from :func:`ftctrl.plants.mujoco.model.robot_summary`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .config import ConfigError
from .resources import data_dir

VARIANT_KEYS = ("servo_kv", "torque_limit", "wheel_speed_limit")


@dataclass(frozen=True)
class Variant:
    name: str
    doc: str
    settings: dict


def models_dir() -> Path:
    return data_dir("models")


def bundled() -> dict[str, Path]:
    """Robot name -> its scene file, for every ``models/NAME/scene.xml``."""
    d = models_dir()
    return {p.parent.name: p for p in sorted(d.glob("*/scene.xml"))} if d.is_dir() else {}


def split(model: str) -> tuple[str, str]:
    """``"NAME:VARIANT"`` -> ``(NAME, VARIANT)``; ``"NAME"`` -> ``(NAME, "")``."""
    name, _, variant = model.partition(":")
    return name, variant


def is_name(model: str) -> bool:
    """A bundled robot's name (optionally with a variant), and not an existing file of that name."""
    if not isinstance(model, str) or "/" in model or "\\" in model or model.endswith(".xml") or Path(model).is_file():
        return False
    return split(model)[0] in bundled()


def variants(name: str) -> dict[str, Variant]:
    """The named variants of robot ``name`` (``models/NAME/variants.yaml``; none if absent)."""
    path = models_dir() / name / "variants.yaml"
    if not path.is_file():
        return {}
    from .yamlio import read_yaml

    data = read_yaml(path, what="variants") or {}
    out = {}
    for vname, entry in data.items():
        settings = dict((entry or {}).get("set") or {})
        bad = sorted(set(settings) - set(VARIANT_KEYS))
        if bad:
            raise ConfigError(f"{vname}.set.{bad[0]}", "one of " + ", ".join(VARIANT_KEYS), source=str(path))
        out[str(vname)] = Variant(str(vname), str((entry or {}).get("doc", "")), settings)
    return out


def resolve(model: str) -> tuple[Path | None, Variant | None]:
    """The scene file and variant of a bundled robot's name; ``(None, None)`` for anything else.
    An unknown variant raises :class:`ConfigError` naming ``mujoco.model``."""
    if not is_name(model):
        return None, None
    name, vname = split(model)
    scene = bundled()[name]
    if not vname:
        return scene, None
    vs = variants(name)
    if vname not in vs:
        listed = ", ".join(f"{name}:{v}" for v in vs) or f"none; {name} has no variants"
        raise ConfigError("mujoco.model", f"a variant of {name} ({listed})", model)
    return scene, vs[vname]
