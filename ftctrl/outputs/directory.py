"""The output directory ftctrl owns once :func:`~ftctrl.outputs.claim` has checked and locked it:
its files checked before they are replaced, staged and committed, removed only while they are
still what ftctrl wrote (the policy: :mod:`ftctrl.outputs`)."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import stat
import sys
import tempfile
import time
from collections.abc import Iterable
from pathlib import Path

from ..config import ConfigError
from .fs import (
    DIR_FLAGS,
    LOCK,
    MARKER,
    STAGE_PREFIX,
    NotOurs,
    dir_mode,
    entry_of,
    open_dir,
    split_rel,
    staged_entry,
    valid_rel,
    write_in,
)
from .marker import MARKER_FORMAT

_SAVE_EVERY_S = 2.0  # at most one marker save per this many seconds for files landing one by one (sweeps)


class OutputDir:
    """A directory ftctrl may write into (from :func:`~ftctrl.outputs.claim`); the rules: :mod:`ftctrl.outputs`.

    Attributes: ``path`` (the directory), ``given`` (what the user wrote, for messages),
    ``kind``, ``files`` (relative POSIX path -> ``{"size", "sha256"}``, or None for a file being
    written outside staging that is not complete yet) and ``dirs`` (the directories ftctrl made).
    Used as a context manager (re-entrant): leaving the outermost ``with`` seals the files
    written directly, saves the marker and releases the lock; leaving it on an exception first
    removes what :meth:`abandon` removes.
    """

    def __init__(self, path: Path, given: str, kind: str, flag: str, overwrite: bool, owned: dict | None,
                 created: list[Path], was_empty: bool, root_fd: int):
        self.path = path
        self.given = given
        self.kind = kind
        self.flag = flag
        self.overwrite = overwrite
        self.old_files: dict[str, dict | None] = dict(owned["files"]) if owned else {}
        self.files: dict[str, dict | None] = dict(self.old_files)
        self.dirs: set[str] = set(owned["dirs"]) if owned else set()
        self.created = created  # directories claim() made, parents first
        self.was_empty = was_empty
        self.notes: list[str] = []
        self._root_fd = root_fd
        self._stages: list[Path] = []
        self._depth = 0
        self._saved_at = 0.0
        self._dirty = False
        self._gone = False  # abandon() removed the directory's own files (marker, lock)
        self._written: set[str] = set()  # files written in this session (never stale to commit())

    # --- names -----------------------------------------------------------------------------------

    def _label(self) -> str:
        return f"{self.flag} {self.given}"

    def rel(self, target: str | Path) -> str | None:
        """``target`` relative to the directory (POSIX), or None when it lies outside it."""
        target = Path(os.path.abspath(target))
        base = Path(os.path.abspath(self.path))
        try:
            return target.relative_to(base).as_posix()
        except ValueError:
            return None

    def _state(self, rel: str) -> dict | str | None:
        """What is at ``rel`` now (see :func:`entry_of`); a string when the way there is not usable."""
        parents, name = split_rel(rel)
        try:
            pfd = open_dir(self._root_fd, parents)
        except FileNotFoundError:
            return None
        except NotOurs as err:
            return f"cannot be reached: {err.at} {err.why}"
        try:
            return entry_of(pfd, name)
        finally:
            os.close(pfd)

    def foreign(self, rel: str) -> str | None:
        """Why ftctrl may not write ``rel`` (None when it may): the way there passes a link, or it
        exists and is not (any more) what ftctrl wrote."""
        if not valid_rel(rel):
            return "is not a name ftctrl writes"
        now = self._state(rel)
        if now is None:
            return None
        if isinstance(now, str):
            return now
        if self.overwrite:
            return None
        if rel not in self.files:
            return "exists and ftctrl did not write it"
        if self.files[rel] is None:
            return "was left incomplete by an earlier ftctrl (no hash recorded)"
        if self.files[rel] != now:
            return "changed since ftctrl wrote it"
        return None

    def check_names(self, rels: Iterable[str]) -> None:
        """Refuse (ConfigError) before any work when a file ftctrl will write would replace one
        it did not write."""
        for rel in rels:
            why = self.foreign(rel)
            if why is not None:
                fixed = why in ("is a directory", "is not a name ftctrl writes") or "link" in why
                hint = "" if fixed else " (or pass --overwrite)"
                raise ConfigError(self._label(), f"!{rel} {why}; choose another {self.flag}{hint}")

    # --- the marker ------------------------------------------------------------------------------

    def _save_marker(self, force: bool = True) -> None:
        """Write the marker (atomically, inside the root); ``force=False`` at most every
        :data:`_SAVE_EVERY_S` (the rest is saved when the output is closed)."""
        self._dirty = True
        if not force and time.monotonic() - self._saved_at < _SAVE_EVERY_S:
            return
        data = {"ftctrl_output": MARKER_FORMAT, "kind": self.kind, "files": dict(sorted(self.files.items())),
                "dirs": sorted(self.dirs),
                "note": "written by ftctrl: the files (size, SHA-256) and directories it owns here (README, 'Where results go')"}
        write_in(self._root_fd, MARKER, (json.dumps(data, indent=1) + "\n").encode())
        self._saved_at = time.monotonic()
        self._dirty = False


    def register(self, rels: Iterable[str]) -> None:
        """Record files ftctrl writes directly (not staged), e.g. a recording streamed during a
        run: owned from now on, but never replaced or removed until :meth:`seal` has recorded
        their hash (when the output is closed, or explicitly)."""
        for rel in rels:
            if not valid_rel(rel):
                raise ConfigError(self._label(), f"!{rel} is not a name ftctrl writes; choose another path")
            self.files[rel] = None  # rewritten from now on: its old hash no longer holds
        self._save_marker()

    def seal(self, rels: Iterable[str] | None = None) -> None:
        """Record size and hash of files written directly (default: every one not yet sealed)."""
        todo = [r for r, e in self.files.items() if e is None] if rels is None else list(rels)
        for rel in todo:
            now = self._state(rel)
            if isinstance(now, dict):
                self.files[rel] = now
            else:
                self.files.pop(rel, None)  # never written, or not a plain file of ours
        if todo:
            self._save_marker()

    # --- writing ---------------------------------------------------------------------------------

    def make_dirs(self, rel: str) -> Path:
        """Create ``rel`` (a directory inside) and its parents, recording the ones ftctrl made;
        refuses a link or a non-directory on the way."""
        made: list[str] = []
        try:
            os.close(open_dir(self._root_fd, rel.split("/"), create=True, made=made))
        except NotOurs as err:
            raise ConfigError(self._label(), f"!{err.at} {err.why}; choose another {self.flag}") from None
        finally:
            if made:
                self.dirs.update(made)
                self._save_marker()
        return self.path / rel

    def write_file(self, rel: str, data: bytes, lazy: bool = False) -> Path:
        """Write one file atomically (a temporary sibling, then ``os.replace``), owning it;
        refused like :meth:`check_names` when ``rel`` is not ftctrl's to replace. ``lazy``: the
        marker is saved at most every few seconds (many small files, e.g. a sweep's records)."""
        why = self.foreign(rel)
        if why is not None:
            raise ConfigError(self._label(), f"!{rel} {why}; choose another {self.flag}")
        parents, name = split_rel(rel)
        if parents:
            self.make_dirs("/".join(parents))
        pfd = self._parent(rel)
        try:
            write_in(pfd, name, data)
        finally:
            os.close(pfd)
        self.files[rel] = {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}
        self._written.add(rel)
        self._save_marker(force=not lazy)
        return self.path / rel

    def _parent(self, rel: str) -> int:
        try:
            return open_dir(self._root_fd, split_rel(rel)[0])
        except NotOurs as err:
            raise ConfigError(self._label(), f"!{err.at} {err.why}; choose another {self.flag}") from None

    def stage(self) -> Path:
        """A fresh hidden staging directory inside the output; :meth:`commit` moves its files in."""
        d = Path(tempfile.mkdtemp(prefix=STAGE_PREFIX, dir=self.path))
        os.chmod(d, dir_mode())
        self._stages.append(d)
        return d

    def put(self, stage: Path, rels: Iterable[str], last: str | None = None, lazy: bool = False) -> list[str]:
        """Move the staged files ``rels`` (relative to ``stage`` and to the output alike) into
        place, each checked and recorded with its hash; ``last`` lands last. Returns ``rels``."""
        rels = sorted(rels, key=lambda r: r == last)
        self.check_names(rels)
        sfd = os.open(stage, DIR_FLAGS)
        try:
            for rel in rels:
                parents, name = split_rel(rel)
                src = open_dir(sfd, parents)
                try:
                    entry = staged_entry(src, name, rel, self._label())
                    if parents:
                        self.make_dirs("/".join(parents))
                    why = self.foreign(rel)  # again, just before it lands
                    if why is not None:
                        raise ConfigError(self._label(), f"!{rel} {why}; choose another {self.flag}")
                    dst = self._parent(rel)
                    try:
                        os.replace(name, name, src_dir_fd=src, dst_dir_fd=dst)
                    finally:
                        os.close(dst)
                finally:
                    os.close(src)
                self.files[rel] = entry
                self._written.add(rel)
                self._save_marker(force=not lazy)
        finally:
            os.close(sfd)
        return rels

    def commit(self, stage: Path, last: str | None = None, keep: Iterable[str] = ()) -> None:
        """Move every file of ``stage`` into place; remove ftctrl's earlier files of this output
        that are neither new nor in ``keep`` (only those still as ftctrl wrote them: a changed one
        is left alone, with a ``note:`` line); ``last`` (e.g. ``summary.json``) is removed first
        and moved in last. The staging directory is removed."""
        try:
            new = sorted(p.relative_to(stage).as_posix() for p in stage.rglob("*") if p.is_file() and not p.is_symlink())
            self.check_names(new)
            if last is not None and last in new and last in self.old_files:
                self._remove(last)
            self.put(stage, new, last=last)
            keep = set(keep)
            for rel in sorted(set(self.old_files) - set(new) - keep - self._written):
                self._remove(rel)
            self._prune_dirs()
            self._save_marker()
        finally:
            self.drop(stage)

    def _remove(self, rel: str) -> None:
        """Delete ``rel`` if it is still exactly what ftctrl wrote; otherwise leave it alone and
        say so. Either way ftctrl no longer owns it."""
        expected = self.files.get(rel, self.old_files.get(rel))
        self.files.pop(rel, None)
        parents, name = split_rel(rel)
        try:
            pfd = open_dir(self._root_fd, parents)
        except FileNotFoundError:
            return
        except NotOurs as err:
            self._note(f"left {rel} alone: {err.at} {err.why}")
            return
        try:
            now = entry_of(pfd, name)
            if now is None:
                return
            if expected is None or now != expected:
                why = now if isinstance(now, str) else "it changed since ftctrl wrote it"
                self._note(f"left {rel} alone: {why}")
                return
            os.unlink(name, dir_fd=pfd)
        finally:
            os.close(pfd)

    def _prune_dirs(self) -> None:
        """Remove the directories ftctrl made that are empty now (deepest first)."""
        for rel in sorted(self.dirs, key=lambda r: -r.count("/")):
            parents, name = split_rel(rel)
            try:
                pfd = open_dir(self._root_fd, parents)
            except (FileNotFoundError, NotOurs):
                continue
            try:
                st = os.stat(name, dir_fd=pfd, follow_symlinks=False)
                if stat.S_ISDIR(st.st_mode):
                    os.rmdir(name, dir_fd=pfd)  # fails (and is kept) unless empty
                self.dirs.discard(rel)
            except FileNotFoundError:
                self.dirs.discard(rel)
            except OSError:
                pass
            finally:
                os.close(pfd)

    def _note(self, text: str) -> None:
        line = f"note: {self._label()}: {text}"
        self.notes.append(line)
        print(line, file=sys.stderr)

    def drop(self, stage: Path) -> None:
        shutil.rmtree(stage, ignore_errors=True)
        if stage in self._stages:
            self._stages.remove(stage)

    def abandon(self) -> None:
        """After a failure: remove staging directories, and the directory itself (with the
        marker) when claim() created it, or found it empty, and nothing else was written."""
        for s in list(self._stages):
            self.drop(s)
        if not self.was_empty:
            return
        try:
            entries = set(os.listdir(self._root_fd))
        except OSError:
            return
        if entries <= {MARKER, LOCK}:
            for name in (MARKER, LOCK):
                try:
                    os.unlink(name, dir_fd=self._root_fd)
                except FileNotFoundError:
                    pass
                except OSError:
                    return
            self._gone = True
            for d in reversed(self.created):
                try:
                    d.rmdir()
                except OSError:
                    break

    def close(self) -> None:
        """Seal, save the marker, remove the pid file and release the lock (closing the directory)."""
        if self._root_fd < 0:
            return
        try:
            if not self._gone:
                if any(e is None for e in self.files.values()):
                    self.seal()
                if self._dirty:
                    self._save_marker()
                try:
                    os.unlink(LOCK, dir_fd=self._root_fd)
                except OSError:
                    pass
        finally:
            os.close(self._root_fd)  # releases the flock
            self._root_fd = -1

    def __enter__(self) -> OutputDir:
        self._depth += 1
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self._depth -= 1
        if exc_type is not None:
            self.abandon()
        if self._depth <= 0:
            self.close()

    def __del__(self):
        try:
            if self._root_fd >= 0:
                os.close(self._root_fd)
        except (OSError, AttributeError):
            pass
