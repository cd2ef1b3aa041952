"""Every command shown in the documentation, what it is expected to do, and a runner for it.

:func:`shown` finds the commands in README.md, docs/*.md, benchmarks/README.md and models/*/*.md:

- each line of a fenced ``bash``/``sh``/``shell``/``console`` block (``\\`` continuations joined,
  a trailing ``# comment`` split off, comment-only lines skipped);
- each line of an indented code block that starts like a command (``ftctrl``, ``python``,
  ``.venv/bin/...``);
- each inline code span that starts like a command in a table row or after ``Command:`` (the
  benchmark pages list their commands that way).

Inline code in running prose names a command (`ftctrl report paper` as the name of the report), it
does not show one, and is not collected.

:data:`REGISTRY` maps each command, exactly as shown, to a :class:`Doc`: its tier (``fast``: a few
seconds; ``slow``: longer; both run by ``.ci/docs_check``, independent chains of commands two at a
time; ``ci``: ``.ci/run``'s set-up step; ``not run``: with the reason),
its expected exit code and what else must hold afterwards. ``tests/test_docs_commands.py`` fails when
the docs show a command the registry lacks, or the registry holds one the docs no longer show.

Each command runs with ``bash -c`` in a fresh temporary directory, with the directory of the running
Python first on ``PATH`` (so ``ftctrl`` and ``python`` are the environment under test), stdin from
/dev/null and no ``DISPLAY``: nothing is written into the checkout. Files a command needs are put
there first (:data:`SETUPS`). Run from the repository root::

    python tests/docs_commands.py --list          # every command: file:line, tier, exit code
    python tests/docs_commands.py --list --json   # the same, machine-readable
    python tests/docs_commands.py all             # run a tier (fast | slow | all), report times
    python tests/docs_commands.py fast --jobs 1   # one command at a time (default: 2 chains at once)
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC_GLOBS = ("README.md", "docs/*.md", "benchmarks/README.md", "models/*/*.md")
SHELL_LANGS = {"bash", "sh", "shell", "console"}
FENCE = re.compile(r"^\s*(```+|~~~+)\s*([\w+-]*)")
COMMAND_START = re.compile(r"^(?:[A-Z_][A-Z0-9_]*=\S*\s+)*(?:(?:ftctrl|python3?)(?:\s|$)|\.venv/bin/\S)")
CODE_SPAN = re.compile(r"`([^`]+)`")
FILE_HEADER = re.compile(r"^# (\S+\.(?:py|yaml|yml|toml))(?::|\s|$)")


@dataclass(frozen=True)
class Shown:
    """A command as the docs show it."""

    text: str  # the command, its trailing comment removed
    file: str  # relative to the repository root
    line: int  # 1-based
    comment: str = ""  # the trailing "# ..." comment without the "#"


def split_comment(line: str) -> tuple[str, str]:
    """``cmd  # note`` -> ("cmd", "note"): a ``#`` after whitespace and outside quotes starts a comment."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip(), line[i + 1 :].strip()
    return line.rstrip(), ""


def parse(text: str, file: str) -> list[Shown]:
    """The commands shown in one Markdown text (see the module docstring for what counts)."""
    out: list[Shown] = []
    lines = text.splitlines()
    fence = lang = None
    pending, start, prev_blank = "", 0, True
    for n, raw in enumerate(lines, 1):
        m = FENCE.match(raw)
        if fence is None and m:
            fence, lang = m.group(1), m.group(2).lower()
            continue
        if fence is not None:
            if raw.strip().startswith(fence[0] * 3) and raw.strip().strip(fence[0]) == "":
                fence = lang = None
            elif lang in SHELL_LANGS:
                line = raw.strip()
                if line.startswith("$ "):
                    line = line[2:]
                if pending:
                    line = pending + " " + line
                else:
                    start = n
                if line.endswith("\\"):
                    pending = line[:-1].rstrip()
                    continue
                pending = ""
                cmd, comment = split_comment(line)
                if cmd:
                    out.append(Shown(cmd, file, start, comment))
            continue
        if raw.startswith("    ") and (prev_blank or (out and out[-1].file == file and out[-1].line == n - 1)):
            cmd, comment = split_comment(raw.strip())
            if COMMAND_START.match(cmd):
                out.append(Shown(cmd, file, n, comment))
        elif raw.lstrip().startswith("|") or "Command:" in raw:
            for span in CODE_SPAN.findall(raw):
                if COMMAND_START.match(span.strip()):
                    out.append(Shown(span.strip(), file, n))
        prev_blank = raw.strip() == ""
    return out


def doc_files(root: Path = ROOT) -> list[Path]:
    """The documentation files searched for commands, in a stable order."""
    files: list[Path] = []
    for pattern in DOC_GLOBS:
        files += sorted(p for p in root.glob(pattern) if p not in files)
    return files


