"""Command line: ``ftctrl run | validate | list | keys | report``.

Exit codes: 0 success; 1 a run failed numerically (results are still written, with
``status: failed``); 2 bad input (one line on stderr naming file, key and expectation; nothing
written).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import controllers, scenario
from .config import ConfigError, describe
from .disturbances import PRESETS, term_types
from .resources import bundled_scenarios, resolve_scenario
from .tables import fmt, text_table

EXIT_OK, EXIT_RUN_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def _load(args) -> scenario.Scenario:
    path = resolve_scenario(args.scenario)
    return scenario.load(path, args.set)


def run_table(runs) -> str:
    rows = []
    for r in runs:
        m = r.metrics
        f = r.trajectory.final
        rows.append(
            [
                r.plant,
                r.trajectory.controller,
                r.status,
                m.get("settling_time"),
                m.get("fixed_time_bound"),
                m.get("z12_at_T1"),
                m.get("peak_u0"),
                m.get("peak_u1"),
                m.get("energy"),
                f["x"],
                f["y"],
                f["theta"],
            ]
        )
    headers = ["plant", "controller", "status", "settle[s]", "bound[s]", "|z12|@T1"]
    headers += ["peak|u0|", "peak|u1|", "energy", "x_f", "y_f", "theta_f"]
    return text_table(headers, rows)


def cmd_run(args) -> int:
    from . import results, runner

    scn = _load(args)
    plant = args.plant or scn.plant
    out = Path(args.out) if args.out else Path("results") / scn.name
    runs = runner.run(scn, plant)
    results.write(out, scn, runs)
    print(f"scenario {scn.name}  hash {scn.hash()}  ({scn.n_steps} steps of {scn.control_dt:g} s)")
    print(run_table(runs))
    for r in runs:
        if r.trajectory.failure is not None:
            fl = r.trajectory.failure
            state = ", ".join(f"{k}={fmt(v)}" for k, v in fl.state.items())
            print(f"FAILED [{r.plant}] at t={fl.t:.4f} s: {fl.reason} ({state})")
    print(f"wrote {out}/summary.json")
    return EXIT_OK if all(r.status == "ok" for r in runs) else EXIT_RUN_FAILED


def cmd_validate(args) -> int:
    scn = _load(args)
    print(f"ok: {scn.name} (hash {scn.hash()}, {scn.n_steps} steps, controller {scn.controller.name}/{scn.controller.preset})")
    return EXIT_OK


def cmd_list(args) -> int:
    print("bundled scenarios:")
    for name, path in bundled_scenarios().items():
        try:
            scn = scenario.load(path)
            print(f"  {name:32s} {scn.controller.name}/{scn.controller.preset}, {scn.disturbance.preset}, {scn.description}")
        except ConfigError as err:
            print(f"  {name:32s} INVALID: {err}")
    print("controllers and presets:")
    for name in controllers.names():
        print(f"  {name:14s} presets: {', '.join(sorted(controllers.get(name).presets))}")
    print("disturbance presets: " + ", ".join(PRESETS))
    print("disturbance terms:   " + ", ".join(sorted(term_types())))
    return EXIT_OK


def cmd_keys(args) -> int:
    rows = [list(r) for r in describe(scenario.Scenario)]
    print(text_table(["key", "type", "default", "doc"], rows))
    for name in controllers.names():
        ctrl = controllers.get(name)
        print(f"\ncontroller.gains for {name} (preset paper):")
        print(text_table(["gain", "type", "default", "doc"], [list(r) for r in describe(ctrl.Gains)]))
    return EXIT_OK


def cmd_report(args) -> int:
    from . import report

    out = Path(args.out)
    path = report.write_paper_report(out, quick=args.quick)
    print(f"wrote {path}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ftctrl", description="Fixed-time stabilization benchmark for nonholonomic robots.")
    sub = p.add_subparsers(dest="command", required=True)

    def scenario_args(sp):
        sp.add_argument("scenario", help="scenario YAML file, or the name of a bundled scenario")
        sp.add_argument(
            "--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="override a scenario key (repeatable)"
        )

    sp = sub.add_parser("run", help="run a scenario and write results")
    scenario_args(sp)
    sp.add_argument("--plant", choices=["ideal"], help="plant to run on (default: the scenario's)")
    sp.add_argument("--out", help="results directory (default results/<scenario name>)")
    sp.set_defaults(func=cmd_run)

    sp = sub.add_parser("validate", help="check a scenario without running it")
    scenario_args(sp)
    sp.set_defaults(func=cmd_validate)

    sp = sub.add_parser("list", help="bundled scenarios, controllers, presets")
    sp.set_defaults(func=cmd_list)

    sp = sub.add_parser("keys", help="every scenario key with its type, default and meaning")
    sp.set_defaults(func=cmd_keys)

    sp = sub.add_parser("report", help="reproduction report")
    sp.add_argument("which", choices=["paper"])
    sp.add_argument("--out", required=True, help="directory for REPORT.md")
    sp.add_argument("--quick", action="store_true", help="fewer initial conditions, shorter runs (for tests)")
    sp.set_defaults(func=cmd_report)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: usage errors are bad input
        return EXIT_BAD_INPUT if exc.code else EXIT_OK
    try:
        return args.func(args)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
