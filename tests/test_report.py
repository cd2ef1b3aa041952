"""The report's claims (verdicts per case, the share beside a strict rule, the robot hook) and its
gain-sensitivity study (the sweep it builds, the summary's ranges and answers), on synthetic data."""

import dataclasses
import math

import pytest

from ftctrl import sweep
from ftctrl.report import claims as C
from ftctrl.report import robot as RB
from ftctrl.report import sections
from ftctrl.report import sensitivity as S
from ftctrl.report import sensitivity_text as T
from ftctrl.report.runs import Results

LABELS = [f"diag r={r:g}" for r in (0.1, 1, 10, 100)]


def _run(settle=None, status="ok", z12=0.0, peak=1.0, tv=1.0, d1_bar=0.5, switches=500.0, growth=0.0):
    return {"status": status, "failure": None if status == "ok" else {"t": 0.005, "reason": "tan(theta) singularity"},
            "metrics": {"settling_time": settle, "z12_at_T1": z12, "peak_u0": peak, "peak_u1": peak, "tv_u0": tv,
                        "tv_u1": tv, "fixed_time_bound": 9.2, "d1_bar": d1_bar, "d0_bar": 0.3},
            "final": {"d0_hat": 0.1, "d1_hat": 0.1, "d2_hat": 0.1}, "u1_sign_changes_per_s": switches,
            "estimate_growth": growth}


def _results(make) -> Results:
    """A report's runs from ``make(case, key, label) -> run summary``."""
    runs = {}
    for case in (1, 2, 3):
        for key in ("anftsmc", "defoort", "anftsmc_bl", "anftsmc_tuned", "defoort_tuned"):
            for lab in LABELS:
                runs[f"{case}|{key}|{lab}"] = make(case, key, lab)
    main = {"quick": False, "setup": {"control_dt": 1e-4, "duration": 12.0, "tolerance": 0.01, "T1": 4.0},
            "ics": [[lab, [1.0, 1.0, 0.46]] for lab in LABELS], "runs": runs, "stall": {}}
    return Results(main)


def test_verdict_names_the_cases():
    assert C.verdict([True, True, True]) == "holds"
    assert C.verdict([False, False, False]) == "does not hold"
    assert C.verdict([False, True, False]) == "holds in case 2, not in cases 1 and 3"
    assert C.verdict([True, False, True]) == "holds in cases 1 and 3, not in case 2"


def test_claim_10_verdict_follows_its_own_measurement():
    # Defoort settles in every completed case-2 run although v_i = 0.3 = sup|D1| there; never in cases 1, 3;
    # the r = 100 run fails in every case (as measured, docs/reproduction.md Table F)
    def make(case, key, lab):
        d1 = {1: 0.8, 2: 0.3, 3: 0.5}[case]
        if lab == "diag r=100":
            return _run(status="failed", z12=None, d1_bar=d1)
        return _run(settle=5.4 if (case == 2 or key != "defoort") else None, d1_bar=d1)

    c = C.defoort_stabilises(_results(make))
    assert c.verdict == "holds in case 2, not in cases 1 and 3; supported in 3 of 12 runs (settled, failed runs counted)"
    assert "case 2: settles in 3/3 completed runs (1 failed), 5.4 s" in c.measured


def test_every_run_rule_reports_the_share_and_the_median_ratio():
    # claim 8: Defoort's peak input larger in all but one run of case 1; ratios 2 in case 1, 1.5 in 2 and 3
    def make(case, key, lab):
        if key == "defoort":
            ratio = {1: 2.0, 2: 1.5, 3: 1.5}[case]
            return _run(settle=6.0, peak=0.5 if (case == 1 and lab == "diag r=1") else ratio)
        return _run(settle=5.0)

    c = C.defoort_larger_inputs(_results(make))
    assert c.verdict == ("holds in cases 2 and 3, not in case 1; supported in 11 of 12 runs completed by both, median "
                         "peak-input ratio 1.5-2")
    c = C.defoort_slower(_results(make))
    assert c.verdict == "holds; supported in 12 of 12 runs"