def shown(root: Path = ROOT) -> list[Shown]:
    """Every command the documentation shows, in document order."""
    return [c for p in doc_files(root) for c in parse(p.read_text(encoding="utf-8"), p.relative_to(root).as_posix())]


def example_files(root: Path = ROOT) -> dict[str, str]:
    """Files the README shows in full: fenced blocks whose first line is ``# NAME.py`` / ``# NAME.yaml``."""
    files: dict[str, str] = {}
    for block in re.findall(r"^```[\w+-]*\n(.*?)^```", (root / "README.md").read_text(encoding="utf-8"), re.S | re.M):
        m = FILE_HEADER.match(block)
        if m:
            files[m.group(1)] = block
    return files


# --- what each command needs in its directory -------------------------------------------------


def _copy_repo_inputs(cwd: Path) -> None:
    """Copies of the bundled inputs that documented commands name by relative path."""
    for rel in ("scenarios", "models", "benchmarks/sweeps"):
        shutil.copytree(ROOT / rel, cwd / rel)


def _write_plugin_example(cwd: Path) -> None:
    """The README's my_controller.py, p.yaml and s.yaml, as printed."""
    files = example_files()
    for name in ("my_controller.py", "p.yaml", "s.yaml"):
        (cwd / name).write_text(files[name])


def _write_plugin_package(cwd: Path) -> None:
    """The same controller as the module my_pkg.my_controller under src/ (a namespace package)."""
    (cwd / "src" / "my_pkg").mkdir(parents=True)
    (cwd / "src" / "my_pkg" / "my_controller.py").write_text(example_files()["my_controller.py"])


def _copy_examples(cwd: Path) -> None:
    """A copy of examples/ (docs/gym.md's scripted policy)."""
    shutil.copytree(ROOT / "examples", cwd / "examples")


SETUPS: dict[str, Callable[[Path], None]] = {
    "inputs": _copy_repo_inputs,
    "plugin": _write_plugin_example,
    "package": _write_plugin_package,
    "examples": _copy_examples,
}


@dataclass(frozen=True)
class Doc:
    """What a documented command is expected to do."""

    tier: str  # "fast" (pytest), "slow" (.ci/docs_check), "ci" (.ci/run's setup step, in the checkout) or "not run"
    exit: int | None = None  # expected exit code; None when not run
    why: str = ""  # not run: the reason; exit 1: the failed run, as the docs say it
    needs: tuple[str, ...] = ()  # SETUPS applied to its directory first, in order
    after: tuple[str, ...] = ()  # documented commands run first in the same directory (their results are its input)
    output: tuple[str, ...] = ()  # substrings its stdout + stderr must hold
    files: tuple[str, ...] = ()  # paths, relative to its directory, that must exist afterwards
    interrupt_after: str = ""  # a server: once its output holds this, it gets SIGINT (Ctrl-C), as a user would


def _bench(why: str = "") -> Doc:
    return Doc("not run", why="regenerates committed results (benchmarks/results/*.json and its docs section); "
               "run by hand" + (f"; {why}" if why else ""))


_FIXED_DIR = "ftctrl sweep benchmarks/sweeps/fixed_time.yaml --out results/fixed_time"
_FIXED = f"{_FIXED_DIR} --workers 2"
_FIXED_WHY = "53 of the 1,000 runs end in the tan(theta) singularity (from large initial radii)"
_CASE1 = "ftctrl run physics_case1_anftsmc"
_CASE1_WHY = "the paper preset on the robot turns into the tan(theta) singularity at t = 9.45 s"
_CASE1_OUT = ("FAILED [mujoco] at t=9.45",)

_BM = "ftctrl bench run --plugin my_controller.py proportional --suite smoke --out results/bench-mine"
_BB = "ftctrl bench run aicardi1995/robotarium --suite smoke --out results/bench-base"
_BA = "ftctrl bench run aicardi1995/robotarium --suite smoke --out results/bench-aicardi"
_BN = "ftctrl bench run anftsmc/tuned --suite smoke --out results/bench-anftsmc"
_GP = "ftctrl bench run --policy examples/gym_policy.py:policy --suite smoke --out results/bench-policy"
_TP = "ftctrl tune posq --suite smoke --tasks ideal_clean --gains K_v,K_alpha --trials 3 --out results/tune-posq"
_TA = ("ftctrl tune anftsmc/bench_tuned --suite default --tasks robot_clean,robot_body_disturbance "
       "--gains T1,h1,h2,a,K2,boundary_layer --start-at-preset --trials 10 --seed 1 --workers 1 "
       "--preset-name bench_tuned --out results/tune-anftsmc-robot")
