"""The gains each controller declares for ``ftctrl tune`` (``Controller.tunable``)."""

from __future__ import annotations

import dataclasses

import pytest

from ftctrl import controllers
from ftctrl.scenario import default_envelope

TUNABLE = [n for n in controllers.names() if controllers.get(n).tunable]

# Preset values outside the declared range, each with its reason (anything else out of range fails).
OUTSIDE = {
    # 0 is the printed pure sign(); the width is searched on a log scale, which cannot reach 0
    **{(c, p, "boundary_layer"): "0 = sign() as printed" for c in ("anftsmc", "nftsmc")
       for p in ("paper", "tuned")},
    ("aicardi1995_robust", "robust_nofilter", "filter_tau"): "0 = no filter (an ablation)",
}


def test_three_controllers_declare_gains():
    assert {"anftsmc", "aicardi1995_robust", "posq"} <= set(TUNABLE)


@pytest.mark.parametrize("name", TUNABLE)
def test_declared_gains_are_gains(name):
    cls = controllers.get(name)
    fields = {f.name: f for f in dataclasses.fields(cls.Gains)}
    names = [t.name for t in cls.tunable]
    assert len(set(names)) == len(names)
    for t in cls.tunable:
        assert t.name in fields, f"{name}: {t.name} is not a field of {cls.Gains.__name__}"
        assert fields[t.name].type in ("float", float, "int", int)
        assert t.doc


@pytest.mark.parametrize("name", TUNABLE)
def test_presets_lie_in_range(name):
    cls = controllers.get(name)
    outside = set()
    for preset in cls.presets:
        g = cls.preset_gains(preset, envelope=default_envelope())
        for t in cls.tunable:
            if not t.contains(getattr(g, t.name)):
                outside.add((name, preset, t.name))
    assert outside == {k for k in OUTSIDE if k[0] == name}


@pytest.mark.parametrize("name", TUNABLE)
def test_range_ends_make_valid_controllers(name):
    """Every corner of the box (each gain alone at its low and high end) is a valid Gains: the
    sampler cannot propose a controller the Gains checks refuse."""
    cls = controllers.get(name)
    base = cls.preset_gains(cls.default_preset)
    for t in cls.tunable:
        for v in (t.low, t.high):
            ctrl = cls(dataclasses.replace(base, **{t.name: int(v) if t.integer else v}))
            assert getattr(ctrl.gains, t.name) == v
