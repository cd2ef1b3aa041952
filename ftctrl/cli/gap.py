"""``ftctrl gap``: the scenario's controller on a ladder of plants, one effect per rung (:mod:`ftctrl.gap`)."""

from __future__ import annotations

import sys
from pathlib import Path

from .. import limits, outputs, plants, scenario
from ..config import ConfigError
from ..resources import resolve_scenario
from ..tables import run_table
from .common import EXIT_OK, limits_of, print_notes, quiet_arg, rerun_arg, scenario_args


def add_parser(sub) -> None:
    sp = sub.add_parser("gap", help="the reality gap: the scenario's controller on a ladder of plants, one effect per rung")
    scenario_args(sp)
    sp.add_argument("--ladder", help="ladder YAML file (default: the bundled default ladder, ftctrl/ladders/default.yaml)")
    sp.add_argument("--out", help="results directory (default results/<scenario name>-gap)")
    rerun_arg(sp, "a recording with every rung's robot overlaid")
    quiet_arg(sp)
    sp.set_defaults(func=cmd_gap)


def cmd_gap(args) -> int:
    from .. import gap

    lim = limits_of(args)
    path = resolve_scenario(args.scenario)
    scn = scenario.load(path, args.set, lim)
    data = scenario.load_data(path, args.set, lim)
    ladder, ladder_source = gap.load_ladder(args.ladder, lim)
    rungs = gap.resolve(data, ladder, str(path))
    notes: list[str] = []
    for r in rungs:
        if r.scenario is not None:
            try:
                notes += [n for n in limits.check_run(r.scenario, [r.rung.plant], lim) if n not in notes]
            except ConfigError as err:
                raise err.with_source(f"{path} (ladder rung {r.rung.name})") from None
    print_notes(notes)
    out = Path(args.out) if args.out else Path("results") / f"{scn.name}-gap"
    outputs.check_path(out)
    od = outputs.claim(out, "gap", args.overwrite, names=gap.file_names(rungs))
    names = [r.rung.name for r in rungs if r.scenario is not None]
    kinds = {r.rung.name: r.rung.plant for r in rungs if r.scenario is not None}
    from ..recording import session

    def make(mode):  # every rung's robot, its own colour (not called for --rerun off: rerun is not imported)
        from ..recording.run import Recorder

        return Recorder(mode, od.path, scn, names, kinds=kinds)

    with od, session(args.rerun, od, args.overwrite, make, "recording.rrd") as recorder:
        shape = plants.robot_shape(scn, dict.fromkeys(kinds.values())) if recorder.enabled else None
        if shape is not None:
            from ..recording.scene import RobotShape

            recorder.set_shape(RobotShape(**shape))
        observers = recorder.observers(names)
        from ..progress import Progress

        with Progress(f"ftctrl gap {scn.name}", scn.duration * len(names), quiet=args.quiet, part=scn.duration):
            rows, runs, summary = gap.run_ladder(rungs, observers)
        if recorder.enabled:
            import dataclasses

            named = [dataclasses.replace(run, plant=name) for name, run in runs.items()]  # rows named by rung
            recorder.finish(run_table(named, markdown=True) + "\n\n" + summary["line"],
                            {name: run.trajectory.failure for name, run in runs.items()})
        gap.write(od, scn, ladder, ladder_source, rungs, rows, runs, summary)
    print(f"scenario {scn.name} (controller {scn.controller.name}/{scn.controller.preset}) on ladder {ladder.name}:")
    print(gap.table(rows))
    print(summary["line"])
    for line in gap.one_effect_problems(rungs):  # a ladder of one's own may change several effects at once
        print(f"note: {line} (ftctrl.gap.EFFECT_GROUPS; gap.json lists the changes)", file=sys.stderr)
    print(f"wrote {out}/gap.json")
    recorder.wait()  # the recording's path; --rerun serve: keeps serving until Ctrl-C / SIGTERM
    return EXIT_OK

