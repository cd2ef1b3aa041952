"""The figures of an ``ftctrl bench board`` record and of an ``ftctrl tune`` study."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .common import pyplot


def plot_board(rec: dict, out: Path) -> list[Path]:
    """Figures of an ``ftctrl bench board`` record: ``intervals.png`` (mean and IQM of the
    composite with their 95 % intervals, per entry), ``profiles.png`` (performance profiles: the
    share of episodes whose composite exceeds tau) and ``success.png`` (successes per task)."""
    plt = pyplot()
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
    plt = pyplot()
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
