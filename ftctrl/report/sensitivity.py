"""The gain-sensitivity study of ``ftctrl report paper``: how far from the printed gains do the
claims start to hold?

For each gain of ANFTSMC and of Defoort et al., the gain alone is varied over a log-spaced range
around its printed value (0.1x ... 10x in quarter decades; exponents and T1, which have bounds,
over their admissible part of it, named in :data:`GAINS`), everything else as printed, and at
each value the fixed-time test (initial radii over four decades in seeded random directions,
headings uniform in (-1.2, 1.2) rad) runs in the three cases (42)-(44). A two-gain map covers the
pair that matters most (:data:`MAP`). Everything is one sweep (:mod:`ftctrl.sweep`, written to
``DIR/sensitivity/sweep.yaml``, rerunnable with ``ftctrl sweep``): on the ideal plant the runs of
one gain value (3 cases x radii x directions) are one batch.

The sweep runs at ``control_dt`` = 1e-3 s (the rest of the report: 1e-4 s) to fit the report's
time budget; the printed gains run at both steps, and the report shows the difference
(:func:`reference_section`). Those printed-gain runs at 1e-4 s are also the runs of the
bound-against-measurement figure (:func:`bound_section`).

:func:`run` executes the sweep and returns its summary (plain data, recorded in the report's
``report.json``); the section functions read only that summary, so the text can be rebuilt from
the recorded results without running anything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..tables import fmt
from .runs import PAPER_SETTLING, PRESET_TIME, SETTLING_BAND, SPREAD_MAX

CONTROL_DT = 1.0e-3  # s, the sweep's control step (module docstring)
REFERENCE_DT = 1.0e-4  # s, the printed gains again at the report's step
DURATION = 12.0  # s, as the bundled scenarios
FACTORS = tuple(10.0 ** (k / 4.0) for k in range(-4, 5))  # 0.1 ... 10, quarter decades
CASES = (1, 2, 3)
CONTROLLERS = ("anftsmc", "defoort2016")
NAMES = {"anftsmc": "ANFTSMC", "defoort2016": "Defoort 2016"}


@dataclass(frozen=True)
class Gain:
    """One gain of the study: ``values(printed)`` gives the tested values, ``how`` says how."""

    controller: str
    name: str
    printed: float
    kind: str = "factor"  # factor: printed x FACTORS; excess: bound + (printed - bound) x FACTORS
    bound: float = 0.0  # for kind "excess": the exponent's lower bound
    upper: float = math.inf  # values at or above this are not admissible (left out)
    note: str = ""

    def values(self, factors=FACTORS) -> list[tuple[float, float]]:
        """``[(factor, value), ...]`` for the admissible values; factor 1 is the printed value."""
        out = []
        for f in factors:
            v = self.printed if f == 1.0 else (self.printed * f if self.kind == "factor" else
                                               self.bound + (self.printed - self.bound) * f)
            if v < self.upper:
                out.append((f, v))
        return out

    def how(self, factors=FACTORS) -> str:
        """The tested range in words: ``x 0.1-10``, or ``1 + (1.2 - 1) x 0.1-10`` for an exponent."""
        fs = [f for f, _ in self.values(factors)]
        span = f"{fmt(min(fs), 2)}-{fmt(max(fs), 2)}"
        if self.kind == "factor":
            return f"x {span}"
        return f"{self.bound:.4g} + ({self.printed:.4g} - {self.bound:.4g}) x {span}"


ANFTSMC = "anftsmc"
DEFOORT = "defoort2016"
GAINS = (
    Gain(ANFTSMC, "A0", 1.0, note="U0 until T1 (10); the laws for A0 != 1 derived in nftsmc.py"),
    Gain(ANFTSMC, "c0", 0.78), Gain(ANFTSMC, "c1", 0.78), Gain(ANFTSMC, "c2", 3.0),
    Gain(ANFTSMC, "h1", 2.0), Gain(ANFTSMC, "h2", 0.5), Gain(ANFTSMC, "a", 0.1), Gain(ANFTSMC, "b", 1.0),
    Gain(ANFTSMC, "mu0", 0.0118), Gain(ANFTSMC, "mu1", 0.01), Gain(ANFTSMC, "mu2", 0.01),
    Gain(ANFTSMC, "K2", 1.0, note="not printed (1.0 chosen)"),
    Gain(ANFTSMC, "alpha1", 1.2, "excess", 1.0, note="alpha1 > 1: its excess over 1 scaled"),
    Gain(ANFTSMC, "alpha2", 0.3, upper=1.0, note="0 < alpha2 < 1: 0.1x-3.2x"),
    Gain(ANFTSMC, "beta1", 5.0 / 3.0, "excess", 1.0, upper=2.0, note="1 < beta1 < 2: excess over 1 scaled, 0.1x-1.4x"),
    Gain(ANFTSMC, "beta2", 2.0, "excess", 5.0 / 3.0, note="beta2 > beta1: its excess over beta1 scaled"),
    Gain(ANFTSMC, "T1", 4.0, upper=8.0, note="T1 < 8 s (the 12 s horizon must hold T1 + T_z0)"),
    Gain(DEFOORT, "kappa_mu1", 0.78), Gain(DEFOORT, "zeta_mu1", 0.78), Gain(DEFOORT, "kappa_mu2", 0.1),
    Gain(DEFOORT, "mu1", 4.2), Gain(DEFOORT, "mu2", 4.2), Gain(DEFOORT, "mu3", 2.1), Gain(DEFOORT, "mu4", 2.1),
    Gain(DEFOORT, "zeta_mu2", 0.3), Gain(DEFOORT, "phi1", 4.2), Gain(DEFOORT, "phi2", 4.2),
    Gain(DEFOORT, "v_i", 0.3), Gain(DEFOORT, "T1", 4.0, upper=8.0, note="as ANFTSMC's T1"),
)
# Defoort's tau0 = 1 for t <= T1 (its A0) is left out: (45)-(46) are printed for tau0 = 1 only.
MAP = ((ANFTSMC, "a"), (ANFTSMC, "h2"))  # the two-gain map (the report says why this pair)
MAP_FACTORS = tuple(10.0 ** (k / 2.0) for k in range(-2, 3))  # 0.1 ... 10, half decades


@dataclass(frozen=True)
class Plan:
    """The size of the study (``quick`` shrinks it for tests)."""

    gains: tuple
    factors: tuple
    map_factors: tuple
    radii: tuple  # logspace [e0, e1, n]
    directions: int
    seed: int = 3
    theta: tuple = (-1.2, 1.2)
    control_dt: float = CONTROL_DT
    reference_dt: float = REFERENCE_DT  # the printed gains again at this step (that of the report's tables)

    def radius_values(self) -> list[float]:
        return np.logspace(self.radii[0], self.radii[1], int(self.radii[2])).tolist()


FULL = Plan(GAINS, FACTORS, MAP_FACTORS, (-2, 2, 5), 4)
QUICK = Plan(tuple(g for g in GAINS if g.name in ("a", "v_i")), (0.1, 1.0, 10.0), (0.1, 1.0), (-1, 1, 2), 1,
             control_dt=2.0e-3, reference_dt=1.0e-3)


def plan_of(quick: bool) -> Plan:
    return QUICK if quick else FULL


def _key(g: Gain) -> str:
    return f"controller.gains.{g.name}"


def entries(plan: Plan) -> list[dict]:
    """The sweep's ``list`` axis: one entry per controller setting (the printed gains of each
    controller at both steps, each gain at each value, the map's cells off its axes)."""
    out = []
    for c in CONTROLLERS:
        out.append({"controller.name": c})
        out.append({"controller.name": c, "control_dt": plan.reference_dt})
    for g in plan.gains:
        for f, v in g.values(plan.factors):
            if f == 1.0:
                continue
            e = {"controller.name": g.controller, _key(g): v}
            if g.name == "T1" and v + 8.0 > DURATION:
                e["duration"] = float(math.ceil(v + 8.0))  # a whole number of seconds: whole multiples of both steps
            out.append(e)
    (c1, g1), (c2, g2) = MAP
    p1, p2 = _gain(c1, g1).printed, _gain(c2, g2).printed
    for f1 in plan.map_factors:
        for f2 in plan.map_factors:
            e = {"controller.name": c1, **{f"controller.gains.{g}": p * f for g, p, f in ((g1, p1, f1), (g2, p2, f2))
                                           if f != 1.0}}
            if len(e) > 1:
                out.append(e)
    seen, unique = set(), []  # a map cell off the printed value of one gain may be a point of the other's scan
    for e in out:
        k = tuple(sorted(e.items()))
        if k not in seen:
            seen.add(k)
            unique.append(e)
    return unique


