"""The controller registry (``@controllers.register``): its own module, so that the built-in
controllers register without importing the package that imports them."""

from __future__ import annotations

from ..registration import Registry
from .base import Controller, RobotScaled

_REGISTRY = Registry("controller", "@controllers.register(replace=True)")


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
    return _REGISTRY.add(cls.name, cls, replace)


def unregister(name: str) -> None:
    _REGISTRY.remove(name)


def get(name: str) -> type[Controller]:
    return _REGISTRY.get(name)


def names() -> list[str]:
    return sorted(_REGISTRY.names())
