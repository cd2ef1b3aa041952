"""The compiled per-step path of a single run (optional: ``pip install ftctrl[fast]``, numba).

A plant may offer it (``plant.compiled_runner(controller, n_steps)``, asked by
:func:`ftctrl.loop.simulate`): the control law and the plant's per-step maths are translated from
their one Python definition (:mod:`.translate`, against the compiled backend :mod:`.ops`) into a
generated module, with the plant's loop around them, and compiled by numba. The rows, metrics and
failures are bit for bit the Python path's (tests/test_compiled.py); anything the compiled code
does not cover runs in Python as before. The batched loop's law (:func:`ftctrl.loop._batch_loop`):
:mod:`.batch`, the scalar law compiled in a loop over the members (the plant and metrics as before).

When: ``FTCTRL_COMPILED=0`` never, ``=1`` whenever covered (tests, benchmarks), unset (auto): when
numba is importable, the configuration is covered and the run is long enough to pay for numba
(at least :data:`MIN_STEPS` control steps), or its module is loaded in this process already.

The cache: the generated source is written to ``$XDG_CACHE_HOME/ftctrl/compiled/<sha256>.py``
(``~/.cache/ftctrl/compiled``), named by the hash of its text (which names the law, its gains and
the compiled ops' own source), and numba caches the machine code beside it (``__pycache__``).
Delete the folder to clear it.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import time
from pathlib import Path

ENV = "FTCTRL_COMPILED"
# auto, a fresh process: numba's import (0.3 s) and the cached module's load (0.6 s, 0.5 s of it numba's import of
# scipy.linalg) against about 9 us a control step saved: measured to break even near 100,000 steps (ftctrl run,
# 100 s at 1 ms: 2.0 s either way; 20 s: 1.4 s compiled, 0.9 s Python); a first compile costs 3.5 s more, once
MIN_STEPS = 150_000
# what the compiled path did in this process: compile seconds per generated module, and the
# reasons it was not used (newest last; for benchmarks and tests)
stats: dict = {"compile_s": {}, "skipped": []}
_loaded: dict[str, object] = {}


def mode() -> str:
    """``"0"`` (off), ``"1"`` (whenever covered) or ``"auto"`` (from ``FTCTRL_COMPILED``)."""
    v = os.environ.get(ENV, "").strip().lower()
    if v in ("0", "off", "false", "no"):
        return "0"
    if v in ("1", "on", "true", "yes"):
        return "1"
    return "auto"


def available() -> bool:
    """numba installed (not imported here) and the compiled path not switched off."""
    if mode() == "0":
        return False
    try:
        return importlib.util.find_spec("numba") is not None
    except (ImportError, ValueError):
        return False


def worth(n_steps: int) -> bool:
    """Whether a run of ``n_steps`` may take the compiled path at all (cheap: before numba is
    imported or any code translated; :func:`wanted` decides)."""
    m = mode()
    return m != "0" and (m == "1" or n_steps >= MIN_STEPS or bool(_loaded)) and available()


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ftctrl" / "compiled"


def ops_source_hash() -> str:
    """The compiled ops' source, hashed into every generated module's name (a change recompiles)."""
    return hashlib.sha256(Path(__file__).with_name("ops.py").read_bytes()).hexdigest()[:16]


def source_key(source: str) -> str:
    return hashlib.sha256(source.encode()).hexdigest()


def wanted(n_steps: int, source: str) -> bool:
    """Whether a covered run of ``n_steps`` should take the compiled path (module docstring): a
    module already loaded in this process costs nothing; a fresh process pays numba's start and the
    cache's load or, the first time, the compile (:data:`MIN_STEPS`)."""
    if not available():
        return False
    return mode() == "1" or n_steps >= MIN_STEPS or source_key(source) in _loaded


def load(source: str):
    """The generated module of ``source``: imported from the cache (written there first)."""
    key = source_key(source)
    mod = _loaded.get(key)
    if mod is not None:
        return mod
    d = cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"m{key}.py"
    if path.is_symlink() or (path.exists() and not path.is_file()):
        raise OSError(f"{path} is not a file ftctrl wrote")  # the run stays in Python; the link is left alone
    if not path.exists() or path.read_text() != source:
        tmp = d / f".m{key}.{os.getpid()}.tmp"
        # a new file only (never through a link or over a file already there), then renamed into place
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
        with os.fdopen(fd, "w") as f:
            f.write(source)
        os.replace(tmp, path)  # (atomic: concurrent runs see a whole file)
    name = f"ftctrl_compiled_m{key[:24]}"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    _loaded[key] = mod
    return mod


def timed_first_call(key: str, fn, *args):
    """``fn(*args)``, its time recorded as ``key``'s compile time the first time (a call that
    does no work: numba compiles, or loads from the cache, for these argument types)."""
    t0 = time.perf_counter()
    out = fn(*args)
    stats["compile_s"].setdefault(key, time.perf_counter() - t0)
    return out


def skipped(reason: str) -> None:
    """Note why a run did not take the compiled path."""
    stats["skipped"].append(reason)
    del stats["skipped"][:-20]