def _gain(controller: str, name: str) -> Gain:
    return next(g for g in GAINS if g.controller == controller and g.name == name)


def sweep_spec(plan: Plan) -> dict:
    """The study as a sweep file (plain data, YAML-able)."""
    return {
        "name": "sensitivity",
        "description": "ftctrl report paper: each printed gain varied alone (ftctrl/report/sensitivity.py)",
        "base": "paper_case1_anftsmc",
        "set": {"control_dt": plan.control_dt},
        "batch": 100000,
        "axes": [
            {"list": entries(plan)},
            {"grid": {"disturbance.preset": [f"case{c}" for c in CASES]}},
            {"initial": {"radius": {"logspace": list(plan.radii)}, "directions": plan.directions, "seed": plan.seed,
                         "theta": list(plan.theta)}},
        ],
    }


# --- the summary (plain data: what the report records and its sections read) ----------------------


def _entry_key(d: dict, keys) -> tuple:
    """What tells the settings apart (a T1 entry's duration follows from its T1)."""
    return tuple(sorted((k, d[k]) for k in keys if k != "duration" and d.get(k) is not None))


def _quantiles(settle: list, n: int) -> list:
    """10/50/90 % quantiles of the settling time over ``n`` runs, a run that never settled (or
    failed) counted as infinitely late; ``None`` where the quantile is such a run."""
    vals = np.array(sorted(settle) + [math.inf] * (n - len(settle)))
    q = np.quantile(vals, [0.1, 0.5, 0.9], method="inverted_cdf")
    return [float(x) if math.isfinite(x) else None for x in q]


