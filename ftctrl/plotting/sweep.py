"""The figures of a sweep directory (``results.parquet``), and the benchmarks' bar chart of shares."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from .common import COLOURS, legend_outside, pyplot

PALETTE = ["#4682dc", "#2ca02c", "#eb781e", "#9467bd", "#8c564b"]


def plot_sweep(results_dir: Path, out: Path | None = None) -> list[Path]:
    """Figures of a sweep directory (``results.parquet``), into ``DIR/figures``:

    - ``settling_vs_radius.png``: settling time against initial radius (sweeps with an
      ``initial`` axis), per controller, with the fixed-time bound drawn;
    - ``settling_hist.png``: histogram of settling times per plant, never-settled counted;
    - ``success_bars.png``: settled fraction and median settling time per controller, case and
      plant (when those are axes).
    """
    plt = pyplot()
    rows = pq.read_table(Path(results_dir) / "results.parquet").to_pylist()
    out = Path(out) if out else Path(results_dir) / "figures"
    out.mkdir(parents=True, exist_ok=True)
    written = []
    if rows and "initial.radius" in rows[0]:
        written.append(_settling_vs_radius(plt, rows, out / "settling_vs_radius.png"))
    written.append(_settling_hist(plt, rows, out / "settling_hist.png"))
    if _success_bars(plt, rows, out / "success_bars.png"):
        written.append(out / "success_bars.png")
    return written


def _ctrl_of(r: dict) -> str:
    return r.get("controller.name") or "run"


def _settling_vs_radius(plt, rows: list[dict], path: Path) -> Path:
    """``settling_vs_radius.png``: one series per controller; the runs that never settle and the
    failed ones on bands above the horizon, a row per controller in each."""
    ctrls = sorted({_ctrl_of(r) for r in rows})
    colour = {c: PALETTE[i % len(PALETTE)] for i, c in enumerate(ctrls)}
    horizon = max((r.get("duration_simulated") or 0.0) for r in rows) if rows else 0.0
    fig, ax = plt.subplots(figsize=(10, 4.8))
    # the top bands, one row per controller in each, so that one's markers never hide another's
    step = horizon * 0.035
    never = {c: horizon * 1.05 + i * step for i, c in enumerate(ctrls)}
    fail = {c: horizon * 1.05 + (len(ctrls) + 0.6 + i) * step for i, c in enumerate(ctrls)}
    for c in ctrls:
        sel = [r for r in rows if _ctrl_of(r) == c]
        ok = [r for r in sel if r["status"] == "ok" and r["settling_time"] is not None]
        uns = [r for r in sel if r["status"] == "ok" and r["settling_time"] is None]
        bad = [r for r in sel if r["status"] != "ok"]
        ax.scatter([r["initial.radius"] for r in ok], [r["settling_time"] for r in ok], s=8, alpha=0.5, color=colour[c],
                   label=f"{c}: settled ({len(ok)})")
        if uns:
            ax.scatter([r["initial.radius"] for r in uns], [never[c]] * len(uns), s=14, facecolors="none",
                       edgecolors=colour[c], label=f"{c}: never settled ({len(uns)})")
        if bad:
            ax.scatter([r["initial.radius"] for r in bad], [fail[c]] * len(bad), s=14, marker="x", color=colour[c],
                       label=f"{c}: failed ({len(bad)})")
        b = sel[0].get("fixed_time_bound")
        if b is not None and np.isfinite(b):
            ax.axhline(b, color=colour[c], ls="--", lw=1, label=f"{c}: bound T1 + T_z0 = {b:.3g} s")
    for band, text in ((never, "never settled"), (fail, "failed")):
        for y in band.values():
            ax.axhline(y, color="0.85", lw=0.6, zorder=0)
        box = {"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1}
        ax.annotate(text, (0.0, max(band.values())), xycoords=("axes fraction", "data"), xytext=(4, 3),
                    textcoords="offset points", va="bottom", fontsize=8, color="0.3", bbox=box)
    ax.set_xscale("log")
    ax.set_xlabel("initial radius [m]")
    ax.set_ylabel("settling time [s]")
    ax.grid(alpha=0.3)
    ax.set_title("settling time against initial radius (top bands: never settled, failed; a row per controller)")
    fig.tight_layout(rect=(0, 0, 0.74, 1))
    legend_outside(fig, [ax])
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _settling_hist(plt, rows: list[dict], path: Path) -> Path:
    """``settling_hist.png``: the settling times per plant, the runs that did not settle counted."""
    plants = sorted({r["plant"] for r in rows})
    fig, ax = plt.subplots(figsize=(9, 4))
    for p in plants:
        st = [r["settling_time"] for r in rows if r["plant"] == p and r["status"] == "ok" and r["settling_time"] is not None]
        n_bad = sum(1 for r in rows if r["plant"] == p) - len(st)
        if st:
            ax.hist(st, bins=20, alpha=0.6, color=COLOURS.get(p), label=f"{p}: {len(st)} settled, {n_bad} not")
        else:
            ax.plot([], [], color=COLOURS.get(p), label=f"{p}: none settled ({n_bad})")
    ax.set_xlabel("settling time [s]")
    ax.set_ylabel("runs")
    ax.set_title("settling-time distribution")
    fig.tight_layout(rect=(0, 0, 0.74, 1))
    legend_outside(fig, [ax])  # beside the axes: inside, it hid the rightmost bar
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _success_bars(plt, rows: list[dict], path: Path) -> bool:
    """``success_bars.png`` when there is more than one (controller, case, plant) group: the
    settled fraction and the median settling time of each. Returns whether it was written."""
    groups = sorted({(_ctrl_of(r), r.get("disturbance.preset") or "", r["plant"]) for r in rows})
    if len(groups) <= 1:
        return False
    labels, frac, med = [], [], []
    for g in groups:
        sel = [r for r in rows if (_ctrl_of(r), r.get("disturbance.preset") or "", r["plant"]) == g]
        st = [r["settling_time"] for r in sel if r["status"] == "ok" and r["settling_time"] is not None]
        labels.append(" ".join(x for x in g if x))
        frac.append(len(st) / len(sel))
        med.append(float(np.median(st)) if st else 0.0)
    fig, axes = plt.subplots(2, 1, figsize=(max(8, 0.5 * len(groups)), 6), sharex=True)
    xs = np.arange(len(groups))
    axes[0].bar(xs, frac, color=[COLOURS.get(g[2], "#777777") for g in groups])
    axes[0].set_ylabel("settled fraction")
    axes[1].bar(xs, med, color=[COLOURS.get(g[2], "#777777") for g in groups])
    axes[1].set_ylabel("median settling [s] (0: none)")
    axes[1].set_xticks(xs, labels, rotation=60, ha="right", fontsize=7)
    fig.suptitle("settled fraction and median settling time per controller, case and plant"
                 + " (blue: ideal, orange: mujoco)" * all(g[2] in COLOURS for g in groups))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def plot_shares(labels: list[str], shares: list[float], title: str, path: Path, target: float | None = None) -> Path:
    """A horizontal bar chart of shares (0-1) per label, with an optional target line (for the
    benchmarks' summary figures)."""
    plt = pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(10, 0.45 * len(labels) + 1.4))
    y = np.arange(len(labels))[::-1]
    ax.barh(y, shares, color="#4682dc")
    for yi, s in zip(y, shares):
        ax.text(min(s, 1.0) + 0.01, yi, f"{100 * s:.0f} %", va="center", fontsize=8)
    if target is not None:
        ax.axvline(target, color="#d23c3c", ls="--", lw=1)
        ax.text(target, y[0] + 0.6, f"target {100 * target:.0f} %", color="#d23c3c", fontsize=8, ha="right")
    ax.set_yticks(y)
    ax.set_yticklabels(labels, fontsize=8)
    ax.set_xlim(0, 1.12)
    ax.set_xlabel("share of runs settled (within 0.01 m and 0.01 rad to the end)")
    fig.suptitle(title, fontsize=10)  # over the whole figure: long labels push the axes right
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path

