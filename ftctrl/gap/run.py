"""Running a ladder: every rung that applies, one at a time, each compared with the rung before and
with the first (:func:`run_ladder`), and the summary of the table (:func:`summarize`)."""

from __future__ import annotations

from .changes import run_identity
from .ladder import ResolvedRung

ROW_KEYS = ("rung", "plant", "status", "failure", "failure_t", "settling_time", "dev_prev_max_position",
            "dev_prev_mean_position", "dev_prev_max_heading", "dev_first_max_position", "dev_first_mean_position",
            "dev_first_max_heading", "peak_slip_lateral", "peak_slip_long", "saturation_fraction", "traction_force_ratio",
            "traction_torque_ratio", "traction_force_ratio_nominal", "traction_torque_ratio_nominal", "run_id",
            "same_run_as")


def run_ladder(rungs: list[ResolvedRung], observers: dict | None = None) -> tuple[list[dict], dict, dict]:
    """Run every rung that applies (one at a time, each with its time series); returns the table
    rows (one per rung, :data:`ROW_KEYS`), the runs by rung name and the summary."""
    from .. import runner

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
