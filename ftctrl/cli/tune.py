"""``ftctrl tune``: a controller's declared gains searched on a suite's dev split with Optuna
(:mod:`ftctrl.tune`)."""

from __future__ import annotations

import sys

from ..config import ConfigError
from .common import positive_int, quiet_arg


def add_parser(sub) -> None:
    sp = sub.add_parser("tune", help="search a controller's declared gains on a suite's dev split (Optuna)")
    sp.add_argument("controller", help="a registered controller, optionally /PRESET: the gains not searched keep its values")
    sp.add_argument("--suite", default="default", help="a bundled suite name or a suite YAML file (default: default)")
    sp.add_argument("--tasks", help="comma-separated tasks of the suite, run in this order (default: every scored task)")
    sp.add_argument("--gains", help="comma-separated gains to search (default: every gain the controller declares)")
    sp.add_argument("--trials", type=int, required=True, help="trials to add to the study, >= 1")
    sp.add_argument("--workers", type=positive_int, default=1, help="processes sharing the study, >= 1")
    sp.add_argument("--seed", type=int, default=0, help="the sampler's seed (default 0)")
    sp.add_argument("--start-at-preset", action="store_true",
                    help="a fresh study's first trial is the preset's own values of the searched gains")
    sp.add_argument("--preset-name", default="tune_best", help="the preset name best_preset.py adds (default tune_best)")
    sp.add_argument("--out", required=True, help="the study's directory (study.db and the written files); reuse it to resume")
    sp.add_argument("--overwrite", action="store_true", help="write into an --out that holds files ftctrl did not write")
    quiet_arg(sp)
    sp.set_defaults(func=cmd_tune)


def cmd_tune(args) -> int:
    from ..tune import DB, run, spec_from_args
    from ..tune_stop import EXIT_INTERRUPTED, TuneInterrupted

    spec = spec_from_args(args.controller, args.suite, args.tasks, args.trials, args.workers, args.seed, args.gains,
                          args.preset_name, args.start_at_preset)
    try:
        import optuna  # noqa: F401
    except ImportError:
        raise ConfigError("tune", "!needs Optuna: pip install 'ftctrl[tune]'", source="command line") from None
    try:
        doc = run(spec, args.out, args.overwrite, tuple(args.plugin_specs), args.quiet)
    except TuneInterrupted as err:  # Ctrl-C: the study is kept, resumable; one line (ftctrl.tune_stop)
        print(err, file=sys.stderr)
        return EXIT_INTERRUPTED
    b, t = doc["best"], doc["trials"]
    print(f"study {args.out}/{DB}: {t['total']} trials ({t['complete']} complete, {t['pruned']} pruned, "
          f"{t['failed']} failed; {t['this_session']} this run)")
    print(f"best trial {b['number']}: dev score {b['value']:.4f} on {', '.join(spec.tasks)}")
    for k, v in b["gains"].items():
        imp = doc["importances"].get(k)
        print(f"  {k} = {v:.6g}" + (f"  (importance {imp:.2f})" if imp is not None else ""))
    print(f"wrote {args.out}/best.yaml, best_preset.py, history.csv, tune.png, tune.json; score it: ftctrl bench run "
          f"{spec.controller}/{spec.preset_name} --plugin {args.out}/best_preset.py")
    return 0
