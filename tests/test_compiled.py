"""The compiled per-step path of the single MuJoCo run (ftctrl.compiled, numba) gives the Python
path's run bit for bit: every column, the final state, the metrics and a failure's reason, time
and state; where numba is absent or a law does not translate, the Python path runs."""

import math
import os
import re

import numpy as np
import pytest

from ftctrl import compiled, runner, scenario
from ftctrl.controllers.aicardi1995 import Aicardi1995
from ftctrl.loop import simulate
from ftctrl.resources import bundled_scenarios

pytest.importorskip("numba")

CASES = {
    # a unicycle law driving at its wheel-speed limit (saturated): 2 and 1 physics steps per control step
    "aicardi_2to1": ("baseline_aicardi1995", ["duration=2", "control_dt=0.002", "initial.x=8", "initial.y=4"]),
    "aicardi_1to1": ("baseline_aicardi1995", ["duration=2", "control_dt=0.001", "initial.x=8", "initial.y=4"]),
    # the paper's chained law in the plain configuration (no disturbance), past its switch at T1 = 4 s
    "anftsmc": ("physics_case1_anftsmc", ["duration=4.5", "disturbance.preset=none"]),
    # failed runs: the tan(theta) singularity, a state blow-up (theta_feedback: the heading fed before the step)
    "anftsmc_singular": ("physics_case1_anftsmc", ["duration=3", "disturbance.preset=none", "initial.x=3",
                                                   "initial.y=3", "initial.theta=1.45"]),
    "anftsmc_blowup": ("physics_case1_anftsmc", ["duration=3", "disturbance.preset=none", "initial.x=3", "initial.y=3",
                                                 "failure.state_limit=3.05"]),
}


def _run(name, sets, mode, controller=None):
    old = os.environ.get(compiled.ENV)
    os.environ[compiled.ENV] = mode
    try:
        scn = scenario.load(bundled_scenarios()[name], ["plant=mujoco", *sets])
        plant = runner.build_plant(scn, "mujoco")
        if controller is None:
            return runner.run_on(scn, "mujoco", plant), plant
        return simulate(controller, plant, scn.n_steps), plant
    finally:
        if old is None:
            del os.environ[compiled.ENV]
        else:
            os.environ[compiled.ENV] = old


def _same(a, b):
    assert a.columns.keys() == b.columns.keys() and a.n_rows == b.n_rows > 0
    for k in a.columns:
        assert np.array_equal(a.columns[k], b.columns[k], equal_nan=True), k
        assert a.columns[k].view(np.int64).tolist() == b.columns[k].view(np.int64).tolist(), k  # bits (signed zeros)
    assert a.final == b.final
    assert (a.failure is None) == (b.failure is None)
    if a.failure is not None:
        assert (a.failure.reason, a.failure.t, a.failure.state) == (b.failure.reason, b.failure.t, b.failure.state)


@pytest.fixture(scope="module")
def runs():
    """Each case on both paths (the compiled modules compiled once, or loaded from the cache)."""
    return {case: (_run(*CASES[case], "1"), _run(*CASES[case], "0")) for case in CASES}


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_compiled_path_gives_the_python_paths_run_bit_for_bit(runs, case):
    (fast, fast_plant), (slow, slow_plant) = runs[case]
    assert isinstance(fast_plant._rows, np.ndarray) and isinstance(slow_plant._rows, list)  # each took its path
    _same(fast.trajectory, slow.trajectory)
    assert fast.metrics == slow.metrics or (str(fast.metrics) == str(slow.metrics))  # (NaN metrics: compared as text)
    fails = {"anftsmc_singular": "singularity", "anftsmc_blowup": "state blow-up"}
    f = fast.trajectory.failure
    assert (f is None) == (case not in fails)
    if f is not None:
        assert fails[case] in f.reason and fast.trajectory.n_rows * fast.trajectory.dt == pytest.approx(f.t)


def test_without_numba_the_python_path_runs(monkeypatch, runs):
    import sys

    monkeypatch.setitem(sys.modules, "numba", None)  # import numba: ImportError
    assert not compiled.available()
    (fast, _), _ = runs["aicardi_2to1"]
    slow, plant = _run(*CASES["aicardi_2to1"], "1")
    assert isinstance(plant._rows, list)
    _same(fast.trajectory, slow.trajectory)


class _Untranslatable(Aicardi1995):
    """A law that reads an attribute of the controller other than its gains: not translated."""

    scale = 1.0

    def law(self, t, x, y, phi, memory, dt, ops):
        v, om, memory, sig = super().law(t, x, y, phi, memory, dt, ops)
        return self.scale * v, om, memory, sig


class _Divides(Aicardi1995):
    """A law that divides by zero at t = 0.5 s: ZeroDivisionError on both paths (compiled: the run is
    given up and done in Python, which fails with the arithmetic error)."""

    def law(self, t, x, y, phi, memory, dt, ops):
        return 1.0 / (t - 0.5), 0.0, memory, (x, y, phi)


class _NanInput(Aicardi1995):
    """NaN wheel commands from t = 0.1 s: MuJoCo's warning (mjWARN_BADCTRL) ends the run on both paths."""

    def law(self, t, x, y, phi, memory, dt, ops):
        return (1.0 if t < 0.1 else float("nan")), 0.0, memory, (x, y, phi)


def test_a_mujoco_warning_ends_the_compiled_run_as_the_python_one():
    name, sets = CASES["aicardi_2to1"]
    fast, plant = _run(name, sets, "1", _NanInput())
    slow, _ = _run(name, sets, "0", _NanInput())
    assert isinstance(plant._rows, np.ndarray) and "mjWARN_BADCTRL" in fast.failure.reason and fast.n_rows == 51
    _same(fast, slow)


