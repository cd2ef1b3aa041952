"""``ftctrl tune CONTROLLER[/PRESET]``: search a controller's declared gains on a suite's dev split.

The search space is what the controller declares next to its presets (``Controller.tunable``, one
:class:`~ftctrl.controllers.base.Tunable` per gain: range, log or linear scale, float or int); the
gains not searched keep the preset's values. The objective, maximised, is the suite's aggregate
score restricted to the chosen tasks: the mean over those tasks of each task's mean composite on
the **dev** seeds, exactly the ``mean`` of :func:`ftctrl.bench.run.summarize` (``ftctrl bench run``
on a suite of those tasks prints the same number). Each task is run through
:func:`ftctrl.bench.run.run_tasks` (the sweep machinery: batching, workers), never through a second
runner; the test split is never touched.

Optuna does the search:

- sampler: ``TPESampler(seed=seed + trials already in the study, multivariate=True)``, so a fresh
  study with the same ``--seed`` proposes the same trials, and a resumed one draws new points
  instead of repeating its first ones (a seeded sampler restarts its random stream);
- pruning: after each task the running mean is reported (``trial.report(mean so far, task index)``)
  and ``MedianPruner(n_startup_trials=5)`` stops a trial whose running mean is below the median
  of earlier trials at the same task (the tasks run in the order given; never after the last one,
  so with one task nothing is pruned);
- storage: an SQLite file ``DIR/study.db`` (``optuna.storages.RDBStorage``, SQLAlchemy), with a
  heartbeat so that a trial left RUNNING by a killed process is marked failed and retried once
  (``RetryFailedTrialCallback``). A rerun with the same ``--out`` resumes the study: ``--trials N``
  adds N trials to it. ``--workers N`` runs N processes on the one study (each its own sampler
  seed, ``seed + k``; with several workers the proposals depend on timing and are not
  reproducible). The study records what it tunes (controller, preset, gains, suite manifest,
  tasks); a rerun that asks for something else is refused. ``--start-at-preset`` makes a fresh
  study's first trial the preset's own values (``study.enqueue_trial``), so the best found on dev
  is never below the preset's. Ctrl-C stops the study within one control step of the batch in
  flight (:mod:`ftctrl.tune_stop`): the trial in flight is recorded as failed, the files are
  written from the complete trials, one line says so (exit 130), and a rerun resumes.

Written through :mod:`ftctrl.outputs` (kind ``tune``): ``best.yaml`` (the best trial's gains as a
scenario fragment, and the ``--set`` line for ``ftctrl run``), ``best_preset.py`` (a plug-in that
adds them as a preset: ``ftctrl bench run NAME/PRESET --plugin DIR/best_preset.py``),
``history.csv`` (one row per trial: state, value, per-task scores, gains), ``tune.png`` (score per
trial, and the gains' importances from ``optuna.importance.get_param_importances``, PED-ANOVA) and
``tune.json`` (the summary, written last).
"""

from __future__ import annotations

import csv
import io
import json
import math
import shutil
import signal
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from . import outputs, tune_stop
from .config import ConfigError
from .tune_stop import EXIT_INTERRUPTED, STOP, TuneInterrupted, interrupted_line, quiet_interrupted_trials, stop_workers

STUDY_NAME = "ftctrl-tune"
DB = "study.db"
DB_FILES = (DB, f"{DB}-journal")
FILES = ("best.yaml", "best_preset.py", "history.csv", "tune.png", "tune.json")
PRUNER_STARTUP = 5  # complete trials before the median pruner may stop one
HEARTBEAT_S = 30
FORMAT = 1


