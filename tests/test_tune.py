"""ftctrl tune (issue 21, section 2): a tiny study on a two-task ideal suite (two dev seeds, 8 s at
5 ms), so that resuming, the seeded sampler, the written preset and bad input are checked in seconds."""

import csv
import json
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")

from tune_suite import SUITE  # noqa: E402

from ftctrl import cli, controllers, plugins  # noqa: E402
from ftctrl import tune as tune_mod  # noqa: E402


def _study(out: Path):
    return optuna.load_study(study_name=tune_mod.STUDY_NAME, storage=tune_mod.storage(out / tune_mod.DB))


def _tune(suite, out, trials, *extra):
    return cli.main(["tune", "posq", "--suite", str(suite), "--tasks", "near,far", "--gains", "K_v,K_alpha",
                     "--trials", str(trials), "--out", str(out), "-q", *extra])


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    d = tmp_path_factory.mktemp("tune")
    suite = d / "tiny.yaml"
    suite.write_text(SUITE)
    a = d / "a"
    assert _tune(suite, a, 2, "--preset-name", "tune_test_a") == 0
    first = [dict(t.params) for t in _study(a).trials]
    assert _tune(suite, a, 1, "--preset-name", "tune_test_a") == 0  # resumes
    b = d / "b"
    assert _tune(suite, b, 1, "--preset-name", "tune_test_a") == 0  # a fresh study, the same seed
    c = d / "c"
    assert _tune(suite, c, 1, "--seed", "7", "--preset-name", "tune_test_a") == 0
    return {"suite": suite, "a": a, "b": b, "c": c, "first": first}


def test_a_rerun_adds_trials_to_the_same_study(tiny):
    a = tiny["a"]
    st = tune_mod.storage(a / tune_mod.DB)
    assert optuna.get_all_study_names(st) == [tune_mod.STUDY_NAME]  # one study, not a second one
    trials = _study(a).trials
    assert [t.number for t in trials] == [0, 1, 2]
    assert [dict(t.params) for t in trials[:2]] == tiny["first"]  # the first session's trials are kept as they were
    assert trials[2].params != trials[0].params  # the resumed sampler draws a new point, not trial 0 again
    doc = json.loads((a / "tune.json").read_text())
    assert doc["trials"]["total"] == 3 and doc["trials"]["this_session"] == 1
    rows = list(csv.DictReader((a / "history.csv").open()))
    assert [int(r["number"]) for r in rows] == [0, 1, 2]
    assert (a / "tune.png").stat().st_size > 10_000


def test_the_seeded_sampler_repeats_its_first_trial(tiny):
    a0 = _study(tiny["a"]).trials[0]
    b0 = _study(tiny["b"]).trials[0]
    c0 = _study(tiny["c"]).trials[0]
    assert b0.params == a0.params and b0.value == a0.value  # same seed: same proposal, same score
    assert c0.params != a0.params  # another seed: another proposal
    k_v = next(t for t in controllers.get("posq").tunable if t.name == "K_v")
    assert k_v.low <= a0.params["K_v"] <= k_v.high


def test_the_objective_is_the_mean_of_the_task_means(tiny):
    t = _study(tiny["a"]).best_trial
    per_task = [t.user_attrs["composite:near"], t.user_attrs["composite:far"]]
    assert per_task[0] != per_task[1]
    assert t.value == pytest.approx(sum(per_task) / 2, rel=1e-12)


def test_the_written_preset_reproduces_the_best_score_in_bench_run(tiny, tmp_path, capsys):
    a = tiny["a"]
    doc = json.loads((a / "tune.json").read_text())
    try:
        out = tmp_path / "bench"
        assert cli.main(["bench", "run", "posq/tune_test_a", "--suite", str(tiny["suite"]), "--out", str(out), "-q",
                         "--plugin", str(a / "best_preset.py")]) == 0
        bench = json.loads((out / "bench.json").read_text())
    finally:
        controllers.get("posq").presets.pop("tune_test_a", None)
        plugins._loaded.pop(plugins.normalize(str(a / "best_preset.py")), None)
        plugins._info.pop(plugins.normalize(str(a / "best_preset.py")), None)
    # the suite's stress task is not scored: bench's aggregate is over near and far, as the study's
    assert bench["aggregate"]["mean"] == pytest.approx(doc["best"]["value"], rel=1e-12)
    for task in ("near", "far"):
        assert bench["tasks"][task]["composite_mean"] == pytest.approx(doc["best"]["tasks"][task]["composite_mean"],
                                                                       rel=1e-12)
    g = doc["best"]["gains"]
    assert set(g) == {"K_v", "K_alpha"}
    assert "K_v: " + repr(g["K_v"]) in (a / "best.yaml").read_text()