def stats(rows: list[dict], tol: float) -> dict:
    """Counts and settling-time quantiles of one controller setting in one case, and the claims
    that need only these runs (rules as in :mod:`ftctrl.report.claims`)."""
    n = len(rows)
    ok = [r for r in rows if r["status"] == "ok"]
    settle = [r["settling_time"] for r in ok if r["settling_time"] is not None]
    z12 = [r["z12_at_T1"] for r in rows if r.get("z12_at_T1") is not None]
    q10, q50, q90 = _quantiles(settle, n)
    lo, hi = (min(settle), max(settle)) if settle else (None, None)
    med = float(np.median(settle)) if settle else None
    every = len(settle) == n
    return {
        "n": n, "failed": n - len(ok), "settled": len(settle), "q10": q10, "q50": q50, "q90": q90, "min": lo, "max": hi,
        "median_settled": med, "below_preset": sum(1 for s in settle if s < PRESET_TIME),
        "z12_zero": sum(1 for z in z12 if z <= tol),
        "c1": every and abs(med - PAPER_SETTLING) <= SETTLING_BAND,
        "c2": every and hi - lo <= SPREAD_MAX,
        "c3": every and hi < PRESET_TIME,
        "c4": sum(1 for z in z12 if z <= tol) == n,
        "c10": len(ok) > 0 and len(settle) == len(ok),
    }


LIMITED_RADIUS = 10.0  # m: the claims again on the radii up to this one (module docstring of the section)
LIMITED_KEYS = ("n", "settled", "failed", "median_settled", "min", "max", "c1", "c2", "c3", "c4")
SETTING_KEYS = ("n", "settled", "failed", "median_settled", "min", "max", "c1", "c2", "c3", "c4", "c7", "c8", "c9",
                "c10")  # what the record keeps of a setting in one case (the sections read the flags and counts)