@pytest.mark.parametrize("cls", [_Untranslatable, _Divides])
def test_a_law_that_does_not_compile_or_raises_runs_in_python(cls):
    name, sets = CASES["aicardi_2to1"]
    before = len(compiled.stats["skipped"])
    fast, fast_plant = _run(name, sets, "1", cls())
    slow, _ = _run(name, sets, "0", cls())
    assert isinstance(fast_plant._rows, list) and len(compiled.stats["skipped"]) > before
    _same(fast, slow)
    if cls is _Divides:
        assert "arithmetic error" in fast.failure.reason and fast.n_rows == 250


def test_off_and_auto(monkeypatch):
    name, sets = CASES["aicardi_2to1"]
    _, plant = _run(name, sets, "0")
    assert isinstance(plant._rows, list)  # FTCTRL_COMPILED=0
    monkeypatch.setattr(compiled, "_loaded", {})
    _, plant = _run(name, sets, "auto")
    assert isinstance(plant._rows, list)  # auto: 1,000 steps, nothing loaded in this process: Python


def test_the_translation_folds_the_gains_and_drops_the_options_that_are_off():
    from ftctrl.compiled.ops import NAMES
    from ftctrl.compiled.translate import Translator

    tr = Translator(NAMES)
    tr.function(Aicardi1995.law, {"self": Aicardi1995()})
    src = tr.source()
    assert not re.search(r"\b(g|self|ops)\.|goal_radius|v_max", src), src
    assert "memory = (inside,)" not in src and "2.7 * alpha" in src  # the zone (goal_radius 0) is gone; k folded


def test_a_progress_display_is_told_between_blocks_and_the_run_is_the_same(monkeypatch, runs):
    from ftctrl import loop

    ticks = []
    monkeypatch.setattr(loop.progress, "ticker", lambda: ticks.append)
    monkeypatch.setattr(loop, "PROGRESS_STEPS", 300)  # 1,000 steps: blocks of 300, 300, 300, 100
    (fast, _), (slow, _) = runs["aicardi_2to1"]
    again, plant = _run(*CASES["aicardi_2to1"], "1")
    assert isinstance(plant._rows, np.ndarray) and ticks == pytest.approx([0.6, 0.6, 0.6, 0.2])
    _same(again.trajectory, slow.trajectory)


def _registered():
    from ftctrl.controllers import registry

    return [(n, registry.get(n).default_preset) for n in registry.names()]


@pytest.mark.parametrize("name, preset", _registered())
def test_every_registered_law_compiles_to_the_python_paths_run(name, preset):
    """Each bundled law (its default preset) is translated and gives the Python path's run (a
    sub-controller's law, aicardi1995_robust's, included); the first time about 3 s of compile each."""
    sets = ["duration=1", "disturbance.preset=none", f"controller.name={name}",
            f"controller.preset={preset}", "initial.x=2", "initial.y=1"]
    (fast, plant), (slow, _) = _run("physics_case1_anftsmc", sets, "1"), _run("physics_case1_anftsmc", sets, "0")
    assert isinstance(plant._rows, np.ndarray), compiled.stats["skipped"][-1:]
    _same(fast.trajectory, slow.trajectory)


def _log_law(ops, x):
    return math.log(x)  # math.log(0.0) raises in Python, numba's gives -inf: not translated


def _int_law(ops, x):
    return int(x)


class _Mutates:
    k = 2.0

    def law(self, x, ops):
        self.k = x
        return x


@pytest.mark.parametrize("fn, static", [(_log_law, {}), (_int_law, {}), (_Mutates.law, {"self": _Mutates()})])
def test_what_could_differ_from_python_is_not_translated(fn, static):
    from ftctrl.compiled.ops import NAMES
    from ftctrl.compiled.translate import Translator, Untranslatable

    with pytest.raises(Untranslatable):
        Translator(NAMES).function(fn, static)


def test_a_link_in_the_cache_is_never_written_through_and_the_run_stays_in_python(tmp_path, monkeypatch):
    # a link planted at the generated module's name, and one at the temporary file's name: the victims'
    # bytes are unchanged, and the run (on the Python path) gives the Python path's trajectory
    from ftctrl.plants.mujoco import compiled as mj_compiled

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    name, sets = CASES["aicardi_1to1"]
    scn = scenario.load(bundled_scenarios()[name], ["plant=mujoco", *sets])
    controller = scn.controller.build()
    src = mj_compiled.source(runner.build_plant(scn, "mujoco"), controller)
    key = compiled.source_key(src)
    d = compiled.cache_dir()
    d.mkdir(parents=True)
    victim, victim2 = tmp_path / "victim.py", tmp_path / "victim2.txt"
    victim.write_bytes(b"user's module\n")
    victim2.write_bytes(b"user's bytes\n")
    (d / f"m{key}.py").symlink_to(victim)
    (d / f".m{key}.{os.getpid()}.tmp").symlink_to(victim2)
    compiled._loaded.pop(key, None)
    with pytest.raises(OSError):
        compiled.load(src)
    (d / f"m{key}.py").unlink()
    with pytest.raises(OSError):  # the temporary name is a link: O_EXCL | O_NOFOLLOW refuses it
        compiled.load(src)
    assert victim.read_bytes() == b"user's module\n" and victim2.read_bytes() == b"user's bytes\n"
    (d / f"m{key}.py").symlink_to(victim)
    run, _ = _run(name, sets, "1")
    py, _ = _run(name, sets, "0")
    _same(run.trajectory, py.trajectory)
    assert victim.read_bytes() == b"user's module\n" and victim2.read_bytes() == b"user's bytes\n"
