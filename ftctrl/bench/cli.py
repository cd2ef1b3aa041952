"""``ftctrl bench run | compare | board | verify``: the command line of the scored suite (assembly only)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .. import outputs
from ..config import ConfigError


def add_parser(sub, positive_int, quiet_arg) -> None:
    bp = sub.add_parser("bench", help="the scored suite: run a controller on it, compare, board, verify")
    bsub = bp.add_subparsers(dest="bench_command", required=True)
    sp = bsub.add_parser("run", help="run CONTROLLER[/PRESET] on every task of a suite, scored")
    sp.add_argument("controller", nargs="?", help="a registered controller, optionally /PRESET (default: its default preset)")
    sp.add_argument("--policy", help="MODULE:CALLABLE or FILE.py:CALLABLE, an observation -> action policy (ftctrl.gym)")
    sp.add_argument("--suite", default="default", help="a bundled suite name or a suite YAML file (default: default)")
    sp.add_argument("--split", choices=["dev", "test"], default="dev", help="dev (public seeds) or test (held out)")
    sp.add_argument("--salt-file", help="the held-out salt (--split test); checked against the suite's commitment")
    sp.add_argument("--out", help="results directory (default results/bench-<controller>-<preset>-<split>)")
    sp.add_argument("--workers", type=positive_int, default=1, help="worker processes, >= 1")
    sp.add_argument("--executor", choices=["local", "dask"], default="local")
    sp.add_argument("--scheduler", help="Dask scheduler address (default: a LocalCluster on loopback)")
    sp.add_argument("--overwrite", action="store_true", help="write into an --out that holds files ftctrl did not write")
    quiet_arg(sp)
    sp.add_argument("--rerun", choices=["off", "save"], default="off",
                    help="save: record the worst episodes of each task as rerun files under --out/rerun/ (dev split)")
    sp.add_argument("--rerun-worst", type=positive_int, default=None, metavar="K",
                    help="with --rerun save: how many worst episodes of each task (default 2)")
    sp.add_argument("--limit", type=positive_int, default=None, metavar="N",
                    help="only the first N dev seeds of each task: a quick check, marked partial (board and compare "
                    "refuse to rank it against a full result)")
    sp.set_defaults(func=cmd_run)
    sp = bsub.add_parser("compare", help="A against B, paired on the same episodes")
    sp.add_argument("a", help="a bench result (its directory or bench.json)")
    sp.add_argument("b", help="another bench result on the same suite and split")
    sp.set_defaults(func=cmd_compare)
    sp = bsub.add_parser("board", help="a leaderboard (board.md, board.json, figures) of several bench results")
    sp.add_argument("results", nargs="+", help="bench result directories (or bench.json files); test-split results "
                    "of entries on the board are shown beside their dev results")
    sp.add_argument("--out", required=True, help="board directory")
    sp.add_argument("--overwrite", action="store_true", help="write into an --out that holds files ftctrl did not write")
    sp.set_defaults(func=cmd_board)
    sp = bsub.add_parser("verify", help="re-run a sample of a dev result's episodes; fails unless bit for bit equal")
    sp.add_argument("result", help="a bench result (its directory or bench.json)")
    sp.add_argument("--tasks", type=positive_int, default=1, help="how many tasks to re-run (default 1)")
    sp.add_argument("--workers", type=positive_int, default=1, help="worker processes, >= 1")
    sp.set_defaults(func=cmd_verify)


def cmd_run(args) -> int:
    from . import run, seeds, suite

    if args.rerun == "save" and args.split == "test":  # refused before the suite is even read
        raise ConfigError("--rerun", "!save records dev episodes only (a recording of a test episode would reveal its "
                          "held-out states)", source="command line")
    if args.rerun_worst is not None and args.rerun != "save":
        raise ConfigError("--rerun-worst", "!needs --rerun save", source="command line")
    worst = (args.rerun_worst or run.RERUN_WORST) if args.rerun == "save" else 0
    s = suite.load(args.suite)
    salt = seeds.read_salt(args.salt_file, s) if args.split == "test" else None
    if args.split == "dev" and args.salt_file:
        raise ConfigError("--salt-file", "!is only for --split test", source="command line")
    if (args.controller is None) == (args.policy is None):
        raise ConfigError("CONTROLLER", "!give a controller or --policy MODULE:CALLABLE (one of them)", source="command line")
    if args.policy:
        if worst or args.limit:
            raise ConfigError("--policy", "!runs every episode one by one, without --rerun save or --limit",
                              source="command line")
        from .policy import run_policy

        doc = run_policy(s, args.policy, args.split, salt, args.out, args.overwrite)
    else:
        doc = run.run(s, args.controller, args.split, salt, args.out, args.workers, args.executor, args.scheduler,
                      tuple(args.plugin_specs), args.overwrite, args.quiet, rerun_worst=worst, limit=args.limit)
    c = doc["controller"]
    out = Path(args.out or f"results/bench-{c['name']}-{c['preset']}-{args.split}")
    print(task_table(doc))
    a = doc["aggregate"]
    print(f"aggregate (non-stress tasks): mean composite {a['mean']:.3f} [{a['mean_ci'][0]:.3f}, {a['mean_ci'][1]:.3f}], "
          f"IQM {a['iqm']:.3f} [{a['iqm_ci'][0]:.3f}, {a['iqm_ci'][1]:.3f}], success {a['success_mean']:.2f}, "
          f"optimality gap {a['optimality_gap']:.3f}")
    if doc.get("limit"):
        print(f"partial: the first {doc['limit']} dev seeds of each task (--limit); not comparable with a full result")
    print(f"wrote {out}/bench.json, {out}/episodes.parquet")
    if doc.get("recordings"):
        print(f"wrote {len(doc['recordings'])} rerun recordings of the worst episodes under {out}/rerun/: "
              + ", ".join(f"{r['task']} seed {r['seed']} ({r['composite']:.3f})" for r in doc["recordings"]))
    return 0


def task_table(doc: dict) -> str:
    from ..tables import text_table

    rows = []
    for t, v in doc["tasks"].items():
        lo, hi = v["success_ci"]
        rows.append([t, str(v["tier"]) + (" stress" if v["stress"] else ""), f"{v['successes']}/{v['episodes']}",
                     f"[{lo:.2f}, {hi:.2f}]", f"{v['composite_mean']:.3f}", f"{v['composite_iqm']:.3f}"])
    return text_table(["task", "tier", "success", "Wilson 95 %", "composite mean", "IQM"], rows)


def cmd_compare(args) -> int:
    from . import board

    a, b = board.load_results([args.a, args.b])
    print(board.compare_text(a, b, board.compare(a, b)))
    return 0


def cmd_board(args) -> int:
    from ..plotting import PlottingUnavailable, plot_board
    from . import board

    docs = board.load_results(args.results, mixed_splits=True)
    rec = board.board(docs)
    od = outputs.claim(Path(args.out), "board", args.overwrite, names=["board.md", "board.json"])
    with od:
        stage = od.stage()
        (stage / "board.md").write_text("# ftctrl bench board\n\n" + board.markdown(rec) + "\n")
        (stage / "board.json").write_text(json.dumps(rec, indent=1) + "\n")
        try:
            figs = plot_board(rec, stage / "figures")
        except PlottingUnavailable as err:
            print(f"note: no figures ({err})", file=sys.stderr)
            figs = []
        od.commit(stage, last="board.md")
    print(board.markdown(rec, top=len(rec["entries"])))
    for line in board.held_out(rec):
        print(line)
    print(f"wrote {od.path}/board.md, board.json" + (f" and {len(figs)} figures" if figs else ""))
    return 0


def cmd_verify(args) -> int:
    from . import policy, run

    ok, lines = run.verify(args.result, args.tasks, args.workers, tuple(args.plugin_specs), rerun_policy=policy.rerun)
    for line in lines:
        print(line)
    return 0 if ok else 1
