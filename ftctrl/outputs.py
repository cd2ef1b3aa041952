"""Output directories ftctrl owns: checked before any work, written without touching anything
ftctrl did not write, whatever a marker file, a link or a second process says.

The policy (README, "Where results go"):

- An ``--out`` that does not exist is created, with its parents.
- Before anything else ftctrl takes an advisory lock on the directory (``fcntl.flock`` on
  :data:`LOCK` inside it, which holds the pid): a second ftctrl given the same directory is
  refused at once, in one line naming that pid, before it runs.
- An existing directory is used when it is empty, or when ftctrl marked it (the marker file
  :data:`MARKER`) for the same kind of output (``run``, ``sweep``, ``report``, ``figures``,
  ``gap``). The marker lists each file ftctrl wrote there with its size and SHA-256, and the
  directories it made. ftctrl then replaces or removes a file only while it is still what ftctrl
  wrote (same size and hash, a regular file, no symbolic link on the way down); a file that
  changed is never removed (one ``note:`` line says so) and never replaced (the command is
  refused before any work). Everything else is left alone.
- A marker is trusted only if every path it names is relative, normalised (no ``.``, ``..``,
  empty or absolute parts) and reaches its file through real directories: a marker that names
  anything else, or whose paths pass through a symbolic link, counts as no marker, and the
  directory as not ftctrl's. So does a marker of an older format (it holds no hashes).
- An existing directory that holds anything else (no marker, or a marker of another kind) is
  refused before any work, unless ``--overwrite`` is given: then ftctrl writes its files into it
  (replacing regular files of the same name) and marks it. It never deletes a file it did not
  write, and never writes through or replaces a symbolic link below the output's root.
- An existing non-directory (a file, a device, a socket, a FIFO, a symlink to one, a broken
  symlink) is refused. A symlink to a directory given as ``--out`` itself is followed; the link
  itself is never replaced.
- The directory must be writable; that is checked before the run, and the message names the path
  the user gave.

Every file operation below the root goes through directory descriptors opened component by
component with ``O_NOFOLLOW`` (:func:`_open_dir`), so a symbolic link planted inside the output,
before or during a run, is never followed. Files are staged in a hidden directory inside the
output (same file system), then moved into place one by one with ``os.replace``; the file that
says the output is complete (``summary.json``, ``REPORT.md``) is removed first and moved in last,
so an interrupted commit leaves a directory without it, never a mix that looks complete. Staging
files and the lock file are removed on every path. Every file gets the ordinary mode (0666 minus
the umask).
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import re
import shutil
import stat
import sys
import tempfile
import time
from collections.abc import Iterable
from pathlib import Path

from .config import ConfigError

MARKER = ".ftctrl-output.json"
LOCK = ".ftctrl-lock"
MARKER_FORMAT = 2
KINDS = ("run", "sweep", "report", "figures", "gap", "bench", "board", "tune")
_STAGE_PREFIX = ".ftctrl-staging-"
_PROBE_PREFIX = ".ftctrl-probe-"
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)
_DIR_FLAGS = os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | _CLOEXEC
_LOCK_TEXT = re.compile(rb"ftctrl pid (\d+)\n")
_SAVE_EVERY_S = 2.0  # at most one marker save per this many seconds for files landing one by one (sweeps)


def file_mode() -> int:
    """The mode of an ordinary new file under the current umask (0666 & ~umask)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def dir_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o777 & ~umask


