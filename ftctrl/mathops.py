"""Element-wise math backends shared by the controllers and the ideal plants.

Every control law and plant right-hand side in ftctrl is written once, against an ``Ops``
backend, and evaluated either on Python floats (:data:`SCALAR`, the fast path for a single
run) or on numpy arrays with a leading batch axis (:data:`ARRAY`, for sweeps). Only
element-wise operations are used, and each is the same function on both backends, so both
compute the same numbers bit for bit (tests/test_mathops_exact.py checks every one on random
values): the C library's ``sin``, ``cos``, ``tan``, ``atan``, ``atan2``, ``expm1`` and ``pow``,
the correctly rounded ``sqrt``. (numpy's own ``np.tanh`` is not the C library's: :meth:`Ops.tanh`
is written through ``expm1``.) Powers go through :meth:`Ops.power`, never ``**`` on a variable:
numpy's ``**`` (and ``np.power``) take ``x * x``, ``sqrt`` and ``1 / x`` for the exponents 2,
0.5 and -1, where Python's float ``**`` calls ``pow``, and the two differ in the last bit.

Conventions (paper, Section 2): ``sign(0) = 0`` and ``sig(x)^p = |x|^p sign(x)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


def _sign_scalar(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else (x if x != x else 0.0))


def _sat_scalar(x: float) -> float:
    return 1.0 if x > 1.0 else (-1.0 if x < -1.0 else x)


def _sat_array(x: np.ndarray) -> np.ndarray:
    return np.clip(x, -1.0, 1.0)


def _sinc_scalar(x: float) -> float:
    return math.sin(x) / x if x != 0.0 else 1.0


def _sinc_array(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    return np.divide(np.sin(x), x, out=np.ones_like(x), where=x != 0.0)


def _min_scalar(a: float, b: float) -> float:
    return b if b < a else a  # as min(a, b), about 3x faster for two floats


def _max_scalar(a: float, b: float) -> float:
    return b if b > a else a


def _where_scalar(cond: bool, a: float, b: float) -> float:
    return a if cond else b


def _pow_scalar(x: float, p: float) -> float:
    return x**p  # CPython's float ** calls the C library's pow for finite x > 0


_TAU = 2.0 * math.pi
_PI = math.pi


def wrap(x):
    """The angle ``x`` [rad] wrapped to (-pi, pi], the one wrap of ftctrl (floats and arrays):
    ``x - 2 pi round(x / 2 pi)``, then -pi moved to pi. An angle already inside (-pi, pi] is
    returned unchanged, bit for bit (so the chained form's headings, inside (-pi/2, pi/2), are
    never touched); NaN stays NaN."""
    if x.__class__ is float and -_PI < x <= _PI:  # the common case first (a float inside): unchanged
        return x
    if not isinstance(x, (float, int)):
        x = np.asarray(x, dtype=float)
        if x.ndim == 0:
            y = x - _TAU * np.round(x / _TAU)
            return np.where(y <= -math.pi, y + _TAU, y)
        y = np.rint(x / _TAU)  # np.round's arithmetic (half to even) in place, without its Python wrapper
        y *= _TAU
        np.subtract(x, y, out=y)
        np.add(y, _TAU, out=y, where=y <= -math.pi)
        return y
    if not math.isfinite(x):
        return x - x  # NaN (inf - inf for an infinite angle)
    if -math.pi < x <= math.pi:
        return x
    y = x - _TAU * round(x / _TAU)
    return y + _TAU if y <= -math.pi else y


@dataclass(frozen=True)
class Ops:
    """A math backend: ``sign``, ``sat`` (clip to [-1, 1]), ``sin``, ``cos``, ``tan``, ``atan``,
    ``atan2(y, x)`` and ``sinc(x) = sin(x) / x`` (1 at x = 0; unnormalised, unlike ``np.sinc``);
    for the plants also ``copysign``, ``minimum``/``maximum`` (element-wise, of two), ``where(cond,
    a, b)`` and ``any`` (is any element true).

    ``sqrt`` (correctly rounded on both), ``expm1`` and ``pow(x, p)`` (the C library's, element by
    element); powers of a variable through :meth:`power`, ``tanh`` through :meth:`tanh`.

    ``abs``, ``*`` and the comparisons and ``&``/``|`` of their results are Python's own
    operators, which work on floats and arrays alike.
    """

    name: str
    sign: Callable
    sat: Callable
    sin: Callable
    cos: Callable
    tan: Callable
    atan: Callable
    atan2: Callable
    sinc: Callable
    copysign: Callable
    minimum: Callable
    maximum: Callable
    where: Callable
    any: Callable
    sqrt: Callable
    pow: Callable
    expm1: Callable

    def power(self, x, p: float):
        """``x^p`` for ``x >= 0`` and a constant ``p``, the same bits on both backends: ``x * x`` for
        p = 2, ``sqrt`` for p = 0.5, ``1 / x`` for p = -1 (numpy's choices), else ``pow``."""
        if p == 2.0:
            return x * x
        if p == 0.5:
            return self.sqrt(x)
        if p == -1.0:
            return 1.0 / x
        return self.pow(x, p)

    def tanh(self, x):
        """``tanh(x) = sign(x) (1 - e^(-2|x|)) / (1 + e^(-2|x|))``, through ``expm1`` (no cancellation
        near 0; within 1e-15 relative of ``np.tanh``, tests/test_mathops_exact.py)."""
        e = self.expm1(-2.0 * abs(x))
        return self.copysign(-e / (2.0 + e), x)

    def sig(self, x, p: float):
        """``sig(x)^p = |x|^p sign(x)`` (paper notation); ``sig(0)^p = 0`` for p > 0."""
        return self.power(abs(x), p) * self.sign(x)

    def switch(self, x, width: float):
        """``sign(x)``, or the boundary-layer substitute ``sat(x / width)`` when ``width > 0``."""
        if width > 0.0:
            return self.sat(x / width)
        return self.sign(x)

    wrap = staticmethod(wrap)  # the one angle wrap (the module's): (-pi, pi]


class _ScalarOps(Ops):
    """:class:`Ops` on Python floats with :meth:`power`, :meth:`sig` and :meth:`switch` written out
    in one function each (the single run's hot path: one call where the generic methods make three
    or four). The same operations in the same order as the generic methods with this backend's
    ``sqrt``, ``pow``, ``sign`` and ``sat``, so the same bits (tests/test_mathops_exact.py)."""

    @staticmethod
    def power(x, p: float):
        if p == 2.0:
            return x * x
        if p == 0.5:
            return math.sqrt(x)
        if p == -1.0:
            return 1.0 / x
        return x**p

    @staticmethod
    def sig(x, p: float):
        a = abs(x)
        if p == 2.0:
            a = a * a
        elif p == 0.5:
            a = math.sqrt(a)
        elif p == -1.0:
            a = 1.0 / a
        else:
            a = a**p
        return a * (1.0 if x > 0.0 else (-1.0 if x < 0.0 else (x if x != x else 0.0)))  # _sign_scalar(x)

    @staticmethod
    def switch(x, width: float):
        if width > 0.0:
            x = x / width
            return 1.0 if x > 1.0 else (-1.0 if x < -1.0 else x)  # _sat_scalar(x / width)
        return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else (x if x != x else 0.0))  # _sign_scalar(x)


SCALAR = _ScalarOps("scalar", _sign_scalar, _sat_scalar, math.sin, math.cos, math.tan, math.atan, math.atan2, _sinc_scalar,
             copysign=math.copysign, minimum=_min_scalar, maximum=_max_scalar, where=_where_scalar, any=bool,
             sqrt=math.sqrt, pow=_pow_scalar, expm1=math.expm1)
ARRAY = Ops("array", np.sign, _sat_array, np.sin, np.cos, np.tan, np.arctan, np.arctan2, _sinc_array, copysign=np.copysign,
            minimum=np.minimum, maximum=np.maximum, where=np.where, any=np.any, sqrt=np.sqrt, pow=np.power,
            expm1=np.expm1)
