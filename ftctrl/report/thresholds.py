"""How close the claims judged by a threshold come: the verdict as a function of the threshold.

Claims 1-6 of :mod:`.claims` compare a measured quantity per case with a threshold of ours (the
paper states its claims qualitatively): claim 1 the distance of the median settling time from
5.4 s with :data:`~.runs.SETTLING_BAND`, claim 2 the spread of the diagonal runs with
:data:`~.runs.SPREAD_MAX`, claim 3 the worst settling time with the paper's own 10 s, claim 4
max(|Z1|, |Z2|) at T1 with the settling tolerance, claim 5 the sign changes of u1 per second after
T1 with 1 per second, claim 6 the growth of the estimates before T1 with 5 %. Each
:class:`Threshold` gives, per case, the quantity the rule compares (``None`` where the rule fails
whatever the threshold: a run that never settles, a run that fails before T1) and the verdict at
a list of thresholds around the one used; :func:`table` writes them as the report's Table TH. The
verdict at the threshold used is the claim's own (tests/test_report.py checks both against a hand
computation). The printed-gain verdicts of Table C are unchanged: this only shows them against
other thresholds.

The same for the gain-sensitivity study (claims 1 and 2 on the radii up to 10 m, the settings the
findings name): :func:`setting_rows`, Table TH10.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..tables import fmt, markdown_table
from .claims import verdict
from .runs import CASES, PAPER_SETTLING, PRESET_TIME, SETTLING_BAND, SPREAD_MAX, Results

CHATTER_MAX = 1.0  # sign changes of u1 per second after T1 (claim 5's rule)
GROWTH_MAX = 0.05  # relative growth of the estimates over [T1 - 0.5, T1] (claim 6's rule)


def _over(values: list, reduce) -> tuple[float | None, int, int]:
    """``(reduce of the values present, how many are missing, how many in all)``."""
    present = [v for v in values if v is not None]
    return (reduce(present) if present else None), len(values) - len(present), len(values)


def _median_distance(R: Results, case: int):
    return _over(R.settle(case, "anftsmc"), lambda s: abs(float(np.median(s)) - PAPER_SETTLING))


def _spread(R: Results, case: int):
    s = [R.run(case, "anftsmc", lab).metrics["settling_time"] for lab in R.labels if lab.startswith("diag")]
    return _over(s, lambda v: max(v) - min(v))


def _worst(R: Results, case: int):
    return _over(R.settle(case, "anftsmc"), max)


def _z12(R: Results, case: int):
    return _over([R.run(case, "anftsmc", lab).metrics.get("z12_at_T1") for lab in R.labels], max)


def _chatter(R: Results, case: int):
    rates = [R.run(case, "anftsmc", lab).u1_sign_changes_per_s for lab in R.labels
             if R.run(case, "anftsmc", lab).status == "ok"]
    return (max(rates) if rates else None), (0 if rates else 1), len(rates)


def _growth(R: Results, case: int):
    return _over([R.run(case, "anftsmc", lab).estimate_growth for lab in R.labels], max)


@dataclass(frozen=True)
class Threshold:
    """One claim's threshold: ``measure(R, case)`` gives ``(the quantity its rule compares over the
    runs that have it, runs without it, runs)``; a run without it (one that never settles, or fails
    before T1) fails the rule at every threshold. ``strict``: the rule asks ``<`` (else ``<=``)."""

    claim: int
    quantity: str
    used: float
    values: tuple[float, ...]
    unit: str
    measure: Callable[[Results, int], tuple]
    strict: bool = False
    fixed_by_paper: bool = False

    def passes(self, m: float | None, t: float) -> bool:
        return m is not None and (m < t if self.strict else m <= t)

    def verdict_at(self, measured: list[float | None], t: float) -> str:
        return verdict([self.passes(m, t) for m in measured])

    def from_text(self, measured: list[float | None], details: list[tuple] | None = None) -> str:
        """The least threshold at which the claim holds in every case, in words (``details``: the
        :attr:`measure` tuples, to say how many runs block it and how close the others come)."""
        if any(m is None for m in measured):
            text = "at no threshold"
            if self.claim == 5:
                return text + " (a case without a completed run)"
            if details:
                missing, total = sum(d[1] for d in details), sum(d[2] for d in details)
                part = [d[0] for d in details if d[0] is not None]
                text += f" ({missing} of {total} runs {self.none_reason}"
                if part and self.claim != 2:
                    text += (f"; the others {'above' if self.strict else 'from'} {fmt(max(part), 3)} {self.unit}").rstrip()
                text += ")"
            return text
        worst = max(measured)
        return f"{'above' if self.strict else 'from'} {fmt(worst, 3)} {self.unit}".rstrip()

    @property
    def none_reason(self) -> str:
        return {1: "never settle", 2: "never settle", 3: "never settle", 4: "fail before T1",
                6: "fail before T1"}.get(self.claim, "fail")


THRESHOLDS = (
    Threshold(1, "|median settling time - 5.4 s| (every run settled)", SETTLING_BAND, (0.25, 0.5, 1.0, 1.5, 2.0), "s",
              _median_distance),
    Threshold(2, "spread max - min of the diagonal runs' settling times (every one settled)", SPREAD_MAX,
              (0.5, 1.0, 1.25, 1.5, 2.0), "s", _spread),
    Threshold(3, "worst settling time (every run settled)", PRESET_TIME, (6.0, 8.0, 10.0, 12.0), "s", _worst,
              strict=True, fixed_by_paper=True),
    Threshold(4, "largest max(|Z1|, |Z2|) at T1 (every run reached T1)", 0.01, (0.001, 0.01, 0.1, 1.0, 10.0), "",
              _z12),
    Threshold(5, "most sign changes of u1 per second after T1 (completed runs)", CHATTER_MAX,
              (1.0, 10.0, 100.0, 1000.0, 10000.0), "1/s", _chatter, strict=True),
    Threshold(6, "largest relative growth of an estimate over [T1 - 0.5 s, T1] (every run)", GROWTH_MAX,
              (0.01, 0.05, 0.1, 0.2, 0.5), "", _growth, strict=True),
)


def details(th: Threshold, R: Results) -> list[tuple]:
    """Per case, :attr:`Threshold.measure`'s ``(value over the runs that have it, missing, runs)``."""
    return [th.measure(R, case) for case in CASES]


