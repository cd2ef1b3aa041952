"""Claiming an output directory before any work (:func:`claim`: create, lock, check what is there),
and the checks of paths a command writes outside its staging."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

from ..config import ConfigError
from .directory import OutputDir
from .fs import CLOEXEC, LOCK, MARKER, PROBE_PREFIX, dir_mode, kind_of, split_rel, valid_rel, write_in
from .marker import KINDS, lock, names_text, read_marker


def check_path(path: str | Path, flag: str = "--out") -> None:
    """Refuse a path that exists and is not a directory (nothing is touched)."""
    p = Path(path)
    if (p.exists() or p.is_symlink()) and not p.is_dir():
        raise ConfigError(f"{flag} {path}", f"!is {kind_of(p)}, not a directory; choose another {flag}")


def _create(p: Path, flag: str, given: str) -> tuple[list[Path], bool]:
    """Create ``p`` and its missing parents; returns (the directories made, parents first, and
    whether ``p`` itself was made here, not by a process racing us)."""
    created: list[Path] = []
    missing = []
    q = p
    while not (q.exists() or q.is_symlink()):
        missing.append(q)
        if q.parent == q:
            break
        q = q.parent
    if (q.exists() or q.is_symlink()) and not q.is_dir():
        raise ConfigError(f"{flag} {given}", f"!cannot be created: {q} is {kind_of(q)}; choose another {flag}")
    for d in reversed(missing):
        try:
            d.mkdir(mode=dir_mode())
        except FileExistsError:
            if d.is_dir() and not d.is_symlink():
                continue  # made by another process just now
            raise ConfigError(f"{flag} {given}", f"!cannot be created: {d} exists; choose another {flag}") from None
        except OSError as err:
            for c in reversed(created):
                try:
                    c.rmdir()
                except OSError:
                    break
            raise ConfigError(f"{flag} {given}", f"!cannot be created ({err.strerror}); choose another {flag}") from None
        created.append(d)
    return created, bool(created) and created[-1] == p


def claim(path: str | Path, kind: str, overwrite: bool = False, flag: str = "--out", names: Iterable[str] = ()) -> OutputDir:
    """Check ``path`` and make it ready for output of ``kind``, before any work is done.

    ``names``: the files the command will write (relative), checked now so that a collision is
    found before the run. Raises :class:`ConfigError` (exit 2) naming ``flag`` and the path the
    user gave; creates the directory (and parents) when missing; locks it (a second ftctrl on the
    same directory is refused until this one is closed).
    """
    if kind not in KINDS:
        raise ValueError(f"unknown output kind {kind!r}")
    given = str(path)
    label = f"{flag} {given}"
    p = Path(path)
    check_path(p, flag)
    created: list[Path] = []
    if not p.is_dir():
        created, _ = _create(p, flag, given)
    try:
        root_fd = os.open(p, os.O_RDONLY | os.O_DIRECTORY | CLOEXEC)  # the root itself may be a link the user gave
    except OSError as err:
        raise ConfigError(label, f"!cannot be read ({err.strerror}); choose another {flag}") from None
    try:
        lock(root_fd, label)
    except BaseException:
        os.close(root_fd)
        for c in reversed(created):  # only if still empty: another ftctrl may be using it
            try:
                c.rmdir()
            except OSError:
                break
        raise
    try:
        try:
            entries = [e for e in os.listdir(root_fd) if e != LOCK]
        except OSError as err:
            raise ConfigError(label, f"!cannot be read ({err.strerror}); choose another {flag}") from None
        owned = read_marker(root_fd) if MARKER in entries else None
        was_empty = not entries
        if owned is not None and owned["kind"] != kind:
            if not overwrite:
                raise ConfigError(label, f"!holds ftctrl {owned['kind']} output; choose another {flag}")
            owned = None
        if owned is None and entries and not overwrite:
            shown = [e for e in entries if e != MARKER] or [f"{MARKER}, not trusted"]
            raise ConfigError(label, f"!exists and holds files ftctrl did not write ({names_text(shown)}); "
                              f"choose another {flag} or pass --overwrite")
    except BaseException:
        os.close(root_fd)
        raise
    od = OutputDir(p, given, kind, flag, overwrite, owned, created, was_empty, root_fd)
    try:
        _probe(p, label, flag)
        write_in(root_fd, LOCK, f"ftctrl pid {os.getpid()}\n".encode())  # who holds the lock
        od.check_names(names)
        od._save_marker()
    except BaseException:
        od.abandon()
        od.close()
        raise
    return od


def _probe(p: Path, label: str, flag: str) -> None:
    try:
        fd, tmp = tempfile.mkstemp(prefix=PROBE_PREFIX, dir=p)
        os.close(fd)
        os.unlink(tmp)
    except OSError as err:
        raise ConfigError(label, f"!cannot be written ({err.strerror}); choose another {flag}") from None



def check_target(target: str | Path, od: OutputDir | None, overwrite: bool, flag: str) -> str | None:
    """A file a command will write outside its staging (e.g. ``--rerun save:PATH``): inside
    ``od`` it must be ftctrl's (returns its relative path, to :meth:`OutputDir.register`);
    outside, it must not exist unless ``overwrite`` (ftctrl cannot know it wrote it)."""
    rel = od.rel(target) if od is not None else None
    if rel is not None:
        if not valid_rel(rel):
            raise ConfigError(f"{flag}", f"!{target} is a name ftctrl uses for itself; choose another path")
        od.check_names([rel])
        parents = split_rel(rel)[0]
        if parents:
            od.make_dirs("/".join(parents))
        return rel
    p = Path(target)
    if p.is_dir():
        raise ConfigError(f"{flag}", f"!{target} is a directory; give a file path")
    if (p.exists() or p.is_symlink()) and not overwrite:
        raise ConfigError(f"{flag}", f"!{target} exists and ftctrl will not replace a file outside its output "
                          "directory; choose another path or pass --overwrite")
    return None