REGISTRY: dict[str, Doc] = {
    # docs/gym.md
    _GP: Doc("fast", 0, needs=("examples",), output=("aggregate (non-stress tasks)",),
             files=("results/bench-policy/bench.json",)),
    "python benchmarks/gym_vector.py": _bench(),
    "python benchmarks/gym_ppo.py --timesteps 20000": _bench("needs stable-baselines3 and torch, minutes of training"),
    "ftctrl bench verify results/bench-policy": Doc("fast", 0, needs=("examples",), after=(_GP,),
                                                    output=("bit for bit identical",)),
    # README: the scored suite
    _BM: Doc("fast", 0, needs=("plugin",), files=("results/bench-mine/bench.json",)),
    _BB: Doc("fast", 0, files=("results/bench-base/bench.json",)),
    "ftctrl bench compare results/bench-mine results/bench-base": Doc("fast", 0, needs=("plugin",), after=(_BM, _BB),
                                                                      output=("P(A > B)",)),
    "ftctrl bench board results/bench-mine results/bench-base --out results/my-board": Doc(
        "slow", 0, needs=("plugin",), after=(_BM, _BB), files=("results/my-board/board.md",)),
    # docs/bench.md
    _BA: Doc("fast", 0, output=("aggregate (non-stress tasks)",), files=("results/bench-aicardi/bench.json",)),
    _BN: Doc("fast", 0, files=("results/bench-anftsmc/episodes.parquet",)),
    "ftctrl bench compare results/bench-anftsmc results/bench-anftsmc": Doc(
        "fast", 0, after=(_BN,), output=("mean difference A - B: +0.0000 [+0.0000, +0.0000]",)),
    "ftctrl bench verify results/bench-aicardi": Doc("fast", 0, after=(_BA,), output=("bit for bit identical",)),
    "ftctrl bench run anftsmc/tuned --suite smoke --out results/bench-worst --rerun save": Doc(
        "fast", 0, output=("rerun recordings of the worst episodes",), files=("results/bench-worst/bench.json",)),
    # docs/tune.md
    _TP: Doc("fast", 0, output=("best trial",), files=("results/tune-posq/best_preset.py", "results/tune-posq/study.db")),
    _TP.replace("--trials 3", "--trials 2"): Doc("fast", 0, after=(_TP,), output=("5 trials",)),
    "ftctrl bench run posq/tune_best --plugin results/tune-posq/best_preset.py --suite smoke --out results/bench-posq-tuned":
        Doc("fast", 0, after=(_TP,), files=("results/bench-posq-tuned/bench.json",)),
    _TA: Doc("not run", why="the robot study: 4 runs of 10 trials of two MuJoCo tasks, about 19 min on the shared "
             "2-core machine; its record is benchmarks/results/tune_anftsmc_robot/"),
    "ftctrl bench run anftsmc/bench_tuned --out results/bench-anftsmc-bench_tuned": Doc(
        "not run", why="the default suite: minutes of CPU; benchmarks/board.py runs it for the board"),
    ("ftctrl bench run anftsmc/bench_tuned --split test --salt-file /root/.ftctrl/test-salt "
     "--out results/bench-anftsmc-bench_tuned-test"): Doc("not run", why="needs the maintainers' held-out salt"),
    # README: Two commands
    'python3 -m venv .venv && .venv/bin/pip install -e ".[test]" && .venv/bin/ftctrl run paper_case1_anftsmc': Doc(
        "ci", 0, files=(".venv/bin/ftctrl", "results/paper_case1_anftsmc/summary.json")),
    ".venv/bin/python -m pytest -q": Doc(
        "not run", why="the test suite itself: .ci/run runs it (python -m pytest -q in the .venv its set-up step made "
        "from scratch with the README command above)"),
    # README: Physics
    _CASE1: Doc("fast", 1, _CASE1_WHY, output=_CASE1_OUT, files=("results/physics_case1_anftsmc/mujoco/timeseries.parquet",)),
    # README: Traction
    f"{_CASE1} --plant mujoco --set mujoco.disturbance_mapping=wheel_velocity": Doc(
        "fast", 0, output=("mujoco ", " ok ", "never settled"), files=("results/physics_case1_anftsmc/summary.json",)),
    f"{_CASE1} --plant mujoco --set mujoco.rate_limit.mode=yaw_first": Doc(
        "fast", 1, "the rate-limited heading loop of the paper preset turns into the tan(theta) singularity at t = 2.13 s",
        output=("FAILED [mujoco] at t=2.126", "asks for 3.35x the traction"),
        files=("results/physics_case1_anftsmc/summary.json",)),
    "ftctrl run physics_side_push --set mujoco.friction=0.5": Doc(
        "fast", 1, "at friction 0.5 the push slides the robot sideways and the recovery turns it into the tan(theta) "
        "singularity at t = 3.45 s", output=("FAILED [mujoco] at t=3.45",)),
    "ftctrl run paper_case2_anftsmc --plant both": Doc(
        "fast", 1, "the printed gains turn the robot into the tan(theta) singularity at t = 1.07 s",
        output=("note: mujoco.timestep set to 0.0001 s", "FAILED [mujoco] at t=1.06")),
    # README: Watching it
    f"{_CASE1} --rerun save": Doc("fast", 1, _CASE1_WHY, output=_CASE1_OUT,
                                  files=("results/physics_case1_anftsmc/recording.rrd",)),
    f"{_CASE1} --rerun spawn": Doc(
        "slow", 1, _CASE1_WHY + "; with no display it saves the recording instead (one line)",
        output=("rerun: cannot start a viewer here",), files=("results/physics_case1_anftsmc/recording.rrd",)),
    "ftctrl run minimal --rerun connect:rerun+http://127.0.0.1:9876/proxy": Doc(
        "slow", 0, "with no viewer listening it saves the recording instead (one line)",
        output=("rerun: no viewer listening",), files=("results/minimal/recording.rrd",)),
    "ftctrl run minimal --rerun serve": Doc("slow", 0, "serves until Ctrl-C: interrupted once the table is printed",
                                            output=("rerun: serving",), interrupt_after="wrote results/minimal/summary.json"),
    "ftctrl run minimal --rerun serve:0.0.0.0:8080": Doc(
        "slow", 0, "serves on every interface until Ctrl-C: interrupted once the table is printed",
        output=("rerun: serving",), interrupt_after="wrote results/minimal/summary.json"),
    "rerun results/physics_case1_anftsmc/recording.rrd": Doc("not run", why="opens the rerun viewer: needs a display"),
    # README: A second robot (models/turtlebot3_burger)
    "ftctrl run tb3_baseline_aicardi1995 --rerun save": Doc(
        "fast", 0, output=("aicardi1995", " ok ", "11.66"), files=("results/tb3_baseline_aicardi1995/recording.rrd",)),
    "rerun results/tb3_baseline_aicardi1995/recording.rrd": Doc("not run", why="opens the rerun viewer: needs a display"),
    "ftctrl plot results/physics_case1_anftsmc": Doc(
        "fast", 0, after=(f"{_CASE1} --rerun save",), files=("results/physics_case1_anftsmc/figures/overlay.png",)),
    # README: Sweeps
    _FIXED: Doc("slow", 1, _FIXED_WHY, needs=("inputs",), output=("53 failed in all",),
                files=("results/fixed_time/results.parquet",)),
    "ftctrl sweep benchmarks/sweeps/robustness.yaml --out results/robustness --workers 2": Doc(
        "slow", 1, "154 of the 200 physics runs fail (docs/benchmarks.md#robustness-monte-carlo)", needs=("inputs",),
        output=("154 failed in all",), files=("results/robustness/results.parquet",)),
    "ftctrl sweep my_sweep.yaml --executor dask --scheduler tcp://127.0.0.1:8786": Doc(
        "not run", why="needs a running Dask scheduler and workers at that address, and my_sweep.yaml is the user's "
        "sweep; the Dask executor is run on a LocalCluster by tests/test_sweep.py and tests/test_plugins.py"),
    f"{_FIXED_DIR} --rerun save:sweep.rrd": Doc(
        "slow", 1, _FIXED_WHY + "; after the sweep above, as the README lists them: it resumes (the 1,000 runs are done) "
        "and records them all", after=(_FIXED,), output=("1000/1000 runs already done", "53 failed in all"),
        files=("sweep.rrd",)),
    "ftctrl plot results/fixed_time": Doc("slow", 0, after=(_FIXED,), files=("results/fixed_time/figures/success_bars.png",)),
    # README: Using it
    "ftctrl list": Doc("fast", 0, output=("paper_case1_anftsmc", "anftsmc")),
    "ftctrl keys": Doc("fast", 0, output=("controller.gains",)),
    "ftctrl validate scenarios/minimal.yaml": Doc("fast", 0, needs=("inputs",), output=("ok: minimal",)),
    "ftctrl run minimal --set controller.gains.K2=1.5 --set ideal.model=unicycle --out results/mine": Doc(
        "fast", 0, files=("results/mine/summary.json", "results/mine/ideal/timeseries.parquet")),
    "ftctrl report paper --out results/paper": Doc(
        "not run", why="the full report takes about 4 min on 2 cores as fast as the benchmark machine and 10 min "
        "on 2 cores 2.4x slower, "
        "too long for CI; benchmarks/reproduction.py runs it and commits its record (docs/reproduction.json, .md), which "
        "tests/test_docs_report.py checks (a full report, its text rebuilt from the record, robot verdicts rerun); "
        "pytest runs the same code as ftctrl report paper --quick (tests/conftest.py, quick_report)"),
    "ftctrl run paper_case1_anftsmc --set controller.preset=tuned": Doc("fast", 0, files=(
        "results/paper_case1_anftsmc/summary.json",)),
    "python -m ftctrl run minimal": Doc("fast", 0, files=("results/minimal/summary.json",)),
    # README: Scenarios (baselines)
    "ftctrl run baseline_aicardi1995": Doc("fast", 0, output=("aicardi1995", " ok ", "15.79"),
                                           files=("results/baseline_aicardi1995/ideal/timeseries.parquet",)),
    "ftctrl run baseline_astolfi1996": Doc("fast", 0, output=("astolfi1996", " ok ", "4.603"),
                                           files=("results/baseline_astolfi1996/ideal/timeseries.parquet",)),
    "ftctrl run baseline_aicardi1995 --set controller.preset=robot": Doc(
        "fast", 0, output=("aicardi1995", " ok ", "16.03"), files=("results/baseline_aicardi1995/summary.json",)),
    # README: Layout (how to scale the README's timings to another machine)
    ("python -c \"import time, mujoco; m = mujoco.MjModel.from_xml_path('models/warehouse_amr/scene.xml'); "
     "d = mujoco.MjData(m); d.ctrl[:] = [8.0, 10.0]; t = time.perf_counter(); [mujoco.mj_step(m, d) for _ in range(12000)]; "
     "print(f'{12000 / (time.perf_counter() - t):.0f} raw mj_step/s (160000 on the VM of these timings)')\""): Doc(
        "fast", 0, needs=("inputs",), output=("raw mj_step/s (160000 on the VM of these timings)",)),
    "ftctrl run baseline_aicardi1995 --set initial.theta=2.5": Doc(
        "fast", 0, output=("aicardi1995", " ok ", "14.82"), files=("results/baseline_aicardi1995/summary.json",)),
    'ftctrl run baseline_aicardi1995 --set "controller={name: posq, preset: bench_mr}"': Doc(
        "fast", 0, output=("posq", " ok ", "8.506"), files=("results/baseline_aicardi1995/summary.json",)),
    'ftctrl run baseline_aicardi1995 --set "controller={name: aicardi1995_robust, preset: robust}"': Doc(
        "fast", 0, output=("aicardi1995_robust", " ok ", "7.516"), files=("results/baseline_aicardi1995/summary.json",)),
    # README: Adding a controller (my_controller.py, p.yaml and s.yaml are the README's own blocks)
    "ftctrl run --plugin my_controller.py p.yaml": Doc("fast", 0, needs=("plugin",), output=("proportional",),
                                                       files=("results/p/summary.json",)),
    "ftctrl sweep --plugin my_controller.py s.yaml --workers 4": Doc(
        "fast", 0, needs=("plugin",), output=("0 failed in all",), files=("results/s/results.parquet",)),
    "PYTHONPATH=src ftctrl run --plugin my_pkg.my_controller p.yaml": Doc(
        "fast", 0, needs=("plugin", "package"), output=("proportional",), files=("results/p/summary.json",)),
    "ftctrl list --plugin my_controller.py": Doc("fast", 0, needs=("plugin",), output=("proportional",)),
    # docs/benchmarks.md, benchmarks/README.md, models/warehouse_amr/MEASUREMENTS.md
    ".venv/bin/python benchmarks/ideal_speed.py": _bench("--quick writes them too"),
    "python benchmarks/physics_speed.py": _bench(),
    "python benchmarks/rerun_cost.py": _bench(),
    "python benchmarks/suite.py --workers 2": _bench(),
    "python benchmarks/speed.py": _bench(),
    "python benchmarks/fixed_time.py --workers 1": _bench(),
    ".venv/bin/python benchmarks/physics_speed.py": _bench(),
    ".venv/bin/python benchmarks/fixed_time.py [--workers 2]": _bench(),
    ".venv/bin/python benchmarks/speed.py": _bench(),
    ".venv/bin/python benchmarks/suite.py [--workers 2]": _bench(),
    "python benchmarks/suite.py --workers 2 --only compare_baselines": _bench(),
    ".venv/bin/python benchmarks/variants.py mappings": _bench(),
    ".venv/bin/python benchmarks/model_checks.py": _bench(),
    ".venv/bin/python benchmarks/model_checks.py --robot turtlebot3_burger": _bench(),
    ".venv/bin/python benchmarks/robots.py": _bench(),
    ".venv/bin/python benchmarks/robots_compare.py [--workers 2] [--n 40] [--render]": _bench("--render only rewrites it"),
    "python benchmarks/robots_compare.py --workers 2 --n 40": _bench(),
    ".venv/bin/python benchmarks/robotis_compare.py --robotis-dir /tmp/robotis_tb3": Doc(
        "not run", why="needs ROBOTIS's MuJoCo model, which is not in this repository "
        "(models/turtlebot3_burger/MEASUREMENTS.md)"),
    ".venv/bin/python benchmarks/baselines.py": _bench(),
    "python benchmarks/progress_overhead.py": _bench(),
    "ftctrl gap physics_case1_anftsmc": Doc("fast", 0, output=("the first rung that fails is",),
                                            files=("results/physics_case1_anftsmc-gap/gap.json",)),
    'ftctrl gap physics_case1_anftsmc --set "controller={name: aicardi1995, preset: robot}"': Doc(
        "fast", 0, output=("skipped",), files=("results/physics_case1_anftsmc-gap/gap.json",)),
    "ftctrl plot results/physics_case1_anftsmc-gap": Doc(
        "fast", 0, after=("ftctrl gap physics_case1_anftsmc",), files=("results/physics_case1_anftsmc-gap/figures/gap.png",)),
    "python benchmarks/gap.py": _bench(),
    "python benchmarks/variants.py mappings": _bench(),
    "python benchmarks/variants.py rate_limit": _bench(),
    "python benchmarks/baselines_robot.py --workers 2 --n 200": _bench(),
    "python benchmarks/baselines_robot.py --workers 2 --n 200 --only aicardi1995_robust/ --only posq/": _bench(),
    "python benchmarks/baselines_robot.py --workers 2 --n 200 --only aicardi1995_robust/robust_wide": _bench(),
    "python benchmarks/baselines_robot.py --workers 2 --n 200 --only 'aicardi1995_robust/robust_wide, everything on, "
    "servo'": _bench(),
    ".venv/bin/python benchmarks/baselines_robot.py [--workers 2] [--n 200] [--only LABEL ...]": _bench(),
    ".venv/bin/python benchmarks/gap.py": _bench(),
    "python benchmarks/e2e_before_after.py --baseline ...": _bench("--baseline takes another checkout's interpreter"),
    ".venv/bin/python benchmarks/e2e_before_after.py [--baseline OTHER/.venv/bin/python]": _bench(
        "--baseline takes another checkout's interpreter"),
    ".venv/bin/python benchmarks/rerun_cost.py [--quick] [--print-only]": _bench(),
    ".venv/bin/python benchmarks/single_run_speed.py [--reps 3] [--label before] [--profile]": _bench(),
    ".venv/bin/python benchmarks/ownership.py [--repeats N] [--print-only]": _bench(),
    ".venv/bin/python benchmarks/bench_suite.py [--workers 2] [--repeats 1] [--quick] [--render-only]": _bench(),
    ".venv/bin/python benchmarks/board.py [--workers 2] [--only NAME/PRESET ...] [--salt-file FILE] [--keep DIR [--reuse]] "
    "[--text-only]": _bench(),
    ".venv/bin/python benchmarks/tune_robot.py --keep DIR [--salt-file FILE]": _bench(),
    ".venv/bin/python benchmarks/batch_exactness.py [--quick]": _bench("about 20 min of CPU"),
    ".venv/bin/python benchmarks/viewer_screenshots.py": Doc("not run", why="needs the rerun viewer and mesa-vulkan-drivers; "
                                                             "rewrites docs/figures/viewer/"),
    ".venv/bin/python benchmarks/progress_overhead.py [--quick]": _bench(),
    ".venv/bin/python benchmarks/reproduction.py [--workers N] [--readme-only \\| --text-only]": Doc(
        "not run", why="regenerates the committed docs/reproduction.md, docs/reproduction.json, docs/figures/ and "
        "README's findings; run by hand (tests/test_docs_report.py checks what it wrote)"),
}


