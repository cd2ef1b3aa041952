"""``ftctrl bench run``: one controller (or policy) on every task of a suite, scored.

Each task becomes one sweep (:mod:`ftctrl.sweep`: a ``list`` axis of the task's episodes on its
base scenario), so batching, worker processes, Dask and resuming are the sweep's own. Episodes a
controller cannot start (a chained-form law from |theta0| >= pi/2, where (8) is singular) are
failed episodes, scored 0, not run. The dev split runs its sweeps in ``DIR/work/<task>/`` (resumable:
a rerun skips finished episodes); the test split in a temporary directory that is removed
afterwards, so that no per-episode state of the held-out split is left or printed.

``bench.json`` holds the provenance (suite manifest, ftctrl version and commit, MuJoCo and rerun
versions, plugins with their SHA-256, the seed commitment used), the per-episode records (dev:
with their start; test: scores only), the per-task summaries and the aggregates with the
bootstrap settings; ``episodes.parquet`` the same episode rows as a table.

``--rerun save`` (dev split only) records the :data:`RERUN_WORST` worst episodes of each task
(``--rerun-worst K``) as rerun recordings ``DIR/rerun/<task>/seed-<seed>.rrd``: each is re-run
alone with the recorder of ``ftctrl run --rerun save`` (:func:`record_worst`).
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import tempfile
from pathlib import Path

import yaml

from .. import outputs
from .. import plugins as plugins_mod
from .. import scenario as scenario_mod
from .. import sweep as sweep_mod
from ..config import ConfigError
from . import scores as scores_mod
from . import seeds as seeds_mod
from . import stats
from .suite import Suite, Task, manifest

BENCH_FILES = ("bench.json", "episodes.parquet")
FORMAT = 1
RERUN_WORST = 2  # --rerun save: episodes recorded per task, the lowest composites (--rerun-worst K)


def controller_spec(arg: str) -> dict:
    """``NAME[/PRESET]`` -> the scenario's ``controller:`` mapping (checked against the registry)."""
    from .. import controllers

    name, _, preset = arg.partition("/")
    try:
        cls = controllers.get(name)
    except (KeyError, ValueError, ConfigError):
        raise ConfigError("CONTROLLER", "one of " + ", ".join(controllers.names()), name, source="command line") from None
    preset = preset or cls.default_preset
    if preset not in cls.presets:
        raise ConfigError("CONTROLLER", f"a preset of {name}: " + ", ".join(sorted(cls.presets)), preset,
                          source="command line")
    return {"name": name, "preset": preset}


def _v_max(task: Task, scn) -> float:
    if task.v_max is not None:
        return task.v_max
    from ..gap import robot_parameters

    p = robot_parameters(scn)
    return p["wheel_speed_limit"] * p["wheel_radius"]


def _task_data(suite: Suite, task: Task, ctrl: dict) -> tuple[dict, dict]:
    """The task's base scenario data and the overrides every episode shares."""
    base = Path(suite.bases[task.name])
    common = {**task.set, "duration": task.horizon, "control_dt": suite.spec.control_dt, "plant": task.plant,
              "metrics.tolerance": task.tolerance, "controller": dict(ctrl)}
    return scenario_mod.read_yaml(base), common


def task_base(suite: Suite, task: Task, ctrl: dict) -> tuple[dict, dict]:
    """The task's base scenario data (paths resolved) and the overrides every episode shares."""
    base_data, common = _task_data(suite, task, ctrl)
    return scenario_mod.resolve_paths(base_data, Path(suite.bases[task.name]).parent), common


def episode_scenario(suite: Suite, task: Task, base_data: dict, overrides: dict):
    """The scenario of one episode: the task's base data with the episode's overrides applied."""
    return scenario_mod.from_data(sweep_mod.apply_values(base_data, overrides, suite.source), f"{suite.source} ({task.name})")