def _kind_of(path: Path) -> str:
    """What a non-directory path is, in words (for messages)."""
    try:
        st = path.stat()
    except FileNotFoundError:
        return "a broken symbolic link"
    except OSError as err:
        return f"not usable ({err.strerror})"
    mode = st.st_mode
    kinds = ((stat.S_ISREG, "a regular file"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
             (stat.S_ISSOCK, "a socket"), (stat.S_ISFIFO, "a FIFO"))
    what = next((text for test, text in kinds if test(mode)), "not a directory")
    return f"a symbolic link to {what}" if path.is_symlink() else what


# --- paths below the root, walked without following links ----------------------------------------


class _NotOurs(Exception):
    """A path below the root that ftctrl may not use: ``why`` in words, ``at`` the offending part."""

    def __init__(self, at: str, why: str):
        super().__init__(f"{at} {why}")
        self.at, self.why = at, why


def valid_rel(rel) -> bool:
    """A path a marker may name: a relative, normalised POSIX path below the root, not one of
    ftctrl's own names (no ``..``, ``.``, empty or absolute parts, no NUL, no backslash)."""
    if not isinstance(rel, str) or not rel or "\x00" in rel or "\\" in rel or rel.startswith("/"):
        return False
    parts = rel.split("/")
    if any(p in ("", ".", "..") for p in parts):
        return False
    return parts[0] not in (MARKER, LOCK) and not parts[0].startswith((_STAGE_PREFIX, _PROBE_PREFIX))


def _open_dir(root_fd: int, parts: Iterable[str], create: bool = False, made: list[str] | None = None) -> int:
    """A descriptor of the directory ``parts`` below ``root_fd``, each component opened with
    ``O_NOFOLLOW``; missing ones are created when ``create`` (their paths appended to ``made``).
    Raises :class:`_NotOurs` for a link or a non-directory on the way, FileNotFoundError when a
    part is missing and not ``create``. The caller closes the descriptor."""
    fd = os.dup(root_fd)
    done: list[str] = []
    try:
        for part in parts:
            done.append(part)
            try:
                nfd = os.open(part, _DIR_FLAGS, dir_fd=fd)
            except FileNotFoundError:
                if not create:
                    raise
                try:
                    os.mkdir(part, dir_mode(), dir_fd=fd)
                    if made is not None:
                        made.append("/".join(done))
                except FileExistsError:
                    pass
                nfd = os.open(part, _DIR_FLAGS, dir_fd=fd)
            except OSError as err:
                if err.errno in (errno.ELOOP, errno.ENOTDIR):
                    st = os.stat(part, dir_fd=fd, follow_symlinks=False)
                    what = "is a symbolic link ftctrl did not make" if stat.S_ISLNK(st.st_mode) else "is not a directory"
                    raise _NotOurs("/".join(done), what) from None
                raise
            os.close(fd)
            fd = nfd
        return fd
    except BaseException:
        os.close(fd)
        raise


def _split(rel: str) -> tuple[list[str], str]:
    parts = rel.split("/")
    return parts[:-1], parts[-1]


def _digest_fd(fd: int) -> str:
    h = hashlib.sha256()
    while True:
        chunk = os.read(fd, 1 << 20)
        if not chunk:
            return h.hexdigest()
        h.update(chunk)


def _entry_of(parent_fd: int, name: str) -> dict | str | None:
    """What ``name`` in ``parent_fd`` is: None (missing), a string for what it is when it is not
    a regular file, or ``{"size", "sha256"}``; never follows a link."""
    try:
        st = os.stat(name, dir_fd=parent_fd, follow_symlinks=False)
    except FileNotFoundError:
        return None
    if stat.S_ISLNK(st.st_mode):
        return "is a symbolic link ftctrl did not make"
    if stat.S_ISDIR(st.st_mode):
        return "is a directory"
    if not stat.S_ISREG(st.st_mode):
        return "is not a regular file"
    fd = os.open(name, os.O_RDONLY | os.O_NOFOLLOW | _CLOEXEC, dir_fd=parent_fd)
    try:
        return {"size": os.fstat(fd).st_size, "sha256": _digest_fd(fd)}
    finally:
        os.close(fd)


def _staged_entry(dir_fd: int, name: str, rel: str, label: str) -> dict:
    """Give a staged file the ordinary mode and return its size and hash (it must be a regular file)."""
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NOFOLLOW | _CLOEXEC, dir_fd=dir_fd)
    except OSError as err:
        raise ConfigError(label, f"!staged {rel} cannot be read ({err.strerror})") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise ConfigError(label, f"!staged {rel} is not a regular file")
        os.fchmod(fd, file_mode())
        return {"size": os.fstat(fd).st_size, "sha256": _digest_fd(fd)}
    finally:
        os.close(fd)


def digest(path: str | Path) -> dict:
    """``{"size", "sha256"}`` of a regular file (for records of what ftctrl read or wrote)."""
    with open(path, "rb") as f:
        return {"size": os.fstat(f.fileno()).st_size, "sha256": _digest_fd(f.fileno())}


# --- the marker ------------------------------------------------------------------------------------


