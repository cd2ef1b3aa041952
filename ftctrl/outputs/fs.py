"""The primitives below an output's root: every path walked component by component with
``O_NOFOLLOW`` directory descriptors (:func:`open_dir`), so that a symbolic link planted inside
the output is never followed; the names ftctrl keeps for itself; atomic writes; the ordinary
file mode (the policy: :mod:`ftctrl.outputs`)."""

from __future__ import annotations

import errno
import hashlib
import os
import stat
import tempfile
from collections.abc import Iterable
from pathlib import Path

from ..config import ConfigError

MARKER = ".ftctrl-output.json"
LOCK = ".ftctrl-lock"
STAGE_PREFIX = ".ftctrl-staging-"
PROBE_PREFIX = ".ftctrl-probe-"
CLOEXEC = getattr(os, "O_CLOEXEC", 0)
DIR_FLAGS = os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | CLOEXEC


def file_mode() -> int:
    """The mode of an ordinary new file under the current umask (0666 & ~umask)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def dir_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o777 & ~umask


def kind_of(path: Path) -> str:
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


class NotOurs(Exception):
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
    return parts[0] not in (MARKER, LOCK) and not parts[0].startswith((STAGE_PREFIX, PROBE_PREFIX))


def open_dir(root_fd: int, parts: Iterable[str], create: bool = False, made: list[str] | None = None) -> int:
    """A descriptor of the directory ``parts`` below ``root_fd``, each component opened with
    ``O_NOFOLLOW``; missing ones are created when ``create`` (their paths appended to ``made``).
    Raises :class:`NotOurs` for a link or a non-directory on the way, FileNotFoundError when a
    part is missing and not ``create``. The caller closes the descriptor."""
    fd = os.dup(root_fd)
    done: list[str] = []
    try:
        for part in parts:
            done.append(part)
            try:
                nfd = os.open(part, DIR_FLAGS, dir_fd=fd)
            except FileNotFoundError:
                if not create:
                    raise
                try:
                    os.mkdir(part, dir_mode(), dir_fd=fd)
                    if made is not None:
                        made.append("/".join(done))
                except FileExistsError:
                    pass
                nfd = os.open(part, DIR_FLAGS, dir_fd=fd)
            except OSError as err:
                if err.errno in (errno.ELOOP, errno.ENOTDIR):
                    st = os.stat(part, dir_fd=fd, follow_symlinks=False)
                    what = "is a symbolic link ftctrl did not make" if stat.S_ISLNK(st.st_mode) else "is not a directory"
                    raise NotOurs("/".join(done), what) from None
                raise
            os.close(fd)
            fd = nfd
        return fd
    except BaseException:
        os.close(fd)
        raise


def split_rel(rel: str) -> tuple[list[str], str]:
    parts = rel.split("/")
    return parts[:-1], parts[-1]


def digest_fd(fd: int) -> str:
    h = hashlib.sha256()
    while True:
        chunk = os.read(fd, 1 << 20)
        if not chunk:
            return h.hexdigest()
        h.update(chunk)


def entry_of(parent_fd: int, name: str) -> dict | str | None:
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
    fd = os.open(name, os.O_RDONLY | os.O_NOFOLLOW | CLOEXEC, dir_fd=parent_fd)
    try:
        return {"size": os.fstat(fd).st_size, "sha256": digest_fd(fd)}
    finally:
        os.close(fd)


def staged_entry(dir_fd: int, name: str, rel: str, label: str) -> dict:
    """Give a staged file the ordinary mode and return its size and hash (it must be a regular file)."""
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NOFOLLOW | CLOEXEC, dir_fd=dir_fd)
    except OSError as err:
        raise ConfigError(label, f"!staged {rel} cannot be read ({err.strerror})") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise ConfigError(label, f"!staged {rel} is not a regular file")
        os.fchmod(fd, file_mode())
        return {"size": os.fstat(fd).st_size, "sha256": digest_fd(fd)}
    finally:
        os.close(fd)


def digest(path: str | Path) -> dict:
    """``{"size", "sha256"}`` of a regular file (for records of what ftctrl read or wrote)."""
    with open(path, "rb") as f:
        return {"size": os.fstat(f.fileno()).st_size, "sha256": digest_fd(f.fileno())}


def write_in(dir_fd: int, name: str, data: bytes) -> None:
    """Write ``name`` in ``dir_fd`` atomically: a new temporary sibling (O_EXCL, O_NOFOLLOW),
    then ``os.replace`` within the directory."""
    for _ in range(100):
        tmp = f".{name}.{os.urandom(6).hex()}.tmp"
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | CLOEXEC, file_mode(), dir_fd=dir_fd)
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

