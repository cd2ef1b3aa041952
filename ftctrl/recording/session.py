"""The one way a command sets a recording up and tears it down: :func:`session`."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TypeVar

from .. import outputs
from ..config import ConfigError
from .sinks import Sink, parse_mode

S = TypeVar("S", bound=Sink)


def resolve_mode(mode: str, od: outputs.OutputDir, overwrite: bool, fallback: str) -> str:
    """The ``--rerun`` mode with its save path resolved (``save`` alone: ``<out>/<fallback>``) and
    checked before any work: a recording inside the output directory must not replace a file
    ftctrl did not write, one outside must not exist (unless ``overwrite``). A bad mode is a
    :class:`ConfigError` naming ``--rerun``."""
    try:
        kind, target = parse_mode(mode)
    except ValueError as err:
        raise ConfigError("--rerun", str(err), mode, source="command line") from None
    if kind == "save":
        target = target or str(od.path / fallback)
        outputs.check_target(target, od, overwrite, f"--rerun save:{target}")
        return f"save:{target}"
    if kind in ("spawn", "connect"):  # may fall back to saving <out>/<fallback>
        od.check_names([fallback])
    return mode


@contextmanager
def session(mode: str, od: outputs.OutputDir, overwrite: bool, make: Callable[[str], S], fallback: str) -> Iterator[S]:
    """A recording for a command writing into ``od`` (call it inside ``with od``).

    Checks ``mode`` (:func:`resolve_mode`), makes the recorder with ``make(mode)`` (``off``: a
    recorder that records nothing, so that the command needs no ``if``), and registers its file
    with ``od`` when it lies inside (so that the next run may replace it). The body feeds it and
    calls its ``finish``; when the body raises, the sink is closed (what was logged stays readable)
    and a ``serve`` server stopped. After the command has printed its results, ``recorder.wait()``
    says where the file went and keeps a ``serve`` sink serving until Ctrl-C.
    """
    if mode != "off":
        mode = resolve_mode(mode, od, overwrite, fallback)
    rec = make(mode)
    if rec.path is not None:
        rec.rel = od.rel(rec.path)
        if rec.rel is not None:
            od.register([rec.rel])
    try:
        yield rec
    except BaseException:
        rec.abort()
        raise