@dataclass(frozen=True)
class TuneSpec:
    """What a study tunes (checked by :func:`spec_from_args` before anything is written)."""

    controller: str  # registered name
    preset: str  # the base preset: gains not searched keep its values
    gains: tuple  # the Tunable declarations searched
    suite: object  # ftctrl.bench.suite.Suite
    tasks: tuple[str, ...]  # in the order they run (pruning looks at the running mean)
    trials: int  # trials to add in this invocation
    workers: int = 1
    seed: int = 0
    preset_name: str = "tune_best"  # the preset name best_preset.py registers
    start_at_preset: bool = False  # a fresh study's first trial: the preset's own values of the searched gains

    def identity(self) -> dict:
        """What a resumed study must share with the one in the storage."""
        from .bench.suite import manifest

        return {"controller": self.controller, "preset": self.preset, "gains": [g.name for g in self.gains],
                "ranges": {g.name: [g.low, g.high, "log" if g.log else "linear", "int" if g.integer else "float"]
                           for g in self.gains},
                "suite": self.suite.name, "manifest_sha256": manifest(self.suite)["sha256"], "tasks": list(self.tasks)}


def spec_from_args(controller: str, suite_arg: str | None, tasks: str | None, trials: int, workers: int = 1,
                   seed: int = 0, gains: str | None = None, preset_name: str = "tune_best",
                   start_at_preset: bool = False) -> TuneSpec:
    """Check the command line (one-line :class:`ConfigError` for each bad input)."""
    from . import controllers
    from .bench import run as bench_run
    from .bench import suite as suite_mod
    from .scenario import check_name

    if trials < 1:
        raise ConfigError("--trials", "an integer >= 1", trials, source="command line")
    if workers < 1:
        raise ConfigError("--workers", "an integer >= 1", workers, source="command line")
    ctrl = bench_run.controller_spec(controller)
    cls = controllers.get(ctrl["name"])
    if not cls.tunable:
        raise ConfigError("CONTROLLER", f"!{ctrl['name']} declares no tunable gains (Controller.tunable)",
                          source="command line")
    declared = {t.name: t for t in cls.tunable}
    if gains:
        names = [g.strip() for g in gains.split(",") if g.strip()]
        for n in names:
            if n not in declared:
                raise ConfigError("--gains", f"gains {ctrl['name']} declares: " + ", ".join(declared), n,
                                  source="command line")
        if len(set(names)) != len(names):
            raise ConfigError("--gains", "distinct gain names", gains, source="command line")
        chosen = tuple(declared[n] for n in names)
    else:
        chosen = tuple(cls.tunable)
    if start_at_preset:
        from .controllers import RobotScaled

        base = cls.presets[ctrl["preset"]]
        if isinstance(base, RobotScaled):
            raise ConfigError("--start-at-preset", f"!{ctrl['name']}/{ctrl['preset']} is scaled from the robot: it has "
                              "no single value to start at", source="command line")
        for g in chosen:
            if not g.contains(getattr(base, g.name)):
                raise ConfigError("--start-at-preset", f"!{ctrl['name']}/{ctrl['preset']} has {g.name} = "
                                  f"{getattr(base, g.name)!r}, outside its range [{g.low:g}, {g.high:g}]",
                                  source="command line")
    try:
        check_name(preset_name, "--preset-name")
    except ConfigError as err:
        raise err.with_source("command line") from None
    s = suite_mod.load(suite_arg)
    by_name = {t.name: t for t in s.tasks}
    scored = [t.name for t in s.tasks if not t.stress]
    names = [t.strip() for t in (tasks or "").split(",") if t.strip()] or scored
    for n in names:
        if n not in by_name:
            raise ConfigError("--tasks", f"tasks of suite {s.name}: " + ", ".join(by_name), n, source="command line")
        if by_name[n].stress:
            raise ConfigError("--tasks", f"!{n} is a stress task, left out of the suite's aggregate; choose scored "
                              "tasks: " + ", ".join(scored), source="command line")
    if len(set(names)) != len(names):
        raise ConfigError("--tasks", "distinct task names", tasks, source="command line")
    return TuneSpec(ctrl["name"], ctrl["preset"], chosen, s, tuple(names), trials, workers, seed, preset_name,
                    start_at_preset)


# --- the objective ---------------------------------------------------------------------------------