def test_robot_column_only_when_a_claim_has_a_robot_verdict():
    R = _results(lambda case, key, lab: _run(settle=5.4))
    claims = [f(R) for f in C.CLAIMS]
    assert all(c.robot is None for c in claims)
    table = "\n".join(sections.claims_table(claims))
    assert "on the robot" not in table
    claims[0] = dataclasses.replace(claims[0], robot="fails from rung 3")
    table = "\n".join(sections.claims_table(claims))
    header = next(line for line in table.splitlines() if line.startswith("| #"))
    assert header.endswith("| on the robot |")
    assert "| fails from rung 3 |" in table and table.count("| - |") >= len(claims) - 1


def test_a_claim_with_no_completed_run_does_not_hold_and_is_untestable():
    # every run fails (the robot's last rungs): the "runs completed by both" rules have nothing to read
    R = _results(lambda case, key, lab: _run(status="failed", z12=None, growth=None))
    for f in (C.smooth_inputs, C.defoort_larger_inputs, C.defoort_not_smooth):
        c = f(R)
        assert c.total == 0 and c.holds == (False, False, False) and c.verdict.startswith("does not hold"), f.__name__
    assert sections._cell(C.defoort_larger_inputs(R)) == "untestable"
    # a run that fails before T1 counts against "the estimates converge" (its rule says so)
    c = C.estimates_converge(_results(lambda case, key, lab: _run(status="failed", growth=None) if lab == "diag r=100"
                                      else _run(settle=5.0)))
    assert c.holds == (False, False, False) and (c.passed, c.total) == (9, 12)


def _robot_record(make_by_rung) -> tuple[dict, list]:
    """A robot record (``record["robot"]``) from ``make_by_rung[rung](case, key, label) -> run summary``."""
    runs = {}
    for name, make in make_by_rung.items():
        runs[name] = {f"{case}|{key}|{lab}": make(case, key, lab) for case in (1, 2, 3)
                      for key in ("anftsmc", "defoort", "anftsmc_bl") for lab in LABELS}
    rec = {"base": RB.BASE, "quick": False, "rungs": [{"name": n, "plant": "x", "doc": ""} for n in make_by_rung],
           "setup": {"control_dt": 1e-3, "duration": 12.0, "tolerance": 0.01, "T1": 4.0}, "runs": runs}
    return rec, [[lab, [1.0, 1.0, 0.46]] for lab in LABELS]


def test_robot_verdict_names_the_first_rung_where_a_claim_stops_holding():
    ok = lambda case, key, lab: _run(settle=5.4 if key != "defoort" else 6.0, peak=2.0 if key == "defoort" else 1.0)  # noqa: E731
    # rung b: case 3 loses claim 7 (Defoort no longer slower: it settles first); rung c: every run fails
    def b(case, key, lab):
        return _run(settle=5.0) if (case == 3 and key == "defoort") else ok(case, key, lab)

    rec, ics = _robot_record({"a": ok, "b": b, "c": lambda case, key, lab: _run(status="failed", z12=None, growth=None)})
    per_rung = RB.evaluate(rec, ics)
    assert [r["name"] for r, _ in per_rung] == ["a", "b", "c"]
    i7 = C.CLAIMS.index(C.defoort_slower)
    assert per_rung[0][1][i7].holds == (True, True, True) and per_rung[1][1][i7].holds == (True, True, False)
    assert RB.stops_at(per_rung, i7) == "stops holding at `b` (case 3)"
    assert RB.zero_at(per_rung, i7) == "c"
    i1 = C.CLAIMS.index(C.settling_about_5_4)
    assert RB.stops_at(per_rung, i1) == "stops holding at `c` (cases 1, 2 and 3)"
    verdicts = RB.robot_verdicts(rec, ics)
    assert verdicts[i7] == ("does not hold on `c` (0 of 12 passed); stops holding at `b` (case 3); first rung where no "
                            "run passes: `c`")
    i8 = C.CLAIMS.index(C.defoort_larger_inputs)
    assert verdicts[i8].startswith("cannot be tested on `c`: none of the runs its rule reads completes")
    # the report's own runs (Tables M1-M3) come first when the record has them: no run repeated
    main = {"quick": False, "setup": {"control_dt": 1e-4, "duration": 12.0, "tolerance": 0.01, "T1": 4.0}, "ics": ics,
            "runs": {**rec["runs"]["c"], "1|anftsmc_tuned|diag r=1": _run(settle=5.0)}}
    rows = RB.rung_results(rec, ics, main)
    assert [r["name"] for r, _ in rows] == ["report_step", "a", "b", "c"]
    assert [r["control_dt"] for r, _ in rows] == [1e-4, 1e-3, 1e-3, 1e-3]
    assert RB.stops_at(RB.evaluate(rec, ics, main), i1) == ("does not hold on `report_step` but holds on `a` (cases 1, 2 "
                                                           "and 3), `b` (cases 1, 2 and 3)")
    # a claim that never held says so
    never = lambda case, key, lab: _run(settle=None)  # noqa: E731
    rec, ics = _robot_record({"a": never, "b": never})
    assert RB.stops_at(RB.evaluate(rec, ics), i1) == "held on no rung (`a` included)"
    rec, ics = _robot_record({"a": never, "b": ok})
    assert RB.stops_at(RB.evaluate(rec, ics), i1) == "does not hold on `a` but holds on `b` (cases 1, 2 and 3)"
    assert RB.rung_counts(RB.rung_results(rec, ics)[0][1]) == {"total": 24, "distinct": 24, "completed": 24, "settled": 0,
                                                                "failures": {}}


