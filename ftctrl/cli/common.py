"""What every command shares: exit codes, argument types, the scenario loader with its size and
cost checks, ``note:`` lines, the version."""

from __future__ import annotations

import argparse
import os
import sys

from .. import limits, plugins, scenario
from ..config import ConfigError
from ..resources import resolve_scenario

EXIT_OK, EXIT_RUN_FAILED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, as a shell reports a command killed by a closed pipe


def limits_of(args) -> limits.Limits:
    return limits.parse(getattr(args, "limit", None) or [])


def load_scenario(args) -> scenario.Scenario:
    """Load the scenario and check its size and cost for the plants it will run on (exit 2 with
    the estimate), before anything is built; warnings go to stderr, one line each."""
    path = resolve_scenario(args.scenario)
    lim = limits_of(args)
    scn = scenario.load(path, args.set, lim)
    plant = getattr(args, "plant", None)
    if plant is not None:
        scenario.PlantList._from_mapping(plant, "--plant")  # names checked once the plugins are in
    try:
        notes = limits.check_run(scn, runner_plants(scn, plant), lim)
    except ConfigError as err:
        raise err.with_source(str(path)) from None
    for text in scenario.warnings(scn):
        print(f"warning: {path}: {text}", file=sys.stderr)
    print_notes(notes)
    return scn


def print_notes(notes) -> None:
    """One ``note:`` line on stderr for each setting a plant chose itself (its plan's notes)."""
    for note in notes:
        print(f"note: {note}", file=sys.stderr)


def runner_plants(scn, plant) -> list[str]:
    from .. import runner

    return runner.plants_of(scn, plant)


def skip_broken(err: ConfigError) -> None:
    """``ftctrl list`` and ``--version`` go on past a broken entry point: one line on stderr."""
    print(f"warning: {err} (skipped)", file=sys.stderr)


class Version(argparse.Action):
    """``--version``: the version, with the entry points loaded (a broken one is one warning line)."""

    def __call__(self, parser, namespace, values, option_string=None):
        try:
            plugins.load_entry_points(on_error=skip_broken)
        except ConfigError as err:  # not a broken import (those are skipped): still one line
            skip_broken(err)
        print(f"ftctrl {version()}")
        parser.exit(EXIT_OK)


class Parser(argparse.ArgumentParser):
    """Usage errors are one line on stderr (exit 2), like every other bad input."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


def plant_arg(text: str):
    """``--plant ideal`` / ``both`` / ``ideal,mujoco`` (checked against the registry when used,
    after the plugins have loaded)."""
    items = [x.strip() for x in text.split(",")]
    if not all(items):
        raise argparse.ArgumentTypeError(f"expected a plant name or a comma-separated list, got {text!r}")
    return items[0] if len(items) == 1 else items


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def version() -> str:
    """The installed distribution's version (importlib.metadata), else the package's ``__version__``."""
    from importlib import metadata

    try:
        return metadata.version("ftctrl")
    except metadata.PackageNotFoundError:
        from .. import __version__

        return __version__


def quiet_stdout() -> None:
    """After a broken pipe: point stdout at devnull so the interpreter's final flush is silent
    (https://docs.python.org/3/library/signal.html#note-on-sigpipe)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout without a file descriptor (e.g. captured in-process)
        pass



QUIET_HELP = "no progress display on stderr (it is shown only when stderr is a terminal)"


def quiet_arg(sp) -> None:
    """``--quiet`` also after the command; SUPPRESS keeps a ``--quiet`` given before it."""
    sp.add_argument("--quiet", "-q", action="store_true", default=argparse.SUPPRESS, help=QUIET_HELP)


def scenario_args(sp) -> None:
    sp.add_argument("scenario", help="scenario YAML file, or the name of a bundled scenario")
    sp.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="override a scenario key (repeatable)")


def rerun_arg(sp, help: str) -> None:
    sp.add_argument("--rerun", default="off", metavar="MODE", help=help)
