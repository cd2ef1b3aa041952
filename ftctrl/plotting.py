"""Figures from a results directory (``ftctrl plot DIR``), with matplotlib (optional extra).

Writes PNGs into ``DIR/figures/`` (or ``--out``):

- ``states.png``: x, y, theta against t (paper Figs. 4, 8, 11), every plant overlaid;
- ``inputs.png``: u0, u1 (Figs. 5, 9, 12);
- ``estimates.png``: d0_hat, d1_hat, d2_hat (Figs. 6, 10, 13), for controllers that adapt;
- ``xy.png``: the x-y path; ``xyz3d.png``: (x, y, theta) in 3D (Fig. 7);
- ``overlay.png``: ideal against physics (position deviation while both run, and each run's
  heading to its own end, a red cross where a failed run stops), under ``plant: both``.

The core of ftctrl does not need matplotlib; only this module imports it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

COLOURS = {"ideal": "#4682dc", "mujoco": "#eb781e"}
FAILED = "#d62728"
YLABELS = {
    "x": "x [m]", "y": "y [m]", "theta": "theta [rad]", "u0": "u0 [m/s]", "u1": "u1 [1/s]",
    "d0_hat": "d0_hat (estimate)", "d1_hat": "d1_hat (estimate)", "d2_hat": "d2_hat (estimate)",
}


class PlottingUnavailable(RuntimeError):
    pass


def _plt():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlottingUnavailable("matplotlib is not installed (pip install 'ftctrl[plot]')") from None
    return plt


def _failures(summary: dict) -> dict[str, float]:
    """Plant -> time [s] at which its run failed."""
    return {r["plant"]: float(r["failure"]["t"]) for r in summary["runs"] if r.get("failure")}


def _legend_outside(fig, axes, ncol: int = 1) -> None:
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
    plt = _plt()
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
        _legend_outside(fig, axes[:, 0])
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
    _legend_outside(fig, [axes[1], axes[0]])  # the runs first, then the deviation
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sweep(results_dir: Path, out: Path | None = None) -> list[Path]:
    """Figures of a sweep directory (``results.parquet``), into ``DIR/figures``:

    - ``settling_vs_radius.png``: settling time against initial radius (sweeps with an
      ``initial`` axis), per controller, with the fixed-time bound drawn;
    - ``settling_hist.png``: histogram of settling times per plant, never-settled counted;
    - ``success_bars.png``: settled fraction and median settling time per controller, case and
      plant (when those are axes).
    """
    plt = _plt()
    rows = pq.read_table(Path(results_dir) / "results.parquet").to_pylist()
    out = Path(out) if out else Path(results_dir) / "figures"
    out.mkdir(parents=True, exist_ok=True)
    written = []

    def ctrl_of(r):
        return r.get("controller.name") or "run"

    ctrls = sorted({ctrl_of(r) for r in rows})
    palette = ["#4682dc", "#2ca02c", "#eb781e", "#9467bd", "#8c564b"]
    colour = {c: palette[i % len(palette)] for i, c in enumerate(ctrls)}
    horizon = max((r.get("duration_simulated") or 0.0) for r in rows) if rows else 0.0
    if rows and "initial.radius" in rows[0]:
        fig, ax = plt.subplots(figsize=(10, 4.8))
        # the top bands, one row per controller in each, so that one's markers never hide another's
        step = horizon * 0.035
        never = {c: horizon * 1.05 + i * step for i, c in enumerate(ctrls)}
        fail = {c: horizon * 1.05 + (len(ctrls) + 0.6 + i) * step for i, c in enumerate(ctrls)}
        for c in ctrls:
            sel = [r for r in rows if ctrl_of(r) == c]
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
        _legend_outside(fig, [ax])
        fig.savefig(out / "settling_vs_radius.png", dpi=110)
        plt.close(fig)
        written.append(out / "settling_vs_radius.png")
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
    _legend_outside(fig, [ax])  # beside the axes: inside, it hid the rightmost bar
    fig.savefig(out / "settling_hist.png", dpi=110)
    plt.close(fig)
    written.append(out / "settling_hist.png")
    groups = sorted({(ctrl_of(r), r.get("disturbance.preset") or "", r["plant"]) for r in rows})
    if len(groups) > 1:
        labels, frac, med = [], [], []
        for g in groups:
            sel = [r for r in rows if (ctrl_of(r), r.get("disturbance.preset") or "", r["plant"]) == g]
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
        fig.savefig(out / "success_bars.png", dpi=110)
        plt.close(fig)
        written.append(out / "success_bars.png")
    return written


STATUS_COLOURS = {"ok": "#3c9a50", "failed": "#d23c3c", "skipped": "#b0b0b0"}


def plot_gap(results_dir: Path, out: Path | None = None) -> list[Path]:
    """Figures of an ``ftctrl gap`` directory: ``gap.png`` (per rung: the position deviation
    from the rung before and from the first, the settling time, the outcome) and ``gap_xy.png``
    (every rung's x-y path overlaid, failures marked)."""
    plt = _plt()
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
    _legend_outside(fig, [ax])
    written.append(out / "gap_xy.png")
    fig.savefig(written[1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    return written


def plot_shares(labels: list[str], shares: list[float], title: str, path: Path, target: float | None = None) -> Path:
    """A horizontal bar chart of shares (0-1) per label, with an optional target line (for the
    benchmarks' summary figures)."""
    plt = _plt()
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


CASE_COLOURS = {1: "#4682dc", 2: "#eb781e", 3: "#3c9a50"}


def plot_sensitivity(summary: dict, out: Path) -> list[Path]:
    """Figures of ``ftctrl report paper``'s gain-sensitivity study (``summary``:
    :func:`ftctrl.report.sensitivity.summarise`): per controller ``sensitivity_<controller>.png``,
    one panel per gain, the 10/50/90 % quantiles of the settling time over every run (three cases,
    every initial pose; a run that never settles counts as infinitely late and is drawn on the
    "never" line) against the gain's value, and the share of runs that settle; ``map.png``, the
    share settled over the two-gain map; ``bound.png``, measured settling time against the
    fixed-time bound, per run of the printed gains."""
    plt = _plt()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    top = summary["duration"] + 0.8
    written = []
    for controller in ("anftsmc", "defoort2016"):
        gains = [g for g in summary["gains"] if g["controller"] == controller]
        if not gains:
            continue
        ncol = 4
        nrow = -(-len(gains) // ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol, 2.6 * nrow), squeeze=False)
        for ax in axes.flat[len(gains):]:
            ax.axis("off")
        for ax, g in zip(axes.flat, gains):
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
        axes.flat[0].set_ylabel("settling time [s]", fontsize=8)
        for ax in axes[-1]:
            ax.set_xlabel("factor on the printed value", fontsize=7)
        fig.suptitle(f"{controller}: each gain alone (the rest printed); settling time over every run of the three "
                     "cases (left axis) and the share that settles (grey, right axis)", fontsize=9)
        handles = [h for a in (axes.flat[0], axes.flat[0].figure.axes[-1]) for h in a.get_legend_handles_labels()[0]]
        labels = [lab for a in (axes.flat[0], axes.flat[0].figure.axes[-1]) for lab in a.get_legend_handles_labels()[1]]
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, bbox_to_anchor=(0.5, 0.0))
        fig.tight_layout(rect=(0, 0.04, 1, 0.96))
        path = out / f"sensitivity_{controller}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)

    m = summary["map"]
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
    path = out / "map.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    written.append(path)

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
    _legend_outside(fig, list(axes))
    path = out / "bound.png"
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    written.append(path)
    return written


def plot_board(rec: dict, out: Path) -> list[Path]:
    """Figures of an ``ftctrl bench board`` record: ``intervals.png`` (mean and IQM of the
    composite with their 95 % intervals, per entry), ``profiles.png`` (performance profiles: the
    share of episodes whose composite exceeds tau) and ``success.png`` (successes per task)."""
    plt = _plt()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    entries = rec["entries"]
    names = [e["entry"] for e in entries]
    colours = plt.get_cmap("tab10")
    written = []
    fig, axes = plt.subplots(1, 2, figsize=(11, 0.6 * len(entries) + 1.8), sharey=True)
    y = np.arange(len(entries))[::-1]
    for ax, key, title in ((axes[0], "mean", "mean composite over tasks"), (axes[1], "iqm", "IQM of the composite")):
        v = np.array([e["aggregate"][key] for e in entries])
        ci = np.array([e["aggregate"][f"{key}_ci"] for e in entries])
        ax.errorbar(v, y, xerr=[v - ci[:, 0], ci[:, 1] - v], fmt="o", color="#222222", ecolor="#4682dc", capsize=4)
        ax.set_xlim(-0.02, 1.02)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("score (95 % stratified bootstrap interval)")
        ax.grid(axis="x", alpha=0.3)
    axes[0].set_yticks(y, names, fontsize=8)
    fig.suptitle(f"ftctrl bench: suite {rec['suite']} v{rec['version']}, {rec['split']} split", fontsize=11)
    fig.tight_layout()
    written.append(out / "intervals.png")
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(8.5, 5))
    for i, e in enumerate(entries):
        prof = e["aggregate"]["profile"]
        ax.step(prof["tau"], prof["share"], where="post", label=e["entry"], color=colours(i % 10),
                linestyle="-" if i < 10 else "--")
    ax.set_xlabel("tau (composite score)")
    ax.set_ylabel("share of episodes with composite > tau")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    ax.set_title("performance profiles (each task weighted equally; stress tier left out)", fontsize=10)
    fig.tight_layout()
    written.append(out / "profiles.png")
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)
    tasks = list(entries[0]["tasks"]) if entries else []
    fig, ax = plt.subplots(figsize=(max(8.0, 1.3 * len(tasks) + 3), 5))
    w = 0.8 / max(1, len(entries))
    for i, e in enumerate(entries):
        rate = [e["tasks"][t]["success_rate"] for t in tasks]
        lo = [e["tasks"][t]["success_ci"][0] for t in tasks]
        hi = [e["tasks"][t]["success_ci"][1] for t in tasks]
        x = np.arange(len(tasks)) + (i - (len(entries) - 1) / 2) * w
        ax.bar(x, rate, w, label=e["entry"], color=colours(i % 10))
        ax.errorbar(x, rate, yerr=[np.subtract(rate, lo), np.subtract(hi, rate)], fmt="none", ecolor="#333333",
                    elinewidth=0.8, capsize=2)
    ax.set_xticks(np.arange(len(tasks)), [t + (" (stress)" if entries[0]["tasks"][t].get("stress") else "")
                                          for t in tasks], rotation=25, ha="right", fontsize=8)
    ax.set_ylabel("success rate (Wilson 95 % interval)")
    ax.set_ylim(0, 1.05)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    ax.set_title("successes per task", fontsize=10)
    fig.tight_layout()
    written.append(out / "success.png")
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)
    return written