def measured(th: Threshold, R: Results) -> list[float | None]:
    """Per case, the quantity the rule compares; None where some run fails the rule at every threshold."""
    return [v if missing == 0 and n > 0 else None for v, missing, n in details(th, R)]


def _t_text(th: Threshold, t: float) -> str:
    s = f"{fmt(t, 3)}"
    return f"**{s}**" if math.isclose(t, th.used) else s


def table(R: Results) -> str:
    """Table TH: per claim, the measured quantity per case, the verdict at each threshold (the one
    used in bold) and the least threshold at which the claim would hold in every case."""
    rows = []
    for th in THRESHOLDS:
        ms = measured(th, R)
        meas = ", ".join(f"{c}: {fmt(m, 3) if m is not None else '-'}" for c, m in zip(CASES, ms))
        at = "; ".join(f"{_t_text(th, t)}: {th.verdict_at(ms, t)}" for t in th.values)
        rows.append([th.claim, th.quantity + (" (the paper's 10 s)" if th.fixed_by_paper else ""), meas,
                     f"{'<' if th.strict else '<='} {fmt(th.used, 3)} {th.unit}".rstrip(), at,
                     th.from_text(ms, details(th, R))])
    return markdown_table(["claim", "compared quantity", "measured (case: value)", "rule", "verdict at each threshold "
                           "(the rule's in bold)", "would hold in every case"], rows)


# --- the gain-sensitivity settings (claims 1 and 2 on the radii up to 10 m) ---------------------------

SPREADS = (0.5, 1.0, 1.25, 1.5, 2.0)
BANDS = (0.5, 1.0, 1.5)


def limited_measures(cases: dict) -> tuple[list, list]:
    """Per case, from one setting's ``limited`` stats (the radii up to 10 m): the spread max - min
    and |median - 5.4 s|, None where some run does not settle."""
    spread, dist = [], []
    for c in CASES:
        s = cases[str(c)]["limited"]
        every = s["settled"] == s["n"] and s["n"] > 0
        spread.append(s["max"] - s["min"] if every else None)
        dist.append(abs(s["median_settled"] - PAPER_SETTLING) if every else None)
    return spread, dist


