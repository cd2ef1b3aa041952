"""Command line: ``ftctrl run | validate | list | keys | report``.

Exit codes: 0 success; 1 a run failed numerically (results are still written, with
``status: failed``); 2 bad input (one line on stderr naming file, key and expectation; nothing
written); 141 the reader of stdout went away (``ftctrl list | head -1``), silently.

Plugins (``--plugin``, and the entry points of the group ``ftctrl.plugins``; see
:mod:`ftctrl.plugins`) are imported before the command reads anything.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
from pathlib import Path

from . import controllers, limits, outputs, plugins, scenario
from .config import ConfigError, describe
from .disturbances import PRESETS, term_types
from .resources import bundled_scenarios, resolve_scenario
from .tables import fmt, markdown_table, text_table

EXIT_OK, EXIT_RUN_FAILED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, as a shell reports a command killed by a closed pipe


def _limits(args) -> limits.Limits:
    return limits.parse(getattr(args, "limit", None) or [])


def _load(args) -> scenario.Scenario:
    """Load the scenario and check its size and cost for the plants it will run on (exit 2 with
    the estimate), before anything is built; warnings go to stderr, one line each."""
    path = resolve_scenario(args.scenario)
    lim = _limits(args)
    scn = scenario.load(path, args.set, lim)
    plant = getattr(args, "plant", None)
    if plant is not None:
        scenario.PlantList._from_mapping(plant, "--plant")  # names checked once the plugins are in
    try:
        limits.check_run(scn, runner_plants(scn, plant), lim)
    except ConfigError as err:
        raise err.with_source(str(path)) from None
    for text in scenario.warnings(scn):
        print(f"warning: {path}: {text}", file=sys.stderr)
    return scn


def runner_plants(scn, plant) -> list[str]:
    from . import runner

    return runner.plants_of(scn, plant)


def _check_physics_cost(scn, built: dict, args, source: str) -> None:
    phys = built.get("mujoco")
    if phys is not None:
        try:
            limits.check_physics_steps(scn, phys.n_sub, _limits(args))
        except ConfigError as err:
            raise err.with_source(source) from None


def _plant_notes(built: dict) -> None:
    """One ``note:`` line on stderr for each setting a plant chose itself (the physics timestep)."""
    note = getattr(built.get("mujoco"), "timestep_note", None)
    if note:
        print(f"note: {note}", file=sys.stderr)


RUN_TABLE_LEGEND = (
    "settle[s]: settling time (|x|, |y|, |theta| within the tolerance to the end; 'never settled': still outside at "
    "the end); bound[s]: fixed-time bound T1 + T_z0; |z12|@T1: max(|z1|, |z2|) just after T1; peak|u0| [m/s], "
    "peak|u1| [1/s]: max |u|; energy: integral of u0^2 + u1^2 dt (mixed units); x_f, y_f [m], theta_f [rad]: final "
    "pose; -: none (a failed run, or no bound)"
)
TRACTION_LEGEND = ("; traction F, traction M: peak |chassis force| / (mu N) and |yaw torque| / (mu N L/2) the disturbance "
                   "wrench or raw forces asked of the wheels (N: their normal load)")


def _settle_cell(r):
    st = r.metrics.get("settling_time")
    return "never settled" if st is None and r.status == "ok" else st


def run_table(runs, markdown: bool = False) -> str:
    """The results of ``ftctrl run``, one row per plant, with a one-line legend."""
    rows = []
    for r in runs:
        m = r.metrics
        f = r.trajectory.final
        rows.append(
            [
                r.plant,
                r.trajectory.controller,
                r.status,
                _settle_cell(r),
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
    legend = RUN_TABLE_LEGEND
    if any("traction_force_ratio" in r.metrics for r in runs):  # a run with forces: what they ask of the wheels
        headers += ["traction F", "traction M"]
        for row, r in zip(rows, runs):
            row += [r.metrics.get("traction_force_ratio"), r.metrics.get("traction_torque_ratio")]
        legend += TRACTION_LEGEND
    table = (markdown_table if markdown else text_table)(headers, rows)
    return table + ("\n\n" if markdown else "\n") + legend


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


def _rerun_target(mode: str, od: outputs.OutputDir, overwrite: bool, fallback: str) -> tuple[str, str | None]:
    """The rerun mode with its save path resolved (``save`` alone: ``<out>/<fallback>``) and
    checked before the run: a recording inside the output directory must not replace a file
    ftctrl did not write, one outside must not exist (unless ``--overwrite``). Returns the
    mode and the path relative to the output directory when it lies inside it."""
    from .recording import parse_mode

    try:
        kind, target = parse_mode(mode)
    except ValueError as err:
        raise ConfigError("--rerun", str(err), mode, source="command line") from None
    if kind == "save":
        target = target or str(od.path / fallback)
        return f"save:{target}", outputs.check_target(target, od, overwrite, f"--rerun save:{target}")
    if kind in ("spawn", "connect"):  # may fall back to saving <out>/<fallback>
        od.check_names([fallback])
    return mode, None


def cmd_run(args) -> int:
    from . import results, runner

    scn = _load(args)
    source = str(resolve_scenario(args.scenario))
    plant = args.plant
    out = Path(args.out) if args.out else Path("results") / scn.name
    outputs.check_path(out)
    try:
        built = runner.build_plants(scn, plant)
    except ConfigError as err:  # found while building a plant (e.g. the mujoco: section)
        raise err.with_source(source) from None
    _plant_notes(built)
    _check_physics_cost(scn, built, args, source)
    od = outputs.claim(out, "run", args.overwrite, names=results.file_names(built))
    with od:
        mode, rec_rel = (args.rerun, None) if args.rerun == "off" else _rerun_target(args.rerun, od, args.overwrite,
                                                                                       "recording.rrd")
        recorder = None
        observers = {}
        if mode != "off":
            from .recording import Recorder, RobotShape

            recorder = Recorder(mode, od.path, scn, list(built))
            if recorder.path is not None:
                rec_rel = od.rel(recorder.path)
                if rec_rel is not None:
                    od.register([rec_rel])
            phys = built.get("mujoco")
            from .plants.mujoco.config import DEFAULT_MODEL
            from .plants.mujoco_entry import robot_shape, shape_of

            if phys is not None:
                recorder.set_shape(RobotShape(**shape_of(phys.geo)))
            elif scn.mujoco.model != DEFAULT_MODEL:  # an ideal run drawn as the scenario's own robot
                with contextlib.suppress(ConfigError):
                    recorder.set_shape(RobotShape(**robot_shape(scn)))
            observers = {name: recorder.observer(name) for name in built}
        from .progress import Progress, mujoco_note

        runs = []
        with Progress(f"ftctrl run {scn.name}", scn.duration * len(built), quiet=args.quiet, part=scn.duration) as bar:
            for i, (name, obj) in enumerate(built.items()):  # one plant at a time, for the display
                bar.stage(name, done=i * scn.duration)
                runs += runner.run(scn, plant, observers, {name: obj})
        for r in runs:
            fl = r.trajectory.failure
            note = mujoco_note(f"{scn.name} ({r.plant})", fl.reason, fl.t) if fl is not None else None
            if note:
                print(note, file=sys.stderr)
        extra = runner.comparisons(runs) or None
        if recorder is not None:
            for r in runs:
                recorder.failure(r.plant, r.trajectory.failure)
            recorder.finish(run_table(runs, markdown=True))
        results.write(out, scn, runs, extra, keep=[rec_rel] if rec_rel else (), od=od)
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
    if recorder is not None and recorder.path is not None:
        print(f"wrote rerun recording {recorder.path}")
    if recorder is not None:
        sys.stdout.flush()
        recorder.wait()  # --rerun serve: keeps serving until Ctrl-C / SIGTERM
    return EXIT_OK if all(r.status == "ok" for r in runs) else EXIT_RUN_FAILED


def cmd_validate(args) -> int:
    from . import runner

    scn = _load(args)
    source = str(resolve_scenario(args.scenario))
    try:
        built = runner.build_plants(scn, args.plant)
    except ConfigError as err:
        raise err.with_source(source) from None
    _plant_notes(built)
    _check_physics_cost(scn, built, args, source)
    print(f"ok: {scn.name} (hash {scn.hash()}, {scn.n_steps} steps, controller {scn.controller.name}/{scn.controller.preset})")
    return EXIT_OK


def cmd_list(args) -> int:
    print("bundled scenarios:")
    for name, path in bundled_scenarios().items():
        try:
            scn = scenario.load(path)
            desc = scn.description or "-"
            ctrl = f"{scn.controller.name}/{scn.controller.preset}"
            print(f"  {name:32s} {str(scn.plant):6s} {ctrl}, {scn.disturbance.preset}: {desc}")
        except ConfigError as err:
            print(f"  {name:32s} INVALID: {err}")
    print(robots_text())
    print("controllers and presets:")
    width = max(14, *(len(n) for n in controllers.names()))
    for name in controllers.names():
        ctrl = controllers.get(name)
        doc = (ctrl.__doc__ or "").strip().splitlines()[0] if ctrl.__doc__ else ""
        print(f"  {name:{width}s} presets: {', '.join(sorted(ctrl.presets))}")
        if doc:
            print(f"  {'':{width}s}   {doc.replace('``', '')} (default preset {ctrl.default_preset}; docs: {ctrl.__module__})")
    print("disturbance presets: " + ", ".join(PRESETS))
    print("disturbance terms:   " + ", ".join(sorted(term_types())))
    return EXIT_OK


def robots_text() -> str:
    """``ftctrl list``'s robots: each bundled robot and variant with its key numbers, read from its
    compiled model (:func:`ftctrl.plants.mujoco.model.robot_summary`)."""
    from . import robots
    from .plants.mujoco import model as mdl
    from .plants.mujoco.config import MujocoSpec

    rows, bad = [], []
    for name in robots.bundled():
        for label in [name] + [f"{name}:{v}" for v in robots.variants(name)]:
            try:
                k = mdl.robot_summary(MujocoSpec(model=label))
            except ConfigError as err:
                bad.append(f"  {label} INVALID: {err}")
                continue
            rows.append([label, f"{k['mass']:.4g} kg", f"{k['wheel_radius']:.4g} m", f"{k['track']:.4g} m",
                         f"{k['wheel_speed_limit']:.4g} rad/s", f"{k['v_max']:.3g} m/s", f"{k['omega_max']:.3g} rad/s",
                         f"{k['torque_limit']:.3g} N m", f"{k['kv']:.4g} N m s"])
    table = text_table(["robot", "mass", "wheel radius", "track", "wheel speed limit", "speed limit", "yaw limit",
                        "torque limit", "servo kv"], rows)
    lines = ["robots (mujoco.model: NAME or NAME:VARIANT; numbers from the compiled model):"]
    lines += ["  " + ln.rstrip() for ln in table.splitlines()] + bad
    return "\n".join(lines)


def keys_text(markdown: bool = False) -> str:
    """Every scenario key, and every gain of every controller, with type, default and meaning."""
    table = markdown_table if markdown else text_table
    out = []
    if markdown:
        out += ["# Scenario keys", "", "Generated by `ftctrl keys --markdown`; tests check it is current.", ""]
        out += ["Keys marked (required) must be given; every other key takes the default shown.", ""]
    rows = [list(r) for r in describe(scenario.Scenario)]
    i = next(i for i, r in enumerate(rows) if r[0] == "controller")
    rows[i : i + 1] = [
        ["controller", "mapping", "", "controller, preset, gain overrides"],
        ["controller.name", "a registered controller", "'anftsmc'", "one of " + ", ".join(controllers.names())],
        ["controller.preset", "a preset of that controller", "the controller's default",
         "'paper' (the default of the paper's controllers) holds the printed values; the baselines have no 'paper' preset"],
        ["controller.gains", "mapping", "{}", "overrides of the preset's gains (tables below)"],
    ]
    out.append(table(["key", "type", "default", "doc"], rows))
    for name in controllers.names():
        ctrl = controllers.get(name)
        out.append("")
        head = (f"controller.gains for {name} (defaults = preset {ctrl.default_preset}; "
                f"presets: {', '.join(sorted(ctrl.presets))})")
        out += [f"## {head}", ""] if markdown else [head]
        out.append(table(["gain", "type", "default", "doc"], [list(r) for r in describe(ctrl.Gains)]))
    out.append("")
    head = "disturbance terms (entries of disturbance.D0 / disturbance.D1, each with `type:`)"
    out += [f"## {head}", ""] if markdown else [head]
    for kind, cls in sorted(term_types().items()):
        out.append("")
        out.append(f"`type: {kind}`: {(cls.__doc__ or '').strip().splitlines()[0]}")
        out.append("")
        out.append(table(["key", "type", "default", "doc"], [list(r) for r in describe(cls)]))
    from . import sweep as sweep_mod

    sections = (("sweep files (ftctrl sweep FILE)", sweep_mod.SweepSpec), ("sweep axes (entries of axes:)", sweep_mod.Axis),
                ("random axis", sweep_mod.RandomAxis), ("initial axis", sweep_mod.InitialAxis),
                ("distributions of a random axis", sweep_mod.Distribution))
    for title, cls in sections:
        out.append("")
        out += [f"## {title}", ""] if markdown else [title]
        out.append(table(["key", "type", "default", "doc"], [list(r) for r in describe(cls)]))
    return "\n".join(out) + "\n"


def cmd_keys(args) -> int:
    print(keys_text(args.markdown), end="")
    return EXIT_OK


def cmd_plot(args) -> int:
    from .plotting import PlottingUnavailable, plot_gap, plot_results, plot_sweep

    d = Path(args.results)
    is_sweep = (d / "results.parquet").exists()
    is_gap = (d / "gap.json").exists()
    if not (d / "summary.json").exists() and not is_sweep and not is_gap:
        raise ConfigError("", "a results directory (summary.json from ftctrl run, results.parquet from ftctrl sweep, or "
                          "gap.json from ftctrl gap)", str(d), source=str(d))
    fig_out = Path(args.out) if args.out else d / "figures"
    od = outputs.claim(fig_out, "figures", args.overwrite)
    with od:
        stage = od.stage()
        try:
            plot = plot_gap if is_gap else (plot_sweep if is_sweep else plot_results)
            staged = plot(d, stage)
        except PlottingUnavailable as err:
            raise ConfigError("ftctrl plot", f"!{err}", source="command line") from None
        od.commit(stage)
    for p in staged:
        print(f"wrote {od.path / p.relative_to(stage)}")
    return EXIT_OK


def cmd_sweep(args) -> int:
    from . import sweep as sweep_mod

    sw = sweep_mod.load(args.sweep, _limits(args))
    out = Path(args.out) if args.out else Path("results") / sw.name
    od = outputs.claim(out, "sweep", args.overwrite, names=sweep_mod.SWEEP_FILES)
    recorder = None
    with od:
        if args.rerun != "off":
            from .recording import SweepRecorder

            mode, _ = _rerun_target(args.rerun, od, args.overwrite, "sweep.rrd")
            recorder = SweepRecorder(mode, od.path, sw)
            rel = od.rel(recorder.path) if recorder.path is not None else None
            if rel is not None:
                od.register([rel])
        counts = sweep_mod.execute(sw, out, args.executor, args.workers, args.scheduler,
                                   observer=recorder.add if recorder else None, plugins=tuple(args.plugin_specs), od=od,
                                   quiet=args.quiet)
        if recorder is not None:
            recorder.finish()
    print(f"sweep {sw.name}: {counts['total']} runs ({counts['skipped']} already done), {counts['failed_runs']} newly failed, "
          f"{counts['failed_total']} failed in all")
    print(f"wrote {out}/results.parquet ({counts['rows']} rows)")
    if recorder is not None and recorder.path is not None:
        print(f"wrote {recorder.path}")
    if recorder is not None:
        sys.stdout.flush()
        recorder.wait()  # --rerun serve: keeps serving until Ctrl-C / SIGTERM
    return EXIT_RUN_FAILED if counts["failed_total"] else EXIT_OK


def cmd_report(args) -> int:
    from . import report

    od = outputs.claim(Path(args.out), "report", args.overwrite, names=["REPORT.md", "report.json"])
    with od:
        path = report.write_paper_report(od.path, quick=args.quick, od=od, quiet=args.quiet, workers=args.workers)
    print(f"wrote {path}")
    return EXIT_OK


def cmd_gap(args) -> int:
    from . import gap

    lim = _limits(args)
    path = resolve_scenario(args.scenario)
    scn = scenario.load(path, args.set, lim)
    data = scenario.load_data(path, args.set, lim)
    ladder, ladder_source = gap.load_ladder(args.ladder, lim)
    rungs = gap.resolve(data, ladder, str(path))
    for r in rungs:
        if r.scenario is not None:
            try:
                limits.check_run(r.scenario, [r.rung.plant], lim)
            except ConfigError as err:
                raise err.with_source(f"{path} (ladder rung {r.rung.name})") from None
    out = Path(args.out) if args.out else Path("results") / f"{scn.name}-gap"
    outputs.check_path(out)
    od = outputs.claim(out, "gap", args.overwrite, names=gap.file_names(rungs))
    with od:
        recorder = None
        observers = {}
        names = [r.rung.name for r in rungs if r.scenario is not None]
        if args.rerun != "off":
            from .recording import Recorder, RobotShape

            mode, _ = _rerun_target(args.rerun, od, args.overwrite, "recording.rrd")
            kinds = {r.rung.name: r.rung.plant for r in rungs if r.scenario is not None}
            recorder = Recorder(mode, od.path, scn, names, kinds=kinds)  # every rung's robot, its own colour
            rel = od.rel(recorder.path) if recorder.path is not None else None
            if rel is not None:
                od.register([rel])
            if "mujoco" in kinds.values():
                from .plants.mujoco_entry import robot_shape

                recorder.set_shape(RobotShape(**robot_shape(scn)))
            observers = {name: recorder.observer(name) for name in names}
        from .progress import Progress

        with Progress(f"ftctrl gap {scn.name}", scn.duration * len(names), quiet=args.quiet, part=scn.duration):
            rows, runs, summary = gap.run_ladder(rungs, observers)
        if recorder is not None:
            import dataclasses

            for name, run in runs.items():
                recorder.failure(name, run.trajectory.failure)
            named = [dataclasses.replace(run, plant=name) for name, run in runs.items()]  # rows named by rung
            recorder.finish(run_table(named, markdown=True) + "\n\n" + summary["line"])
        gap.write(od, scn, ladder, ladder_source, rungs, rows, runs, summary)
    print(f"scenario {scn.name} (controller {scn.controller.name}/{scn.controller.preset}) on ladder {ladder.name}:")
    print(gap.table(rows))
    print(summary["line"])
    for line in gap.one_effect_problems(rungs):  # a ladder of one's own may change several effects at once
        print(f"note: {line} (ftctrl.gap.EFFECT_GROUPS; gap.json lists the changes)", file=sys.stderr)
    print(f"wrote {out}/gap.json")
    if recorder is not None and recorder.path is not None:
        print(f"wrote rerun recording {recorder.path}")
    if recorder is not None:
        sys.stdout.flush()
        recorder.wait()  # --rerun serve: keeps serving until Ctrl-C / SIGTERM
    return EXIT_OK


def _skip_broken(err: ConfigError) -> None:
    """``ftctrl list`` and ``--version`` go on past a broken entry point: one line on stderr."""
    print(f"warning: {err} (skipped)", file=sys.stderr)


class _Version(argparse.Action):
    """``--version``: the version, with the entry points loaded (a broken one is one warning line)."""

    def __call__(self, parser, namespace, values, option_string=None):
        try:
            plugins.load_entry_points(on_error=_skip_broken)
        except ConfigError as err:  # not a broken import (those are skipped): still one line
            _skip_broken(err)
        print(f"ftctrl {version()}")
        parser.exit(EXIT_OK)


class _Parser(argparse.ArgumentParser):
    """Usage errors are one line on stderr (exit 2), like every other bad input."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


