"""Command line: ``ftctrl run | validate | list | keys | sweep | gap | plot | report | bench``, one
module per command (each with its ``add_parser`` and ``cmd_*``); :mod:`.common` holds what they
share. ``ftctrl bench`` is the scored suite's own (:mod:`ftctrl.bench.cli`).

Exit codes: 0 success; 1 a run failed numerically (results are still written, with
``status: failed``); 2 bad input (one line on stderr naming file, key and expectation; nothing
written); 141 the reader of stdout went away (``ftctrl list | head -1``), silently.

Plugins (``--plugin``, and the entry points of the group ``ftctrl.plugins``; see
:mod:`ftctrl.plugins`) are imported before the command reads anything.
"""

from __future__ import annotations

import argparse
import sys

from .. import plugins
from ..config import ConfigError
from ..tables import run_table
from . import gap, listing, plot, report, run, sweep, tune
from .common import (
    EXIT_BAD_INPUT,
    EXIT_BROKEN_PIPE,
    EXIT_OK,
    EXIT_RUN_FAILED,
    QUIET_HELP,
    Parser,
    Version,
    positive_int,
    quiet_arg,
    quiet_stdout,
    skip_broken,
    version,
)
from .listing import keys_text
from .run import traction_notes

__all__ = ["EXIT_BAD_INPUT", "EXIT_BROKEN_PIPE", "EXIT_OK", "EXIT_RUN_FAILED", "build_parser", "keys_text", "main",
           "run_table", "traction_notes", "version"]
COMMANDS = (run, listing, sweep, gap, plot, report, tune)  # the order of ftctrl --help (bench after them)


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="ftctrl", description="Fixed-time stabilization benchmark for nonholonomic robots.")
    p.add_argument("--version", action=Version, nargs=0, help="show the version and exit")
    p.add_argument("--quiet", "-q", action="store_true", help=QUIET_HELP)
    sub = p.add_subparsers(dest="command", required=True)
    for module in COMMANDS:
        module.add_parser(sub)
    from ..bench.cli import add_parser as add_bench

    add_bench(sub, positive_int, quiet_arg)
    limit_help = ("raise a size or cost limit, e.g. steps=1e8 or memory=16GiB (repeatable; names and defaults: "
                  "README, 'Limits')")
    for name in ("run", "validate", "sweep", "gap"):
        sub.choices[name].add_argument("--limit", action="append", default=[], metavar="NAME=VALUE", help=limit_help)
    for name in ("run", "sweep", "plot", "report", "gap"):
        sub.choices[name].add_argument(
            "--overwrite", action="store_true",
            help="write into an existing --out that holds files ftctrl did not write (replacing files of ftctrl's names; "
                 "nothing else is deleted)")
    plugin_parsers = [sp for n, sp in sub.choices.items() if n != "bench"]
    plugin_parsers += [sp for n, sp in sub.choices["bench"]._subparsers._group_actions[0].choices.items()
                       if n in ("run", "verify")]
    for sp in plugin_parsers:
        sp.add_argument("--plugin", action="append", default=[], metavar="MODULE_OR_FILE.py",
                        help="import a module (by name) or a .py file that registers controllers, before anything "
                             "is read (repeatable; entry points of the group ftctrl.plugins load always)")
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: usage errors are bad input
        return EXIT_BAD_INPUT if exc.code else EXIT_OK
    try:
        on_error = skip_broken if args.command == "list" else None  # list shows what works
        args.plugin_specs = plugins.load_all(getattr(args, "plugin", []), on_error)  # before any scenario is read
        code = args.func(args)
        sys.stdout.flush()  # inside the try: a reader that went away is a broken pipe here
        return code
    except BrokenPipeError:  # e.g. `ftctrl list | head -1`: the reader has what it wanted
        quiet_stdout()
        return EXIT_BROKEN_PIPE
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as err:  # e.g. an output directory that cannot be written
        print(f"error: {err.filename or ''}: {err.strerror or err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
