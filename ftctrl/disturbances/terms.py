"""Disturbance terms: open-loop time signals that add up to D0(t) and D1(t).

Each term is a frozen dataclass, evaluated vectorised over an array of times (s). A scenario
lists terms as mappings with a ``type`` key, e.g. ``{type: sin, amplitude: 0.3, frequency: 25}``.
Frequencies are angular, in rad/s, so the paper's S(25 t) is ``frequency: 25``.
No string from a file is ever evaluated.

To add a term: subclass :class:`Term`, set ``type``, implement ``__call__`` and ``bound``, and
decorate with :func:`ftctrl.disturbances.register_term`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..config import ConfigError, convert, param, to_plain
from ..registration import Registry

_TERMS = Registry("disturbance term", "@disturbances.register_term(replace=True)")


def register_term(cls: type[Term] | None = None, *, replace: bool = False):
    """Class decorator: make ``cls`` usable as ``{type: cls.type, ...}`` in scenarios.

    ``@register_term`` refuses a type already registered by another class
    (:class:`~ftctrl.registration.NameClash`); ``@register_term(replace=True)`` overrides it."""
    if cls is None:
        return lambda c: register_term(c, replace=replace)
    if not cls.type:
        raise ValueError(f"{cls.__name__} needs a non-empty class attribute 'type'")
    return _TERMS.add(cls.type, cls, replace)


def unregister_term(name: str) -> None:
    _TERMS.remove(name)


def term_types() -> dict[str, type[Term]]:
    return _TERMS.loaded()


@dataclass(frozen=True)
class Term:
    """Base class of a disturbance term ``d(t)`` (units of the channel it is added to)."""

    type: ClassVar[str] = ""

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Values at times ``t`` (s), same shape as ``t``."""
        raise NotImplementedError

    def bound(self) -> float:
        """An upper bound on ``sup_t |d(t)|`` (``inf`` if unbounded)."""
        raise NotImplementedError

    @classmethod
    def _from_mapping(cls, data: Any, key: str) -> Term:
        if not isinstance(data, dict):
            raise ConfigError(key, "a mapping with a 'type' key", data)
        if "type" not in data:
            raise ConfigError(f"{key}.type", "one of " + ", ".join(sorted(_TERMS)) + " (this key is required)")
        kind = data["type"]
        if kind not in _TERMS:
            raise ConfigError(f"{key}.type", "one of " + ", ".join(sorted(_TERMS)), kind)
        rest = {k: v for k, v in data.items() if k != "type"}
        return convert(_TERMS[kind], rest, key)

    def _to_mapping(self) -> dict:
        out = {"type": self.type}
        out.update({k: to_plain(v) for k, v in self.__dict__.items()})
        return out


@register_term
@dataclass(frozen=True)
class Constant(Term):
    """``d(t) = value``."""

    type: ClassVar[str] = "constant"
    value: float = param(0.0, "constant value")

    def __call__(self, t):
        return np.full_like(np.asarray(t, dtype=float), self.value)

    def bound(self):
        return abs(self.value)


@register_term
@dataclass(frozen=True)
class Sin(Term):
    """``d(t) = amplitude * sin(frequency * t + phase)``; frequency in rad/s, phase in rad."""

    type: ClassVar[str] = "sin"
    amplitude: float = param(1.0, "amplitude")
    frequency: float = param(1.0, "angular frequency [rad/s]")
    phase: float = param(0.0, "phase [rad]")

    def __call__(self, t):
        return self.amplitude * np.sin(self.frequency * np.asarray(t, dtype=float) + self.phase)

    def bound(self):
        return abs(self.amplitude)


@register_term
@dataclass(frozen=True)
class Cos(Sin):
    """``d(t) = amplitude * cos(frequency * t + phase)``; frequency in rad/s, phase in rad."""

    type: ClassVar[str] = "cos"

    def __call__(self, t):
        return self.amplitude * np.cos(self.frequency * np.asarray(t, dtype=float) + self.phase)


@register_term
@dataclass(frozen=True)
class Tanh(Term):
    """``d(t) = amplitude * tanh(rate * t - offset)``; the paper's -0.2 tanh(20t - 10) is
    ``{amplitude: -0.2, rate: 20, offset: 10}``."""

    type: ClassVar[str] = "tanh"
    amplitude: float = param(1.0, "amplitude")
    rate: float = param(1.0, "rate [1/s]")
    offset: float = param(0.0, "offset (dimensionless)")

    def __call__(self, t):
        return self.amplitude * np.tanh(self.rate * np.asarray(t, dtype=float) - self.offset)

    def bound(self):
        return abs(self.amplitude)


@register_term
@dataclass(frozen=True)
class Step(Term):
    """``d(t) = amplitude`` for ``start <= t < stop``, else 0."""

    type: ClassVar[str] = "step"
    amplitude: float = param(1.0, "amplitude")
    start: float = param(0.0, "switch-on time [s]", ge=0.0)
    stop: float | None = param(None, "switch-off time [s]; null: never")

    def __post_init__(self):
        if self.stop is not None and not self.stop > self.start:
            raise ConfigError("stop", f"a number > start = {self.start:g} or null", self.stop)

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        on = t >= self.start
        if self.stop is not None:
            on &= t < self.stop
        return np.where(on, self.amplitude, 0.0)

    def bound(self):
        return abs(self.amplitude)


@register_term
@dataclass(frozen=True)
class Noise(Term):
    """Seeded Gaussian noise, held piecewise constant over intervals of ``hold`` s.

    ``d(t) = std * n_k`` for ``k * hold <= t < (k + 1) * hold``, with ``n_k`` the k-th draw of
    ``numpy.random.default_rng(seed).standard_normal``. Holding makes the signal integrable
    by RK4 and independent of the controller's sample time; the same seed gives the same signal.
    """

    type: ClassVar[str] = "noise"
    std: float = param(0.1, "standard deviation", ge=0.0)
    hold: float = param(0.01, "hold interval [s]", gt=0.0)
    seed: int = param(0, "seed of numpy.random.default_rng", ge=0)

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        k = np.floor(t / self.hold).astype(np.int64)
        if k.size == 0:
            return np.zeros_like(t)
        if k.min() < 0:
            raise ValueError("noise is defined for t >= 0 only")
        draws = np.random.default_rng(self.seed).standard_normal(int(k.max()) + 1)
        return self.std * draws[k]

    def bound(self):
        return math.inf if self.std > 0 else 0.0