def test_table_rc_counts_identical_runs_once():
    """A rung whose three cases are one run (no disturbance reaches the plant: the same run_id) counts
    each controller and start once: 24 runs, 8 distinct; one of them failing counts one failure, not three."""
    def same(case, key, lab):
        r = _run(settle=5.0) if lab != "diag r=100" else _run(status="failed", z12=None, growth=None)
        return {**r, "run_id": f"{key}|{lab}"}  # the case is not part of the run

    def apart(case, key, lab):
        return {**same(case, key, lab), "run_id": f"{case}|{key}|{lab}"}

    rec, ics = _robot_record({"none": same, "forces": apart})
    (_, r_none), (_, r_forces) = RB.rung_results(rec, ics)
    assert RB.rung_counts(r_none) == {"total": 24, "distinct": 8, "completed": 6, "settled": 6,
                                      "failures": {"tan(theta) singularity": 2}}
    assert RB.rung_counts(r_forces) == {"total": 24, "distinct": 24, "completed": 18, "settled": 18,
                                        "failures": {"tan(theta) singularity": 6}}
    record = {"robot": rec, "main": {"ics": ics, "setup": {"control_dt": 1e-4}, "runs": {}}}
    text = "\n".join(sections.robot_section(record, RB.evaluate(rec, ics)))
    assert "| 24 (8 distinct) | 6/8 | 6 | 2 tan(theta) singularity |" in text
    assert "| 24 (24 distinct) | 18/24 | 18 | 6 tan(theta) singularity |" in text


