"""One registry class (ftctrl.registration.Registry) behind every extension point: controllers,
plants, disturbance terms, metrics and sweep axis types refuse a taken name alike
(NameClash, unless replace=True) and take the same object twice as a no-op."""

import dataclasses
from typing import ClassVar

import numpy as np
import pytest

from ftctrl import controllers, metrics, plants, sweep
from ftctrl.disturbances import terms
from ftctrl.registration import NameClash, Registry


def test_every_extension_point_is_one_registry():
    for table in (controllers._REGISTRY, plants._REGISTRY, terms._TERMS, metrics._ACCUMULATORS, sweep._AXES):
        assert type(table) is Registry
    assert {"grid", "list", "random", "initial"} <= set(sweep.axis_types())
    assert [c.__name__ for c in metrics.accumulators()][:2] == ["Settling", "SigmaReaching"]  # built-ins first, in order


def test_clash_replace_and_repeat_behave_alike_for_every_kind():
    reg = Registry("gadget", "@gadgets.register(replace=True)")
    a, b = object(), object()
    assert reg.add("x", a) is a and reg.add("x", a) is a  # the same object again: nothing happens
    with pytest.raises(NameClash, match=r"registers gadget 'x', which .* already registered \(to override it, say so: "
                                        r"@gadgets.register\(replace=True\)\)"):
        reg.add("x", b)
    assert reg.add("x", b, replace=True) is b and reg.get("x") is b and reg["x"] is b
    reg.remove("x")
    assert "x" not in reg and reg.names() == []
    with pytest.raises(KeyError):
        reg.get("x")


@dataclasses.dataclass(frozen=True)
class Linspace:
    """``linspace:``: ``n`` evenly spaced values of one key (a test's own axis type)."""

    kind: ClassVar[str] = "linspace"
    doc: ClassVar[str] = "n evenly spaced values of one key"
    key: str = ""
    lo: float = 0.0
    hi: float = 1.0
    n: int = 2

    @property
    def size(self) -> int:
        return self.n

    def values(self):
        return [({self.key: float(v)}, {self.key: float(v)}) for v in np.linspace(self.lo, self.hi, self.n)]


def test_a_new_sweep_axis_type_is_one_registered_class(tmp_path):
    """An axis type is one class and one decorator (no edit of sweep.py), like a disturbance term;
    a taken kind is refused unless replace=True."""
    sweep.register_axis(Linspace)
    try:
        p = tmp_path / "sw.yaml"
        p.write_text("name: sw\nbase: minimal\naxes:\n  - linspace: {key: initial.x, lo: 0.5, hi: 1.0, n: 3}\n"
                     "  - grid: {initial.y: [0.2, 0.4]}\n")
        sw = sweep.load(p)
        xs = sorted({r.scenario.initial.x for r in sw.runs})
        assert len(sw.runs) == 6 and xs == pytest.approx([0.5, 0.75, 1.0])
        assert sweep.axis_rows()[-1][::3] == ("linspace", "n evenly spaced values of one key")
        with pytest.raises(NameClash, match="sweep axis type 'grid'"):
            sweep.register_axis(dataclasses.make_dataclass("G", [], namespace={"kind": "grid"}))
    finally:
        sweep._AXES.remove("linspace")


def test_an_axis_with_two_types_is_one_line(tmp_path, capsys):
    from ftctrl import cli

    p = tmp_path / "sw.yaml"
    p.write_text("name: sw\nbase: minimal\naxes:\n  - {grid: {initial.x: [1.0]}, list: [{initial.y: 0.1}]}\n")
    assert cli.main(["sweep", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "axes.0: expected a mapping with exactly one of grid, list, random, initial" in err[0], err