def plot_tune(rows: list[dict], importances: dict[str, float], summary: dict, path: Path) -> Path:
    """The figure of an ``ftctrl tune`` study: the dev score per trial (complete trials, pruned
    ones marked, the best so far) and the gains' importances (PED-ANOVA, :func:`ftctrl.tune.importances`)."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [3, 2]})
    ax = axes[0]
    done = [(r["number"], r["value"]) for r in rows if r["state"] == "COMPLETE" and r["value"] is not None]
    pruned = [r["number"] for r in rows if r["state"] == "PRUNED"]
    if done:
        n, v = zip(*done)
        ax.plot(n, v, "o", color="#222222", label="complete")
        ax.step(n, np.maximum.accumulate(v), where="post", color="#4682dc", label="best so far")
    if pruned:
        ax.plot(pruned, [0.0] * len(pruned), "x", color="#c0392b", label="pruned (after its first tasks)")
    ax.set_xlabel("trial")
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.set_ylabel("dev score (mean composite over the tasks)")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"{summary['controller']}/{summary['preset']} on {', '.join(summary['tasks'])}", fontsize=9)
    ax = axes[1]
    if importances:
        names = list(importances)[::-1]
        ax.barh(names, [importances[k] for k in names], color="#4682dc")
        ax.set_xlabel("importance (PED-ANOVA, optuna.importance)")
    else:
        ax.text(0.5, 0.5, "importances need 2 complete trials\nwith different scores", ha="center", va="center",
                transform=ax.transAxes, fontsize=9)
        ax.set_axis_off()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