def suggest(trial, gains) -> dict:
    """The trial's gains: ``suggest_int`` / ``suggest_float(log=...)`` per declaration."""
    out = {}
    for g in gains:
        if g.integer:
            out[g.name] = trial.suggest_int(g.name, int(g.low), int(g.high), log=g.log)
        else:
            out[g.name] = trial.suggest_float(g.name, g.low, g.high, log=g.log)
    return out


def evaluate(spec: TuneSpec, gains: dict, report=None, plugins: tuple[str, ...] = ()) -> tuple[float, dict]:
    """Score ``gains`` (over the preset) on the dev split of ``spec.tasks``, task by task; returns
    (the mean of the task means of the composite, task -> that task's summary). ``report(step,
    running_mean, task, summary)`` is called after each task (it may raise ``optuna.TrialPruned``)."""
    from .bench import run as bench_run

    ctrl = {"name": spec.controller, "preset": spec.preset, "gains": dict(gains)}
    per_task: dict[str, dict] = {}
    work = Path(tempfile.mkdtemp(prefix="ftctrl-tune-"))  # the sweeps' scratch: outside DIR, removed
    try:
        for step, task in enumerate(spec.tasks):
            with STOP.simulations():  # where Ctrl-C may cut a trial short (ftctrl.tune_stop)
                records = bench_run.run_tasks(spec.suite, ctrl, "dev", None, work / f"{step}", 1, plugins=plugins,
                                              tasks=[task])
            per_task[task] = bench_run.summarize(spec.suite, records)["tasks"][task]
            running = sum(v["composite_mean"] for v in per_task.values()) / len(per_task)
            if report is not None:
                report(step, running, task, per_task[task])
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return sum(v["composite_mean"] for v in per_task.values()) / len(per_task), per_task


def _objective(spec: TuneSpec, plugins: tuple[str, ...]):
    import optuna

    def objective(trial):
        gains = suggest(trial, spec.gains)

        def report(step, running, task, summary):
            trial.set_user_attr(f"composite:{task}", summary["composite_mean"])
            trial.set_user_attr(f"success:{task}", summary["success_rate"])
            trial.report(running, step)
            if step < len(spec.tasks) - 1 and trial.should_prune():  # after the last task the trial is done
                raise optuna.TrialPruned(f"running mean {running:.4f} after {task}")

        value, _ = evaluate(spec, gains, report, plugins)
        return value

    return objective


# --- the study -------------------------------------------------------------------------------------

def storage(path: Path):
    """The SQLite storage, with a heartbeat: a trial whose process died is failed and retried once."""
    import warnings

    import optuna

    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    try:  # Optuna >= 4.9 names the retry callback after stale heartbeats
        from optuna.storages import RetryHeartbeatStaleTrialCallback

        retry = {"heartbeat_stale_trial_callback": RetryHeartbeatStaleTrialCallback(max_retry=1)}
    except ImportError:
        from optuna.storages import RetryFailedTrialCallback

        retry = {"failed_trial_callback": RetryFailedTrialCallback(max_retry=1)}
    return optuna.storages.RDBStorage(f"sqlite:///{path}", engine_kwargs={"connect_args": {"timeout": 120}},
                                      heartbeat_interval=HEARTBEAT_S, grace_period=4 * HEARTBEAT_S, **retry)


def open_study(spec: TuneSpec, db: Path, worker: int = 0):
    """The study in ``db`` (created on first use), its sampler seeded with ``seed + trials so far + worker``."""
    import optuna

    st = storage(db)
    probe = optuna.load_study(study_name=STUDY_NAME, storage=st) if STUDY_NAME in optuna.get_all_study_names(st) else None
    done = len(probe.trials) if probe is not None else 0
    sampler = optuna.samplers.TPESampler(seed=spec.seed + done + worker, multivariate=True)
    pruner = optuna.pruners.MedianPruner(n_startup_trials=PRUNER_STARTUP, n_warmup_steps=0)
    study = optuna.create_study(study_name=STUDY_NAME, storage=st, direction="maximize", sampler=sampler,
                                pruner=pruner, load_if_exists=True)
    return study


