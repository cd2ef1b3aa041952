"""The gain-sensitivity sections of ``ftctrl report paper``: tables and sentences built from the
summary of :mod:`ftctrl.report.sensitivity` alone (so the text can be rebuilt from the recorded
results without running anything)."""

from __future__ import annotations

import math

from ..tables import fmt, markdown_table
from .sensitivity import ANFTSMC, CASES, CONTROLLERS, DEFOORT, LIMITED_RADIUS, NAMES  # noqa: F401  (read as sens.* too)

# --- the sections (read only the summary) -----------------------------------------------------------

CLAIMS_ANFTSMC = (("c1", "1: about 5.4 s"), ("c2", "2: nearly constant"), ("c3", "3: below 10 s"),
                  ("c4", "4: Z1, Z2 = 0 by T1"), ("c7", "7: Defoort slower"), ("c8", "8: Defoort larger inputs"),
                  ("c9", "9: Defoort less smooth"))
CLAIMS_DEFOORT = (("c10", "10: Defoort stabilises"), ("c7", "7: Defoort slower"), ("c8", "8: Defoort larger inputs"),
                  ("c9", "9: Defoort less smooth"))
CLAIMS_LIMITED = (("c1", "1: about 5.4 s"), ("c2", "2: nearly constant"), ("c3", "3: below 10 s"),
                  ("c4", "4: Z1, Z2 = 0 by T1"))


def _flag(case_stats: dict, key: str, limited: bool = False) -> bool:
    s = case_stats["limited"] if limited else case_stats
    if key == "paper":  # the paper's "about 5.4 s, nearly independent of the initial state"
        return bool(s["c1"] and s["c2"])
    return bool(s[key])


def holds_in(cases: dict, key: str, limited: bool = False) -> list[int]:
    return [c for c in CASES if _flag(cases[str(c)], key, limited)]


def _case_set(cs: list[int]) -> str:
    return "all" if len(cs) == len(CASES) else ("case " if len(cs) == 1 else "cases ") + ", ".join(map(str, cs))


def ranges_text(values: list[dict], key: str, limited: bool = False) -> str:
    """Where a claim holds over the tested values: runs of consecutive values with the same cases,
    ``0.316-1 (all); 1.78 (case 2)``; ``-`` where it holds at no tested value."""
    parts, run = [], None
    for v in values + [None]:
        cs = holds_in(v["cases"], key, limited) if v is not None else []
        if run is not None and (v is None or cs != run[2]):
            lo, hi = fmt(run[0], 3), fmt(run[1], 3)
            parts.append(f"{lo if lo == hi else lo + '-' + hi} ({_case_set(run[2])})")
            run = None
        if v is not None and cs:
            run = [v["value"], v["value"], cs] if run is None else [run[0], v["value"], cs]
    return "; ".join(parts) if parts else "-"


def nearest(values: list[dict], limited: bool = False) -> dict | None:
    """The tested value nearest the printed one (in log factor) where the paper's "about 5.4 s,
    nearly independent of the initial state" holds in every case; ``None`` if none."""
    ok = [v for v in values if len(holds_in(v["cases"], "paper", limited)) == len(CASES)]
    return min(ok, key=lambda v: (abs(math.log(v["factor"])), v["factor"])) if ok else None


def share(cases: dict) -> tuple[int, int]:
    return sum(cases[str(c)]["settled"] for c in CASES), sum(cases[str(c)]["n"] for c in CASES)


def _pct(a: int, b: int) -> str:
    return f"{100.0 * a / b:.0f} %" if b else "-"


def _printed_entry(g: dict) -> dict:
    return next(v for v in g["values"] if v["factor"] == 1.0)


def _best(g: dict) -> dict:
    return max(g["values"], key=lambda v: (share(v["cases"])[0], -abs(math.log(v["factor"]))))


def _nearest_text(v: dict | None) -> str:
    return "none" if v is None else f"{fmt(v['value'], 3)} ({fmt(v['factor'], 3)}x)"