def plan_task(suite: Suite, task: Task, ctrl: dict, split: str, salt: bytes | None, limit: int | None = None):
    """(episodes, the in-domain ones as (episode, overrides), out-of-domain reasons by index, v_max).
    ``limit``: only the first ``limit`` episodes (``--limit``)."""
    base_data, common = task_base(suite, task, ctrl)
    eps = seeds_mod.episodes(suite, task, split, salt)[:limit]
    runnable, outside = [], {}
    v_max = None
    for ep in eps:
        ov = {**common, **ep.overrides()}
        try:
            scn = episode_scenario(suite, task, base_data, ov)
        except ConfigError as err:
            if str(err.key).startswith("initial.theta"):
                outside[ep.index] = f"outside the controller's domain: {err.expected.lstrip('!')}"
                continue
            raise ConfigError(f"tasks.{task.name}", f"!episode {ep.index}: {err}", source=suite.source) from None
        if v_max is None:
            v_max = _v_max(task, scn)
        runnable.append((ep, ov))
    if v_max is None:
        v_max = task.v_max or 1.0
    return eps, runnable, outside, v_max


# Fewer episodes than this run one by one on the ideal plant: its batched step costs about the same
# whatever the batch's size up to 16 (a 20 s episode at 1e-3: 6.1 s for 3, 8 or 16 members, against
# 0.46 s for one single run, measured on the 2-core machine); MuJoCo tasks always batch.
MIN_BATCH = {"ideal": 16, "mujoco": 1}


def _sweep_text(task: Task, base: str, runnable) -> str:
    spec = {"name": task.name, "base": str(Path(base).resolve()), "batch": 256, "min_batch": MIN_BATCH[task.plant],
            "axes": [{"list": [ov for _, ov in runnable]}]}
    return "# written by ftctrl bench: one task's episodes as a sweep\n" + yaml.safe_dump(spec, sort_keys=False)


def _commit() -> str | None:
    try:
        here = Path(__file__).resolve().parents[2]
        out = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
        return out.stdout.strip() or None if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None


def plugin_records(specs=()) -> list[dict]:
    """Every plugin loaded in this process (``--plugin`` and entry points) with its file's SHA-256."""
    return plugins_mod.records()


def run_tasks(suite: Suite, ctrl: dict, split: str, salt: bytes | None, work: Path, workers: int = 1,
              executor: str = "local", scheduler: str | None = None, plugins: tuple[str, ...] = (),
              tasks: list[str] | None = None, progress=None, od: outputs.OutputDir | None = None,
              limit: int | None = None) -> list[dict]:
    """Run (or resume) the tasks' sweeps in ``work`` and return the episode records with scores
    (``limit``: of the first ``limit`` episodes of each task only).
    ``od``: the output ``work`` lies in (``work`` = ``od.path / "work"``): its folders and files are
    made through it (no link followed); otherwise ``work`` is a private temporary directory.
    Local ``workers`` > 1 run whole tasks side by side (:func:`_run_sweeps`)."""
    jobs = []  # (task, episodes, runnable, outside, v_max, sweep or None)
    for task in suite.tasks:
        if tasks is not None and task.name not in tasks:
            continue
        eps, runnable, outside, v_max = plan_task(suite, task, ctrl, split, salt, limit)
        sw = _task_sweep(suite, task, runnable, work, od) if runnable else None
        jobs.append((task, eps, runnable, outside, v_max, sw))
    _run_sweeps([(sw, work / task.name / "out") for task, *_, sw in jobs if sw is not None], executor, workers,
                scheduler, plugins, progress)
    records = []
    for task, eps, runnable, outside, v_max, sw in jobs:
        rows = {}
        for (ep, _), r in zip(runnable, sw.runs if sw is not None else ()):
            rec = json.loads((work / task.name / "out" / "runs" / f"{r.run_id}.json").read_text())
            rows[ep.index] = rec["rows"][0]
        for ep in eps:
            row = rows.get(ep.index) or {"status": "failed", "failure": outside.get(ep.index, "not run"),
                                         "failure_t": 0.0, "metrics": {}}
            sc = scores_mod.episode_scores(row, ep.r, v_max, task, suite.spec.weights)
            m = row.get("metrics") or {}
            rec = {"task": task.name, "tier": task.tier, "split": split, "index": ep.index, "status": row["status"],
                   "failure": row.get("failure"), "failure_t": row.get("failure_t"),
                   "settling_time": m.get("settling_time"), "final_window_error": m.get("final_window_error"),
                   "energy_body": m.get("energy_body"), "tv_body": m.get("tv_body"), "v_max": v_max, **sc}
            if split == "dev":  # the held-out split keeps its states to itself
                rec.update({"r": ep.r, "x0": ep.x, "y0": ep.y, "theta0": ep.theta, "drawn": ep.drawn})
            records.append(rec)
    return records