def _check_identity(study, spec: TuneSpec, out: str) -> None:
    want = spec.identity()
    have = study.user_attrs.get("ftctrl")
    if have is None:
        study.set_user_attr("ftctrl", want)
        study.set_user_attr("seed", spec.seed)
        return
    for key in ("controller", "preset", "gains", "ranges", "suite", "manifest_sha256", "tasks"):
        if have.get(key) != want.get(key):
            raise ConfigError(f"--out {out}", f"!holds a study of another {key} ({have.get(key)!r}, asked "
                              f"{want.get(key)!r}); choose another --out to start a new study", source="command line")


def _worker(spec: TuneSpec, db: str, worker: int, target: int, plugins: tuple[str, ...]) -> None:
    """One process of ``--workers``: trials until the study holds ``target`` finished ones."""
    import optuna
    from optuna.study import MaxTrialsCallback
    from optuna.trial import TrialState

    from . import plugins as plugins_mod

    tune_stop.worker_signals()  # the parent forwards an interrupt once, as SIGTERM (ftctrl.tune_stop)
    plugins_mod.load_all(plugins)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = open_study(spec, Path(db), worker)
    try:
        with quiet_interrupted_trials():
            study.optimize(_objective(spec, plugins), n_trials=spec.trials, callbacks=[
                MaxTrialsCallback(target, states=(TrialState.COMPLETE, TrialState.PRUNED)), STOP.callback])
    except KeyboardInterrupt:  # recorded as a failed trial by Optuna
        raise SystemExit(EXIT_INTERRUPTED) from None


def run(spec: TuneSpec, out: str | Path, overwrite: bool = False, plugins: tuple[str, ...] = (),
        quiet: bool = False) -> dict:
    """Run (or resume) the study in ``out`` and write its files; returns the ``tune.json`` document."""
    import optuna
    from optuna.trial import TrialState

    out = Path(out)
    od = outputs.claim(out, "tune", overwrite, names=FILES)
    with od:
        for rel in DB_FILES:  # an interrupted study (no hash recorded) is resumable: SQLite is transactional
            if not (rel in od.files and od.files[rel] is None):
                od.check_names([rel])
        od.register(DB_FILES)
        db = od.path / DB
        if not quiet:
            optuna.logging.set_verbosity(optuna.logging.WARNING)
        study = open_study(spec, db)
        _check_identity(study, spec, str(out))
        finished = (TrialState.COMPLETE, TrialState.PRUNED)
        before = len(study.get_trials(states=finished))
        target = before + spec.trials
        if spec.start_at_preset and not study.trials:
            from . import controllers

            base = controllers.get(spec.controller).presets[spec.preset]
            study.enqueue_trial({g.name: getattr(base, g.name) for g in spec.gains})
        procs: list = []
        try:
            if spec.workers == 1:
                from optuna.study import MaxTrialsCallback

                with quiet_interrupted_trials(), tune_stop.taking(signal.SIGINT) as noted:
                    study.optimize(_objective(spec, plugins), n_trials=spec.trials, callbacks=[
                        MaxTrialsCallback(target, states=finished), _Printer(quiet, spec), STOP.callback])
                if noted["requested"]:  # noted between trials: the study stopped after the one in flight
                    raise KeyboardInterrupt
            else:
                import multiprocessing as mp

                ctx = mp.get_context("spawn")
                procs = [ctx.Process(target=_worker, args=(spec, str(db), k, target, plugins)) for k in range(spec.workers)]
                for p in procs:
                    p.start()
                for p in procs:
                    p.join()
        except KeyboardInterrupt:  # the study keeps its trials; write what the complete ones give, then stop
            stop_workers(procs)
            study = optuna.load_study(study_name=STUDY_NAME, storage=storage(db))
            counts = {k: len(study.get_trials(states=(st,))) for k, st in (("complete", TrialState.COMPLETE),
                                                                            ("pruned", TrialState.PRUNED))}
            if counts["complete"]:
                write_outputs(od, study, spec, before)
            raise TuneInterrupted(interrupted_line(out / DB, counts, bool(counts["complete"]))) from None
        if procs:
            bad = [p.exitcode for p in procs if p.exitcode != 0]
            if bad:
                raise ConfigError(f"--out {out}", f"!{len(bad)} of {spec.workers} tune workers failed (exit {bad[0]}); "
                                  "the study keeps the trials they finished: rerun to resume")
        study = optuna.load_study(study_name=STUDY_NAME, storage=storage(db))
        doc = write_outputs(od, study, spec, before)
    return doc