def setting_rows(summary: dict, settings: list[tuple[str, dict]]) -> str:
    """Table TH10: for each named setting ``(label, value entry of the summary)``, claims 1 and 2
    on the radii up to 10 m against their thresholds."""
    c1 = next(t for t in THRESHOLDS if t.claim == 1)
    c2 = next(t for t in THRESHOLDS if t.claim == 2)
    rows = []
    for label, v in settings:
        spread, dist = limited_measures(v["cases"])
        lim = [v["cases"][str(c)]["limited"] for c in CASES]
        settled = sum(s["settled"] for s in lim)
        n = sum(s["n"] for s in lim)
        lo = [s["min"] for s in lim if s["min"] is not None]
        hi = [s["max"] for s in lim if s["max"] is not None]
        rows.append([label, f"{settled} of {n}", f"{fmt(min(lo), 3)}-{fmt(max(hi), 3)}" if lo else "-",
                     ", ".join(fmt(x, 3) if x is not None else "-" for x in spread),
                     "; ".join(f"{fmt(t, 3) if t != SPREAD_MAX else f'**{fmt(t, 3)}**'}: {c2.verdict_at(spread, t)}"
                               for t in SPREADS),
                     ", ".join(fmt(x, 3) if x is not None else "-" for x in dist),
                     "; ".join(f"{fmt(t, 3) if t != SETTLING_BAND else f'**{fmt(t, 3)}**'}: {c1.verdict_at(dist, t)}"
                               for t in BANDS)])
    return markdown_table(["setting", "settled (radii <= 10 m)", "settling times [s]", "spread per case [s]",
                           "claim 2 at spread threshold [s] (the rule's in bold)", "abs(median - 5.4 s) per case [s]",
                           "claim 1 at band [s]"], rows)


def named_settings(summary: dict, top: int = 3) -> list[tuple[str, dict]]:
    """The printed gains and the ``top`` single changes of an ANFTSMC gain that let the most runs
    settle (as the findings name them): ``[(label, value entry), ...]``."""
    from . import sensitivity_text as sens

    gains = [g for g in summary["gains"] if g["controller"] == sens.ANFTSMC]
    out = [("printed gains", sens._printed_entry(gains[0]))]
    best = []
    for g in gains:
        b = sens._best(g)
        if b["factor"] != 1.0:
            best.append((sens.share(b["cases"])[0], f"{g['gain']} = {fmt(b['value'], 3)}", b))
    best.sort(key=lambda x: -x[0])
    return out + [(label, b) for _, label, b in best[:top]]


def section(R: Results, record: dict) -> list[str]:
    """The report's section: Table TH (the report's runs) and Table TH10 (the sensitivity settings)."""
    lines = ["", "## How close the claims come: the verdicts against their thresholds", "", (
        "Claims 1-6 are judged by thresholds of ours (claim 3 by the paper's own 10 s). Table TH gives, per claim, the "
        "quantity its rule compares in each case (Tables M1-M3), the verdict at thresholds around the one used (in bold: "
        "the verdict of Table C) and the least threshold at which the claim would hold in every case; `-` and \"at no "
        "threshold\" mark a case where the rule fails whatever the threshold (a run that never settles, or fails before "
        "T1). The verdicts of Table C are unchanged."), "", "**Table TH**: claims 1-6 against their thresholds, the "
        "report's runs (printed gains).", "", table(R)]
    s = record.get("sensitivity")
    if s:
        lines += ["", (
            "The same for claims 1 and 2 in the gain-sensitivity study, on the radii up to 10 m (Table GA10), at the "
            "printed gains and at the single changes that let the most runs settle (Table GA): the settling times of the "
            "runs, their spread per case against the spread threshold (claim 2) and the median's distance from 5.4 s "
            "against the band (claim 1)."), "", "**Table TH10**: claims 1 and 2 on the radii <= 10 m against their "
            "thresholds, gain-sensitivity settings.", "", setting_rows(s, named_settings(s))]
    return lines