def _read_marker(root_fd: int) -> dict | None:
    """The marker's ownership record, or None when there is none or it cannot be trusted (see the
    module docstring: every named path valid and reached through real directories)."""
    try:
        fd = os.open(MARKER, os.O_RDONLY | os.O_NOFOLLOW | _CLOEXEC, dir_fd=root_fd)
    except OSError:
        return None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        raw = b""
        while chunk := os.read(fd, 1 << 20):
            raw += chunk
        data = json.loads(raw)
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    finally:
        os.close(fd)
    if not isinstance(data, dict) or data.get("ftctrl_output") != MARKER_FORMAT or data.get("kind") not in KINDS:
        return None
    files, dirs = data.get("files"), data.get("dirs")
    if not (isinstance(files, dict) and isinstance(dirs, list)):
        return None
    for rel, entry in files.items():
        if not valid_rel(rel):
            return None
        if entry is not None and not (isinstance(entry, dict) and isinstance(entry.get("size"), int)
                                      and isinstance(entry.get("sha256"), str) and len(entry["sha256"]) == 64):
            return None
    if not all(valid_rel(d) for d in dirs):
        return None
    for rel in list(files) + list(dirs):
        parents = rel.split("/")[:-1] if rel in files else rel.split("/")
        try:
            os.close(_open_dir(root_fd, parents))
        except FileNotFoundError:
            continue  # gone: nothing there to protect or to delete
        except (_NotOurs, OSError):
            return None
    return {"kind": data["kind"], "files": {k: (dict(v) if v else None) for k, v in files.items()}, "dirs": set(dirs)}


def _names(items: Iterable[str], limit: int = 3) -> str:
    items = sorted(items)
    text = ", ".join(items[:limit])
    return text + (f" and {len(items) - limit} more" if len(items) > limit else "")


# --- the lock ---------------------------------------------------------------------------------------