def _versus(a_rows: list[dict], d_rows: list[dict]) -> dict:
    """Claims 7-9 on runs paired by initial pose: ANFTSMC's rows ``a_rows`` against Defoort's."""
    inf = math.inf
    d_by = {(r["initial.radius"], r["initial.direction"]): r for r in d_rows}
    earlier = both = peak = tv = 0
    n = 0
    for a in a_rows:
        d = d_by.get((a["initial.radius"], a["initial.direction"]))
        if d is None:
            continue
        n += 1
        ta = a["settling_time"] if a["status"] == "ok" and a["settling_time"] is not None else inf
        td = d["settling_time"] if d["status"] == "ok" and d["settling_time"] is not None else inf
        earlier += ta < td
        if a["status"] == d["status"] == "ok":
            both += 1
            peak += max(d["peak_u0"], d["peak_u1"]) > max(a["peak_u0"], a["peak_u1"])
            tv += d["tv_u0"] + d["tv_u1"] > a["tv_u0"] + a["tv_u1"]
    return {"pairs": n, "earlier": earlier, "both": both, "larger_peak": peak, "larger_tv": tv,
            "c7": n > 0 and earlier == n, "c8": both > 0 and peak == both, "c9": both > 0 and tv == both}


def summarise(rows: list[dict], plan: Plan, tol: float) -> dict:
    """The study's summary from the sweep's rows (``results.parquet`` as dicts)."""
    ents = entries(plan)
    keys = sorted({k for e in ents for k in e})
    index = {_entry_key(e, keys): i for i, e in enumerate(ents)}
    by: dict[tuple[int, int], list[dict]] = {}
    for r in rows:
        i = index[_entry_key(r, keys)]
        by.setdefault((i, int(r["disturbance.preset"][4:])), []).append(r)

    def find(controller, **gains) -> int:
        e = {"controller.name": controller, **{f"controller.gains.{k}": v for k, v in gains.items()}}
        return index[_entry_key(e, keys)]

    printed = {c: find(c) for c in CONTROLLERS}

    def setting(i: int) -> dict:
        c = ents[i]["controller.name"]
        other = by_case_rows(printed[DEFOORT if c == ANFTSMC else ANFTSMC])
        out = {}
        for case in CASES:
            rows_i = by[(i, case)]
            s = stats(rows_i, tol)
            pair = _versus(rows_i, other[case]) if c == ANFTSMC else _versus(other[case], rows_i)
            near = stats([r for r in rows_i if r["initial.radius"] <= LIMITED_RADIUS * (1 + 1e-9)], tol)
            out[str(case)] = {**{k: v for k, v in {**s, **pair}.items() if k in SETTING_KEYS},
                              "limited": {k: near[k] for k in LIMITED_KEYS}}
        every = [r for case in CASES for r in by[(i, case)]]
        out["all"] = {k: v for k, v in stats(every, tol).items() if k in ("n", "settled", "failed", "q10", "q50", "q90")}
        near_all = stats([r for r in every if r["initial.radius"] <= LIMITED_RADIUS * (1 + 1e-9)], tol)
        out["all"]["limited"] = {k: near_all[k] for k in ("n", "settled", "failed", "median_settled", "min", "max")}
        return out

    def by_case_rows(i: int) -> dict:
        return {case: by[(i, case)] for case in CASES}

    gains = []
    for g in plan.gains:
        vals = []
        for f, v in g.values(plan.factors):
            i = printed[g.controller] if f == 1.0 else find(g.controller, **{g.name: v})
            vals.append({"factor": f, "value": v, "cases": setting(i)})
        gains.append({"controller": g.controller, "gain": g.name, "printed": g.printed, "how": g.how(plan.factors),
                      "note": g.note, "values": vals})
    (c1, g1), (c2, g2) = MAP
    p1, p2 = _gain(c1, g1).printed, _gain(c2, g2).printed
    cells = []
    for f1 in plan.map_factors:
        row = []
        for f2 in plan.map_factors:
            gs = {k: v for k, v, f in ((g1, p1 * f1, f1), (g2, p2 * f2, f2)) if f != 1.0}
            row.append({"factor1": f1, "factor2": f2, "cases": setting(find(c1, **gs) if gs else printed[c1])})
        cells.append(row)
    reference = {}
    bound_runs = {}
    for c in CONTROLLERS:
        fine = index[_entry_key({"controller.name": c, "control_dt": plan.reference_dt}, keys)]
        reference[c] = {step: {str(k): {**stats(by[(i, k)], tol), "by_radius": _by_radius(by[(i, k)])} for k in CASES}
                        for step, i in (("coarse", printed[c]), ("fine", fine))}
        hold = {ANFTSMC: _gain_value(ANFTSMC, "K2"), DEFOORT: _gain_value(DEFOORT, "v_i")}[c]
        bound_runs[c] = [
            [case, r["initial.radius"], r["initial.direction"], r["status"],
             r["settling_time"] if r["status"] == "ok" else None, r.get("fixed_time_bound"),
             r.get("fixed_time_bound_from_state"), r.get("z12_at_T1"), r.get("d1_bar"), hold]
            for case in CASES for r in sorted(by[(fine, case)], key=lambda r: (r["initial.radius"], r["initial.direction"]))
        ]
    return {
        "control_dt": plan.control_dt, "reference_dt": plan.reference_dt, "duration": DURATION, "tolerance": tol,
        "radii": plan.radius_values(), "directions": plan.directions, "seed": plan.seed, "theta": list(plan.theta),
        "n_runs": len(rows), "n_settings": len(ents),
        "gains": gains, "map": {"controller": c1, "gains": [g1, g2], "printed": [p1, p2],
                                "factors": list(plan.map_factors), "cells": cells},
        "reference": reference,
        "bound_runs": {"columns": ["case", "radius", "direction", "status", "settle", "bound", "bound_from_state",
                                   "z12_at_T1", "d1_bar", "hold_gain"], **bound_runs},
    }


