"""``ftctrl report paper``: the reproduction report (:mod:`ftctrl.report`)."""

from __future__ import annotations

from pathlib import Path

from .. import outputs
from .common import EXIT_OK, positive_int, quiet_arg


def add_parser(sub) -> None:
    sp = sub.add_parser("report", help="reproduction report")
    sp.add_argument("which", choices=["paper"])
    sp.add_argument("--out", required=True, help="directory for REPORT.md")
    sp.add_argument("--quick", action="store_true", help="fewer initial conditions, shorter runs (for tests)")
    sp.add_argument("--workers", type=positive_int, default=None,
                    help="worker processes for the runs and the sensitivity sweep, >= 1 (default: one per CPU; 1 with --quick)")
    quiet_arg(sp)
    sp.set_defaults(func=cmd_report)


def cmd_report(args) -> int:
    from .. import report

    od = outputs.claim(Path(args.out), "report", args.overwrite, names=["REPORT.md", "report.json"])
    with od:
        path = report.write_paper_report(od.path, quick=args.quick, od=od, quiet=args.quiet, workers=args.workers)
    print(f"wrote {path}")
    return EXIT_OK

