"""Machine-readable results: ``summary.json`` and ``<plant>/timeseries.parquet``.

Everything is written into a temporary sibling directory first and moved into place at the
end, so a results directory is either complete or absent (never half-written).
"""

from __future__ import annotations

import json
import math
import os
import platform
import shutil
import tempfile
from importlib import metadata
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from .runner import Run
from .scenario import Scenario


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("ftctrl", "mujoco", "numpy", "pyarrow", "rerun-sdk", "pyyaml"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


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
        "scenario": scn.to_dict(),
        "runs": [run_record(r) for r in runs],
    }
    if extra:
        out.update(extra)
    return _clean(out)


def timeseries_table(run: Run) -> pa.Table:
    cols = run.trajectory.columns
    order = ["t", "x", "y", "theta", "z0", "z1", "z2", "u0", "u1", "D0", "D1"]
    names = order + [n for n in cols if n not in order]
    return pa.table({n: pa.array(np.asarray(cols[n], dtype=float)) for n in names})


def write(out_dir: str | Path, scn: Scenario, runs: list[Run], extra: dict | None = None, keep=()) -> Path:
    """Write ``summary.json`` and one parquet file per plant into ``out_dir`` atomically.

    Files named in ``keep`` that already exist in ``out_dir`` (e.g. a rerun recording being
    written during the run) are moved into the new directory (same inode: open writers go on).
    """
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it 0700; results are ordinary files
    try:
        for run in runs:
            (tmp / run.plant).mkdir(exist_ok=True)
            pq.write_table(timeseries_table(run), tmp / run.plant / "timeseries.parquet")
        (tmp / "summary.json").write_text(json.dumps(summary(scn, runs, extra), indent=2) + "\n")
        for name in keep:
            if (out_dir / name).exists():
                os.replace(out_dir / name, tmp / name)
        if out_dir.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.old.", dir=out_dir.parent))
            os.replace(out_dir, old / "x")
            os.replace(tmp, out_dir)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out_dir