def _by_radius(rows: list[dict]) -> list[list]:
    """``[[radius, runs, settled, failed, median settling time of those settled], ...]``."""
    out = []
    for r in sorted({x["initial.radius"] for x in rows}):
        sel = [x for x in rows if x["initial.radius"] == r]
        st = [x["settling_time"] for x in sel if x["status"] == "ok" and x["settling_time"] is not None]
        out.append([r, len(sel), len(st), sum(1 for x in sel if x["status"] != "ok"),
                    float(np.median(st)) if st else None])
    return out


def _gain_value(controller: str, name: str) -> float:
    from .. import controllers

    return float(getattr(controllers.get(controller).presets["paper"], name))


# --- running it ------------------------------------------------------------------------------------


def run(stage, quick: bool = False, workers: int = 1, quiet: bool = False) -> dict:
    """Run the study as one sweep and return its summary. Writes ``stage/sensitivity/sweep.yaml``
    (the sweep file) and ``stage/sensitivity/results.parquet`` (one row per run); the sweep's
    per-run records live in a scratch directory inside ``stage`` that is removed afterwards.
    Progress: the sweep's own display (runs done, failed, ETA), titled as a part of the report."""
    import shutil
    import tempfile
    import time
    from pathlib import Path

    import pyarrow.parquet as pq
    import yaml

    from .. import sweep

    plan = plan_of(quick)
    sdir = Path(stage) / "sensitivity"
    sdir.mkdir(parents=True, exist_ok=True)
    (sdir / "sweep.yaml").write_text("# ftctrl report paper: the gain-sensitivity sweep (ftctrl/report/sensitivity.py);\n"
                                     "# rerun with: ftctrl sweep sweep.yaml --out DIR\n"
                                     + yaml.safe_dump(sweep_spec(plan), sort_keys=False))
    t0 = time.perf_counter()
    sw = sweep.load(sdir / "sweep.yaml")
    scratch = Path(tempfile.mkdtemp(prefix=".sensitivity-", dir=stage))
    try:
        bar = sweep._Progress(sw, 0, quiet)
        bar.title = "ftctrl report paper: gain sensitivity"
        with bar:
            sweep.execute(sw, scratch / "sweep", workers=workers, progress=bar)
        shutil.copyfile(scratch / "sweep" / "results.parquet", sdir / "results.parquet")
        rows = pq.read_table(sdir / "results.parquet").to_pylist()
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    tol = sw.runs[0].scenario.metrics.tolerance
    out = summarise(rows, plan, tol)
    out["wall_s"] = time.perf_counter() - t0
    out["workers"] = workers
    return out