def test_the_threshold_table_against_a_hand_computation():
    """Table TH's verdicts: claim 2 with diagonal spreads 1.2 s (case 1), 0.8 s (case 2) and a run that
    never settles (case 3); claim 1 with medians 4.5, 5.4, -; claim 5 with 600 sign changes per second."""
    from ftctrl.report import thresholds as TH

    times = {1: [4.2, 4.5, 4.6, 5.4], 2: [5.0, 5.4, 5.4, 5.8], 3: [5.0, 5.1, 5.2, None]}

    def make(case, key, lab):
        return _run(settle=times[case][LABELS.index(lab)], switches=600.0 if case == 1 else 50.0)

    R = _results(make)
    th = {t.claim: t for t in TH.THRESHOLDS}
    spread = TH.measured(th[2], R)
    assert spread[0] == pytest.approx(1.2) and spread[1] == pytest.approx(0.8) and spread[2] is None
    assert th[2].verdict_at(spread, 0.5) == "does not hold"
    assert th[2].verdict_at(spread, 1.0) == "holds in case 2, not in cases 1 and 3"
    assert C.settling_nearly_constant(R).verdict.split(";")[0] == "holds in case 2, not in cases 1 and 3"
    assert th[2].verdict_at(spread, 1.25) == "holds in cases 1 and 2, not in case 3"
    assert th[2].from_text(spread, TH.details(th[2], R)) == "at no threshold (1 of 12 runs never settle)"
    # claim 3 (worst settling time) over the runs that settle: 5.8 s
    text = th[3].from_text(TH.measured(th[3], R), TH.details(th[3], R))
    assert text == "at no threshold (1 of 12 runs never settle; the others above 5.8 s)"
    dist = TH.measured(th[1], R)  # medians 4.55 and 5.4: distances 0.85 and 0
    assert dist[0] == pytest.approx(0.85) and dist[1] == pytest.approx(0.0) and dist[2] is None
    assert th[1].verdict_at(dist, 0.5) == "holds in case 2, not in cases 1 and 3"
    assert th[1].verdict_at(dist, 1.0) == "holds in cases 1 and 2, not in case 3"
    assert C.settling_about_5_4(R).verdict.split(";")[0] == "holds in cases 1 and 2, not in case 3"
    chatter = TH.measured(th[5], R)
    assert chatter == [600.0, 50.0, 50.0]
    assert th[5].verdict_at(chatter, 100.0) == "holds in cases 2 and 3, not in case 1"
    assert th[5].verdict_at(chatter, 1000.0) == "holds" and th[5].from_text(chatter) == "above 600 1/s"
    # at the rule's own threshold every row gives the claim's verdict (Table C is unchanged)
    for t in TH.THRESHOLDS:
        claim = C.CLAIMS[t.claim - 1](R)
        assert t.verdict_at(TH.measured(t, R), t.used) == claim.verdict.split(";")[0], t.claim
    table = TH.table(R)
    assert "| 2 |" in table and "**1**: holds in case 2, not in cases 1 and 3" in table


def test_the_threshold_table_of_the_sensitivity_settings():
    """Table TH10 from a setting's limited stats: spreads 1.08, 1.25, 1.1 s hold from 1.25 s, not at the rule's 1 s."""
    from ftctrl.report import thresholds as TH

    lim = {1: (4.06, 5.14, 4.7), 2: (4.13, 5.38, 4.8), 3: (4.1, 5.2, 4.73)}
    cases = {str(c): {"limited": {"n": 16, "settled": 16, "failed": 0, "min": lo, "max": hi, "median_settled": med}}
             for c, (lo, hi, med) in lim.items()}
    spread, dist = TH.limited_measures(cases)
    assert spread == pytest.approx([1.08, 1.25, 1.1])
    text = TH.setting_rows({}, [("a = 1", {"cases": cases})])
    assert "| a = 1 | 48 of 48 | 4.06-5.38 |" in text
    assert "**1**: does not hold; 1.25: holds;" in text


# --- the sensitivity study ---------------------------------------------------------------------------


def test_each_gain_alone_over_at_least_a_tenth_to_ten_times():
    ents = S.entries(S.FULL)
    gains_of = [{k for k in e if k.startswith("controller.gains.")} for e in ents]
    map_keys = {f"controller.gains.{g}" for _, g in S.MAP}
    for e, gs in zip(ents, gains_of):
        assert len(gs) <= 1 or gs == map_keys, e  # one gain at a time, but for the two-gain map
    for g in S.GAINS:
        if g.kind == "factor" and g.upper == math.inf:
            vals = [e[f"controller.gains.{g.name}"] for e in ents if e.get("controller.name") == g.controller
                    and set(e) & {f"controller.gains.{g.name}"} and len(e) == 2]
            assert min(vals) <= 0.1 * g.printed * (1 + 1e-12) and max(vals) >= 10 * g.printed * (1 - 1e-12), g.name
    assert {g.controller for g in S.GAINS} == {"anftsmc", "defoort2016"}