def _lock(root_fd: int, label: str) -> None:
    """Take the directory's advisory lock: ``flock`` on the directory itself, so that nothing is
    written before the directory is known to be ftctrl's (the pid goes into :data:`LOCK` then)."""
    try:
        fcntl.flock(root_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise ConfigError("", f"!{label} is in use by another ftctrl (pid {_lock_holder(root_fd)}); wait for it to "
                          f"finish or choose another {label.split()[0]}") from None
    except OSError as err:
        raise ConfigError(label, f"!cannot be locked ({err.strerror}); choose another {label.split()[0]}") from None


def _lock_holder(root_fd: int) -> str:
    """The pid the holder of the lock wrote into :data:`LOCK` (it does so right after its checks)."""
    for _ in range(50):
        try:
            fd = os.open(LOCK, os.O_RDONLY | os.O_NOFOLLOW | _CLOEXEC, dir_fd=root_fd)
            try:
                m = _LOCK_TEXT.fullmatch(os.read(fd, 256))
            finally:
                os.close(fd)
            if m:
                return m.group(1).decode()
        except OSError:
            pass
        time.sleep(0.01)
    return "unknown"


class OutputDir:
    """A directory ftctrl may write into (from :func:`claim`); see the module docstring.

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
        """What is at ``rel`` now (see :func:`_entry_of`); a string when the way there is not usable."""
        parents, name = _split(rel)
        try:
            pfd = _open_dir(self._root_fd, parents)
        except FileNotFoundError:
            return None
        except _NotOurs as err:
            return f"cannot be reached: {err.at} {err.why}"
        try:
            return _entry_of(pfd, name)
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
        self._write_in(self._root_fd, MARKER, (json.dumps(data, indent=1) + "\n").encode())
        self._saved_at = time.monotonic()
        self._dirty = False

    @staticmethod
    def _write_in(dir_fd: int, name: str, data: bytes) -> None:
        """Write ``name`` in ``dir_fd`` atomically: a new temporary sibling (O_EXCL, O_NOFOLLOW),
        then ``os.replace`` within the directory."""
        for _ in range(100):
            tmp = f".{name}.{os.urandom(6).hex()}.tmp"
            try:
                fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | _CLOEXEC, file_mode(), dir_fd=dir_fd)
                break
            except FileExistsError:
                continue
        else:
            raise OSError(errno.EEXIST, "no temporary name free", name)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            os.replace(tmp, name, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)
        except BaseException:
            try:
                os.unlink(tmp, dir_fd=dir_fd)
            except OSError:
                pass
            raise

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
            os.close(_open_dir(self._root_fd, rel.split("/"), create=True, made=made))
        except _NotOurs as err:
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
        parents, name = _split(rel)
        if parents:
            self.make_dirs("/".join(parents))
        pfd = self._parent(rel)
        try:
            self._write_in(pfd, name, data)
        finally:
            os.close(pfd)
        self.files[rel] = {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}
        self._written.add(rel)
        self._save_marker(force=not lazy)
        return self.path / rel

    def _parent(self, rel: str) -> int:
        try:
            return _open_dir(self._root_fd, _split(rel)[0])
        except _NotOurs as err:
            raise ConfigError(self._label(), f"!{err.at} {err.why}; choose another {self.flag}") from None

    def stage(self) -> Path:
        """A fresh hidden staging directory inside the output; :meth:`commit` moves its files in."""
        d = Path(tempfile.mkdtemp(prefix=_STAGE_PREFIX, dir=self.path))
        os.chmod(d, dir_mode())
        self._stages.append(d)
        return d

    def put(self, stage: Path, rels: Iterable[str], last: str | None = None, lazy: bool = False) -> list[str]:
        """Move the staged files ``rels`` (relative to ``stage`` and to the output alike) into
        place, each checked and recorded with its hash; ``last`` lands last. Returns ``rels``."""
        rels = sorted(rels, key=lambda r: r == last)
        self.check_names(rels)
        sfd = os.open(stage, _DIR_FLAGS)
        try:
            for rel in rels:
                parents, name = _split(rel)
                src = _open_dir(sfd, parents)
                try:
                    entry = _staged_entry(src, name, rel, self._label())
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
        parents, name = _split(rel)
        try:
            pfd = _open_dir(self._root_fd, parents)
        except FileNotFoundError:
            return
        except _NotOurs as err:
            self._note(f"left {rel} alone: {err.at} {err.why}")
            return
        try:
            now = _entry_of(pfd, name)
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
            parents, name = _split(rel)
            try:
                pfd = _open_dir(self._root_fd, parents)
            except (FileNotFoundError, _NotOurs):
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


def check_path(path: str | Path, flag: str = "--out") -> None:
    """Refuse a path that exists and is not a directory (nothing is touched)."""
    p = Path(path)
    if (p.exists() or p.is_symlink()) and not p.is_dir():
        raise ConfigError(f"{flag} {path}", f"!is {_kind_of(p)}, not a directory; choose another {flag}")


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
        raise ConfigError(f"{flag} {given}", f"!cannot be created: {q} is {_kind_of(q)}; choose another {flag}")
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
        root_fd = os.open(p, os.O_RDONLY | os.O_DIRECTORY | _CLOEXEC)  # the root itself may be a link the user gave
    except OSError as err:
        raise ConfigError(label, f"!cannot be read ({err.strerror}); choose another {flag}") from None
    try:
        _lock(root_fd, label)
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
        owned = _read_marker(root_fd) if MARKER in entries else None
        was_empty = not entries
        if owned is not None and owned["kind"] != kind:
            if not overwrite:
                raise ConfigError(label, f"!holds ftctrl {owned['kind']} output; choose another {flag}")
            owned = None
        if owned is None and entries and not overwrite:
            shown = [e for e in entries if e != MARKER] or [f"{MARKER}, not trusted"]
            raise ConfigError(label, f"!exists and holds files ftctrl did not write ({_names(shown)}); "
                              f"choose another {flag} or pass --overwrite")
    except BaseException:
        os.close(root_fd)
        raise
    od = OutputDir(p, given, kind, flag, overwrite, owned, created, was_empty, root_fd)
    try:
        _probe(p, label, flag)
        OutputDir._write_in(root_fd, LOCK, f"ftctrl pid {os.getpid()}\n".encode())  # who holds the lock
        od.check_names(names)
        od._save_marker()
    except BaseException:
        od.abandon()
        od.close()
        raise
    return od


def _probe(p: Path, label: str, flag: str) -> None:
    try:
        fd, tmp = tempfile.mkstemp(prefix=_PROBE_PREFIX, dir=p)
        os.close(fd)
        os.unlink(tmp)
    except OSError as err:
        raise ConfigError(label, f"!cannot be written ({err.strerror}); choose another {flag}") from None


def write_bytes(path: Path, data: bytes) -> Path:
    """Write ``path`` atomically: a temporary sibling with the ordinary file mode, then ``os.replace``
    (for files outside any output directory ftctrl owns, e.g. benchmark results)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, file_mode())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def check_target(target: str | Path, od: OutputDir | None, overwrite: bool, flag: str) -> str | None:
    """A file a command will write outside its staging (e.g. ``--rerun save:PATH``): inside
    ``od`` it must be ftctrl's (returns its relative path, to :meth:`OutputDir.register`);
    outside, it must not exist unless ``overwrite`` (ftctrl cannot know it wrote it)."""
    rel = od.rel(target) if od is not None else None
    if rel is not None:
        if not valid_rel(rel):
            raise ConfigError(f"{flag}", f"!{target} is a name ftctrl uses for itself; choose another path")
        od.check_names([rel])
        parents = _split(rel)[0]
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
