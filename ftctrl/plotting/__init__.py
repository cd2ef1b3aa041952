"""Figures from a results directory (``ftctrl plot DIR``), with matplotlib (optional extra).

Writes PNGs into ``DIR/figures/`` (or ``--out``):

- ``states.png``: x, y, theta against t (paper Figs. 4, 8, 11), every plant overlaid;
- ``inputs.png``: u0, u1 (Figs. 5, 9, 12);
- ``estimates.png``: d0_hat, d1_hat, d2_hat (Figs. 6, 10, 13), for controllers that adapt;
- ``xy.png``: the x-y path; ``xyz3d.png``: (x, y, theta) in 3D (Fig. 7);
- ``overlay.png``: ideal against physics (position deviation while both run, and each run's
  heading to its own end, a red cross where a failed run stops), under ``plant: both``.

The core of ftctrl does not need matplotlib; only this package imports it.

The package: :mod:`.common` (colours, the matplotlib import, the legend), :mod:`.run` (a run's
figures), :mod:`.sweep` (a sweep's, and the benchmarks' bar chart of shares), :mod:`.gap` (a ladder's),
:mod:`.sensitivity` (the report's gain-sensitivity study), :mod:`.board` (a bench board's, a tune study's).
"""

from __future__ import annotations

from .board import plot_board, plot_tune
from .common import COLOURS, FAILED, PlottingUnavailable
from .gap import plot_gap
from .run import load, plot_results
from .sensitivity import plot_sensitivity
from .sweep import plot_shares, plot_sweep

__all__ = ["COLOURS", "FAILED", "PlottingUnavailable", "load", "plot_board", "plot_gap", "plot_results", "plot_sensitivity",
           "plot_shares", "plot_sweep", "plot_tune"]
