"""Where the bundled scenarios (and, later, models) live: the repository's top-level folders,
or their copies inside an installed wheel (``ftctrl/_data``)."""

from __future__ import annotations

from pathlib import Path

_PKG = Path(__file__).resolve().parent


def data_dir(name: str) -> Path:
    for candidate in (_PKG.parent / name, _PKG / "_data" / name):
        if candidate.is_dir():
            return candidate
    return _PKG.parent / name


def scenarios_dir() -> Path:
    return data_dir("scenarios")


def bundled_scenarios() -> dict[str, Path]:
    d = scenarios_dir()
    return {p.stem: p for p in sorted(d.glob("*.yaml"))} if d.is_dir() else {}


def resolve_scenario(arg: str) -> Path:
    """A path, or the name of a bundled scenario (``minimal`` -> scenarios/minimal.yaml)."""
    p = Path(arg)
    if p.exists() or "/" in arg or arg.endswith((".yaml", ".yml")):
        return p
    return bundled_scenarios().get(arg, p)
