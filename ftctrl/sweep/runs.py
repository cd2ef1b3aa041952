"""Running a sweep: grouping runs into batches, the tasks, the executors (local processes or
Dask), resume, the records and ``results.parquet``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .. import outputs, plants
from ..config import ConfigError
from ..progress import Progress
from .spec import RunSpec, Sweep

# --- execution -----------------------------------------------------------------------------------


def plan(sweep: Sweep, todo: list[RunSpec]) -> list[list[RunSpec]]:
    """Group runs into tasks. Batchable runs on one plant that differ only in what a batch can
    hold per member (initial pose, disturbance; on the MuJoCo plant also the model parameters
    in ``ftctrl.plants.mujoco.members.RULES``) share a batch of at most ``sweep.batch`` members."""
    from .. import runner

    groups: dict[str, list[RunSpec]] = {}
    singles = []
    for r in todo:
        if not sweep.timeseries and runner.batchable(r.scenario):
            groups.setdefault(_batch_key(r.scenario), []).append(r)
        else:
            singles.append([r])
    tasks = []
    for members in groups.values():
        if len(members) < sweep.min_batch:  # a group this small is cheaper one by one
            singles += [[r] for r in members]
            continue
        for i in range(0, len(members), sweep.batch):
            tasks.append(members[i : i + sweep.batch])
    return tasks + singles


def spread(tasks: list[list[RunSpec]], workers: int) -> list[list[RunSpec]]:
    """Halve the largest batches until there are at least ``workers`` tasks (so every worker
    gets one); the members and their order within the sweep are unchanged."""
    tasks = list(tasks)
    while len(tasks) < workers:
        i = max(range(len(tasks)), key=lambda j: len(tasks[j]), default=None)
        if i is None or len(tasks[i]) < 2:
            break
        t = tasks.pop(i)
        h = len(t) // 2
        tasks[i:i] = [t[:h], t[h:]]
    return tasks


def _batch_key(scn) -> str:
    """What members of one batch share: the scenario without its per-member parts (the initial
    pose, the name, the disturbance, and what the plant's entry holds per member)."""
    from .. import plants

    (name,) = scn.plant.names
    data = {k: v for k, v in scn.to_dict().items() if k not in ("initial", "name", "disturbance")}
    return json.dumps(plants.get(name).batch_key(data), sort_keys=True, default=str)


def run_task(members: list[RunSpec], out_dir: str | None = None, timeseries: bool = False, nthread: int = 0,
             plugins: tuple[str, ...] = ()) -> list[dict]:
    """Run one task (a batch, or a single run); returns one record per run. Pure: usable from
    any worker process (Dask, a process pool), which first imports ``plugins`` (normalised specs,
    see :mod:`ftctrl.plugins`). Batches of physics runs use ``nthread`` threads. With
    ``timeseries``, each run's time series go to ``out_dir/runs/<id>/<plant>.parquet``, where
    ``out_dir`` is a staging directory of the output (:meth:`ftctrl.outputs.OutputDir.stage`):
    the record's ``_files`` lists them for :func:`execute` to move into place with its checks."""
    from .. import runner
    from ..plugins import load_all

    load_all(plugins)

    scns = [r.scenario for r in members]
    records = []
    if not timeseries and runner.batchable(scns[0]) and len(members) > 1:  # one run: the single path is faster
        (plant,) = scns[0].plant.names
        initials = [(s.initial.x, s.initial.y, s.initial.theta) for s in scns]
        results = runner.run_batch_metrics(scns[0], plant, initials, members=scns, nthread=nthread)
        for r, res in zip(members, results):
            records.append(_record(r, [dict(res, plant=plant)], None))
        return records
    (r,), (scn,) = members, scns
    runs = runner.run(scn)
    rows = [{"plant": x.plant, "final": x.trajectory.final, "failure": x.trajectory.failure, "metrics": x.metrics} for x in runs]
    comparison = runner.comparisons(runs).get("comparison")
    files = []
    if timeseries and out_dir is not None:
        import pyarrow.parquet as pq

        from ..results import timeseries_table

        d = Path(out_dir) / "runs" / r.run_id  # a staging directory: the parent moves them into place
        d.mkdir(parents=True, exist_ok=True)
        for x in runs:
            pq.write_table(timeseries_table(x), d / f"{x.plant}.parquet", use_dictionary=False)
            files.append(f"runs/{r.run_id}/{x.plant}.parquet")
    records.append(_record(r, rows, comparison))
    if files:
        records[-1]["_files"] = files  # staged time series, for the parent to move in
    return records


def _record(r: RunSpec, rows: list[dict], comparison) -> dict:
    from ..results import _clean

    out = []
    for row in rows:
        f = row["failure"]
        out.append({
            "plant": row["plant"],
            "status": "ok" if f is None else "failed",
            "failure": None if f is None else f.reason,
            "failure_t": None if f is None else f.t,
            "metrics": row["metrics"],
            "final": row["final"],
        })
    return _clean({"run_id": r.run_id, "index": r.index, "labels": r.labels, "overrides": r.overrides,
                   "scenario_hash": r.scenario_hash, "rows": out, "comparison": comparison})


SWEEP_FILES = ("sweep.json", "results.parquet")


def existing(out_dir: Path, sweep: Sweep) -> set[str]:
    """Run ids already finished in ``out_dir`` with the same resolved scenario."""
    done = set()
    d = out_dir / "runs"
    if not d.is_dir():
        return done
    by_id = {r.run_id: r for r in sweep.runs}
    for p in d.glob("*.json"):
        try:
            rec = json.loads(p.read_text())
        except (OSError, ValueError):
            continue  # a torn file cannot exist (atomic writes), but be safe
        r = by_id.get(rec.get("run_id"))
        if r is not None and rec.get("scenario_hash") == r.scenario_hash:
            done.add(r.run_id)
    return done


def execute(sweep: Sweep, out_dir: str | Path, executor: str = "local", workers: int = 1, scheduler: str | None = None,
            progress=None, stop_after: int | None = None, observer=None, plugins: tuple[str, ...] = (),
            od: outputs.OutputDir | None = None, overwrite: bool = False, quiet: bool = False, nthread: int = 0) -> dict:
    """Run the sweep's unfinished runs, write their records, then ``results.parquet``.

    ``observer(records)`` (e.g. :meth:`ftctrl.recording.sweep.SweepRecorder.add`) sees the records
    already in ``out_dir`` first, then each chunk as it finishes. ``stop_after`` (tests) stops
    after that many tasks, as an interruption would. ``plugins`` (absolute file paths or module
    names) are imported by every worker before its task. ``progress``: an object with
    ``advance(n_runs, n_failed)`` and ``finish()``, by default a display on stderr
    (:class:`ftctrl.progress.Progress`; none with ``quiet``). A run that failed on a MuJoCo
    warning gets a one-line note on stderr.
    ``od``: the output directory claimed before (:func:`ftctrl.outputs.claim`, kind ``sweep``);
    otherwise ``out_dir`` is claimed here (``overwrite`` as ``--overwrite``). ``nthread``: the
    threads of a physics batch run in this process (``workers`` 1; 0: every CPU).
    Returns counts: total, skipped (already done), ran, failed_runs (newly failed), failed_total
    (runs of the sweep that failed, resumed ones included), rows.
    """
    if od is None:
        od = outputs.claim(out_dir, "sweep", overwrite, names=SWEEP_FILES)
    with od:  # released here when claimed here (re-entrant when the caller holds it)
        return _execute(sweep, od, executor, workers, scheduler, progress, stop_after, observer, plugins, quiet, nthread)


def _execute(sweep, od, executor, workers, scheduler, progress, stop_after, observer, plugins, quiet, nthread) -> dict:
    out_dir = od.path
    od.make_dirs("runs")  # refused when runs/ is a link or not a directory: nothing is read through it
    done = existing(out_dir, sweep)
    todo = [r for r in sweep.runs if r.run_id not in done]
    tasks = spread(plan(sweep, todo), workers if (executor == "dask" or workers > 1) else 1)
    own = progress is None
    progress = progress or _Progress(sweep, len(done), quiet)
    od.write_file("sweep.json", json.dumps(_sweep_meta(sweep), indent=1).encode())
    stage = od.stage() if sweep.timeseries else None
    n_failed = 0
    if observer is not None and done:
        observer([json.loads((out_dir / "runs" / f"{r.run_id}.json").read_text()) for r in sweep.runs if r.run_id in done])

    def handle(records):
        nonlocal n_failed
        for rec in records:
            files = rec.pop("_files", [])
            if files:
                od.put(stage, files, lazy=True)
            od.write_file(f"runs/{rec['run_id']}.json", json.dumps(rec, indent=1).encode(), lazy=True)
            n_failed += any(row["status"] != "ok" for row in rec["rows"])
            for row in rec["rows"]:
                note = plants.failure_note(row["plant"], f"run {rec['index']} ({row['plant']})", row["failure"],
                                           row["failure_t"])
                if note and hasattr(progress, "note"):
                    progress.note(note)  # above the status line
                elif note:
                    print(note, file=sys.stderr)
        progress.advance(len(records), n_failed)
        if observer is not None:
            observer(records)

    target = str(stage) if stage is not None else None
    try:
        if own:
            progress.__enter__()  # the loop reports the simulated time of a batch in this process
        if executor == "dask":
            _execute_dask(tasks, target, sweep.timeseries, workers, scheduler, handle, stop_after, tuple(plugins))
        elif workers > 1:
            from concurrent.futures import ProcessPoolExecutor, as_completed

            with ProcessPoolExecutor(max_workers=workers) as pool:
                futs = [pool.submit(run_task, t, target, sweep.timeseries, 1, tuple(plugins)) for t in tasks[:stop_after]]
                for fut in as_completed(futs):
                    handle(fut.result())
        else:
            for t in tasks[:stop_after]:
                handle(run_task(t, target, sweep.timeseries, nthread, plugins=tuple(plugins)))
    finally:
        if own:
            progress.finish()
        if stage is not None:
            od.drop(stage)
    table, failed_total = write_table(out_dir, sweep, od)
    return {"total": len(sweep.runs), "skipped": len(done), "ran": len(todo) if stop_after is None else None,
            "failed_runs": n_failed, "failed_total": failed_total, "rows": table}


def _execute_dask(tasks, out_dir, timeseries, workers, scheduler, handle, stop_after, plugins=()):
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ConfigError("--executor", "dask with the 'distributed' package installed (pip install 'ftctrl[dask]')",
                          source="command line") from None
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
        client = Client(cluster)
    try:
        futs = [client.submit(run_task, t, str(out_dir), timeseries, 1, plugins, pure=False) for t in tasks[:stop_after]]
        for fut in as_completed(futs):
            handle(fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _sweep_meta(sweep: Sweep) -> dict:
    from ..results import plugin_records, versions

    return {"name": sweep.name, "source": sweep.source, "base": sweep.base_path, "spec": sweep.spec,
            "n_runs": len(sweep.runs), "versions": versions(), "plugins": plugin_records(),
            "runs": [{"index": r.index, "run_id": r.run_id, "labels": r.labels} for r in sweep.runs]}


def write_table(out_dir: Path, sweep: Sweep, od: outputs.OutputDir | None = None) -> tuple[int, int]:
    """Assemble ``results.parquet`` (atomic; through ``od`` when given) from the finished runs, in
    sweep order. Returns (rows, runs with a failed row)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = []
    n_failed = 0
    for r in sweep.runs:
        p = out_dir / "runs" / f"{r.run_id}.json"
        if not p.exists():
            continue
        rec = json.loads(p.read_text())
        n_failed += any(row["status"] != "ok" for row in rec["rows"])
        for row in rec["rows"]:
            flat = {"run_id": rec["run_id"], "index": rec["index"], "scenario_hash": rec["scenario_hash"]}
            flat.update({k: _scalar(v) for k, v in rec["labels"].items()})
            flat.update(
                {"plant": row["plant"], "status": row["status"], "failure": row["failure"], "failure_t": row["failure_t"]}
            )
            flat.update({k: _scalar(v) for k, v in row["metrics"].items()})
            flat.update({f"final.{k}": v for k, v in row["final"].items()})
            for k, v in (rec.get("comparison") or {}).items():
                flat[f"comparison.{k}"] = v
            rows.append(flat)
    cols: dict[str, list] = {}
    for i, row in enumerate(rows):
        for k in row:
            cols.setdefault(k, [None] * i)
        for k in cols:
            cols[k].append(row.get(k))
    table = pa.table({k: pa.array(v) for k, v in cols.items()}) if rows else pa.table({"run_id": pa.array([], pa.string())})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    if od is not None:
        od.write_file("results.parquet", sink.getvalue().to_pybytes())
    else:
        outputs.write_bytes(Path(out_dir) / "results.parquet", sink.getvalue().to_pybytes())
    return table.num_rows, n_failed


def _scalar(v):
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return v


class _Progress(Progress):
    """The sweep's display: runs done, failed, ETA. Work is counted in simulated seconds of runs
    (a run on ``both`` plants counts twice), so that within a batch the loop's blocks move it."""

    def __init__(self, sweep: Sweep, done: int, quiet: bool = False, stream=None):
        self.n_runs, self.done = len(sweep.runs), done
        per_run = [r.scenario.duration * len(r.scenario.plant.names) for r in sweep.runs]
        self.weight = sum(per_run) / len(per_run)  # one run's share (runs finish in any order)
        super().__init__(f"ftctrl sweep {sweep.name}", sum(per_run), stream, quiet)
        self.stage(f"runs {done}/{self.n_runs}, 0 failed", done=done * self.weight, resumed=True)
        if done:
            self.message(f"sweep: resuming, {done}/{self.n_runs} runs already done")

    def advance(self, n: int, failed: int) -> None:
        self.done += n
        self.stage(f"runs {self.done}/{self.n_runs}, {failed} failed", done=self.done * self.weight)

    def finish(self) -> None:
        self.close()