# --- running ------------------------------------------------------------------------------------


@dataclass
class Result:
    """One command's run: exit code (None: timed out), wall time [s], combined output, and what did not hold."""

    command: str
    rc: int | None
    wall_s: float
    output: str
    problems: list[str]


def environment() -> dict[str, str]:
    """The environment under test first on PATH; no display, so no viewer is started."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "PYTHONPATH")}
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env["MPLBACKEND"] = "Agg"
    return env


LIMIT_S = 600.0  # per command, in seconds of the benchmark machine (benchmarks/results/speed.json); scaled by slowness()
_SLOWNESS: list[float] = []


def slowness() -> float:
    """How many times slower this machine is than the one benchmarks/results/speed.json was measured
    on (at least 1): its calibration, 12,000 raw ``mj_step`` of the robot (benchmarks/physics_speed.py,
    best of 3, about 0.1-0.3 s), against that file's row "raw mj_step, 1 thread". Measured once."""
    if not _SLOWNESS:
        import mujoco

        rows = json.loads((ROOT / "benchmarks" / "results" / "speed.json").read_text())["rows"]
        ref = next(r["(state-)steps/s"] for r in rows if r["what"] == "raw mj_step, 1 thread")
        m = mujoco.MjModel.from_xml_path(str(ROOT / "models" / "warehouse_amr" / "scene.xml"))
        d = mujoco.MjData(m)
        best = float("inf")
        for _ in range(3):
            mujoco.mj_resetData(m, d)
            d.ctrl[:] = [8.0, 10.0]
            t0 = time.perf_counter()
            for _ in range(12000):
                mujoco.mj_step(m, d)
            best = min(best, time.perf_counter() - t0)
        _SLOWNESS.append(max(1.0, ref * best / 12000))
    return _SLOWNESS[0]


