"""The paper's claims, one function each: ``claim(results) -> Claim``.

Each function states the claim as the paper makes it, measures it on the report's runs (the
recorded summaries, :class:`~ftctrl.report.runs.Results`), and gives a verdict by a rule it
states. The rules are ours; the paper states its claims qualitatively. A verdict is per case
where the cases differ (:func:`verdict`: "holds in case 2, not in cases 1 and 3"), and a rule
that asks for "every run" also reports the share of runs that passed (:func:`support`).

Hook for the robot (added later, from the reality-gap ladder): :attr:`Claim.robot` holds a
second verdict per claim on the MuJoCo robot; it defaults to ``None``, and the claims table gets
its column only when some claim has one (:func:`ftctrl.report.sections.claims_table`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..tables import fmt
from .runs import CASES, PAPER_SETTLING, PRESET_TIME, SETTLING_BAND, SPREAD_MAX, Results
from .runs import settle_text as _settle_text

MEASUREMENTS = "Tables M1-M3"  # the measurement tables every claim reads (sections.measurements)


@dataclass(frozen=True)
class Claim:
    """One row of the claims table (and one section of the report)."""

    statement: str
    measured: str
    verdict: str
    rule: str
    tables: str = MEASUREMENTS  # where the measured numbers are shown
    passed: int | None = None  # runs that passed the rule's per-run test (the share beside the verdict) ...
    total: int | None = None  # ... out of these
    holds: tuple[bool, ...] = ()  # whether the rule holds, per case (CASES order)
    robot: str | None = None  # the verdict on the MuJoCo robot (reality-gap ladder, :mod:`.robot`); None: not measured


def cases_text(cases: list[int]) -> str:
    """``case 2`` / ``cases 1 and 3`` / ``cases 1, 2 and 3``."""
    if len(cases) == 1:
        return f"case {cases[0]}"
    return "cases " + ", ".join(str(c) for c in cases[:-1]) + f" and {cases[-1]}"


def verdict(flags: list[bool]) -> str:
    """``holds`` / ``holds in case 2, not in cases 1 and 3`` / ``does not hold``, one flag per case."""
    if all(flags):
        return "holds"
    if not any(flags):
        return "does not hold"
    yes = [i + 1 for i, f in enumerate(flags) if f]
    no = [i + 1 for i, f in enumerate(flags) if not f]
    return f"holds in {cases_text(yes)}, not in {cases_text(no)}"


def support(passed: int, total: int, what: str = "runs") -> str:
    """The share beside a strict "every run" verdict: ``supported in 31 of 36 runs``."""
    return f"supported in {passed} of {total} {what}"


def _range(values: list[float], form=lambda v: fmt(v, 2)) -> str:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    if not vals:
        return "-"
    lo, hi = form(min(vals)), form(max(vals))
    return lo if lo == hi else f"{lo}-{hi}"


def settling_about_5_4(R: Results) -> Claim:
    meas, verdicts, n_pass, n_all = [], [], 0, 0
    for case in CASES:
        s = R.settle(case, "anftsmc")
        settled = [x for x in s if x is not None]
        med = float(np.median(settled)) if settled else None
        n_fail = sum(1 for lab in R.labels if R.run(case, "anftsmc", lab).status != "ok")
        meas.append(
            f"case {case}: {len(settled)}/{len(s)} settled ({n_fail} failed), median {fmt(med)} s, range "
            f"{fmt(min(settled)) if settled else '-'}-{fmt(max(settled)) if settled else '-'} s"
        )
        verdicts.append(len(settled) == len(s) and med is not None and abs(med - PAPER_SETTLING) <= SETTLING_BAND)
        n_pass += sum(1 for x in settled if abs(x - PAPER_SETTLING) <= SETTLING_BAND)
        n_all += len(s)
    return Claim("Convergence time is about 5.4 s (Figure 4).", "; ".join(meas),
                 f"{verdict(verdicts)}; {support(n_pass, n_all)} (settled within {SETTLING_BAND:g} s of 5.4 s)",
                 f"holds in a case if every run settles and the median is within {SETTLING_BAND:g} s of 5.4 s",
                 passed=n_pass, total=n_all, holds=tuple(verdicts))


def settling_nearly_constant(R: Results) -> Claim:
    meas, verdicts, n_pass, n_all = [], [], 0, 0
    for case in CASES:
        s = [R.run(case, "anftsmc", lab).metrics["settling_time"] for lab in R.labels if lab.startswith("diag")]
        meas.append(f"case {case} (diagonal r ascending): " + ", ".join(_settle_text(x) for x in s))
        settled = [x for x in s if x is not None]
        verdicts.append(len(settled) == len(s) and (max(settled) - min(settled) <= SPREAD_MAX))
        n_pass += len(settled)
        n_all += len(s)
    return Claim("The convergence time is nearly constant as the initial value grows.", "; ".join(meas),
                 f"{verdict(verdicts)}; {support(n_pass, n_all, 'diagonal runs')} (settled at all)",
                 f"holds in a case if all diagonal runs settle within a spread of {SPREAD_MAX:g} s",
                 passed=n_pass, total=n_all, holds=tuple(verdicts))


def below_preset_time(R: Results) -> Claim:
    meas, verdicts, n_pass, n_all = [], [], 0, 0
    for case in CASES:
        s = R.settle(case, "anftsmc")
        b = R.run(case, "anftsmc", R.labels[0]).metrics.get("fixed_time_bound")
        worst = None if any(x is None for x in s) else max(s)
        never = sum(1 for x in s if x is None)
        worst_text = f"{never} of {len(s)} runs never settle" if never else f"worst {_settle_text(worst)} s"
        meas.append(f"case {case}: {worst_text}; bound T1 + T_z0 = {fmt(b)} s")
        verdicts.append(worst is not None and worst < PRESET_TIME)
        n_pass += sum(1 for x in s if x is not None and x < PRESET_TIME)
        n_all += len(s)
    return Claim("Convergence is considerably below the predetermined duration of 10 s, for any initial value.",
                 "; ".join(meas), f"{verdict(verdicts)}; {support(n_pass, n_all)} (settled before 10 s)",
                 "holds in a case if every run settles before 10 s. The bound the printed gains imply (measured column) "
                 "is close to 10 s, and Polyakov's closed form exceeds it", passed=n_pass, total=n_all, holds=tuple(verdicts))


def z12_zero_by_T1(R: Results) -> Claim:
    meas, verdicts, n_pass, n_all = [], [], 0, 0
    tol = R.tol
    for case in CASES:
        z = [R.run(case, "anftsmc", lab).metrics.get("z12_at_T1") for lab in R.labels]
        n_ok = sum(1 for x in z if x is not None and x <= tol)
        zz = [x for x in z if x is not None]
        n_fail = len(z) - len(zz)
        meas.append(
            f"case {case}: {n_ok}/{len(z)} runs have max(|Z1|,|Z2|) <= {tol:g} at T1 (largest {fmt(max(zz) if zz else None)}"
            + (f"; {n_fail} failed before T1)" if n_fail else ")")
        )
        verdicts.append(n_ok == len(z))
        n_pass += n_ok
        n_all += len(z)
    return Claim(f"With T1 = {R.T1:g} s, Z1 and Z2 converge to zero before T1 (Theorem 3, part 1).", "; ".join(meas),
                 f"{verdict(verdicts)}; {support(n_pass, n_all)}", f"holds in a case if every run has max(|Z1|, |Z2|) <= "
                 f"{tol:g} at T1", passed=n_pass, total=n_all, holds=tuple(verdicts))


def smooth_inputs(R: Results) -> Claim:
    meas, verdicts, n_pass, n_all = [], [], 0, 0
    lab0 = R.labels[0]
    for case in CASES:
        run, bl = R.run(case, "anftsmc", lab0), R.run(case, "anftsmc_bl", lab0)
        rates = [R.run(case, "anftsmc", lab).u1_sign_changes_per_s for lab in R.labels
                 if R.run(case, "anftsmc", lab).status == "ok"]  # a run that failed has no inputs after T1
        meas.append(
            f"case {case}: u1 changes sign {_range(rates, lambda v: f'{v:.0f}')} times/s after T1 over the runs; {lab0}: "
            f"{run.u1_sign_changes_per_s:.0f} times/s (TV(u1) {fmt(run.metrics['tv_u1'])}/s, TV(u0) "
            f"{fmt(run.metrics['tv_u0'])}/s), the `boundary_layer` variant {bl.u1_sign_changes_per_s:.0f} times/s, "
            f"TV(u1) {fmt(bl.metrics['tv_u1'])}/s"
        )
        verdicts.append(bool(rates) and all(x < 1.0 for x in rates))  # no completed run: not shown
        n_pass += sum(1 for x in rates if x < 1.0)
        n_all += len(rates)
    return Claim("The control inputs are smooth and have small magnitudes during the transients.", "; ".join(meas),
                 f"{verdict(verdicts)}; {support(n_pass, n_all)}",
                 "holds in a case if u1 changes sign less than once per second after T1 in every completed run. (41) and the "
                 "c2 sign(Z0) term of (10) are discontinuous; sampled at control_dt they chatter at the sample rate",
                 passed=n_pass, total=n_all, holds=tuple(verdicts))


def estimates_converge(R: Results) -> Claim:
    meas, verdicts, n_pass, n_all = [], [], 0, 0
    lab0 = R.labels[0]
    for case in CASES:
        g = [R.run(case, "anftsmc", lab).estimate_growth for lab in R.labels]
        g = [x for x in g if x is not None]
        fin = R.run(case, "anftsmc", lab0).final
        meas.append(
            f"case {case}: largest relative growth over [T1 - 0.5, T1] {fmt(max(g)) if g else '-'}; final "
            f"d_hat ({lab0}) = ({fmt(fin['d0_hat'])}, {fmt(fin['d1_hat'])}, {fmt(fin['d2_hat'])})"
        )
        verdicts.append(len(g) == len(R.labels) and max(g) < 0.05)  # a run that fails before T1 counts against
        n_pass += sum(1 for x in g if x < 0.05)
        n_all += len(R.labels)
    return Claim("The adaptive estimates d0^, d1^, d2^ converge to constant values (Figures 6, 10, 13).", "; ".join(meas),
                 f"{verdict(verdicts)}; {support(n_pass, n_all)}",
                 "holds in a case if every estimate grows by less than 5 % over the last 0.5 s of the sliding phase in "
                 "every run (a run that fails before T1 counts against it). After T1 the estimates are frozen by our "
                 "reading (they are not used by (41)), so constancy after T1 is by construction",
                 passed=n_pass, total=n_all, holds=tuple(verdicts))


def defoort_slower(R: Results) -> Claim:
    meas, verdicts, n_pass, n_all = [], [], 0, 0
    for case in CASES:
        a, d = R.settle(case, "anftsmc"), R.settle(case, "defoort")
        inf = math.inf
        better = sum(1 for x, y in zip(a, d) if (x if x is not None else inf) < (y if y is not None else inf))
        ties = sum(1 for x, y in zip(a, d) if x is None and y is None)
        meas.append(f"case {case}: ANFTSMC settles earlier in {better}/{len(a)} runs ({ties} where neither settles)")
        verdicts.append(better == len(a))
        n_pass += better
        n_all += len(a)
    return Claim("Defoort et al.'s convergence time is larger.", "; ".join(meas),
                 f"{verdict(verdicts)}; {support(n_pass, n_all)}",
                 "holds in a case if ANFTSMC settles strictly earlier in every run (never = infinitely late)",
                 passed=n_pass, total=n_all, holds=tuple(verdicts))


def _completed_by_both(R: Results, case) -> list[str]:
    return [lab for lab in R.labels if R.run(case, "anftsmc", lab).status == R.run(case, "defoort", lab).status == "ok"]


def defoort_larger_inputs(R: Results) -> Claim:
    meas, verdicts, n_pass, n_all, medians = [], [], 0, 0, []
    for case in CASES:
        both = _completed_by_both(R, case)

        def peak(key, lab, case=case):
            m = R.run(case, key, lab).metrics
            return max(m["peak_u0"], m["peak_u1"])

        pa = [peak("anftsmc", lab) for lab in both]
        pd = [peak("defoort", lab) for lab in both]
        n = sum(1 for x, y in zip(pa, pd) if y > x)
        med = float(np.median(np.array(pd) / np.array(pa))) if pa else None  # none completed by both (the robot)
        medians.append(med)
        meas.append(f"case {case}: Defoort's peak input is larger in {n}/{len(pa)} runs completed by both "
                    f"(median ratio Defoort/ANFTSMC {fmt(med)})")
        verdicts.append(bool(pa) and n == len(pa))  # no run completed by both: not shown
        n_pass += n
        n_all += len(pa)
    return Claim("Defoort et al.'s control magnitude during transients is larger.", "; ".join(meas),
                 f"{verdict(verdicts)}; {support(n_pass, n_all, 'runs completed by both')}, median peak-input ratio "
                 f"{_range(medians)}",
                 "holds in a case if max(peak|u0|, peak|u1|) of Defoort exceeds ANFTSMC's in every run completed by both",
                 passed=n_pass, total=n_all, holds=tuple(verdicts))


def defoort_not_smooth(R: Results) -> Claim:
    meas, verdicts, n_pass, n_all, ratios = [], [], 0, 0, []
    for case in CASES:
        both = _completed_by_both(R, case)

        def tv(key, lab, case=case):
            m = R.run(case, key, lab).metrics
            return m["tv_u1"] + m["tv_u0"]

        ta = [tv("anftsmc", lab) for lab in both]
        td = [tv("defoort", lab) for lab in both]
        n = sum(1 for x, y in zip(ta, td) if y > x)
        ratios.append(float(np.median(np.array(td) / np.array(ta))) if ta else None)
        meas.append(
            f"case {case}: Defoort's total variation of (u0, u1) is larger in {n}/{len(ta)} runs completed by both "
            f"(median TV/s ANFTSMC {fmt(float(np.median(ta)) if ta else None)}, "
            f"Defoort {fmt(float(np.median(td)) if td else None)})"
        )
        verdicts.append(bool(ta) and n == len(ta))
        n_pass += n
        n_all += len(ta)
    return Claim("Defoort et al.'s control signals are not smooth (less smooth than ANFTSMC's).", "; ".join(meas),
                 f"{verdict(verdicts)}; {support(n_pass, n_all, 'runs completed by both')}, median TV ratio "
                 f"Defoort/ANFTSMC {_range(ratios)}",
                 "holds in a case if Defoort's TV(u0) + TV(u1) per second exceeds ANFTSMC's in every run completed by both",
                 passed=n_pass, total=n_all, holds=tuple(verdicts))


def defoort_stabilises(R: Results) -> Claim:
    meas, verdicts, n_pass, n_all = [], [], 0, 0
    for case in CASES:
        runs = [R.run(case, "defoort", lab) for lab in R.labels]
        done = [r for r in runs if r.status == "ok"]
        settled = [r.metrics["settling_time"] for r in done if r.metrics["settling_time"] is not None]
        d1 = runs[0].metrics.get("d1_bar")
        meas.append(
            f"case {case}: settles in {len(settled)}/{len(done)} completed runs ({len(runs) - len(done)} failed)"
            + (f", {_range(settled, lambda v: fmt(v, 3))} s" if settled else "")
            + f"; v_i = 0.3 vs sup|D1| <= {fmt(d1)}"
        )
        verdicts.append(bool(done) and len(settled) == len(done))
        n_pass += len(settled)
        n_all += len(runs)
    return Claim("(Implied) Defoort et al.'s law, with the printed gains, also stabilises the system under the same conditions.",
                 "; ".join(meas), f"{verdict(verdicts)}; {support(n_pass, n_all)} (settled, failed runs counted)",
                 "holds in a case if every run that completes settles (runs that end in the tan(theta) singularity are "
                 "counted apart). v_i > sup|D1| is sufficient for -v_i sign(eps2) to hold eps2 at 0 after T1, not "
                 "necessary: in case 2, |D1| = 0.3 |sin t| reaches v_i = 0.3 only at isolated instants, and the runs settle",
                 passed=n_pass, total=n_all, holds=tuple(verdicts))


# the claims table, in order
CLAIMS = (settling_about_5_4, settling_nearly_constant, below_preset_time, z12_zero_by_T1, smooth_inputs,
          estimates_converge, defoort_slower, defoort_larger_inputs, defoort_not_smooth, defoort_stabilises)
