"""ftctrl bench (issue 19): suite files, seeds, scores, statistics, runs, verify, the board.

The runs use a small ideal-plant suite written here (two tasks, three dev seeds, short horizons),
so that every property is checked in seconds; the bundled default suite is checked for its keys."""

import hashlib
import hmac
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as st

from ftctrl import cli, metrics, runner, scenario
from ftctrl.bench import board, scores, seeds, stats, suite
from ftctrl.config import ConfigError
from ftctrl.mathops import wrap

SALT = b"the maintainers' secret salt"


def small_suite(tmp_path: Path, **over) -> Path:
    text = f"""\
name: small
version: "0.1"
commitment: {hashlib.sha256(SALT).hexdigest()}
dev_seeds: [1, 2, 3]
test_episodes: 3
control_dt: 2.0e-3
tasks:
  - name: easy
    why: "a unicycle law settles here"
    base: minimal
    plant: ideal
    set: {{ideal.model: unicycle, disturbance.preset: none}}
    horizon: 15.0
    tolerance: 0.05
    v_max: 1.0
    start: {{radius: [0.5, 1.0], heading: [-0.8, 0.8]}}
  - name: wide
    why: "headings a chained law cannot start from"
    base: minimal
    plant: ideal
    set: {{ideal.model: unicycle, disturbance.preset: none}}
    horizon: 15.0
    tolerance: 0.05
    v_max: 1.0
    start: {{radius: [0.5, 1.0], heading: [2.0, 3.0]}}
"""
    for k, v in over.items():
        text = text.replace(k, v)
    p = tmp_path / "small.yaml"
    p.write_text(text)
    return p


# --- the suite file ---------------------------------------------------------------------------


def test_bundled_default_suite_loads_and_every_task_says_why():
    s = suite.load("default")
    assert len(s.tasks) >= 6 and len({t.tier for t in s.tasks}) >= 4
    assert all(len(t.why) > 40 for t in s.tasks)
    assert any(t.stress for t in s.tasks) and any(t.plant == "ideal" for t in s.tasks)
    m = suite.manifest(s)
    assert m["files"]["suite"]["sha256"] == hashlib.sha256(Path(s.source).read_bytes()).hexdigest()
    assert m["files"]["models"]  # its MuJoCo tasks read the bundled models