def limit_s() -> float:
    """The wall-clock limit of one documented command on this machine: :data:`LIMIT_S` x :func:`slowness`."""
    return LIMIT_S * slowness()


def _stop(p: subprocess.Popen, sig: int) -> None:
    """``sig`` to the command's process group; SIGKILL if it is still there 30 s (x :func:`slowness`) later."""
    import signal

    try:
        os.killpg(p.pid, sig)
        p.wait(30 * slowness())
    except ProcessLookupError:
        pass
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()


def default_sigint() -> None:
    """For ``preexec_fn``: the child gets SIGINT's default action, also where this process was started
    with SIGINT ignored (a shell's ``cmd &`` ignores it), so that the Ctrl-C it is sent stops it."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def execute(command: str, cwd: Path, timeout: float | None = None, interrupt_after: str = "") -> tuple[int | None, float, str]:
    """``bash -c command`` in ``cwd``, in a process group of its own: (exit code, wall seconds,
    stdout + stderr). With ``interrupt_after``, the command (a server) gets SIGINT once its output
    holds that text. Past ``timeout`` (default :func:`limit_s`) the whole group is killed and the
    exit code is None: a timeout is a result, never an exception."""
    import signal
    import threading

    timeout = limit_s() if timeout is None else timeout
    t0 = time.perf_counter()
    p = subprocess.Popen(["bash", "-c", f"exec {command}" if interrupt_after else command], cwd=cwd, env=environment(),
                         stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         start_new_session=True, preexec_fn=default_sigint)
    out: list[str] = []
    seen = threading.Event()

    def read():
        for line in p.stdout:
            out.append(line)
            if interrupt_after and interrupt_after in line:
                seen.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    timed_out = False
    if interrupt_after:
        while not seen.is_set() and p.poll() is None and time.perf_counter() - t0 < timeout:
            seen.wait(0.1)
        timed_out = not seen.is_set() and p.poll() is None
        if p.poll() is None:
            if not timed_out:
                time.sleep(0.5)  # serving: the address is live now
            _stop(p, signal.SIGKILL if timed_out else signal.SIGINT)  # SIGINT: Ctrl-C, as a user would
    else:
        try:
            p.wait(timeout)
        except subprocess.TimeoutExpired:
            timed_out = True
            _stop(p, signal.SIGKILL)
    wall = time.perf_counter() - t0
    reader.join(5)
    return (None if timed_out else p.returncode), wall, "".join(out)


def check(command: str, cwd: Path, already: tuple[str, ...] = ()) -> list[Result]:
    """Run ``command`` in ``cwd``, after those of its ``after`` commands not ``already`` run there,
    and check each against the registry."""
    doc = REGISTRY[command]
    if doc.tier == "not run":
        raise ValueError(f"{command!r} is not run: {doc.why}")
    before = tuple(a for a in doc.after if a not in already)
    for name in (*(n for a in before for n in REGISTRY[a].needs), *doc.needs):
        marker = cwd / f".setup-{name}"
        if not marker.exists():
            SETUPS[name](cwd)
            marker.touch()
    results = []
    for cmd in (*before, command):
        d = REGISTRY[cmd]
        rc, wall, out = execute(cmd, cwd, interrupt_after=d.interrupt_after)
        if rc is None:
            why = (f"timed out after {wall:.0f} s (the limit here: {LIMIT_S:.0f} s x this machine's slowness "
                   f"{slowness():.2f}, from a raw mj_step calibration)")
            results.append(Result(cmd, rc, wall, out, [why]))
            break  # what comes after it reads its results
        problems = [] if rc == d.exit else [f"exit {rc}, expected {d.exit}"]
        problems += [f"output lacks {s!r}" for s in d.output if s not in out]
        problems += [f"{f} missing" for f in d.files if not (cwd / f).exists()]
        results.append(Result(cmd, rc, wall, out, problems))
    return results


def report(results: list[Result]) -> str:
    """One line per command: ok/FAIL/TIMEOUT, exit code, wall time, the command; the output of failures."""
    lines = []
    for r in results:
        if r.rc is None:
            lines.append(f"TIMEOUT {r.command}: {r.problems[0]}")
            lines += ["     | " + s for s in r.output.splitlines()[-15:]]
            continue
        lines.append(f"{'ok  ' if not r.problems else 'FAIL'} exit {r.rc}  {r.wall_s:6.1f} s  {r.command}")
        if r.problems:
            lines += [f"     {p}" for p in r.problems] + ["     | " + s for s in r.output.splitlines()[-15:]]
    return "\n".join(lines)


def ci_setup() -> int:
    """The README's "set up and run the main job" command, exactly as shown, in the checkout itself:
    ``.ci/run`` runs it first on its clean clone, so the install a new user types is the one the tests
    then use (the environment is not installed twice). No time limit: nothing is installed yet to
    calibrate one with, and ``.ci/run``'s own cap holds."""
    (cmd,) = [c for c, d in REGISTRY.items() if d.tier == "ci"]
    doc = REGISTRY[cmd]
    print(f"ci setup: {cmd}", flush=True)
    rc, wall, out = execute(cmd, ROOT, timeout=float("inf"))
    problems = [] if rc == doc.exit else [f"exit {rc}, expected {doc.exit}"]
    problems += [f"{f} missing" for f in doc.files if not (ROOT / f).exists()]
    print(report([Result(cmd, rc, wall, out, problems)]), flush=True)
    return 1 if problems else 0


