"""The two math backends compute the same bits: every element-wise function of ``Ops`` on Python
floats (SCALAR) equals its numpy form (ARRAY) on many random values of many magnitudes, so a
control law gives the same inputs whether it runs alone or in a batch (mathops' docstring).
On a numpy build whose float64 ufuncs do not call the C library (e.g. SVML on AVX-512) this
test fails, and says which function differs."""

import math

import numpy as np
import pytest

from ftctrl.mathops import ARRAY, SCALAR

N = 20000


def _values(seed, positive=False):
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(N) * rng.choice([1e-9, 1e-4, 1e-2, 1.0, 3.0, 30.0, 1e4], N)
    x[:4] = (0.0, -0.0, 1.0, -1.0)
    return np.abs(x) if positive else x


def _bits_differ(scalar_fn, array_fn, *cols):
    a = np.asarray(array_fn(*cols), dtype=float)
    s = np.array([scalar_fn(*(float(c[i]) for c in cols)) for i in range(len(cols[0]))])
    return int(np.sum(a.view(np.int64) != s.view(np.int64)))  # bit for bit (signed zeros, NaN payloads too)


@pytest.mark.parametrize("name", ["sign", "sat", "sin", "cos", "tan", "atan", "sinc", "expm1", "sqrt", "tanh"])
def test_every_unary_op_gives_the_same_bits_on_both_backends(name):
    x = _values(1, positive=name == "sqrt")
    if name == "expm1":
        x = np.clip(x, -700.0, 700.0)  # math.expm1 raises past e^709
    assert _bits_differ(getattr(SCALAR, name), getattr(ARRAY, name), x) == 0


@pytest.mark.parametrize("name", ["atan2", "copysign", "minimum", "maximum"])
def test_every_binary_op_gives_the_same_bits_on_both_backends(name):
    assert _bits_differ(getattr(SCALAR, name), getattr(ARRAY, name), _values(2), _values(3)) == 0


@pytest.mark.parametrize("p", [2.0, 0.5, -1.0, 3.0, 5.0 / 3.0, 0.3])
def test_the_scalar_backends_written_out_power_sig_and_switch_are_the_generic_methods(p):
    # SCALAR's power/sig/switch are one function each (the single run's hot path): the same bits as
    # Ops' generic methods on the same primitives, zeros, NaN and infinities included
    from ftctrl.mathops import Ops

    x = np.concatenate([_values(6), [np.nan, np.inf, -np.inf, 5e-324, -5e-324]])
    for fn in ("power", "sig", "switch"):
        arg = abs(x) if fn == "power" else x
        for width in ((0.0, 0.01, 2.5) if fn == "switch" else (p,)):
            generic = getattr(Ops, fn).__get__(SCALAR)  # the dataclass's method, bound to the scalar primitives
            ok = [v for v in arg.tolist() if not (fn != "switch" and v == 0.0 and p < 0.0)]  # 0 ** -p raises on floats
            a = np.array([generic(v, width) for v in ok])
            b = np.array([getattr(SCALAR, fn)(v, width) for v in ok])
            assert type(SCALAR).__name__ != "Ops" and np.array_equal(a.view(np.int64), b.view(np.int64)), (fn, width)


# 2, 0.5 and -1: numpy's ** and np.power take x*x, sqrt, 1/x; the others: the gains' exponents
# (nftsmc/anftsmc beta1 = 5/3, beta1 - 1, 2 - beta1, alpha1, alpha2; defoort2016's 3) and a few more
@pytest.mark.parametrize("p", [2.0, 0.5, -1.0, 3.0, 5.0 / 3.0, 2.0 / 3.0, 1.0 / 3.0, 1.2, 0.3, 1.5, 0.25, 4.0, 1.0])
def test_power_and_sig_give_the_same_bits_on_both_backends(p):
    x = _values(4, positive=True)[4:]  # x > 0 (1 / 0 raises on floats)
    assert _bits_differ(lambda v: SCALAR.power(v, p), lambda v: ARRAY.power(v, p), x) == 0
    assert _bits_differ(lambda v: SCALAR.sig(v, p), lambda v: ARRAY.sig(v, p), _values(5)[4:]) == 0


@pytest.mark.parametrize("p", [2.0, 0.5])
def test_numpys_own_power_shortcuts_are_what_power_avoids(p):
    # the reason for Ops.power: Python's float ** is pow, numpy's ** is x * x / sqrt for 2 / 0.5;
    # pow differs from both in the last bit somewhere in these values (were it not so, the
    # shortcuts would be harmless, and this test would say so)
    x = _values(6, positive=True)
    assert _bits_differ(lambda v: v**p, lambda v: v**p, x) > 0  # float ** against numpy's **
    assert _bits_differ(lambda v: v**p, lambda v: ARRAY.power(v, p), x) > 0  # float ** against Ops.power


def test_tanh_is_tanh_to_the_last_bits():
    x = _values(7)
    ref = np.tanh(x)
    got = ARRAY.tanh(x)
    assert np.all(np.abs(got - ref) <= 2e-15 * np.abs(ref))
    assert SCALAR.tanh(0.0) == 0.0 and math.copysign(1.0, SCALAR.tanh(0.0)) == 1.0 and SCALAR.tanh(-0.0) == 0.0
    assert SCALAR.tanh(1e300) == 1.0 and SCALAR.tanh(-1e300) == -1.0
