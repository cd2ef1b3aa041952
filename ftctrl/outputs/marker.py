"""What ftctrl keeps in an output's root: the marker (:data:`~ftctrl.outputs.fs.MARKER`, the files
and directories ftctrl wrote there, with sizes and SHA-256) and the advisory lock (the pid in
:data:`~ftctrl.outputs.fs.LOCK`)."""

from __future__ import annotations

import fcntl
import json
import os
import re
import stat
import time
from collections.abc import Iterable

from ..config import ConfigError
from .fs import CLOEXEC, LOCK, MARKER, NotOurs, open_dir, valid_rel

MARKER_FORMAT = 2
KINDS = ("run", "sweep", "report", "figures", "gap", "bench", "board", "tune")
_LOCK_TEXT = re.compile(rb"ftctrl pid (\d+)\n")


def read_marker(root_fd: int) -> dict | None:
    """The marker's ownership record, or None when there is none or it cannot be trusted (see
    :mod:`ftctrl.outputs`: every named path valid and reached through real directories)."""
    try:
        fd = os.open(MARKER, os.O_RDONLY | os.O_NOFOLLOW | CLOEXEC, dir_fd=root_fd)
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
            os.close(open_dir(root_fd, parents))
        except FileNotFoundError:
            continue  # gone: nothing there to protect or to delete
        except (NotOurs, OSError):
            return None
    return {"kind": data["kind"], "files": {k: (dict(v) if v else None) for k, v in files.items()}, "dirs": set(dirs)}


def names_text(items: Iterable[str], limit: int = 3) -> str:
    items = sorted(items)
    text = ", ".join(items[:limit])
    return text + (f" and {len(items) - limit} more" if len(items) > limit else "")


# --- the lock ---------------------------------------------------------------------------------------


def lock(root_fd: int, label: str) -> None:
    """Take the directory's advisory lock: ``flock`` on the directory itself, so that nothing is
    written before the directory is known to be ftctrl's (the pid goes into :data:`LOCK` then)."""
    try:
        fcntl.flock(root_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise ConfigError("", f"!{label} is in use by another ftctrl (pid {lock_holder(root_fd)}); wait for it to "
                          f"finish or choose another {label.split()[0]}") from None
    except OSError as err:
        raise ConfigError(label, f"!cannot be locked ({err.strerror}); choose another {label.split()[0]}") from None


def lock_holder(root_fd: int) -> str:
    """The pid the holder of the lock wrote into :data:`LOCK` (it does so right after its checks)."""
    for _ in range(50):
        try:
            fd = os.open(LOCK, os.O_RDONLY | os.O_NOFOLLOW | CLOEXEC, dir_fd=root_fd)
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
