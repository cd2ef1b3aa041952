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
component with ``O_NOFOLLOW`` (:func:`.fs.open_dir`), so a symbolic link planted inside the output,
before or during a run, is never followed. Files are staged in a hidden directory inside the
output (same file system), then moved into place one by one with ``os.replace``; the file that
says the output is complete (``summary.json``, ``REPORT.md``) is removed first and moved in last,
so an interrupted commit leaves a directory without it, never a mix that looks complete. Staging
files and the lock file are removed on every path. Every file gets the ordinary mode (0666 minus
the umask).

The package: :mod:`.fs` (paths below the root, descriptors, atomic writes), :mod:`.marker` (the
marker and the lock), :mod:`.directory` (:class:`OutputDir`), :mod:`.claim` (:func:`claim` and the
checks of paths outside staging).
"""

from __future__ import annotations

from ..config import ConfigError
from .claim import check_path, check_target, claim
from .directory import OutputDir
from .fs import LOCK, MARKER, digest, dir_mode, file_mode, valid_rel, write_bytes
from .marker import KINDS, MARKER_FORMAT

__all__ = ["KINDS", "LOCK", "MARKER", "MARKER_FORMAT", "ConfigError", "OutputDir", "check_path", "check_target", "claim",
           "digest", "dir_mode", "file_mode", "valid_rel", "write_bytes"]
