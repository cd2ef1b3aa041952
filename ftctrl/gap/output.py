"""What ``ftctrl gap`` prints (:func:`table`) and writes (:func:`write`: ``gap.json``, ``gap.parquet``,
every rung's time series)."""

from __future__ import annotations

import json

from .changes import EFFECT_GROUPS, changes, groups_of
from .ladder import Ladder, ResolvedRung
from .run import ROW_KEYS


def table(rows: list[dict]) -> str:
    """The rungs' table as ``ftctrl gap`` prints it: the failure time in its own column, the
    failure (or skip) reason whole, last."""
    from ..tables import text_table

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

    from ..results import _clean, plugin_records, timeseries_table, versions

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
