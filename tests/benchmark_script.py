"""A benchmark script of ``benchmarks/`` imported as a module, for the tests that check a committed
results file against the section its script generates."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load(name: str):
    """``benchmarks/<name>.py`` as a module (it is a script, not a package module)."""
    spec = importlib.util.spec_from_file_location(f"benchmarks_{name}", ROOT / "benchmarks" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
