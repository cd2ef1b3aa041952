"""``ftctrl run`` and ``ftctrl validate``: one scenario on its plants, the results table."""

from __future__ import annotations

import math
import sys
from pathlib import Path

from .. import outputs, plants
from ..config import ConfigError
from ..resources import resolve_scenario
from ..tables import fmt, run_table
from .common import EXIT_OK, EXIT_RUN_FAILED, load_scenario, plant_arg, quiet_arg, rerun_arg, scenario_args


def add_parser(sub) -> None:
    sp = sub.add_parser("run", help="run a scenario and write results")
    scenario_args(sp)
    sp.add_argument("--plant", type=plant_arg, metavar="PLANT[,PLANT...]",
                    help="plant(s) to run on: ideal, mujoco, both, or a comma-separated list (default: the scenario's)")
    sp.add_argument("--out", help="results directory (default results/<scenario name>)")
    rerun_arg(sp, "off | save:PATH.rrd | spawn | connect:URL | serve[:HOST[:PORT]] (default off; serve keeps serving "
              "until Ctrl-C)")
    quiet_arg(sp)
    sp.set_defaults(func=cmd_run)

    sp = sub.add_parser("validate", help="check a scenario without running it (builds the physics model)")
    scenario_args(sp)
    sp.add_argument("--plant", type=plant_arg, metavar="PLANT[,PLANT...]",
                    help="plant(s) to check: ideal, mujoco, both, or a comma-separated list (default: the scenario's)")
    sp.set_defaults(func=cmd_validate)


def traction_notes(scn, runs) -> list[str]:
    """One line per run whose forces ask for more than the wheels can carry (ratio above 1): the
    heading-0 demand of ``servo_inverse`` (``*_nominal``, what it asks whatever the controller
    does), else the peak over the run (raw forces)."""
    out = []
    for r in runs:
        m = r.metrics
        nominal = "traction_force_ratio_nominal" in m
        f = m.get("traction_force_ratio_nominal" if nominal else "traction_force_ratio")
        t = m.get("traction_torque_ratio_nominal" if nominal else "traction_torque_ratio")
        if f is None or t is None or max(f, t) <= 1.0:
            continue
        fa, ta = m.get("traction_available_force", math.nan), m.get("traction_available_torque", math.nan)
        where = " at heading 0" if nominal else ", peak"
        if f >= t:
            text = f"{f:.3g}x the traction the wheels carry (force{where}: {f * fa:.4g} N against mu N = {fa:.4g} N"
            text += f"; yaw torque {t:.3g}x)" if t > 1.0 else ")"
        else:
            text = (f"{t:.3g}x the traction the wheels carry (yaw torque{where}: {t * ta:.4g} N m against mu N L/2 = "
                    f"{ta:.4g} N m" + (f"; force {f:.3g}x)" if f > 1.0 else ")"))
        why = ("held at heading 0 the wheels cannot carry it (servo_inverse: the force is mostly the servos' b_v D0, "
               "b_v = 2 kv / R^2, so the demand scales with the servo gain kv)" if nominal and f > 1.0
               else "the wheels slide where it peaks")
        out.append(f"note: {scn.name} ({r.plant}) asks for {text}; {why}")
    return out


def cmd_run(args) -> int:
    from .. import results, runner

    scn = load_scenario(args)
    source = str(resolve_scenario(args.scenario))
    plant = args.plant
    out = Path(args.out) if args.out else Path("results") / scn.name
    outputs.check_path(out)
    try:
        built = runner.build_plants(scn, plant)
    except ConfigError as err:  # found while building a plant (e.g. its section)
        raise err.with_source(source) from None
    od = outputs.claim(out, "run", args.overwrite, names=results.file_names(built))
    from ..recording import session

    def make(mode):  # not called for --rerun off: rerun is not imported
        from ..recording.run import Recorder

        return Recorder(mode, od.path, scn, list(built))

    with od, session(args.rerun, od, args.overwrite, make, "recording.rrd") as recorder:
        shape = plants.robot_shape(scn, built, built) if recorder.enabled else None  # an ideal run: the scenario's robot
        if shape is not None:
            from ..recording.scene import RobotShape

            recorder.set_shape(RobotShape(**shape))
        observers = recorder.observers(built)
        from ..progress import Progress

        runs = []
        with Progress(f"ftctrl run {scn.name}", scn.duration * len(built), quiet=args.quiet, part=scn.duration) as bar:
            for i, (name, obj) in enumerate(built.items()):  # one plant at a time, for the display
                bar.stage(name, done=i * scn.duration)
                runs += runner.run(scn, plant, observers, {name: obj})
        for r in runs:
            fl = r.trajectory.failure
            note = plants.failure_note(r.plant, f"{scn.name} ({r.plant})", fl.reason, fl.t) if fl is not None else None
            if note:
                print(note, file=sys.stderr)
        extra = runner.comparisons(runs) or None
        recorder.finish(run_table(runs, markdown=True), {r.plant: r.trajectory.failure for r in runs})
        results.write(out, scn, runs, extra, keep=[recorder.rel] if recorder.rel else (), od=od)
    print(f"scenario {scn.name}  hash {scn.hash()}  ({scn.n_steps} steps of {scn.control_dt:g} s)")
    print(run_table(runs))
    for line in traction_notes(scn, runs):
        print(line)
    for r in runs:
        if r.trajectory.failure is not None:
            fl = r.trajectory.failure
            state = ", ".join(f"{k}={fmt(v)}" for k, v in fl.state.items())
            print(f"FAILED [{r.plant}] at t={fl.t:.4f} s: {fl.reason} ({state})")
    pairs = (extra or {}).get("comparisons") or ([{"from": runs[0].plant, "to": runs[1].plant, **extra["comparison"]}]
                                                if extra else [])
    for cmp in pairs:
        print(
            f"{cmp['from']} vs {cmp['to']}: max position deviation "
            f"{fmt(cmp['max_position_deviation'])} m, max heading deviation {fmt(cmp['max_heading_deviation'])} rad, "
            f"settling-time difference {fmt(cmp['settling_time_difference'])} s"
        )
    others = [f"{out}/{name}" for name in results.file_names(r.plant for r in runs) if name != "summary.json"]
    print(", ".join([f"wrote {out}/summary.json", *others]))  # every file of the run, one line
    recorder.wait()  # the recording's path; --rerun serve: keeps serving until Ctrl-C / SIGTERM
    return EXIT_OK if all(r.status == "ok" for r in runs) else EXIT_RUN_FAILED


def cmd_validate(args) -> int:
    from .. import runner

    scn = load_scenario(args)
    source = str(resolve_scenario(args.scenario))
    try:
        runner.build_plants(scn, args.plant)  # built, and so checked
    except ConfigError as err:
        raise err.with_source(source) from None
    print(f"ok: {scn.name} (hash {scn.hash()}, {scn.n_steps} steps, controller {scn.controller.name}/{scn.controller.preset})")
    return EXIT_OK