@pytest.mark.parametrize("old,new,message", [
    ("dev_seeds: [1, 2, 3]", "dev_seeds: [1, 1]", "dev_seeds: expected a non-empty list of distinct"),
    ("radius: [0.5, 1.0], heading: [-0.8", "radius: [1.0, 0.5], heading: [-0.8", "radius: expected [lo, hi] with 0 < lo <= hi"),
    ("horizon: 15.0\n    tolerance: 0.05\n    v_max: 1.0\n    start: {radius: [0.5, 1.0], heading: [2.0",
     "horizon: 15.0\n    tolerance: 0.05\n    start: {radius: [0.5, 1.0], heading: [2.0", "v_max: expected a speed"),
    ("version: \"0.1\"", "version: \"0.1\"\nbogus: 1", "bogus"),
    ("commitment: ", "commitment: abc #", "commitment: expected 64 lowercase hex digits"),
    ("horizon: 15.0\n    tolerance: 0.05\n    v_max: 1.0\n    start: {radius: [0.5, 1.0], heading: [-0.8",
     "horizon: 1.0e+9\n    tolerance: 0.05\n    v_max: 1.0\n    start: {radius: [0.5, 1.0], heading: [-0.8",
     "tasks.0.horizon: 1e+09 s at control_dt 0.002 is 5e+11 steps"),
])
def test_bad_suite_files_are_one_line_errors_naming_the_key(tmp_path, capsys, old, new, message):
    p = small_suite(tmp_path, **{old: new})
    with pytest.raises(ConfigError, match=message.split(":")[0]) as err:
        suite.load(str(p))
    assert message in str(err.value) and "\n" not in str(err.value) and str(p) in str(err.value)
    assert cli.main(["bench", "run", "aicardi1995", "--suite", str(p), "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()


# --- seeds ------------------------------------------------------------------------------------


def test_test_seeds_are_hmac_sha256_of_the_salt_and_dev_seeds_are_public(tmp_path):
    s = suite.load(str(small_suite(tmp_path)))
    task = s.tasks[0]
    expect = int.from_bytes(hmac.new(SALT, b"0.1|easy|2", hashlib.sha256).digest()[:8], "big")
    assert seeds.seed_of(s, task, "test", 2, SALT) == expect
    assert seeds.seed_of(s, task, "dev", 1) == int.from_bytes(hashlib.sha256(b"0.1|easy|dev|2").digest()[:8], "big")
    a, b = seeds.episode(s, task, "test", 2, SALT), seeds.episode(s, task, "test", 2, SALT)
    assert a == b and 0.5 <= a.r <= 1.0 and -0.8 <= a.theta <= 0.8 and math.isclose(math.hypot(a.x, a.y), a.r)
    assert seeds.episode(s, task, "test", 2, SALT + b"x") != a


def test_test_split_needs_the_salt_that_matches_the_commitment(tmp_path, capsys):
    p = small_suite(tmp_path)
    assert cli.main(["bench", "run", "aicardi1995", "--suite", str(p), "--split", "test", "--out", str(tmp_path / "o")]) == 2
    assert "needs the held-out salt: pass --salt-file" in capsys.readouterr().err
    wrong = tmp_path / "wrong"
    wrong.write_bytes(b"guess\n")
    assert cli.main(["bench", "run", "aicardi1995", "--suite", str(p), "--split", "test", "--salt-file", str(wrong),
                     "--out", str(tmp_path / "o")]) == 2
    assert "does not match the suite's commitment" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


# --- scores and statistics ----------------------------------------------------------------------


def test_tolerance_has_dm_controls_shape():
    assert scores.tolerance(0.5, 0.0, 1.0, 2.0) == 1.0
    assert math.isclose(scores.tolerance(3.0, 0.0, 1.0, 2.0), 0.1)  # value_at_margin at the margin
    assert math.isclose(scores.tolerance(2.0, 0.0, 1.0, 2.0), 0.1 ** 0.25)  # gaussian: 0.1^((d/margin)^2)
    assert scores.tolerance(None, 0, 1, 1) == 0.0 and scores.tolerance(float("nan"), 0, 1, 1) == 0.0


def test_episode_scores_follow_their_definitions(tmp_path):
    s = suite.load(str(small_suite(tmp_path)))
    task, w = s.tasks[0], s.spec.weights
    row = {"status": "ok", "metrics": {"settling_time": 3.0, "final_window_error": 0.001, "energy_body": 1.0,
                                       "tv_body": 1.0}}
    sc = scores.episode_scores(row, r=1.0, v_max=1.0, task=task, weights=w)
    assert sc["success"] == 1.0 and math.isclose(sc["time"], 1.0 / 3.0) and sc["bound"] == 1.0
    assert sc["effort"] == 1.0 and sc["chattering"] == 1.0
    assert math.isclose(sc["composite"], (w.time / 3 + w.bound + w.effort + w.chattering) / (w.time + w.bound + w.effort
                                                                                            + w.chattering))
    slow = scores.episode_scores({**row, "metrics": {**row["metrics"], "settling_time": 12.0}}, 1.0, 1.0, task, w)
    assert math.isclose(slow["time"], 1.0 / 8.0)  # clipped at 8 T_ref
    failed = scores.episode_scores({"status": "failed", "metrics": {}}, 1.0, 1.0, task, w)
    assert failed["composite"] == 0.0 and failed["success"] == 0.0


def test_wilson_interval_matches_the_closed_form():
    k, n, z = 7, 10, st.norm.ppf(0.975)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    lo, hi = stats.wilson(k, n)
    assert math.isclose(lo, centre - half, rel_tol=1e-9) and math.isclose(hi, centre + half, rel_tol=1e-9)


def test_stratified_bootstrap_resamples_within_tasks():
    # task a is all 0, task b all 1: resampling within tasks keeps the mean of task means at 0.5 exactly,
    # while pooling the episodes would not
    lo, hi = stats.stratified_ci([np.zeros(5), np.ones(3)], stats._mean_of_task_means)
    assert lo == hi == 0.5
    lo, hi = stats.stratified_ci([np.array([0.0, 1.0, 0.0, 1.0]), np.array([0.5, 0.5, 0.5, 0.5])], stats._mean_of_task_means)
    assert 0.25 <= lo < 0.5 < hi <= 0.75


def test_paired_comparison_of_a_controller_with_itself_is_exactly_zero():
    a = {"t1": [0.1, 0.5, 0.9], "t2": [0.0, 0.3]}
    p = stats.paired(a, a)
    assert p["mean_difference"] == 0.0 and p["mean_difference_ci"] == [0.0, 0.0] and p["p_a_better"] == 0.5
    assert all(v["wilcoxon_p"] == 1.0 for v in p["tasks"].values())
    b = {"t1": [0.0, 0.2, 0.4], "t2": [0.0, 0.1]}
    q = stats.paired(a, b)
    assert q["mean_difference"] > 0 and q["p_a_better"] > 0.5
    assert math.isclose(q["tasks"]["t1"]["wilcoxon_p"], st.wilcoxon([0.1, 0.3, 0.5]).pvalue)


# --- metrics the scores read --------------------------------------------------------------------


def test_body_inputs_and_final_window_against_the_trajectory():
    scn = scenario.load("scenarios/baseline_aicardi1995.yaml", ["duration=4", "control_dt=1e-3"])
    (r,) = runner.run(scn)
    tr = r.trajectory
    v, w = tr.columns["v_cmd"], tr.columns["omega_cmd"]
    dt = scn.control_dt
    assert math.isclose(r.metrics["energy_body"], float(np.sum(v * v + w * w) * dt), rel_tol=1e-9)
    tv = (np.abs(np.diff(v)).sum() + np.abs(np.diff(w)).sum()) / (len(v) * dt)
    assert math.isclose(r.metrics["tv_body"], float(tv), rel_tol=1e-9)
    k = len(tr.columns["x"]) - int(round(metrics.FINAL_WINDOW_S / dt))
    c = tr.columns
    e = np.maximum(np.maximum(np.abs(c["x"][k:]), np.abs(c["y"][k:])), np.abs(wrap(c["theta"][k:])))
    f = tr.final
    fe = max(abs(f["x"]), abs(f["y"]), abs(float(wrap(f["theta"]))))
    assert math.isclose(r.metrics["final_window_error"], max(float(e.max()), fe), rel_tol=1e-12)


def test_chained_body_inputs_go_through_eq_8():
    scn = scenario.load("scenarios/minimal.yaml", ["duration=1", "control_dt=1e-3"])
    (r,) = runner.run(scn)
    tr = r.trajectory
    q = 1 + tr.columns["z2"] ** 2
    v, w = tr.columns["u0"] * np.sqrt(q), tr.columns["u1"] / q
    assert math.isclose(r.metrics["energy_body"], float(np.sum(v * v + w * w) * scn.control_dt), rel_tol=1e-9)


# --- runs, resume, verify, test split, board -----------------------------------------------------


@pytest.fixture(scope="module")
def small_results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bench")
    p = small_suite(tmp)
    outs = {}
    for ctrl in ("aicardi1995/robotarium", "anftsmc/tuned"):
        out = tmp / ctrl.replace("/", "-")
        assert cli.main(["bench", "run", ctrl, "--suite", str(p), "--out", str(out), "-q"]) == 0
        outs[ctrl] = out
    return tmp, p, outs


def test_bench_run_scores_every_episode_and_fails_chained_laws_outside_their_domain(small_results):
    tmp, p, outs = small_results
    doc = json.loads((outs["anftsmc/tuned"] / "bench.json").read_text())
    assert [e["task"] for e in doc["episodes"]].count("easy") == 3
    wide = [e for e in doc["episodes"] if e["task"] == "wide"]
    assert all(e["status"] == "failed" and "domain" in e["failure"] and e["composite"] == 0.0 for e in wide)
    for e in doc["episodes"]:
        assert all(0.0 <= e[k] <= 1.0 for k in scores.SCORES)
    assert doc["provenance"]["manifest"]["files"]["suite"]["sha256"] == hashlib.sha256(p.read_bytes()).hexdigest()
    assert doc["provenance"]["versions"]["mujoco"] and "commit" in doc["provenance"]
    t = doc["tasks"]["easy"]
    assert t["success_ci"] == list(stats.wilson(t["successes"], 3))
    import pyarrow.parquet as pq

    tab = pq.read_table(outs["anftsmc/tuned"] / "episodes.parquet")
    assert tab.num_rows == 6 and tab.column("composite").to_pylist() == [e["composite"] for e in doc["episodes"]]


def test_bench_run_resumes_and_verify_is_bit_for_bit(small_results, capsys):
    tmp, p, outs = small_results
    out = outs["aicardi1995/robotarium"]
    before = (out / "bench.json").read_bytes()
    assert cli.main(["bench", "run", "aicardi1995/robotarium", "--suite", str(p), "--out", str(out), "-q"]) == 0
    after = json.loads((out / "bench.json").read_text())
    assert after["episodes"] == json.loads(before)["episodes"]  # resumed: the same episodes, not re-run
    capsys.readouterr()
    assert cli.main(["bench", "verify", str(out), "--tasks", "2"]) == 0
    assert "bit for bit identical" in capsys.readouterr().out
    tampered = json.loads(before)
    tampered["episodes"][0]["settling_time"] = (tampered["episodes"][0]["settling_time"] or 1.0) + 1e-12
    f = tmp / "tampered.json"
    f.write_text(json.dumps(tampered))
    assert cli.main(["bench", "verify", str(f)]) == 1
    assert "differs in settling_time" in capsys.readouterr().out


def test_test_split_prints_and_keeps_no_per_episode_state(tmp_path, capsys):
    p = small_suite(tmp_path)
    salt = tmp_path / "salt"
    salt.write_bytes(SALT + b"\n")
    out = tmp_path / "t"
    assert cli.main(["bench", "run", "aicardi1995/robotarium", "--suite", str(p), "--split", "test", "--salt-file",
                     str(salt), "--out", str(out), "-q"]) == 0
    printed = capsys.readouterr().out
    doc = json.loads((out / "bench.json").read_text())
    assert doc["provenance"]["seed_commitment"] == hashlib.sha256(SALT).hexdigest()
    s = suite.load(str(p))
    ep = seeds.episode(s, s.tasks[0], "test", 0, SALT)
    text = (out / "bench.json").read_text() + printed
    assert not any(k in e for e in doc["episodes"] for k in ("x0", "y0", "theta0", "r", "drawn"))
    assert f"{ep.x:.6f}"[:7] not in text and not (out / "work").exists()
    assert sorted(q.name for q in out.iterdir() if not q.name.startswith(".")) == ["bench.json", "episodes.parquet"]


def test_board_ranks_compares_and_refuses_other_suites(small_results, tmp_path, capsys):
    tmp, p, outs = small_results
    bd = tmp_path / "board"
    assert cli.main(["bench", "board", *map(str, outs.values()), "--out", str(bd)]) == 0
    rec = json.loads((bd / "board.json").read_text())
    means = [e["aggregate"]["mean"] for e in rec["entries"]]
    assert means == sorted(means, reverse=True)
    other = next(e for e in rec["entries"] if e["entry"] == "anftsmc/tuned")
    assert other["against"] == "aicardi1995/robotarium"
    a, b = board.read(outs["anftsmc/tuned"]), board.read(outs["aicardi1995/robotarium"])
    assert other["paired"] == stats.paired(board.composites(a), board.composites(b))
    assert {"intervals.png", "profiles.png", "success.png"} <= {q.name for q in (bd / "figures").iterdir()}
    md = (bd / "board.md").read_text()
    assert "`anftsmc/tuned`" in md and "Paired against the best baseline" in md
    p2 = small_suite(tmp_path, **{'version: "0.1"': 'version: "0.2"'})
    out2 = tmp_path / "v2"
    assert cli.main(["bench", "run", "aicardi1995/robotarium", "--suite", str(p2), "--out", str(out2), "-q"]) == 0
    capsys.readouterr()
    assert cli.main(["bench", "board", str(outs["anftsmc/tuned"]), str(out2), "--out", str(tmp_path / "b2")]) == 2
    assert "was run on another suite" in capsys.readouterr().err


# --- --rerun save: the worst episodes of each task, recorded ----------------------------------------


def _rrd_states(path):
    """(t [s], (x, y, theta) rows) of a recording's ``states`` series and its metrics document."""
    from test_recording import read, series

    data = read(path)
    (plant,) = [e.rsplit("/", 1)[1] for e in data if e.startswith("/series/states/")]
    t, v = series(data, f"/series/states/{plant}")
    return t, v, data["/docs/metrics"]["TextDocument:text"][-1][1][0]


def test_rerun_save_records_the_k_worst_episodes_of_each_task(tmp_path, capsys):
    from ftctrl.tables import fmt

    p = small_suite(tmp_path, **{"dev_seeds: [1, 2, 3]": "dev_seeds: [1, 2, 3, 4]"})
    p.write_text(p.read_text() + """\
  - name: robot
    why: "the small robot, short: batched in the sweep, re-run alone for the recording"
    base: tb3_minimal
    plant: mujoco
    set: {disturbance.preset: none, mujoco.disturbance_mapping: none}
    horizon: 1.5
    tolerance: 0.02
    start: {radius: [0.2, 0.4], heading: [-0.5, 0.5]}
""")
    out = tmp_path / "o"
    assert cli.main(["bench", "run", "anftsmc/tuned", "--suite", str(p), "--out", str(out), "-q", "--rerun", "save",
                     "--rerun-worst", "2"]) == 0
    printed = capsys.readouterr().out
    doc = json.loads((out / "bench.json").read_text())
    recs = doc["recordings"]
    for task in ("easy", "robot"):  # the 2 lowest composites, ties in seed order
        eps = [e for e in doc["episodes"] if e["task"] == task]
        want = sorted(eps, key=lambda e: (e["composite"], e["index"]))[:2]
        assert [(r["index"], r["composite"]) for r in recs if r["task"] == task] == [(e["index"], e["composite"]) for e in want]
        assert max(e["composite"] for e in want) <= min(e["composite"] for e in eps if e not in want)
    assert not any(r["task"] == "wide" for r in recs)  # outside the domain: never run, nothing to record
    assert "wrote 4 rerun recordings" in printed
    marker = json.loads((out / ".ftctrl-output.json").read_text())
    for r in recs:
        f = out / r["file"]
        assert r["file"] == f"rerun/{r['task']}/seed-{doc['provenance']['dev_seeds'][r['index']]}.rrd"
        assert marker["files"][r["file"]]["sha256"] == hashlib.sha256(f.read_bytes()).hexdigest()
        ep = next(e for e in doc["episodes"] if (e["task"], e["index"]) == (r["task"], r["index"]))
        sweep_rec = next(json.loads(q.read_text()) for q in (out / "work" / r["task"] / "out" / "runs").glob("*.json")
                         if json.loads(q.read_text())["index"] == r["index"])
        final = sweep_rec["rows"][0]["final"]
        # the recorded run ends where the scored episode ended, exactly: on the ideal plant (run alone
        # in both) and on MuJoCo, whose episodes were batched (one arithmetic on every path:
        # tests/test_batch_exact.py)
        assert all(r["final"][k] == final[k] for k in ("x", "y", "theta"))
        assert r["status"] == ep["status"] == sweep_rec["rows"][0]["status"]
        t, v, metrics_md = _rrd_states(f)
        assert t[0] == 0.0 and v[0].tolist() == [ep["x0"], ep["y0"], ep["theta0"]]  # this episode's start
        assert f"| {fmt(final['x'])} | {fmt(final['y'])} | {fmt(final['theta'])} |" in metrics_md  # its end


def test_rerun_save_is_refused_on_the_test_split_and_rerun_worst_needs_it(tmp_path, capsys):
    p = small_suite(tmp_path)
    salt = tmp_path / "salt"
    salt.write_bytes(SALT)
    out = tmp_path / "t"
    assert cli.main(["bench", "run", "aicardi1995/robotarium", "--suite", str(p), "--split", "test", "--salt-file",
                     str(salt), "--out", str(out), "--rerun", "save"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "held-out" in err and not out.exists()
    assert cli.main(["bench", "run", "aicardi1995/robotarium", "--suite", str(p), "--out", str(out),
                     "--rerun-worst", "3"]) == 2
    assert "--rerun-worst: needs --rerun save" in capsys.readouterr().err and not out.exists()


def test_limit_runs_the_first_n_dev_seeds_and_partial_results_are_not_ranked_against_full(small_results, tmp_path,
                                                                                           capsys):
    tmp, p, outs = small_results
    out = tmp_path / "quick"
    assert cli.main(["bench", "run", "aicardi1995/robotarium", "--suite", str(p), "--out", str(out), "-q",
                     "--limit", "2"]) == 0
    assert "partial: the first 2 dev seeds" in capsys.readouterr().out
    quick = json.loads((out / "bench.json").read_text())
    full = json.loads((outs["aicardi1995/robotarium"] / "bench.json").read_text())
    assert quick["limit"] == 2 and full["limit"] is None
    assert [(e["task"], e["index"]) for e in quick["episodes"]] == [(t, i) for t in ("easy", "wide") for i in (0, 1)]
    # the same episodes as the full run's first two, score for score
    assert quick["episodes"] == [e for e in full["episodes"] if e["index"] < 2]
    assert quick["tasks"]["easy"]["episodes"] == 2
    for cmd in (["bench", "compare", str(out), str(outs["anftsmc/tuned"])],
                ["bench", "board", str(outs["anftsmc/tuned"]), str(out), "--out", str(tmp_path / "b")]):
        assert cli.main(cmd) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "partial" in err and "--limit 2" in err
    assert not (tmp_path / "b").exists()
    # two partial results on the same seeds compare; verify re-runs the partial episodes alone
    out2 = tmp_path / "quick2"
    assert cli.main(["bench", "run", "anftsmc/tuned", "--suite", str(p), "--out", str(out2), "-q", "--limit", "2"]) == 0
    assert cli.main(["bench", "compare", str(out), str(out2)]) == 0
    # and make a board that says it is partial, at its top (a full board does not)
    assert cli.main(["bench", "board", str(out), str(out2), "--out", str(tmp_path / "pb")]) == 0
    md = (tmp_path / "pb" / "board.md").read_text()
    assert "**Partial results** (`--limit 2`: the first 2 dev seeds of each task" in md.split("\n|", 1)[0]
    assert json.loads((tmp_path / "pb" / "board.json").read_text())["limit"] == 2
    assert cli.main(["bench", "board", str(outs["anftsmc/tuned"]), str(outs["aicardi1995/robotarium"]), "--out",
                     str(tmp_path / "fb")]) == 0
    assert "Partial" not in (tmp_path / "fb" / "board.md").read_text()
    assert cli.main(["bench", "verify", str(out)]) == 0
    assert "2 episodes of easy re-run, bit for bit identical" in capsys.readouterr().out
    # --limit at or above the number of dev seeds is a full run; the test split refuses it
    assert cli.main(["bench", "run", "aicardi1995/robotarium", "--suite", str(p), "--out", str(tmp_path / "f"), "-q",
                     "--limit", "3"]) == 0
    assert json.loads((tmp_path / "f" / "bench.json").read_text())["limit"] is None
    salt = tmp_path / "salt"
    salt.write_bytes(SALT)
    assert cli.main(["bench", "run", "aicardi1995/robotarium", "--suite", str(p), "--split", "test", "--salt-file",
                     str(salt), "--out", str(tmp_path / "t"), "--limit", "1"]) == 2
    assert "--limit: is a quick check on the dev split" in capsys.readouterr().err


def test_board_shows_test_results_beside_their_dev_entries(small_results, tmp_path, capsys):
    """A held-out result sits beside its dev entry (ranking unchanged, dev - test shown); a test
    result of an entry without a dev result is refused; compare still needs one split."""
    tmp, p, outs = small_results
    salt = tmp_path / "salt"
    salt.write_bytes(SALT)
    test_out = tmp_path / "robotarium-test"
    assert cli.main(["bench", "run", "aicardi1995/robotarium", "--suite", str(p), "--split", "test", "--salt-file",
                     str(salt), "--out", str(test_out), "-q"]) == 0
    bd = tmp_path / "board"
    assert cli.main(["bench", "board", *map(str, outs.values()), str(test_out), "--out", str(bd)]) == 0
    rec = json.loads((bd / "board.json").read_text())
    assert rec["split"] == "dev" and len(rec["entries"]) == 2
    e = next(e for e in rec["entries"] if e["entry"] == "aicardi1995/robotarium")
    t = json.loads((test_out / "bench.json").read_text())
    assert e["test"]["aggregate"]["mean"] == t["aggregate"]["mean"]
    assert e["test"]["tasks"]["easy"]["successes"] == t["tasks"]["easy"]["successes"]
    assert "test" not in next(x for x in rec["entries"] if x["entry"] == "anftsmc/tuned")
    md = (bd / "board.md").read_text()
    gap = f"| {e['aggregate']['mean'] - t['aggregate']['mean']:+.3f} |"  # the dev - test column
    assert "Dev against held-out test seeds" in md
    assert any(line.startswith("| `aicardi1995/robotarium` | ") and gap in line for line in md.splitlines())
    capsys.readouterr()
    lone = tmp_path / "tuned-test"
    assert cli.main(["bench", "run", "anftsmc/tuned", "--suite", str(p), "--split", "test", "--salt-file", str(salt),
                     "--out", str(lone), "-q"]) == 0
    capsys.readouterr()
    assert cli.main(["bench", "board", str(outs["aicardi1995/robotarium"]), str(lone), "--out", str(tmp_path / "b3")]) == 2
    assert "has no dev result on the board" in capsys.readouterr().err
    assert cli.main(["bench", "compare", str(outs["aicardi1995/robotarium"]), str(test_out)]) == 2
