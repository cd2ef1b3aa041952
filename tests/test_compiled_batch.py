"""The compiled law of a batched run (ftctrl.compiled.batch, numba) gives the batch's own run bit for
bit: every row of the full log, the streamed metrics, the final states and each member's failure
(reason, time, state), members failing mid-run included; where numba is absent, a law does not
translate or the scalar law raises in a member, the ARRAY law gives the outcome."""

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest

from ftctrl import compiled, loop, runner, scenario
from ftctrl.compiled import batch as cbatch
from ftctrl.controllers.aicardi1995 import Aicardi1995
from ftctrl.controllers.base import Controller

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[1]
PUSH = "disturbance.D0=[{type: step, amplitude: 1.0e8, start: 0.15}]"  # pushed off (a failure) at 0.15 s
ICS = [(1.2, 0.8, 0.3), (0.9, 1.1, 0.5), (-1.0, 0.5, 0.2), (0.7, -0.9, -0.3)]
CASES = {
    # the paper's law on case 1 past its switch at T1 = 4 s, one member pushed off at 0.15 s
    "anftsmc": ("anftsmc", "paper", ["duration=4.2"]),
    "defoort2016": ("defoort2016", "tuned", ["duration=0.5"]),
    # a unicycle law on the unicycle plant (7), undisturbed; its pushed member fails where its own D0 makes (8) singular
    "aicardi1995": ("aicardi1995", "robot", ["duration=0.5", "ideal.model=unicycle", "disturbance.preset=none",
                                             "initial.theta=1.55"]),
    # the MuJoCo batch (ftctrl bench's), the physics preset
    "mujoco": ("anftsmc", "physics", ["plant=mujoco", "duration=0.35"]),
}


def _scenario(name, preset, extra, *more):
    sets = ["plant=ideal", "control_dt=1.0e-3", f"controller.name={name}", f"controller.preset={preset}", *extra, *more]
    base = "physics_case1_anftsmc.yaml" if "plant=mujoco" in extra else "paper_case1_anftsmc.yaml"
    return scenario.load(ROOT / "scenarios" / base, sets)


class _Path:
    """``FTCTRL_COMPILED=mode`` inside, and which law each batch loop called (``laws``)."""

    def __init__(self, mode):
        self.mode, self.laws = mode, []

    def __enter__(self):
        self.old = os.environ.get(compiled.ENV)
        os.environ[compiled.ENV] = self.mode
        self.orig = loop.batch_law

        def spy(*args):
            law = self.orig(*args)
            self.laws.append(law)
            return law

        loop.batch_law = spy
        return self

    def __exit__(self, *exc):
        loop.batch_law = self.orig
        if self.old is None:
            os.environ.pop(compiled.ENV, None)
        else:
            os.environ[compiled.ENV] = self.old


def _episodes(me, pushed):
    """The streamed metrics of [me, me, pushed, me] and the full log of the same batch."""
    members = [me, me, pushed, me]
    name = runner.plants_of(me)[0]
    opts = {"split": False, "full_log": True} if name == "mujoco" else {}
    res = runner.run_batch_metrics(me, name, ICS, members=members, nthread=1)
    (plant,) = runner.make_batch(me, name, ICS, members=members, nthread=1, **opts)
    trs = loop.simulate_batch(me.controller.build(), plant, me.n_steps)
    return res, trs


def _same_run(a, b):
    (ra, ta), (rb, tb) = a, b
    for x, y in zip(ra, rb):
        assert str(x["metrics"]) == str(y["metrics"]) and x["final"] == y["final"]  # (NaN metrics: as text)
        fa, fb = x["failure"], y["failure"]
        assert (fa is None) == (fb is None) and (fa is None or (fa.reason, fa.t, fa.state) == (fb.reason, fb.t, fb.state))
    for x, y in zip(ta, tb):
        assert x.columns.keys() == y.columns.keys() and x.final == y.final
        for k in x.columns:
            assert x.columns[k].tobytes() == y.columns[k].tobytes(), k  # bits (NaN, signed zeros)


@pytest.fixture(scope="module")
def runs():
    """Each case on both paths (each law compiled once, or loaded from the cache)."""
    out = {}
    for case, (name, preset, extra) in CASES.items():
        me, pushed = _scenario(name, preset, extra), _scenario(name, preset, extra, PUSH)
        with _Path("1") as fast:
            a = _episodes(me, pushed)
        with _Path("0") as slow:
            b = _episodes(me, pushed)
        out[case] = (a, b, fast.laws, slow.laws)
    return out


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_compiled_law_gives_the_batchs_run_bit_for_bit(runs, case):
    a, b, fast_laws, slow_laws = runs[case]
    assert fast_laws and all(isinstance(law, cbatch.CompiledLaw) and law.raises == 0 for law in fast_laws)
    assert slow_laws and not any(isinstance(law, cbatch.CompiledLaw) for law in slow_laws)
    _same_run(a, b)
    res, trs = a
    assert [r["failure"] is None for r in res] == [True, True, False, True]  # the pushed member fails mid-run
    n = round(res[2]["failure"].t / 1e-3)
    assert 150 < n < 200 and trs[2].n_rows == n and trs[0].n_rows == trs[0].n_steps
    if case == "anftsmc":
        assert trs[0].columns["t"][-1] > 4.0 and np.isnan(trs[0].columns["sigma"][-1])  # past T1


_Gains = dataclasses.make_dataclass("Gains", [("k", float, 1.0), ("t_sing", float, 0.1)], frozen=True)


