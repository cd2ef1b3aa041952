"""What every figure shares: the plants' colours, the import of matplotlib (:func:`pyplot`) and the
legend beside the axes."""

from __future__ import annotations

COLOURS = {"ideal": "#4682dc", "mujoco": "#eb781e"}
FAILED = "#d62728"
YLABELS = {
    "x": "x [m]", "y": "y [m]", "theta": "theta [rad]", "u0": "u0 [m/s]", "u1": "u1 [1/s]",
    "d0_hat": "d0_hat (estimate)", "d1_hat": "d1_hat (estimate)", "d2_hat": "d2_hat (estimate)",
}


class PlottingUnavailable(RuntimeError):
    pass


def pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlottingUnavailable("matplotlib is not installed (pip install 'ftctrl[plot]')") from None
    return plt


def legend_outside(fig, axes, ncol: int = 1) -> None:
    """One legend for the figure, right of the axes (never over the data)."""
    handles, labels = {}, []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in handles:
                handles[lab] = h
                labels.append(lab)
    if handles:
        right = max(a.get_position().x1 for a in axes) + 0.01
        fig.legend([handles[lab] for lab in labels], labels, loc="upper left", bbox_to_anchor=(right, 0.93), fontsize=8,
                   ncol=ncol, frameon=False)

