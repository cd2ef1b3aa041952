"""``ftctrl sweep``: many runs over axes, resumable (:mod:`ftctrl.sweep`)."""

from __future__ import annotations

from pathlib import Path

from .. import outputs
from .common import EXIT_OK, EXIT_RUN_FAILED, limits_of, positive_int, print_notes, quiet_arg, rerun_arg


def add_parser(sub) -> None:
    sp = sub.add_parser("sweep", help="many runs over axes; resumable results.parquet")
    sp.add_argument("sweep", help="sweep YAML file")
    sp.add_argument("--out", help="results directory (default results/<sweep name>); rerun to resume")
    sp.add_argument("--executor", choices=["local", "dask"], default="local")
    sp.add_argument("--scheduler", help="Dask scheduler address (default: a LocalCluster on loopback)")
    sp.add_argument("--workers", type=positive_int, default=1, help="worker processes (local: a process pool), >= 1")
    rerun_arg(sp, "a recording of the runs as they finish: off | save:PATH.rrd | spawn | connect:URL | serve[:HOST[:PORT]]")
    quiet_arg(sp)
    sp.set_defaults(func=cmd_sweep)


def cmd_sweep(args) -> int:
    from .. import sweep as sweep_mod

    sw = sweep_mod.load(args.sweep, limits_of(args))
    print_notes(sw.notes)
    out = Path(args.out) if args.out else Path("results") / sw.name
    od = outputs.claim(out, "sweep", args.overwrite, names=sweep_mod.SWEEP_FILES)
    from ..recording import session

    def make(mode):  # not called for --rerun off: rerun is not imported
        from ..recording.sweep import SweepRecorder

        return SweepRecorder(mode, od.path, sw)

    with od, session(args.rerun, od, args.overwrite, make, "sweep.rrd") as recorder:
        counts = sweep_mod.execute(sw, out, args.executor, args.workers, args.scheduler,
                                   observer=recorder.add if recorder.enabled else None, plugins=tuple(args.plugin_specs), od=od,
                                   quiet=args.quiet)
        recorder.finish()
    print(f"sweep {sw.name}: {counts['total']} runs ({counts['skipped']} already done), {counts['failed_runs']} newly failed, "
          f"{counts['failed_total']} failed in all")
    print(f"wrote {out}/results.parquet ({counts['rows']} rows)")
    recorder.wait()  # the recording's path; --rerun serve: keeps serving until Ctrl-C / SIGTERM
    return EXIT_RUN_FAILED if counts["failed_total"] else EXIT_OK