def test_a_rerun_that_tunes_something_else_is_refused(tiny, capsys):
    n = len(_study(tiny["a"]).trials)
    assert cli.main(["tune", "posq", "--suite", str(tiny["suite"]), "--tasks", "near,far", "--gains", "K_v",
                     "--trials", "1", "--out", str(tiny["a"]), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert "holds a study of another gains" in err and "\n" not in err
    assert len(_study(tiny["a"]).trials) == n


@pytest.mark.parametrize("args, message", [
    (["nosuch"], "CONTROLLER"),
    (["defoort2016"], "declares no tunable gains"),
    (["posq", "--gains", "K_rho,gamma"], "--gains"),
    (["posq", "--tasks", "near,nosuch"], "--tasks"),
    (["posq", "--tasks", "shove"], "is a stress task"),
    (["posq", "--trials", "0"], "--trials"),
    (["posq/robot", "--start-at-preset"], "is scaled from the robot"),
    (["anftsmc/paper", "--gains", "a,boundary_layer", "--start-at-preset"], "boundary_layer = 0.0, outside its range"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, args, message):
    suite = tmp_path / "tiny.yaml"
    suite.write_text(SUITE)
    out = tmp_path / "out"
    argv = ["tune", *args[:1], "--suite", str(suite), "--out", str(out), *args[1:]]
    if "--trials" not in argv:
        argv += ["--trials", "1"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and message in err and "\n" not in err
    assert not out.exists()


RECORD = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "tune_anftsmc_robot"


def test_the_committed_bench_tuned_preset_is_the_study_s_best_trial():
    """anftsmc/bench_tuned is the robot study's best trial over physics (the gains not searched),
    gain for gain; the study started at the previous study's best (suite-1.0/), and each record
    agrees with its own history."""
    import dataclasses

    doc = json.loads((RECORD / "tune.json").read_text())
    old = json.loads((RECORD / "suite-1.0" / "tune.json").read_text())
    cls = controllers.get("anftsmc")
    assert doc["controller"] == old["controller"] == "anftsmc"
    assert doc["preset"] == "bench_tuned" and old["preset"] == "physics" and doc["gains"] == old["gains"]
    assert cls.presets["bench_tuned"] == dataclasses.replace(cls.presets["physics"], **doc["best"]["gains"])
    for rec, d in ((RECORD, doc), (RECORD / "suite-1.0", old)):
        rows = list(csv.DictReader((rec / "history.csv").open()))
        done = [r for r in rows if r["state"] == "COMPLETE"]
        assert len(done) == d["trials"]["complete"]
        best = max(done, key=lambda r: float(r["value"]))
        assert int(best["number"]) == d["best"]["number"] and float(best["value"]) == d["best"]["value"]
        assert d["best"]["value"] == pytest.approx(sum(v["composite_mean"] for v in d["best"]["tasks"].values())
                                                   / len(d["tasks"]), rel=1e-12)
    first = list(csv.DictReader((RECORD / "history.csv").open()))[0]  # --start-at-preset: the previous best
    assert all(float(first[g]) == old["best"]["gains"][g] for g in doc["gains"])
    old_first = list(csv.DictReader((RECORD / "suite-1.0" / "history.csv").open()))[0]
    assert all(float(old_first[g]) == getattr(cls.presets["physics"], g) for g in old["gains"])


def test_docs_quote_the_study_and_the_scores_as_recorded():

    root = RECORD.parents[2]
    text = (root / "docs" / "tune.md").read_text()
    doc = json.loads((RECORD / "tune.json").read_text())
    rows = list(csv.DictReader((RECORD / "history.csv").open()))
    assert f"dev score on the two tasks {doc['best']['value']:.3f}" in text
    assert f"against {float(rows[0]['value']):.3f} for the previous `bench_tuned` (trial 0" in text
    assert f"{doc['trials']['complete']} complete trials" in text
    import benchmark_script

    mod = benchmark_script.load("tune_robot")
    scores = json.loads(mod.OUT.read_text())
    assert mod.table(scores) in text