def _plant_arg(text: str):
    """``--plant ideal`` / ``both`` / ``ideal,mujoco`` (checked against the registry when used,
    after the plugins have loaded)."""
    items = [x.strip() for x in text.split(",")]
    if not all(items):
        raise argparse.ArgumentTypeError(f"expected a plant name or a comma-separated list, got {text!r}")
    return items[0] if len(items) == 1 else items


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="ftctrl", description="Fixed-time stabilization benchmark for nonholonomic robots.")
    p.add_argument("--version", action=_Version, nargs=0, help="show the version and exit")
    quiet_help = "no progress display on stderr (it is shown only when stderr is a terminal)"
    p.add_argument("--quiet", "-q", action="store_true", help=quiet_help)
    sub = p.add_subparsers(dest="command", required=True)

    def quiet_arg(sp):  # also after the command; SUPPRESS keeps a --quiet given before it
        sp.add_argument("--quiet", "-q", action="store_true", default=argparse.SUPPRESS, help=quiet_help)

    def scenario_args(sp):
        sp.add_argument("scenario", help="scenario YAML file, or the name of a bundled scenario")
        sp.add_argument(
            "--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="override a scenario key (repeatable)"
        )

    sp = sub.add_parser("run", help="run a scenario and write results")
    scenario_args(sp)
    sp.add_argument("--plant", type=_plant_arg, metavar="PLANT[,PLANT...]",
                    help="plant(s) to run on: ideal, mujoco, both, or a comma-separated list (default: the scenario's)")
    sp.add_argument("--out", help="results directory (default results/<scenario name>)")
    sp.add_argument(
        "--rerun", default="off", metavar="MODE",
        help="off | save:PATH.rrd | spawn | connect:URL | serve[:HOST[:PORT]] (default off; serve keeps serving until Ctrl-C)"
    )
    quiet_arg(sp)
    sp.set_defaults(func=cmd_run)

    sp = sub.add_parser("validate", help="check a scenario without running it (builds the physics model)")
    scenario_args(sp)
    sp.add_argument("--plant", type=_plant_arg, metavar="PLANT[,PLANT...]",
                    help="plant(s) to check: ideal, mujoco, both, or a comma-separated list (default: the scenario's)")
    sp.set_defaults(func=cmd_validate)

    sp = sub.add_parser("list", help="bundled scenarios, controllers, presets")
    sp.set_defaults(func=cmd_list)

    sp = sub.add_parser("keys", help="every scenario key with its type, default and meaning")
    sp.add_argument("--markdown", action="store_true", help="Markdown (docs/scenarios.md)")
    sp.set_defaults(func=cmd_keys)

    sp = sub.add_parser("sweep", help="many runs over axes; resumable results.parquet")
    sp.add_argument("sweep", help="sweep YAML file")
    sp.add_argument("--out", help="results directory (default results/<sweep name>); rerun to resume")
    sp.add_argument("--executor", choices=["local", "dask"], default="local")
    sp.add_argument("--scheduler", help="Dask scheduler address (default: a LocalCluster on loopback)")
    sp.add_argument("--workers", type=_positive_int, default=1, help="worker processes (local: a process pool), >= 1")
    sp.add_argument("--rerun", default="off", metavar="MODE",
                    help="a recording of the runs as they finish: off | save:PATH.rrd | spawn | connect:URL | "
                         "serve[:HOST[:PORT]]")
    quiet_arg(sp)
    sp.set_defaults(func=cmd_sweep)

    sp = sub.add_parser("gap", help="the reality gap: the scenario's controller on a ladder of plants, one effect per rung")
    scenario_args(sp)
    sp.add_argument("--ladder", help="ladder YAML file (default: the bundled default ladder, ftctrl/ladders/default.yaml)")
    sp.add_argument("--out", help="results directory (default results/<scenario name>-gap)")
    sp.add_argument("--rerun", default="off", metavar="MODE", help="a recording with every rung's robot overlaid")
    quiet_arg(sp)
    sp.set_defaults(func=cmd_gap)

    sp = sub.add_parser("plot", help="PNG figures from a run or sweep results directory (needs matplotlib)")
    sp.add_argument("results", help="results directory written by ftctrl run or ftctrl sweep")
    sp.add_argument("--out", help="figure directory (default RESULTS/figures)")
    quiet_arg(sp)
    sp.set_defaults(func=cmd_plot)

    sp = sub.add_parser("report", help="reproduction report")
    sp.add_argument("which", choices=["paper"])
    sp.add_argument("--out", required=True, help="directory for REPORT.md")
    sp.add_argument("--quick", action="store_true", help="fewer initial conditions, shorter runs (for tests)")
    sp.add_argument("--workers", type=_positive_int, default=None,
                    help="worker processes for the runs and the sensitivity sweep, >= 1 (default: one per CPU; 1 with --quick)")
    quiet_arg(sp)
    sp.set_defaults(func=cmd_report)
    from .bench.cli import add_parser as add_bench

    add_bench(sub, _positive_int, quiet_arg)
    from .tune import add_parser as add_tune

    add_tune(sub, _positive_int, quiet_arg)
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


def version() -> str:
    """The installed distribution's version (importlib.metadata), else the package's ``__version__``."""
    from importlib import metadata

    try:
        return metadata.version("ftctrl")
    except metadata.PackageNotFoundError:
        from . import __version__

        return __version__


def _quiet_stdout() -> None:
    """After a broken pipe: point stdout at devnull so the interpreter's final flush is silent
    (https://docs.python.org/3/library/signal.html#note-on-sigpipe)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout without a file descriptor (e.g. captured in-process)
        pass


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: usage errors are bad input
        return EXIT_BAD_INPUT if exc.code else EXIT_OK
    try:
        on_error = _skip_broken if args.command == "list" else None  # list shows what works
        args.plugin_specs = plugins.load_all(getattr(args, "plugin", []), on_error)  # before any scenario is read
        code = args.func(args)
        sys.stdout.flush()  # inside the try: a reader that went away is a broken pipe here
        return code
    except BrokenPipeError:  # e.g. `ftctrl list | head -1`: the reader has what it wanted
        _quiet_stdout()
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