def chains(todo: list[str]) -> list[list[str]]:
    """``todo`` split into chains that can run side by side: a command and those reading its results
    (``after``) are one chain, in registry order, and so are the commands that talk to a viewer or
    serve on a fixed port (``--rerun spawn/connect/serve``: two at once would take the same port)."""
    parent = {c: c for c in todo}

    def find(c):
        while parent[c] != c:
            c = parent[c]
        return c

    viewer = [c for c in todo if re.search(r"--rerun (spawn|connect|serve)", c)]
    for c in todo:
        for other in [a for a in REGISTRY[c].after if a in parent] + viewer[:1] * (c in viewer):
            parent[find(c)] = find(other)
    out: dict[str, list[str]] = {}
    for c in todo:
        out.setdefault(find(c), []).append(c)
    return list(out.values())


def run_in_order(chain: list[str], top: Path) -> list[Result]:
    """Run one chain's commands in order, each in the directory of the first of its ``after``
    commands that ran (a fresh one under ``top`` otherwise), removing a directory once nothing
    later reads it."""
    results, dirs = [], {}
    for i, cmd in enumerate(chain):
        after = REGISTRY[cmd].after
        cwd = next((dirs[a] for a in after if a in dirs), None) or Path(tempfile.mkdtemp(dir=top))
        results += check(cmd, cwd, already=tuple(a for a in after if dirs.get(a) == cwd))
        dirs[cmd] = cwd
        here = {c for c, d in dirs.items() if d == cwd}
        if not any(here & set(REGISTRY[c].after) for c in chain[i + 1 :]):  # nothing later reads this directory
            shutil.rmtree(cwd, ignore_errors=True)
    return results


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="run or list the commands shown in the documentation")
    ap.add_argument("tier", nargs="?", choices=["fast", "slow", "all"], default="slow")
    ap.add_argument("--jobs", type=int, default=2, help="independent chains of commands run at a time (default 2)")
    ap.add_argument("--list", action="store_true", help="list every documented command and its entry, run nothing")
    ap.add_argument("--json", action="store_true", help="with --list: JSON")
    ap.add_argument("--ci-setup", action="store_true",
                    help="run the README's set-up command (the one \"ci\" entry) exactly as shown, in this checkout "
                    "(.ci/run's first step, on a clean clone), and check what it must leave")
    args = ap.parse_args(argv)
    if args.ci_setup:
        return ci_setup()
    found = shown()
    if args.list:
        rows = [{**asdict(c), **asdict(REGISTRY[c.text])} if c.text in REGISTRY else {**asdict(c), "tier": "UNREGISTERED"}
                for c in found]
        if args.json:
            print(json.dumps(rows, indent=1))
        else:
            for r in rows:
                print(f"{r['file']}:{r['line']}  {r['tier']:<8} exit {r.get('exit')}  {r['text']}")
        return 0
    missing = sorted({c.text for c in found} - set(REGISTRY))
    stale = sorted(set(REGISTRY) - {c.text for c in found})
    if missing or stale:
        print("docs and tests/docs_commands.py REGISTRY differ:", *[f"  not registered: {c}" for c in missing],
              *[f"  no longer in the docs: {c}" for c in stale], sep="\n", file=sys.stderr)
        return 1
    tiers = ("fast", "slow") if args.tier == "all" else (args.tier,)
    todo = [c for c, d in REGISTRY.items() if d.tier in tiers]
    groups = chains(todo)
    print(f"docs check ({args.tier}): this machine is {slowness():.2f}x slower than the benchmark machine "
          f"(raw mj_step); each command may take {limit_s():.0f} s; {len(todo)} commands in {len(groups)} "
          f"independent chains, {args.jobs} at a time", flush=True)
    t0, results, lock = time.perf_counter(), [], threading.Lock()
    with tempfile.TemporaryDirectory(prefix="ftctrl-docs-") as top:

        def run_chain(chain: list[str]) -> None:
            done = run_in_order(chain, Path(tempfile.mkdtemp(dir=top)))
            with lock:  # a chain's lines together, as it ends
                print(report(done), flush=True)
                results.extend(done)

        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            list(pool.map(run_chain, sorted(groups, key=len, reverse=True)))  # the longest chains first
    failed = [r for r in results if r.problems]
    print(f"docs check ({args.tier}): {len(results)} commands run, {len(failed)} failed, {time.perf_counter() - t0:.0f} s")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
