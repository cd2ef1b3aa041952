"""The figures of an ``ftctrl gap`` directory (``gap.json`` and every rung's time series)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from .common import legend_outside, pyplot

STATUS_COLOURS = {"ok": "#3c9a50", "failed": "#d23c3c", "skipped": "#b0b0b0"}


def plot_gap(results_dir: Path, out: Path | None = None) -> list[Path]:
    """Figures of an ``ftctrl gap`` directory: ``gap.png`` (per rung: the position deviation
    from the rung before and from the first, the settling time, the outcome) and ``gap_xy.png``
    (every rung's x-y path overlaid, failures marked)."""
    plt = pyplot()
    results_dir = Path(results_dir)
    doc = json.loads((results_dir / "gap.json").read_text())
    out = Path(out) if out else results_dir / "figures"
    out.mkdir(parents=True, exist_ok=True)
    rungs = doc["rungs"]
    names = [r["name"] for r in rungs]
    res = [r["result"] for r in rungs]
    x = np.arange(len(rungs))

    def val(r, k):
        v = r.get(k)
        return np.nan if v is None else float(v)

    fig, axes = plt.subplots(3, 1, figsize=(11, 8.5), sharex=True, gridspec_kw={"height_ratios": [3, 2, 1]})
    ax = axes[0]
    ax.bar(x - 0.2, [val(r, "dev_prev_max_position") for r in res], 0.4, label="from the rung before", color="#4682dc")
    ax.bar(x + 0.2, [val(r, "dev_first_max_position") for r in res], 0.4, label="from the first rung", color="#eb781e")
    ax.set_ylabel("max position deviation [m]")
    ctrl = (doc.get("scenario") or {}).get("controller") or {}
    who = f" ({ctrl['name']}/{ctrl.get('preset', '')})" if ctrl.get("name") else ""
    ax.set_title(f"{doc['scenario_name']}{who} on the {doc['ladder']['name']} ladder: {doc['summary']['line']}", fontsize=9,
                 wrap=True)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    ax = axes[1]
    st = [val(r, "settling_time") for r in res]
    ax.bar(x, [s if np.isfinite(s) else 0.0 for s in st], 0.6, color="#6a5acd")
    for i, s in enumerate(st):
        if not np.isfinite(s):
            label = "never\nsettled" if res[i]["status"] == "ok" else res[i]["status"]
            ax.text(i, 0.0, label, ha="center", va="bottom", fontsize=7)
    ax.set_ylabel("settling time [s]")
    ax.set_ylim(0.0, max([doc["scenario"]["duration"], *[v for v in st if np.isfinite(v)]]))
    ax.grid(axis="y", alpha=0.3)
    ax = axes[2]
    ax.bar(x, np.ones(len(x)), 0.8, color=[STATUS_COLOURS.get(r["status"], "#888888") for r in res])
    for i, r in enumerate(res):
        txt = r["status"] if r["status"] != "failed" else f"failed\n{val(r, 'failure_t'):.3g} s"
        ax.text(i, 0.5, txt, ha="center", va="center", fontsize=7, color="white")
    ax.set_yticks([])
    ax.set_ylabel("outcome")
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=30, ha="right", fontsize=8)
    fig.tight_layout()
    written = [out / "gap.png"]
    fig.savefig(written[0], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 7))
    cmap = plt.get_cmap("viridis")
    for i, name in enumerate(names):
        p = results_dir / "rungs" / name / "timeseries.parquet"
        if not p.exists():
            continue
        tab = pq.read_table(p, columns=["x", "y"])
        xs, ys = tab.column("x").to_numpy(), tab.column("y").to_numpy()
        colour = cmap(i / max(1, len(names) - 1))
        ax.plot(xs, ys, color=colour, lw=1.2, label=name)
        if res[i]["status"] == "failed" and xs.size:
            ax.plot(xs[-1], ys[-1], "x", color="#d23c3c", ms=9, mew=2)
    ax.plot([0], [0], "k+", ms=12, label="target (origin)")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.set_title("paths of every rung (red cross: where a failed rung stopped)", fontsize=9)
    legend_outside(fig, [ax])
    written.append(out / "gap_xy.png")
    fig.savefig(written[1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    return written