def _task_sweep(suite: Suite, task: Task, runnable, work: Path, od: outputs.OutputDir | None):
    """The sweep of a task's runnable episodes, written to ``work/<task>/sweep.yaml`` and loaded."""
    d = work / task.name
    text = _sweep_text(task, suite.bases[task.name], runnable)
    if od is not None:
        od.make_dirs(f"work/{task.name}/out")
        f = od.write_file(f"work/{task.name}/sweep.yaml", text.encode())
    else:
        (d / "out").mkdir(parents=True, exist_ok=True)
        f = d / "sweep.yaml"
        f.write_text(text)
    return sweep_mod.load(f)


def _run_sweeps(sweeps: list, executor: str, workers: int, scheduler: str | None, plugins: tuple[str, ...],
                progress=None) -> None:
    """Execute the tasks' sweeps ``[(sweep, out_dir), ...]``. Local ``workers`` > 1: whole sweeps
    side by side, one per worker process, each stepping its batch in one thread (a task is a small
    batch, 8 dev episodes, whose per-step Python costs more than its physics: one batch per task
    pays it once; benchmarks/bench_suite.py measures it); otherwise one after another through the
    sweep's own executor (Dask: ``--executor dask``, unchanged). A member's results do not depend
    on the batch it shares (tests/test_bench_speed.py), so neither does the result on ``workers``."""
    if executor == "local" and workers > 1 and len(sweeps) > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=min(workers, len(sweeps))) as pool:
            for fut in [pool.submit(_execute_one, sw, out, plugins) for sw, out in sweeps]:
                fut.result()
        return
    for sw, out in sweeps:  # nthread 1: one batch per task here too, whatever the machine's CPU count
        sweep_mod.execute(sw, out, executor, workers, scheduler, plugins=plugins, progress=progress or _Quiet(), nthread=1)


def _execute_one(sw, out: Path, plugins: tuple[str, ...]) -> None:
    """One task's sweep in a worker process: its batch in this process's one thread."""
    plugins_mod.load_all(plugins)
    sweep_mod.execute(sw, out, "local", 1, plugins=plugins, progress=_Quiet(), nthread=1)


class _Quiet:
    def advance(self, *a):
        pass

    def finish(self):
        pass


def summarize(suite: Suite, records: list[dict]) -> dict:
    """Per-task summaries, per-tier success, and the aggregates over the non-stress tasks."""
    by_task: dict[str, list[dict]] = {}
    for r in records:
        by_task.setdefault(r["task"], []).append(r)
    tasks = {}
    for t in suite.tasks:
        if t.name in by_task:
            tasks[t.name] = {"tier": t.tier, "stress": t.stress, **stats.task_summary(by_task[t.name])}
    scored = {t.name: [r["composite"] for r in by_task[t.name]] for t in suite.tasks if t.name in by_task and not t.stress}
    agg = stats.aggregate(scored) if scored else {}
    success = {t: [r["success"] for r in by_task[t]] for t in scored}
    if scored:
        agg["success_mean"] = float(sum(sum(v) / len(v) for v in success.values()) / len(success))
        agg["success_mean_ci"] = list(stats.stratified_ci(list(success.values()), stats._mean_of_task_means))
    return {"tasks": tasks, "aggregate": agg, "stress_tasks": [t.name for t in suite.tasks if t.stress]}


