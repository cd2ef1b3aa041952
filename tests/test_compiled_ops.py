"""The compiled backend (ftctrl/compiled/ops.py) computes SCALAR's bits: every primitive on many
random values of many magnitudes (zeros, infinities, NaN included), and it raises where SCALAR
raises (the compiled run then gives up and the Python path raises as before)."""

import math

import numpy as np
import pytest

from ftctrl.mathops import SCALAR

pytest.importorskip("numba")
from ftctrl.compiled import ops as nbops  # noqa: E402

N = 3000
SPECIAL = [0.0, -0.0, 1.0, -1.0, math.inf, -math.inf, math.nan, 5e-324, -5e-324, math.pi, -math.pi, 2 * math.pi, 1e300]


def _values(seed):
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(N) * rng.choice([1e-9, 1e-4, 1e-2, 1.0, 3.0, 30.0, 1e4, 1e12], N)
    return [*SPECIAL, *x.tolist()]


def _outcome(fn, *args):
    try:
        r = fn(*args)
    except (ArithmeticError, ValueError) as err:
        return ("raises", isinstance(err, ArithmeticError))
    if isinstance(r, complex):  # a negative base to a fractional power: the compiled pow raises (ValueError)
        return ("raises", False)
    if isinstance(r, bool):
        return ("bool", r)
    return ("bits", np.float64(r).view(np.int64).item())


def _differ(name, scalar_fn, *cols):
    compiled_fn = getattr(nbops, name)
    bad = [args for args in zip(*cols) if _outcome(scalar_fn, *args) != _outcome(compiled_fn, *args)]
    return bad[:5]


@pytest.mark.parametrize("name", ["sign", "sat", "sin", "cos", "tan", "atan", "sinc", "expm1", "sqrt", "tanh", "wrap", "any"])
def test_every_unary_primitive_gives_scalars_bits(name):
    x = _values(1) + [709.0, 710.0, -750.0]
    if name == "wrap":
        x = x + [v * 7.0 for v in x] + [math.pi * k for k in range(-9, 10)]
    assert _differ(name, getattr(SCALAR, name), x) == []


def test_exp_is_maths():
    assert _differ("exp", math.exp, _values(8) + [709.0, 710.0, -750.0, 1e3]) == []


@pytest.mark.parametrize("name", ["atan2", "copysign", "minimum", "maximum", "pow"])
def test_every_binary_primitive_gives_scalars_bits(name):
    x, y = _values(2), _values(3)
    if name == "pow":  # powers of a law: x >= 0 mostly, and the exponents of the gains
        y = [p for p in (2.0, 0.5, -1.0, 3.0, 5.0 / 3.0, 2.0 / 3.0, 0.3, 1.2, -0.5, 1e3) for _ in range(len(x) // 10)]
        x = [abs(v) for v in x][: len(y)] + [-2.0, -0.0, 0.0]
        y = y + [0.5, -1.0, -1.0]
    assert _differ(name, getattr(SCALAR, name), x, y) == []


@pytest.mark.parametrize("name", ["power", "sig", "switch"])
def test_power_sig_and_switch_give_scalars_bits(name):
    x = _values(4)
    for p in ((0.0, 0.01, 0.05, 2.5) if name == "switch" else (2.0, 0.5, -1.0, 1.0, 3.0, 5.0 / 3.0, 2.0 / 3.0, 0.3, 1.2)):
        args = [abs(v) for v in x] + (x if p == 1.0 else []) if name == "power" else x  # (1.0: negatives too)
        assert _differ(name, getattr(SCALAR, name), args, [p] * len(args)) == [], p


def test_where_and_the_constants():
    for c in (True, False):
        assert nbops.where(c, 1.5, -2.5) == SCALAR.where(c, 1.5, -2.5)
    assert math.isnan(nbops.NAN) and nbops.INF == math.inf
    assert set(nbops.NAMES) <= {n for n in dir(nbops) if not n.startswith("_")}