class _Printer:
    def __init__(self, quiet: bool, spec: TuneSpec):
        self.quiet = quiet
        self.spec = spec

    def __call__(self, study, trial) -> None:
        if self.quiet:
            return
        v = "-" if trial.value is None else f"{trial.value:.4f}"
        if trial.state.name == "PRUNED" and trial.intermediate_values:
            v = f"pruned at {trial.intermediate_values[max(trial.intermediate_values)]:.4f}"
        try:
            best = f"{study.best_value:.4f}"
        except ValueError:
            best = "-"
        print(f"trial {trial.number}: {trial.state.name.lower()} {v} (best {best})", file=sys.stderr, flush=True)


# --- outputs ---------------------------------------------------------------------------------------

def history_rows(study, spec: TuneSpec) -> list[dict]:
    rows = []
    for t in study.trials:
        row = {"number": t.number, "state": t.state.name, "value": t.value,
               "duration_s": t.duration.total_seconds() if t.duration is not None else None}
        for task in spec.tasks:
            row[f"composite:{task}"] = t.user_attrs.get(f"composite:{task}")
            row[f"success:{task}"] = t.user_attrs.get(f"success:{task}")
        for g in spec.gains:
            row[g.name] = t.params.get(g.name)
        rows.append(row)
    return rows


def _csv(rows: list[dict]) -> bytes:
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue().encode()


def best_gains(spec: TuneSpec, params: dict) -> dict:
    """The best trial's searched gains, as the Gains fields take them."""
    return {g.name: (int(params[g.name]) if g.integer else float(params[g.name])) for g in spec.gains}


def preset_yaml(spec: TuneSpec, gains: dict, summary: dict) -> str:
    import yaml

    flow = "{" + ", ".join(f"{k}: {v!r}" for k, v in gains.items()) + "}"
    head = (f"# written by ftctrl tune: the best trial of {summary['trials']['complete']} complete trials on suite "
            f"{spec.suite.name} (dev split), tasks {', '.join(spec.tasks)}; dev score {summary['best']['value']:.4f}.\n"
            "# A scenario fragment (merge it into a scenario), or on the command line:\n"
            f"#   ftctrl run SCENARIO --set controller.name={spec.controller} --set controller.preset={spec.preset} "
            f"--set 'controller.gains={flow}'\n"
            "# On the scored suite: ftctrl bench run "
            f"{spec.controller}/{spec.preset_name} --plugin best_preset.py\n")
    return head + yaml.safe_dump({"controller": {"name": spec.controller, "preset": spec.preset, "gains": gains}},
                                 sort_keys=False)