def run(suite: Suite, controller: str, split: str = "dev", salt: bytes | None = None, out: str | Path | None = None,
        workers: int = 1, executor: str = "local", scheduler: str | None = None, plugins: tuple[str, ...] = (),
        overwrite: bool = False, quiet: bool = False, od: outputs.OutputDir | None = None,
        rerun_worst: int = 0, limit: int | None = None) -> dict:
    """Run, score and write; returns the ``bench.json`` document. ``rerun_worst`` > 0 (dev split
    only): record that many worst episodes of each task (:func:`record_worst`). ``limit`` (dev
    split only): the first ``limit`` dev seeds of each task, a quick check; the result is marked
    partial (``"limit": N``), and the board and compare refuse to rank it against a full one."""
    from ..results import _clean, versions

    ctrl = controller_spec(controller)
    if split == "test" and salt is None:
        raise ConfigError("--split test", "!needs the held-out salt: pass --salt-file FILE", source="command line")
    if rerun_worst and split != "dev":
        raise ConfigError("--rerun", "!save records dev episodes only (a recording of a test episode would reveal its "
                          "held-out states)", source="command line")
    if limit is not None and split != "dev":
        raise ConfigError("--limit", "!is a quick check on the dev split (a test result is always whole)",
                          source="command line")
    if limit is not None and limit >= len(suite.spec.dev_seeds):
        limit = None  # every dev seed: a full result
    out = Path(out or Path("results") / f"bench-{ctrl['name']}-{ctrl['preset']}-{split}")
    if od is None:
        od = outputs.claim(out, "bench", overwrite, names=BENCH_FILES)
    with od:
        if split == "dev":
            od.make_dirs("work")
            work = od.path / "work"
            records = run_tasks(suite, ctrl, split, salt, work, workers, executor, scheduler, plugins, od=od,
                                limit=limit)
        else:
            tmp = Path(tempfile.mkdtemp(prefix="ftctrl-bench-test-"))
            try:
                records = run_tasks(suite, ctrl, split, salt, tmp, workers, executor, scheduler, plugins)
            finally:
                shutil.rmtree(tmp, ignore_errors=True)
        summary = summarize(suite, records)
        recordings = record_worst(suite, ctrl, records, od, rerun_worst) if rerun_worst else []
        doc = {"ftctrl_bench": FORMAT, "controller": ctrl, "split": split, "limit": limit,
               "provenance": {"manifest": manifest(suite), "suite_source": str(Path(suite.source).resolve()),
                              "versions": versions(), "commit": _commit(),
                              "plugins": plugin_records(plugins),
                              "seed_commitment": suite.spec.commitment if split == "test" else None,
                              "dev_seeds": list(suite.spec.dev_seeds) if split == "dev" else None},
               "weights": vars(suite.spec.weights), **summary, "episodes": records}
        if recordings:
            doc["recordings"] = recordings
        doc = _clean(doc)
        stage = od.stage()
        _write_parquet(stage / "episodes.parquet", records)
        (stage / "bench.json").write_text(json.dumps(doc, indent=1) + "\n")
        od.commit(stage, last="bench.json", keep=[r for r in od.files if r.startswith("work/")]
                  + [r["file"] for r in recordings])
    return doc


def worst(records: list[dict], k: int, ran: dict[str, set[int]]) -> list[dict]:
    """The ``k`` lowest-composite records of each task among its episodes that ran (``ran``: task ->
    episode indices; one outside the controller's domain has no run to record), ties broken by seed
    order (the index in ``dev_seeds``); tasks in record order."""
    out: list[dict] = []
    for task in dict.fromkeys(r["task"] for r in records):
        mine = [r for r in records if r["task"] == task and r["index"] in ran.get(task, ())]
        out += sorted(mine, key=lambda r: (r["composite"], r["index"]))[:k]
    return out


def record_worst(suite: Suite, ctrl: dict, records: list[dict], od: outputs.OutputDir, k: int) -> list[dict]:
    """Re-run the :func:`worst` ``k`` episodes of each task alone, each with the recorder ``ftctrl run
    --rerun save`` uses, into ``rerun/<task>/seed-<seed>.rrd`` (through ``od``). Returns one entry per
    recording: task, index, seed, composite, file, and the re-run's final state and status (equal to
    the scored episode's: the same scenario, the same plant step)."""
    from .. import plants, runner
    from ..recording.run import Recorder
    from ..recording.scene import RobotShape
    from ..tables import run_table

    ran, plans = {}, {}
    for task in suite.tasks:
        if any(r["task"] == task.name for r in records):
            _, runnable, _, _ = plan_task(suite, task, ctrl, "dev", None)
            plans[task.name] = {ep.index: ov for ep, ov in runnable}
            ran[task.name] = set(plans[task.name])
    tasks = {t.name: t for t in suite.tasks}
    out = []
    for rec in worst(records, k, ran):
        task = tasks[rec["task"]]
        seed = suite.spec.dev_seeds[rec["index"]]
        rel = f"rerun/{task.name}/seed-{seed}.rrd"
        od.check_names([rel])
        od.make_dirs(f"rerun/{task.name}")
        base_data, _ = task_base(suite, task, ctrl)
        scn = episode_scenario(suite, task, base_data, plans[task.name][rec["index"]])
        built = runner.build_plants(scn, task.plant)
        recorder = Recorder(f"save:{od.path / rel}", od.path, scn, list(built))
        od.register([rel])
        shape = plants.robot_shape(scn, built, built)
        if shape is not None:
            recorder.set_shape(RobotShape(**shape))
        runs = runner.run(scn, task.plant, recorder.observers(built), built)
        recorder.finish(run_table(runs, markdown=True), {r.plant: r.trajectory.failure for r in runs})
        (r,) = runs
        fl = r.trajectory.failure
        out.append({"task": task.name, "index": rec["index"], "seed": seed, "composite": rec["composite"], "file": rel,
                    "final": r.trajectory.final, "status": "ok" if fl is None else "failed",
                    "failure_t": None if fl is None else fl.t})
    return out


