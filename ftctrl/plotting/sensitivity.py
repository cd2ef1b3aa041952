"""The figures of ``ftctrl report paper``'s gain-sensitivity study."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .common import legend_outside, pyplot

CASE_COLOURS = {1: "#4682dc", 2: "#eb781e", 3: "#3c9a50"}


def plot_sensitivity(summary: dict, out: Path) -> list[Path]:
    """Figures of ``ftctrl report paper``'s gain-sensitivity study (``summary``:
    :func:`ftctrl.report.sensitivity.summarise`): per controller ``sensitivity_<controller>.png``,
    one panel per gain, the 10/50/90 % quantiles of the settling time over every run (three cases,
    every initial pose; a run that never settles counts as infinitely late and is drawn on the
    "never" line) against the gain's value, and the share of runs that settle; ``map.png``, the
    share settled over the two-gain map; ``bound.png``, measured settling time against the
    fixed-time bound, per run of the printed gains."""
    plt = pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    top = summary["duration"] + 0.8
    written = []
    for controller in ("anftsmc", "defoort2016"):
        gains = [g for g in summary["gains"] if g["controller"] == controller]
        if not gains:
            continue
        path = out / f"sensitivity_{controller}.png"
        _gains_figure(plt, controller, gains, top, path)
        written.append(path)
    written.append(_map_figure(plt, summary["map"], out / "map.png"))
    written.append(_bound_figure(plt, summary, top, out / "bound.png"))
    return written


def _gains_figure(plt, controller: str, gains: list[dict], top: float, path: Path) -> None:
    """``sensitivity_<controller>.png``: a panel per gain (:func:`_gain_panel`), one legend below."""
    ncol = 4
    nrow = -(-len(gains) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol, 2.6 * nrow), squeeze=False)
    for ax in axes.flat[len(gains):]:
        ax.axis("off")
    for ax, g in zip(axes.flat, gains):
        _gain_panel(ax, g, top)
    axes.flat[0].set_ylabel("settling time [s]", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("factor on the printed value", fontsize=7)
    fig.suptitle(f"{controller}: each gain alone (the rest printed); settling time over every run of the three "
                 "cases (left axis) and the share that settles (grey, right axis)", fontsize=9)
    handles = [h for a in (axes.flat[0], axes.flat[0].figure.axes[-1]) for h in a.get_legend_handles_labels()[0]]
    labels = [lab for a in (axes.flat[0], axes.flat[0].figure.axes[-1]) for lab in a.get_legend_handles_labels()[1]]
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, bbox_to_anchor=(0.5, 0.0))
    fig.tight_layout(rect=(0, 0.04, 1, 0.96))
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _gain_panel(ax, g: dict, top: float) -> None:
    """One gain: the settling-time quantiles against its factor on the printed value (left axis)
    and the share of runs that settle (right axis)."""
    xs = np.array([v["factor"] for v in g["values"]])  # every panel on one axis: 1 is the printed value
    q = {k: np.array([top if v["cases"]["all"][k] is None else v["cases"]["all"][k] for v in g["values"]])
         for k in ("q10", "q50", "q90")}
    shr = np.array([v["cases"]["all"]["settled"] / v["cases"]["all"]["n"] for v in g["values"]])
    ax.fill_between(xs, q["q10"], q["q90"], color="#4682dc", alpha=0.25, lw=0, label="10-90 %")
    ax.plot(xs, q["q50"], "o-", color="#4682dc", ms=3, lw=1.2, label="median")
    ax.axhline(5.4, color="k", ls="--", lw=0.8, label="paper: 5.4 s")
    ax.axhline(top, color="#d62728", ls=":", lw=0.8)
    ax.axvline(1.0, color="#888888", ls=":", lw=1.0, label="printed value")
    ax.set_xscale("log")
    ax.set_xlim(0.08, 12.5)
    ax.set_ylim(0.0, top + 0.6)
    ax.set_yticks([0, 4, 8, 12, top], ["0", "4", "8", "12", "never"])
    ax.set_title(f"{g['gain']} (printed {g['printed']:.4g}; {g['how']})", fontsize=8)
    ax.tick_params(labelsize=7)
    ax2 = ax.twinx()
    ax2.plot(xs, shr, "s-", color="#6a6a6a", ms=2.5, lw=0.8, label="share settled")
    ax2.set_ylim(0.0, 1.05)
    ax2.tick_params(labelsize=7)


def _map_figure(plt, m: dict, path: Path) -> Path:
    """``map.png``: the share of runs that settle over the two-gain map (P: the paper's claims hold)."""
    f = np.array(m["factors"])
    grid = np.array([[c["cases"]["all"]["settled"] / c["cases"]["all"]["n"] for c in row] for row in m["cells"]])
    fig, ax = plt.subplots(figsize=(6.2, 5.0))
    im = ax.imshow(grid, origin="lower", cmap="viridis", vmin=0.0, vmax=1.0, aspect="auto")
    for i, row in enumerate(m["cells"]):
        for j, c in enumerate(row):
            cs = [c["cases"][str(k)] for k in (1, 2, 3)]
            mark = "\nP" if all(x["c1"] and x["c2"] for x in cs) else (
                "\nP10" if all(x["limited"]["c1"] and x["limited"]["c2"] for x in cs) else "")
            ax.text(j, i, f"{100 * grid[i, j]:.0f}%{mark}", ha="center", va="center", fontsize=8,
                    color="white" if grid[i, j] < 0.6 else "black")
    ax.set_xticks(range(len(f)), [f"{m['printed'][1] * x:.3g}" for x in f])
    ax.set_yticks(range(len(f)), [f"{m['printed'][0] * x:.3g}" for x in f])
    ax.set_xlabel(m["gains"][1])
    ax.set_ylabel(m["gains"][0])
    ax.set_title(f"{m['controller']}: share of runs that settle (three cases, every initial pose)", fontsize=9)
    fig.colorbar(im, ax=ax, fraction=0.046)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _bound_figure(plt, summary: dict, top: float, path: Path) -> Path:
    """``bound.png``: measured settling time against the fixed-time bound, per run of the printed gains."""
    tol = summary["tolerance"]
    cols = summary["bound_runs"]["columns"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    for ax, controller in zip(axes, ("anftsmc", "defoort2016")):
        rows = [dict(zip(cols, r)) for r in summary["bound_runs"][controller]]
        lo, hi = 0.0, top + 0.6
        for case in (1, 2, 3):
            for held in (True, False):
                sel = [r for r in rows if r["case"] == case and
                       ((r["z12_at_T1"] is not None and r["z12_at_T1"] <= tol and r["hold_gain"] > (r["d1_bar"] or 0.0))
                        == held)]
                xs = [r["bound_from_state"] if r["bound_from_state"] is not None else r["bound"] for r in sel]
                ys = [r["settle"] if r["settle"] is not None else top for r in sel]
                ax.scatter(xs, ys, s=18 if held else 22, marker="o" if held else "x", color=CASE_COLOURS[case],
                           linewidths=0.9, label=f"case {case}, assumptions {'hold' if held else 'fail'}")
            b = next((r["bound"] for r in rows if r["case"] == case and r["bound"] is not None), None)
            if b is not None:
                ax.axvline(b, color=CASE_COLOURS[case], ls=":", lw=0.8)
        ax.plot([lo, hi], [lo, hi], color="k", lw=0.8, label="settle = bound")
        ax.axhline(top, color="#d62728", ls=":", lw=0.8)
        ax.set_ylim(lo, hi)
        ax.set_yticks([0, 4, 8, 12, top], ["0", "4", "8", "12", "never / failed"])
        ax.set_xlabel("bound T1 + T_z0(|Z0(T1)|) [s] (dotted: T1 + T_z0(inf))")
        ax.set_title(f"{controller} (x: an assumption of the bound fails)", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("measured settling time [s]")
    legend_outside(fig, list(axes))
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path