def gain_table(summary: dict, controller: str, claims) -> str:
    rows = []
    for g in summary["gains"]:
        if g["controller"] != controller:
            continue
        vals = g["values"]
        p, b = _printed_entry(g), _best(g)
        row = [g["gain"], fmt(g["printed"], 4), f"{fmt(vals[0]['value'], 3)}-{fmt(vals[-1]['value'], 3)} ({g['how']})"]
        row += [ranges_text(vals, k) for k, _ in claims]
        row += [_pct(*share(p["cases"])), f"{_pct(*share(b['cases']))} at {fmt(b['value'], 3)}",
                _nearest_text(nearest(vals)), _nearest_text(nearest(vals, limited=True))]
        rows.append(row)
    hdr = ["gain", "printed", "tested"] + [f"claim {t}" for _, t in claims] + [
        "settled (printed)", "settled (best value)", "paper's 5.4 s met nearest at",
        f"... on radii <= {LIMITED_RADIUS:g} m"]
    return markdown_table(hdr, rows)


def limited_table(summary: dict) -> str:
    rows = []
    for g in summary["gains"]:
        if g["controller"] != ANFTSMC:
            continue
        rows.append([g["gain"], fmt(g["printed"], 4)] + [ranges_text(g["values"], k, limited=True) for k, _ in CLAIMS_LIMITED]
                    + [ranges_text(g["values"], "paper", limited=True)])
    hdr = ["gain", "printed"] + [f"claim {t}" for _, t in CLAIMS_LIMITED] + ["paper's 5.4 s (claims 1 and 2)"]
    return markdown_table(hdr, rows)


def gain_sentence(g: dict, table: str) -> str:
    """One sentence per gain: how the share of settled runs moves and where the claims hold."""
    vals = g["values"]
    p, b = _printed_entry(g), _best(g)
    claims = CLAIMS_ANFTSMC if g["controller"] == ANFTSMC else CLAIMS_DEFOORT
    holding = [f"claim {t.split(':')[0]} at {ranges_text(vals, k)}" for k, t in claims if ranges_text(vals, k) != "-"]
    n_near, n_near_lim = nearest(vals), nearest(vals, limited=True)
    text = (f"`{g['gain']}` (printed {fmt(g['printed'], 4)}, tested {fmt(vals[0]['value'], 3)}-{fmt(vals[-1]['value'], 3)}): "
            f"{_pct(*share(p['cases']))} of the runs settle at the printed value, "
            + (f"at most {_pct(*share(b['cases']))} (at {fmt(b['value'], 3)})" if b is not p else "no other value does better")
            + "; " + ("; ".join(holding) if holding else "no claim holds at any tested value")
            + "; the paper's 5.4 s is met " + (f"nearest at {_nearest_text(n_near)}" if n_near else "at no tested value")
            + (f" (on radii <= {LIMITED_RADIUS:g} m: {_nearest_text(n_near_lim)})" if n_near is None else "")
            + f" ({table}).")
    return text


def reproduces(summary: dict) -> list[str]:
    """The single changes that reproduce the paper's "about 5.4 s, nearly independent of the
    initial state" in all three cases: ``gain = value`` texts (strict, all radii)."""
    out = []
    for g in summary["gains"]:
        for v in g["values"]:
            if v["factor"] != 1.0 and len(holds_in(v["cases"], "paper")) == len(CASES):
                out.append(f"{NAMES[g['controller']]} {g['gain']} = {fmt(v['value'], 3)}")
    return out


