"""Element-wise math backends shared by the controllers and the ideal plants.

Every control law and plant right-hand side in ftctrl is written once, against an ``Ops``
backend, and evaluated either on Python floats (:data:`SCALAR`, the fast path for a single
run) or on numpy arrays with a leading batch axis (:data:`ARRAY`, for sweeps). Only
element-wise operations are used, so both backends compute the same numbers; the tests check
that they agree.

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

    ``abs``, ``**`` and the comparisons and ``&``/``|`` of their results are Python's own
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

    def sig(self, x, p: float):
        """``sig(x)^p = |x|^p sign(x)`` (paper notation); ``sig(0)^p = 0`` for p > 0."""
        return abs(x) ** p * self.sign(x)

    def switch(self, x, width: float):
        """``sign(x)``, or the boundary-layer substitute ``sat(x / width)`` when ``width > 0``."""
        if width > 0.0:
            return self.sat(x / width)
        return self.sign(x)

    wrap = staticmethod(wrap)  # the one angle wrap (the module's): (-pi, pi]


SCALAR = Ops("scalar", _sign_scalar, _sat_scalar, math.sin, math.cos, math.tan, math.atan, math.atan2, _sinc_scalar,
             copysign=math.copysign, minimum=_min_scalar, maximum=_max_scalar, where=_where_scalar, any=bool)
ARRAY = Ops("array", np.sign, _sat_array, np.sin, np.cos, np.tan, np.arctan, np.arctan2, _sinc_array, copysign=np.copysign,
            minimum=np.minimum, maximum=np.maximum, where=np.where, any=np.any)
