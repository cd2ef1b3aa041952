"""Controllers: pure math from (t, chained state) to chained inputs (u0, u1).

Registered controllers (``controller.name`` in a scenario):

- ``anftsmc``: the paper's adaptive NFTSMC with the T1 switching strategy, eqs. (40)-(41).
- ``nftsmc``: the same strategy with the non-adaptive law (21) and known bounds d0, d1, d2.
- ``defoort2016``: Defoort et al. 2016 as printed in the paper, eqs. (45)-(46).
- ``aicardi1995``: baseline, Aicardi et al. (1995) polar-coordinate Lyapunov law (unicycle coordinates).
- ``aicardi1995_robust``: baseline, aicardi1995 on a low-passed pose with a linear hold inside a goal region.
- ``posq``: baseline, Palmieri and Arras (2014) POSQ, a bounded-speed polar-coordinate law (unicycle coordinates).
- ``astolfi1996``: baseline, Astolfi (1996) discontinuous sigma-process law for the chained form.
"""

from __future__ import annotations

from ..registration import check as _check_clash
from .base import Controller, RobotScaled, Tunable

_REGISTRY: dict[str, type[Controller]] = {}


def register(cls: type[Controller] | None = None, *, replace: bool = False):
    """Class decorator: make ``cls`` available to scenarios as ``controller.name: cls.name``.

    ``@register`` refuses a name already registered by another class
    (:class:`~ftctrl.registration.NameClash`); ``@register(replace=True)`` overrides it."""
    if cls is None:
        return lambda c: register(c, replace=replace)
    if not cls.name:
        raise ValueError(f"{cls.__name__} needs a non-empty class attribute 'name'")
    if not cls.presets:
        raise ValueError(f"{cls.__name__} needs at least one preset")
    if cls.default_preset not in cls.presets:
        raise ValueError(f"{cls.__name__}.default_preset {cls.default_preset!r} is not one of its presets")
    if isinstance(cls.presets[cls.default_preset], RobotScaled):
        raise ValueError(f"{cls.__name__}.default_preset {cls.default_preset!r} must not be scaled from a robot")
    _check_clash("controller", cls.name, _REGISTRY, cls, replace, "@controllers.register(replace=True)")
    _REGISTRY[cls.name] = cls
    return cls


def unregister(name: str) -> None:
    _REGISTRY.pop(name, None)


def get(name: str) -> type[Controller]:
    return _REGISTRY[name]


def names() -> list[str]:
    return sorted(_REGISTRY)


from . import aicardi1995, aicardi1995_robust, anftsmc, astolfi1996, defoort2016, nftsmc, posq  # noqa: E402,F401  (register the built-ins)

__all__ = ["Controller", "RobotScaled", "Tunable", "register", "unregister", "get", "names"]
