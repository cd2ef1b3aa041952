"""The registries that plugins extend (controllers, plants, disturbance terms, metrics, sweep axis
types): one :class:`Registry` class, and its name clashes.

A name that is already registered is refused (:class:`NameClash`) unless the new registration
says it overrides (``replace=True``); registering the same object again is a no-op (a module
imported twice). :mod:`ftctrl.plugins` turns a clash raised while a plugin loads into one line
naming the plugin and the name.
"""

from __future__ import annotations

from typing import Any


class NameClash(ValueError):
    """``kind`` ``name`` is already registered (by ``origin``) and the new one did not say ``replace=True``."""

    def __init__(self, kind: str, name: str, origin: str, how: str):
        self.kind, self.name, self.origin, self.how = kind, name, origin, how
        super().__init__(f"registers {kind} {name!r}, which {origin} already registered "
                         f"(to override it, say so: {how})")


def origin(obj: Any) -> str:
    """Where a registered object comes from: a class's module (``ftctrl.controllers.anftsmc``),
    else the module of its ``build`` function (a plant entry), else its type's module."""
    if isinstance(obj, type):
        return obj.__module__
    return getattr(getattr(obj, "build", None), "__module__", None) or type(obj).__module__


def check(kind: str, name: str, table: dict, obj: Any, replace: bool, how: str) -> None:
    """Raise :class:`NameClash` if ``name`` is in ``table`` with another object and not ``replace``
    (``how``: what the new registration would say to override, for the message)."""
    old = table.get(name)
    if old is None or replace or old is obj or old == obj:
        return
    raise NameClash(kind, name, origin(old), how)


class Registry:
    """One table of named extensions (controllers, plants, disturbance terms, metrics, sweep axis
    types): the registry every extension point of ftctrl uses.

    ``kind`` names the extension in messages (``"controller"``); ``how`` is what a registration
    says to override a name (for :class:`NameClash`'s message). ``builtin`` maps names to modules
    imported on first use (so that ``import ftctrl`` imports no optional dependency): a name
    there is registered by its module, and a plugin registering it is compared with that one.
    Names keep their order of registration (built-ins first).
    """

    def __init__(self, kind: str, how: str, builtin: dict[str, str] | None = None):
        self.kind, self.how = kind, how
        self.builtin = dict(builtin or {})
        self._table: dict[str, Any] = {}

    def add(self, name: str, obj: Any, replace: bool = False) -> Any:
        """Register ``obj`` as ``name``: refused (:class:`NameClash`) when another object holds
        the name, unless ``replace``; the same object again is a no-op. A built-in's module
        registering it after a plugin replaced it leaves the plugin's in place."""
        if name in self.builtin:
            if origin(obj) == self.builtin[name]:  # the built-in itself
                self._table.setdefault(name, obj)
                return obj
            if name not in self._table and not replace:
                self._load(name)  # register the built-in, to compare
        check(self.kind, name, self._table, obj, replace, self.how)
        self._table[name] = obj
        return obj

    def remove(self, name: str) -> None:
        self._table.pop(name, None)

    def _load(self, name: str) -> None:
        import importlib

        importlib.import_module(self.builtin[name])

    def get(self, name: str) -> Any:
        """The object registered as ``name`` (KeyError if none)."""
        if name not in self._table and name in self.builtin:
            self._load(name)
        return self._table[name]

    def names(self) -> list[str]:
        """Registered names: the built-ins (imported or not) first, then the others, sorted."""
        return [*self.builtin, *sorted(n for n in self._table if n not in self.builtin)]

    def loaded(self) -> dict[str, Any]:
        """The registered objects by name (built-ins not yet imported are left out)."""
        return dict(self._table)

    __getitem__ = get

    def __contains__(self, name: object) -> bool:
        return name in self._table or name in self.builtin

    def __iter__(self):
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def copy(self) -> Registry:
        """A registry with the same entries (tests: registrations into the copy do not leak)."""
        new = Registry(self.kind, self.how, self.builtin)
        new._table = dict(self._table)
        return new
