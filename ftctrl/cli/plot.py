"""``ftctrl plot``: PNG figures of a run, sweep or ladder results directory (:mod:`ftctrl.plotting`)."""

from __future__ import annotations

from pathlib import Path

from .. import outputs
from ..config import ConfigError
from .common import EXIT_OK, quiet_arg


def add_parser(sub) -> None:
    sp = sub.add_parser("plot", help="PNG figures from a run or sweep results directory (needs matplotlib)")
    sp.add_argument("results", help="results directory written by ftctrl run or ftctrl sweep")
    sp.add_argument("--out", help="figure directory (default RESULTS/figures)")
    quiet_arg(sp)
    sp.set_defaults(func=cmd_plot)


def cmd_plot(args) -> int:
    from ..plotting import PlottingUnavailable, plot_gap, plot_results, plot_sweep

    d = Path(args.results)
    is_sweep = (d / "results.parquet").exists()
    is_gap = (d / "gap.json").exists()
    if not (d / "summary.json").exists() and not is_sweep and not is_gap:
        raise ConfigError("", "a results directory (summary.json from ftctrl run, results.parquet from ftctrl sweep, or "
                          "gap.json from ftctrl gap)", str(d), source=str(d))
    fig_out = Path(args.out) if args.out else d / "figures"
    od = outputs.claim(fig_out, "figures", args.overwrite)
    with od:
        stage = od.stage()
        try:
            plot = plot_gap if is_gap else (plot_sweep if is_sweep else plot_results)
            staged = plot(d, stage)
        except PlottingUnavailable as err:
            raise ConfigError("ftctrl plot", f"!{err}", source="command line") from None
        od.commit(stage)
    for p in staged:
        print(f"wrote {od.path / p.relative_to(stage)}")
    return EXIT_OK