class _Singular(Controller):
    """u0 = -sig(z0)^-0.5: 0 ** -0.5 raises in the scalar law (ZeroDivisionError), the ARRAY law's is inf."""

    name = "singular_test"
    Gains = _Gains
    presets = {"paper": _Gains()}

    def law(self, t, z0, z1, z2, memory, dt, ops):
        return -self.gains.k * ops.sig(z0, -0.5), -z2, memory, ()


class _SingularOnce(_Singular):
    """u0 = -z0 min(|t - 0.1|^-0.5, 1): raises at t = 0.1 s only (the ARRAY law's min(inf, 1) = 1); its
    memory integrates z0 until 0.05 s, then is the constant k (a float from the ARRAY law)."""

    memory_names = ("m",)

    def initial_memory(self):
        return (0.0,)

    def law(self, t, z0, z1, z2, memory, dt, ops):
        g = self.gains
        m = memory[0] + dt * z0 if t < 0.5 * g.t_sing else g.k
        return -z0 * ops.minimum(ops.power(abs(z1 * 0.0 + (t - g.t_sing)), -0.5), g.k), -z2, (m,), ()


@pytest.mark.parametrize("cls", [_Singular, _SingularOnce])
def test_a_law_raising_in_a_member_gives_the_array_laws_run(cls):
    # _Singular: member 1 starts at z0 = 0: its u0 is -inf (nan) on the ARRAY path and it fails at once; parked at
    # the origin it raises again every step, so after MAX_RAISES steps the ARRAY law runs the rest.
    # _SingularOnce: every member raises at step 100 (t = 0.1 s exactly), that step is the ARRAY law's
    from ftctrl.disturbances import PRESETS
    from ftctrl.plants.ideal import IdealPlantBatch

    init = (np.array([0.5, 0.0, -0.3]), np.array([0.2, 0.1, 0.4]), np.array([0.1, -0.2, 0.3]))
    out = {}
    for mode in ("1", "0"):
        with _Path(mode) as p:
            rows = []
            plant = IdealPlantBatch("chained", init, PRESETS["case1"], 1e-3, 300)
            z, mem, fails, rows_of = loop._batch_loop(cls(), plant, 300, 100, lambda k0, r, a, rows=rows: rows.append(r.copy()))
        out[mode] = (np.concatenate(rows).tobytes(), [np.broadcast_to(v, (3,)).tobytes() for v in (*z, *mem)], rows_of.tolist(),
                     str([None if f is None else (f.reason, f.t, f.state) for f in fails]), p.laws[0])  # (NaN states: text)
    fast, slow = out["1"], out["0"]
    assert fast[:4] == slow[:4] and isinstance(fast[4], cbatch.CompiledLaw)
    assert "ZeroDivisionError" in compiled.stats["skipped"][-1]
    if cls is _Singular:
        assert fast[2][1] == 1 and "non-finite" in fast[3] and fast[4].raises == cbatch.MAX_RAISES
    else:
        assert fast[2] == [300] * 3 and fast[4].raises == 1 and "t=0.1:" in compiled.stats["skipped"][-1]


class _Untranslatable(Aicardi1995):
    """A law that reads an attribute of the controller other than its gains: not translated."""

    scale = 1.0

    def law(self, t, x, y, phi, memory, dt, ops):
        v, om, memory, sig = super().law(t, x, y, phi, memory, dt, ops)
        return self.scale * v, om, memory, sig


def test_without_numba_or_translation_the_array_law_runs(monkeypatch, runs):
    import sys

    name, preset, extra = CASES["aicardi1995"]
    me, pushed = _scenario(name, preset, extra), _scenario(name, preset, extra, PUSH)
    with _Path("1") as p:
        before = len(compiled.stats["skipped"])
        (plant,) = runner.make_batch(me, "ideal", ICS, members=[me, me, pushed, me], nthread=1)
        untranslated = loop.simulate_batch(_Untranslatable(me.controller.build().gains), plant, me.n_steps)
        assert "not translated" in compiled.stats["skipped"][before]
        monkeypatch.setitem(sys.modules, "numba", None)  # import numba: ImportError
        assert not compiled.available()
        absent = _episodes(me, pushed)
    assert p.laws and not any(isinstance(law, cbatch.CompiledLaw) for law in p.laws)
    a = runs["aicardi1995"][0]
    _same_run(a, absent)
    _same_run((a[0], a[1]), (a[0], untranslated))


def test_off_and_auto(monkeypatch):
    from ftctrl import controllers

    c = controllers.get("anftsmc")()
    monkeypatch.setenv(compiled.ENV, "0")
    assert cbatch.batch_law(c, 1000, 100_000) == c.step_batch
    monkeypatch.setenv(compiled.ENV, "auto")
    monkeypatch.setattr(compiled, "_loaded", {})
    assert cbatch.batch_law(c, 1000, 1000) == c.step_batch  # 1e6 member-steps, nothing loaded: the ARRAY law
    assert isinstance(cbatch.batch_law(c, 1000, cbatch.MIN_MEMBER_STEPS // 1000), cbatch.CompiledLaw)


def _registered():
    from ftctrl.controllers import registry

    return [(n, registry.get(n).default_preset) for n in registry.names()]


@pytest.mark.parametrize("name, preset", _registered())
def test_every_registered_law_compiles_to_the_batchs_run(name, preset):
    """Each bundled law (its default preset) is translated and gives the ARRAY law's run (the first
    time a second or two of compile each)."""
    me = _scenario(name, preset, ["duration=0.2"])
    with _Path("1") as fast:
        a = runner.run_batch_metrics(me, "ideal", ICS, nthread=1)
    with _Path("0"):
        b = runner.run_batch_metrics(me, "ideal", ICS, nthread=1)
    assert isinstance(fast.laws[0], cbatch.CompiledLaw), compiled.stats["skipped"][-1:]
    _same_run((a, []), (b, []))
