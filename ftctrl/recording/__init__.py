"""Rerun output: stream or save a run's, a ladder's or a sweep's recording (``--rerun MODE``).

Only this package imports ``rerun``. It reads trajectories, finished or streaming; it is not built
into a plant. Its modules, each importing only those above it:

- :mod:`~ftctrl.recording.sinks`: the modes and where a recording goes (file, viewer, server);
- :mod:`~ftctrl.recording.style`: column metadata, panel titles, colours, y ranges;
- :mod:`~ftctrl.recording.scene`: the robots, paths and failure markers in 3D;
- :mod:`~ftctrl.recording.layout`: the viewer layout of a run (blueprint);
- :mod:`~ftctrl.recording.run`: :class:`Recorder`, one run or ladder on the ``sim_time`` timeline;
- :mod:`~ftctrl.recording.plot2d`: a 2D chart from rerun's primitives; :mod:`~ftctrl.recording.charts`:
  a sweep's charts; :mod:`~ftctrl.recording.sweep`:
  :class:`SweepRecorder`, a sweep on the ``run`` timeline;
- :mod:`~ftctrl.recording.session`: :func:`session`, how a command sets one up and tears it down.

This module exports only what needs no ``rerun`` (the modes, the session, the column metadata):
the recorders are imported from their modules (``from ftctrl.recording.run import Recorder``)
where a recording is made, so that a command run without ``--rerun`` never loads ``rerun``
(about 0.35 s of every command's start on a 2-core machine, ``python -X importtime``).
"""

from .session import Off, resolve_mode, session
from .sinks import RerunUnavailable, WebServer, parse_mode, serve_address, viewer_binary, viewer_can_start
from .style import COLUMN_META, ColumnMeta

__all__ = [
    "COLUMN_META",
    "ColumnMeta",
    "Off",
    "RerunUnavailable",
    "WebServer",
    "parse_mode",
    "resolve_mode",
    "serve_address",
    "session",
    "viewer_binary",
    "viewer_can_start",
]