def test_the_study_is_one_sweep_batched_by_setting(tmp_path):
    import yaml

    spec = S.sweep_spec(S.QUICK)
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(spec))
    sw = sweep.load(p)
    tasks = sweep.plan(sw, list(sw.runs))
    per_setting = len(S.CASES) * S.QUICK.radii[2] * S.QUICK.directions
    assert len(sw.runs) == len(S.entries(S.QUICK)) * per_setting
    assert len(tasks) == len(S.entries(S.QUICK))  # the three cases and every pose of a setting in one batch
    assert all(len(t) == per_setting for t in tasks)


def _rows(plan, settle_of):
    """Synthetic sweep rows: ``settle_of(entry, case, radius) -> settling time or None``."""
    rows = []
    for e in S.entries(plan):
        for case in S.CASES:
            for r in plan.radius_values():
                for d in range(plan.directions):
                    t = settle_of(e, case, r)
                    rows.append({**e, "disturbance.preset": f"case{case}", "initial.radius": r, "initial.direction": d,
                                 "status": "ok", "settling_time": t, "z12_at_T1": 0.0 if t is not None else 1.0,
                                 "peak_u0": 1.0, "peak_u1": 1.0, "tv_u0": 1.0, "tv_u1": 1.0, "fixed_time_bound": 9.0,
                                 "fixed_time_bound_from_state": 6.0, "d1_bar": 0.5})
    return rows


def test_summary_finds_where_the_paper_is_reproduced():
    plan = S.QUICK  # a in (0.01, 0.1, 1), v_i in (0.03, 0.3, 3), map a x h2 at (0.1, 1) x
    a_key = "controller.gains.a"

    def settle_of(e, case, r):
        if e.get("controller.name") != "anftsmc":
            return None
        a = e.get(a_key, 0.1)
        if a == pytest.approx(1.0) and "controller.gains.h2" not in e:
            return 5.4 + 0.1 * case  # the paper: about 5.4 s from every start
        if a == pytest.approx(0.01):
            return 9.0 if case == 2 else None  # case 2 only, late
        return None

    s = S.summarise(_rows(plan, settle_of), plan, 0.01)
    g = next(x for x in s["gains"] if x["gain"] == "a")
    assert [v["factor"] for v in g["values"]] == [0.1, 1.0, 10.0]
    assert T.ranges_text(g["values"], "c1") == "1 (all)"
    assert T.ranges_text(g["values"], "c3") == "0.01 (case 2); 1 (all)"
    assert T.nearest(g["values"])["value"] == pytest.approx(1.0)
    assert T.reproduces(s) == ["ANFTSMC a = 1"]
    assert "ANFTSMC a = 1" in T.verdict_text(s)
    v = next(x for x in s["gains"] if x["gain"] == "v_i")
    assert T.ranges_text(v["values"], "c10") == "-" and T.nearest(v["values"]) is None
    assert s["map"]["gains"] == ["a", "h2"] and len(s["map"]["cells"]) == len(plan.map_factors)


def test_nobody_reproduces_the_paper_says_so():
    # every setting settles at 5.4 s from r = 0.1 m and never from r = 100 m
    plan = S.Plan(tuple(g for g in S.GAINS if g.name == "a"), (0.1, 1.0, 10.0), (0.1, 1.0), (-1, 2, 2), 1)
    s = S.summarise(_rows(plan, lambda e, case, r: 5.4 if r < 50 else None), plan, 0.01)
    assert T.reproduces(s) == []
    text = T.verdict_text(s)
    assert text.startswith("No single change of a printed gain")
    assert "on the radii up to 10 m the printed gains already meet it" in text
    # and when only a larger a settles on the small radii, that is the nearest change
    s = S.summarise(_rows(plan, lambda e, case, r: 5.4 if r < 50 and e.get("controller.gains.a", 0) > 0.5 else None),
                    plan, 0.01)
    assert "the nearest single changes that do are a = 1 (Table GA10)" in T.verdict_text(s)