def verdict_text(summary: dict) -> str:
    """The study's answer to "which single change, if any, reproduces the paper?"."""
    strict = reproduces(summary)
    lim, already = [], False
    for g in summary["gains"]:
        if g["controller"] == ANFTSMC:
            v = nearest(g["values"], limited=True)
            if v is not None and v["factor"] == 1.0:
                already = True
            elif v is not None:
                lim.append(f"{g['gain']} = {fmt(v['value'], 3)}")
    if strict:
        return ("These single changes reproduce the paper's \"about 5.4 s, nearly independent of the initial state\" in "
                "all three cases (Tables GA, GD): " + ", ".join(strict) + ".")
    text = ("No single change of a printed gain within 0.1x-10x reproduces the paper's \"about 5.4 s, nearly independent "
            "of the initial state\" in all three cases over the whole test (Tables GA, GD)")
    if already:
        text += f"; on the radii up to {LIMITED_RADIUS:g} m the printed gains already meet it (Table GA10)."
    elif lim:
        text += (f"; on the radii up to {LIMITED_RADIUS:g} m (leaving out the larger ones, where the tan(theta) "
                 "singularity ends most runs, Table R) the nearest single changes that do are " + ", ".join(lim)
                 + " (Table GA10).")
    else:
        text += f", nor on the radii up to {LIMITED_RADIUS:g} m (Table GA10)."
    return text


def map_table(summary: dict) -> str:
    m = summary["map"]
    g1, g2 = m["gains"]
    p1, p2 = m["printed"]
    rows = []
    for row in m["cells"]:
        cells = [f"{fmt(p1 * row[0]['factor1'], 3)}"]
        for cell in row:
            a, n = share(cell["cases"])
            mark = " P" if len(holds_in(cell["cases"], "paper")) == len(CASES) else (
                " P10" if len(holds_in(cell["cases"], "paper", limited=True)) == len(CASES) else "")
            cells.append(f"{_pct(a, n)}{mark}")
        rows.append(cells)
    hdr = [f"{g1} \\ {g2}"] + [fmt(p2 * f, 3) for f in m["factors"]]
    return markdown_table(hdr, rows)


def map_sentence(summary: dict) -> str:
    m = summary["map"]
    g1, g2 = m["gains"]
    best = max((c for row in m["cells"] for c in row), key=lambda c: share(c["cases"])[0])
    strict = [c for row in m["cells"] for c in row if len(holds_in(c["cases"], "paper")) == len(CASES)]
    lim = [c for row in m["cells"] for c in row if len(holds_in(c["cases"], "paper", limited=True)) == len(CASES)]
    p1, p2 = m["printed"]

    def at(c):
        return f"{g1} = {fmt(p1 * c['factor1'], 3)}, {g2} = {fmt(p2 * c['factor2'], 3)}"

    text = f"The most runs settle at {at(best)} ({_pct(*share(best['cases']))}, Table MAP); "
    if strict:
        text += "the paper's 5.4 s holds in all cases at " + "; ".join(at(c) for c in strict) + "."
    elif lim:
        text += (f"the paper's 5.4 s holds in all cases on radii <= {LIMITED_RADIUS:g} m at "
                 + "; ".join(at(c) for c in lim) + ", and over the whole test at no cell.")
    else:
        text += "the paper's 5.4 s holds in all cases at no cell, not even on the smaller radii."
    return text


def reference_table(summary: dict) -> str:
    rows = []
    for c in CONTROLLERS:
        ref = summary["reference"][c]
        for case in CASES:
            fine, coarse = ref["fine"][str(case)]["by_radius"], ref["coarse"][str(case)]["by_radius"]
            for f, k in zip(fine, coarse):
                rows.append([NAMES[c], case, fmt(f[0], 3), f[1], f"{f[2]} / {k[2]}", f"{f[3]} / {k[3]}",
                             f"{fmt(f[4])} / {fmt(k[4])}"])
    steps = f"({summary['reference_dt']:g} / {summary['control_dt']:g} s)"
    hdr = ["controller", "case", "radius [m]", "runs", f"settled {steps}", f"failed {steps}", f"median settle [s] {steps}"]
    return markdown_table(hdr, rows)


def step_sentence(summary: dict) -> str:
    """Where the two control steps of Table R give different counts (settled or failed)."""
    same, differ = set(), set()
    for c in CONTROLLERS:
        ref = summary["reference"][c]
        for case in CASES:
            for f, k in zip(ref["fine"][str(case)]["by_radius"], ref["coarse"][str(case)]["by_radius"]):
                (same if (f[2], f[3]) == (k[2], k[3]) else differ).add(f[0])
    same -= differ
    def radii(rs):
        return ", ".join(fmt(r, 3) for r in sorted(rs)) + " m"
    if not differ:
        return "The two steps give the same counts of settled and failed runs at every radius (Table R)."
    text = f"The two steps give different counts of settled or failed runs at r = {radii(differ)}"
    return text + (f" and the same at r = {radii(same)} (Table R)." if same else " (Table R).")


