"""The one way a command sets a recording up and tears it down: :func:`session`."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TypeVar

from .. import outputs
from ..config import ConfigError
from .sinks import Sink, parse_mode

S = TypeVar("S", bound=Sink)


class Off:
    """The recorder of ``--rerun off``: records nothing and needs no ``rerun`` (a command records
    through it without an ``if``). Has what a command calls on a :class:`~ftctrl.recording.Recorder`
    or :class:`~ftctrl.recording.SweepRecorder`."""

    kind = "off"
    enabled = False
    live = False
    path = None
    rel = None
    url = None

    def set_shape(self, shape) -> None:
        pass

    def observers(self, plants) -> dict:
        return {}

    def add(self, *args, **kwargs) -> None:
        pass

    def finish(self, *args, **kwargs) -> None:
        pass

    def close(self) -> None:
        pass

    def abort(self) -> None:
        pass

    def wait(self) -> None:
        pass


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
def session(mode: str, od: outputs.OutputDir, overwrite: bool, make: Callable[[str], S], fallback: str) -> Iterator[S | Off]:
    """A recording for a command writing into ``od`` (call it inside ``with od``).

    Checks ``mode`` (:func:`resolve_mode`), makes the recorder with ``make(mode)`` (``off``: an
    :class:`Off`, which records nothing, so that the command needs no ``if``; ``make`` is not called), and registers its file
    with ``od`` when it lies inside (so that the next run may replace it). The body feeds it and
    calls its ``finish``; when the body raises, the sink is closed (what was logged stays readable)
    and a ``serve`` server stopped. After the command has printed its results, ``recorder.wait()``
    says where the file went and keeps a ``serve`` sink serving until Ctrl-C.
    """
    if mode == "off":
        yield Off()
        return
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
