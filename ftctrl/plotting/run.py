"""The figures of one run's results directory (``summary.json`` and its time series)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from .common import COLOURS, FAILED, YLABELS, legend_outside, pyplot


def _failures(summary: dict) -> dict[str, float]:
    """Plant -> time [s] at which its run failed."""
    return {r["plant"]: float(r["failure"]["t"]) for r in summary["runs"] if r.get("failure")}


def load(results_dir: Path) -> tuple[dict, dict[str, dict[str, np.ndarray]]]:
    results_dir = Path(results_dir)
    summary = json.loads((results_dir / "summary.json").read_text())
    series = {}
    for run in summary["runs"]:
        tab = pq.read_table(results_dir / run["timeseries"])
        series[run["plant"]] = {n: tab.column(n).to_numpy() for n in tab.column_names}
    return summary, series


def plot_results(results_dir: Path, out: Path | None = None) -> list[Path]:
    """Write the figures for one results directory; returns the paths written."""
    plt = pyplot()
    summary, series = load(results_dir)
    out = Path(out) if out else Path(results_dir) / "figures"
    out.mkdir(parents=True, exist_ok=True)
    title = summary["scenario_name"]
    T1 = summary["scenario"]["controller"]["gains"].get("T1")
    failed = _failures(summary)
    written = []

    def grid(names, fname, ylabels, suptitle):
        present = [n for n in names if any(n in s for s in series.values())]
        if not present:
            return
        fig, axes = plt.subplots(len(present), 1, figsize=(9.5, 2.2 * len(present) + 0.6), sharex=True, squeeze=False)
        for ax, name in zip(axes[:, 0], present):
            for plant, s in series.items():
                if name in s:
                    ax.plot(s["t"], s[name], color=COLOURS.get(plant), lw=1.0, label=plant)
                    if plant in failed and len(s["t"]):  # the trace stops here: say why
                        ax.plot(s["t"][-1], s[name][-1], "x", color=FAILED, ms=8, mew=2,
                                label=f"{plant} failed at {failed[plant]:.3g} s")
            t_end = max(float(s["t"][-1]) for s in series.values() if len(s["t"]))
            if T1 is not None and T1 <= t_end:
                ax.axvline(T1, color="0.5", ls="--", lw=0.8, label=f"T1 = {T1:g} s (switch)")
            ax.set_ylabel(ylabels.get(name, YLABELS.get(name, name)))
            ax.grid(alpha=0.3)
        axes[-1, 0].set_xlabel("t [s]")
        fig.suptitle(f"{title}: {suptitle}")
        fig.tight_layout(rect=(0, 0, 0.79, 1))
        legend_outside(fig, axes[:, 0])
        path = out / fname
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    grid(["x", "y", "theta"], "states.png", {}, "states")
    grid(["u0", "u1"], "inputs.png", {}, "control inputs (chained form)")
    grid(["d0_hat", "d1_hat", "d2_hat"], "estimates.png", {}, "adaptive estimates")

    fig, ax = plt.subplots(figsize=(6, 6))
    for plant, s in series.items():
        ax.plot(s["x"], s["y"], color=COLOURS.get(plant), label=plant)
        ax.plot(s["x"][:1], s["y"][:1], "o", color=COLOURS.get(plant))
    ax.plot([0], [0], "r*", ms=12, label="target")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(f"{title}: path")
    fig.tight_layout()
    fig.savefig(out / "xy.png", dpi=110)
    plt.close(fig)
    written.append(out / "xy.png")

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    for plant, s in series.items():
        ax.plot(s["x"], s["y"], s["theta"], color=COLOURS.get(plant), label=plant)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("theta [rad]")
    ax.legend()
    ax.set_title(f"{title}: (x, y, theta)")
    fig.tight_layout()
    fig.savefig(out / "xyz3d.png", dpi=110)
    plt.close(fig)
    written.append(out / "xyz3d.png")

    if "ideal" in series and "mujoco" in series:
        path = out / "overlay.png"
        _overlay(plt, series, failed, f"{title}: ideal vs physics", path)
        written.append(path)
    return written


def _overlay(plt, series: dict, failed: dict[str, float], title: str, path: Path) -> None:
    """``overlay.png``: the position deviation ideal - physics where both runs exist, and theta of
    each run to its own end; a red cross where a failed run stops; the legend beside the axes."""
    a, b = series["ideal"], series["mujoco"]
    n = min(len(a["t"]), len(b["t"]))  # both sampled every control_dt from t = 0
    fig, axes = plt.subplots(2, 1, figsize=(9.5, 5), sharex=True)
    dev = np.hypot(a["x"][:n] - b["x"][:n], a["y"][:n] - b["y"][:n])
    axes[0].plot(a["t"][:n], dev, color="k", lw=1.0, label="|ideal - mujoco| (while both run)")
    axes[0].set_ylabel("position deviation [m]")
    for plant in ("ideal", "mujoco"):
        s = series[plant]
        axes[1].plot(s["t"], s["theta"], color=COLOURS[plant], lw=1.0, label=plant)
    for plant in ("ideal", "mujoco"):
        s = series[plant]
        if plant in failed and len(s["t"]):  # the trace stops here: say why
            label = f"{plant} failed at {failed[plant]:.3g} s"
            axes[1].plot(s["t"][-1], s["theta"][-1], "x", color=FAILED, ms=8, mew=2, label=label)
            if len(s["t"]) == n and n:  # the deviation stops with it
                axes[0].plot(s["t"][-1], dev[-1], "x", color=FAILED, ms=8, mew=2, label=label)
    axes[1].set_ylabel("theta [rad]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 0.72, 1))
    legend_outside(fig, [axes[1], axes[0]])  # the runs first, then the deviation
    fig.savefig(path, dpi=110)
    plt.close(fig)