def singular_sentence(summary: dict) -> str:
    """How many ANFTSMC settings lose most of their runs beyond LIMITED_RADIUS to a numerical failure."""
    n = bad = 0
    for g in summary["gains"]:
        if g["controller"] != ANFTSMC:
            continue
        for v in g["values"]:
            n += 1
            far = sum(v["cases"][str(c)]["n"] - v["cases"][str(c)]["limited"]["n"] for c in CASES)
            far_failed = sum(v["cases"][str(c)]["failed"] - v["cases"][str(c)]["limited"]["failed"] for c in CASES)
            bad += far > 0 and 2 * far_failed > far
    return (f"In {bad} of the {n} ANFTSMC settings most runs from beyond {LIMITED_RADIUS:g} m end in a numerical failure "
            "(the tan(theta) singularity at the printed gains: Tables R, F), so the claims are also evaluated on the radii "
            f"up to {LIMITED_RADIUS:g} m (Table GA10).")


def bound_rows(summary: dict, controller: str) -> list[dict]:
    cols = summary["bound_runs"]["columns"]
    return [dict(zip(cols, r)) for r in summary["bound_runs"][controller]]


def bound_conditions(r: dict, tol: float) -> tuple[bool, bool]:
    """(Z1 = Z2 = 0 at T1 within the tolerance, post-switch gain > sup|D1|) for one run."""
    z_ok = r["z12_at_T1"] is not None and r["z12_at_T1"] <= tol
    return z_ok, r["d1_bar"] is not None and r["hold_gain"] > r["d1_bar"]


def bound_table(summary: dict) -> str:
    tol = summary["tolerance"]
    rows = []
    for c in CONTROLLERS:
        for case in CASES:
            rs = [r for r in bound_rows(summary, c) if r["case"] == case]
            met = [r for r in rs if all(bound_conditions(r, tol))]
            z_fail = sum(1 for r in rs if not bound_conditions(r, tol)[0])
            k_fail = sum(1 for r in rs if not bound_conditions(r, tol)[1])
            within = [r for r in met if r["settle"] is not None and r["bound"] is not None and r["settle"] <= r["bound"]]
            other_within = [r for r in rs if r not in met and r["settle"] is not None and r["bound"] is not None
                            and r["settle"] <= r["bound"]]
            rows.append([NAMES[c], case, len(rs), fmt(rs[0]["bound"]) if rs else "-", z_fail, k_fail, len(met),
                         f"{len(within)} / {len(met)}", len(other_within)])
    hdr = ["controller", "case", "runs", "bound T1 + T_z0 [s]", "Z1, Z2 not 0 at T1", "post-switch gain <= sup abs D1",
           "assumptions hold", "settled within the bound (assumptions hold)", "settled within it anyway (assumptions fail)"]
    return markdown_table(hdr, rows)


def bound_sentence(summary: dict) -> str:
    tol = summary["tolerance"]
    met = viol = fails_ok = n = 0
    for c in CONTROLLERS:
        for r in bound_rows(summary, c):
            n += 1
            if all(bound_conditions(r, tol)):
                met += 1
                viol += not (r["settle"] is not None and r["bound"] is not None and r["settle"] <= r["bound"])
            elif r["settle"] is not None and r["bound"] is not None and r["settle"] <= r["bound"]:
                fails_ok += 1
    text = f"The bound's assumptions hold in {met} of {n} runs"
    text += (", and every one of them settles within the bound (Table B)" if met and not viol else
             f"; {viol} of those settle later than the bound (Table B)" if met else " (Table B)")
    return text + f"; {fails_ok} runs whose assumptions fail settle within it anyway (Table B)."