def preset_plugin(spec: TuneSpec, gains: dict, summary: dict) -> str:
    body = "".join(f"    {k!r}: {v!r},\n" for k, v in gains.items())
    return f'''"""Written by ftctrl tune: a plug-in that adds the study's best gains as the preset
``{spec.controller}/{spec.preset_name}`` ({spec.preset} with {len(gains)} gains replaced).

Study: {summary['trials']['complete']} complete trials, {summary['trials']['pruned']} pruned, suite {spec.suite.name}
(dev split), tasks {", ".join(spec.tasks)}; best trial {summary['best']['number']}, dev score {summary['best']['value']:.6f}.
Use: ``ftctrl bench run {spec.controller}/{spec.preset_name} --plugin best_preset.py [--split test --salt-file FILE]``.
"""

import dataclasses

from ftctrl import controllers
from ftctrl.controllers import RobotScaled

NAME, BASE, PRESET = {spec.controller!r}, {spec.preset!r}, {spec.preset_name!r}
GAINS = {{
{body}}}

_cls = controllers.get(NAME)
_base = _cls.presets[BASE]
if isinstance(_base, RobotScaled):  # scaled from the scenario's robot: replace after scaling
    _preset = RobotScaled(lambda e: dataclasses.replace(_base(e), **GAINS), "ftctrl tune: " + BASE + " with GAINS")
else:
    _preset = dataclasses.replace(_base, **GAINS)
if PRESET in _cls.presets and _cls.presets[PRESET] != _preset:
    raise ValueError(f"{{NAME}} already has a preset {{PRESET!r}}: choose another --preset-name")
_cls.presets[PRESET] = _preset
'''


def importances(study, spec: TuneSpec) -> dict[str, float]:
    """PED-ANOVA importances of the searched gains over the complete trials (empty below 2 or when
    every value is equal: nothing to explain). PED-ANOVA (``PedAnovaImportanceEvaluator``, Optuna's
    own, deterministic) rather than the default fANOVA, which needs scikit-learn: it says how much
    each gain matters for reaching the top 10 % of the trials' scores."""
    import optuna
    from optuna.trial import TrialState

    done = study.get_trials(states=(TrialState.COMPLETE,))
    if len(done) < 2 or len({t.value for t in done}) < 2 or len(spec.gains) < 1:
        return {}
    ev = optuna.importance.PedAnovaImportanceEvaluator()
    return {k: float(v) for k, v in optuna.importance.get_param_importances(study, evaluator=ev).items()}


def write_outputs(od: outputs.OutputDir, study, spec: TuneSpec, before: int) -> dict:
    from optuna.trial import TrialState

    from .plotting import PlottingUnavailable, plot_tune

    states = {s: len(study.get_trials(states=(s,))) for s in (TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL)}
    complete = states[TrialState.COMPLETE]
    if complete == 0:
        raise ConfigError(f"--out {od.given}", "!no trial completed (all pruned or failed); rerun to add trials")
    best = study.best_trial
    gains = best_gains(spec, best.params)
    imp = importances(study, spec)
    summary = {
        "ftctrl_tune": FORMAT, "study": STUDY_NAME, "storage": DB, **spec.identity(), "seed": spec.seed,
        "sampler": "TPESampler(multivariate=True), seed = --seed + trials in the study when the session began",
        "pruner": f"MedianPruner(n_startup_trials={PRUNER_STARTUP}) on the running mean after each task",
        "objective": "mean over the tasks of each task's mean composite, dev split",
        "trials": {"total": len(study.trials), "complete": complete, "pruned": states[TrialState.PRUNED],
                   "failed": states[TrialState.FAIL], "this_session": len(study.trials) - before},
        "best": {"number": best.number, "value": best.value, "gains": gains,
                 "tasks": {t: {"composite_mean": best.user_attrs.get(f"composite:{t}"),
                               "success_rate": best.user_attrs.get(f"success:{t}")} for t in spec.tasks}},
        "written_preset": {"name": spec.preset_name, "base": spec.preset, "gains": gains},
        "importances": imp,
    }
    rows = history_rows(study, spec)
    stage = od.stage()
    (stage / "best.yaml").write_text(preset_yaml(spec, gains, summary))
    (stage / "best_preset.py").write_text(preset_plugin(spec, gains, summary))
    (stage / "history.csv").write_bytes(_csv(rows))
    try:
        plot_tune(rows, imp, summary, stage / "tune.png")
    except PlottingUnavailable as err:
        print(f"note: no figure ({err})", file=sys.stderr)
    (stage / "tune.json").write_text(json.dumps(_finite(summary), indent=1) + "\n")
    od.commit(stage, last="tune.json", keep=DB_FILES)
    return summary


def _finite(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x
