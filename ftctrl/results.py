"""Machine-readable results: ``summary.json`` and ``<plant>/timeseries.parquet``.

The directory is claimed through :mod:`ftctrl.outputs` (never replaced: only ftctrl's own files
in it are), the files are staged inside it and moved into place with ``summary.json`` last, so a
directory with a ``summary.json`` holds one complete run.
"""

from __future__ import annotations

import functools
import json
import math
import platform
from importlib import metadata
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from . import outputs
from .runner import Run
from .scenario import Scenario


def plugin_records() -> list[dict]:
    """Every plugin this process loaded (:func:`ftctrl.plugins.records`: module or file, SHA-256)."""
    from . import plugins

    return plugins.records()


def versions() -> dict[str, str]:
    """The versions of Python and the packages a result depends on (a new dict each call)."""
    return dict(_versions())


@functools.lru_cache(maxsize=1)
def _versions() -> tuple[tuple[str, str], ...]:
    # read once a process: importlib.metadata parses each package's METADATA file (about 30 ms
    # for the six, a few per cent of a 60 s physics run: benchmarks/single_run_speed.py)
    out = [("python", platform.python_version())]
    for pkg in ("ftctrl", "mujoco", "numpy", "pyarrow", "rerun-sdk", "pyyaml"):
        try:
            out.append((pkg, metadata.version(pkg)))
        except metadata.PackageNotFoundError:
            out.append((pkg, "not installed"))
    return tuple(out)


def _clean(value):
    """JSON-safe: numpy scalars to floats, NaN/inf to None."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def run_record(run: Run) -> dict:
    tr = run.trajectory
    return {
        "plant": run.plant,
        "controller": tr.controller,
        "status": run.status,
        "failure": None if tr.failure is None else tr.failure.to_dict(),
        "metrics": run.metrics,
        "final": dict(tr.final),
        "timeseries": f"{run.plant}/timeseries.parquet",
    }


def summary(scn: Scenario, runs: list[Run], extra: dict | None = None) -> dict:
    out = {
        "ftctrl_results": 1,
        "scenario_name": scn.name,
        "scenario_hash": scn.hash(),
        "versions": versions(),
        "plugins": plugin_records(),
        "scenario": scn.to_dict(),
        "runs": [run_record(r) for r in runs],
    }
    if extra:
        out.update(extra)
    return _clean(out)


def timeseries_table(run: Run) -> pa.Table:
    cols = run.trajectory.columns
    order = ["t", "x", "y", "theta", "z0", "z1", "z2", "u0", "u1", "D0", "D1"]
    names = [n for n in order if n in cols] + [n for n in cols if n not in order]  # a unicycle controller logs no z, u
    return pa.table({n: pa.array(np.asarray(cols[n], dtype=float)) for n in names})


def file_names(plants) -> list[str]:
    """The files :func:`write` puts in a run's directory, relative to it (``summary.json`` last)."""
    return [f"{p}/timeseries.parquet" for p in plants] + ["summary.json"]


def write(out_dir: str | Path, scn: Scenario, runs: list[Run], extra: dict | None = None, keep=(),
          overwrite: bool = False, od: outputs.OutputDir | None = None) -> Path:
    """Write ``summary.json`` and one parquet file per plant into ``out_dir``.

    ``od``: the output directory, claimed before the run (:func:`ftctrl.outputs.claim`, which
    checks it); otherwise it is claimed here (``overwrite`` as ``--overwrite``). ftctrl's earlier
    files there that this run does not write are removed, except those named in ``keep``
    (relative paths, e.g. a rerun recording written during the run); nothing else is touched.
    Files are staged and moved into place, ``summary.json`` last.
    """
    if od is None:
        od = outputs.claim(out_dir, "run", overwrite, names=file_names(r.plant for r in runs))
    with od:
        stage = od.stage()
        for run in runs:
            (stage / run.plant).mkdir(exist_ok=True)
            pq.write_table(timeseries_table(run), stage / run.plant / "timeseries.parquet", use_dictionary=False)
        (stage / "summary.json").write_text(json.dumps(summary(scn, runs, extra), indent=2) + "\n")
        od.commit(stage, last="summary.json", keep=keep)
    return od.path