def _write_parquet(path: Path, records: list[dict]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    keys = [k for k in records[0] if k != "drawn"] if records else ["task"]
    cols = {k: [r.get(k) for r in records] for k in keys}
    if records and "drawn" in records[0]:
        cols["drawn"] = [json.dumps(r.get("drawn") or {}) for r in records]
    pq.write_table(pa.table({k: pa.array([None if isinstance(v, float) and not math.isfinite(v) else v for v in vals])
                             for k, vals in cols.items()}), path)


def verify(path: str | Path, tasks: int = 1, workers: int = 1, plugins: tuple[str, ...] = (),
           rerun_policy=None) -> tuple[bool, list[str]]:
    """Re-run every episode of ``tasks`` tasks of a dev ``bench.json`` (the first ones in suite
    order that ran any episode) in a temporary directory and compare every record field bit for
    bit. Returns (ok, lines)."""
    from .board import read
    from .suite import load

    doc = read(path)
    if doc.get("split") != "dev":
        raise ConfigError(str(path), "!only a dev result can be verified here (the test split needs its salt)")
    suite = load(_suite_path(doc))
    if manifest(suite)["sha256"] != doc["provenance"]["manifest"]["sha256"]:
        return False, [f"the suite on this machine differs from the one {path} was run on (manifest sha256)"]
    plugins_mod.load_all(plugins)
    ran = [t for t in doc["tasks"] if any(e["task"] == t and e["status"] == "ok" for e in doc["episodes"])]
    chosen = (ran or list(doc["tasks"]))[:tasks]
    ctrl = doc["controller"]
    with tempfile.TemporaryDirectory(prefix="ftctrl-bench-verify-") as tmp:
        from ..results import _clean

        if doc.get("policy"):  # a policy result: re-run through ftctrl.gym, the policy file as recorded
            if rerun_policy is None:
                raise ConfigError(str(path), "!a policy result: verify it with ftctrl bench verify (ftctrl.bench.policy)")
            fresh = _clean(rerun_policy(suite, doc["policy"], chosen))
        else:
            fresh = _clean(run_tasks(suite, ctrl, "dev", None, Path(tmp), workers, plugins=plugins, tasks=chosen,
                                     limit=doc.get("limit")))
    old = [e for e in doc["episodes"] if e["task"] in chosen]
    lines, ok = [], True
    for a, b in zip(old, json.loads(json.dumps(fresh))):
        same = a == b
        ok &= same
        if not same:
            diff = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
            lines.append(f"{a['task']} episode {a['index']}: differs in {', '.join(diff)}")
    if len(old) != len(fresh):
        ok = False
        lines.append(f"{len(old)} episodes recorded, {len(fresh)} re-run")
    lines.append(f"{'ok' if ok else 'MISMATCH'}: {len(fresh)} episodes of {', '.join(chosen)} re-run, "
                 f"{'bit for bit identical' if ok else 'not identical'}")
    return ok, lines


def _suite_path(doc: dict) -> str:
    """The suite file a result was run on: where it was, else the bundled suite of that file name."""
    from .suite import SUITES_DIR

    where = doc["provenance"].get("suite_source")
    if where and Path(where).is_file():
        return where
    return str(SUITES_DIR / doc["provenance"]["manifest"]["files"]["suite"]["path"])
