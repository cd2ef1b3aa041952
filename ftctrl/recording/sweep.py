"""Rerun recording of a sweep (``ftctrl sweep --rerun MODE``), fed as runs finish.

Timeline ``run``: the run's index in the sweep. A *series* is a plant and the value of the
sweep's main categorical axis (``controller.name`` when it is an axis, else the first axis with
text values), e.g. ``mujoco/anftsmc``; other axes (the disturbance case, ...) stay apart along
the run index and are named in each run's document. Entity paths:

- ``sweep/metrics/<metric>/<series>``: each run's metric (Scalars), one colour per main-axis
  value (lighter for the plants that come first), one marker shape per plant;
- ``sweep/outcome/<series>``: settled / not settled / failed per run (StateChange: a lane per series);
- ``sweep/initial/...``: a chart of the initial poses, x to the right and y up (2D views draw y
  downwards, so the chart's y is negated), with axes, ticks and labels (``axes``), around each
  pose one marker per run coloured by outcome (``<series>``), a count per pose (``counts``), the
  paths of runs that kept a time series (``paths/<series>/<run_id>``) and a ring around the run
  under the cursor (``current``); radii over more than two decades are drawn on a log scale;
- ``sweep/settling/...``: settling time against |z(0)| (log axis over more than a decade), runs
  that never settled and runs that failed in bands above the horizon, the fixed-time bound of
  each series as a labelled line (``<series>/runs``, ``<series>/bound``, ``axes``, ``current``);
- ``docs/run``: the run under the cursor (one TextDocument per run index: axis values, outcome
  per plant, the resolved scenario); ``docs/sweep``: counts per series and per pose;
- ``events``: one text line per failed run.

The runs are buffered and logged in large columns: when the sweep ends (``save``), or at most
every 2 s (live sinks); the blueprint is built from what was logged.
``spawn``, ``connect`` and ``serve`` fall back to saving ``<out_dir>/sweep.rrd`` when no viewer is
reachable (:mod:`ftctrl.recording.sinks`).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .charts import SweepCharts
from .plot2d import finite, fmt_value, outcome, pose_key, pose_of
from .sinks import Sink
from .style import OUTCOMES, STATUS_COLOURS, nice_range, yaml_text

SWEEP_METRICS = (
    "settling_time",
    "settling_over_bound",
    "energy",
    "peak_u0",
    "peak_u1",
    "tv_u0",
    "tv_u1",
    "iae",
    "peak_torque",
    "peak_slip_lateral",
    "time_in_saturation",
)
METRIC_UNITS = {
    "settling_time": "s",
    "peak_u0": "m/s",
    "peak_u1": "1/s",
    "tv_u0": "m/s^2",
    "tv_u1": "1/s^2",
    "peak_torque": "N m",
    "peak_slip_lateral": "m/s",
    "time_in_saturation": "s",
}
# hues of the main-axis values: none of them green, orange or red (the outcome colours)
# one colour per series (plant and main-axis value), none of them green, orange or red (the outcome colours)
SERIES_COLOURS = (
    (70, 130, 230),
    (190, 110, 250),
    (40, 200, 210),
    (240, 110, 200),
    (220, 210, 80),
    (160, 160, 160),
    (120, 80, 180),
    (170, 120, 80),
    (150, 220, 255),
    (90, 110, 120),
)
OUTCOME_LABELS = {"settled": "ok", "not settled": "open", "failed": "FAIL"}  # short: a lane's segment is one run wide
PLANT_MARKERS = ("circle", "square", "diamond", "up", "down", "cross")
LIVE_FLUSH_S = 2.0
SPLIT_RATIO = 100.0  # a metric's panel splits per plant when the plants' largest values differ more than this


class SweepRecorder(Sink, SweepCharts):
    """One rerun recording of a sweep: :meth:`add` per chunk of finished runs, then :meth:`finish`
    (and :meth:`wait`, which keeps a ``serve`` sink serving until interrupted). See the module
    docstring for the entity paths."""

    def __init__(self, mode: str, out_dir: Path, sweep, announce=None, max_paths: int = 200):
        self._mode(mode, announce)
        self.out_dir = Path(out_dir)
        self.sweep = sweep
        self.by_id = {r.run_id: r for r in sweep.runs}
        self.max_paths = max_paths
        self.primary = _primary_axis(sweep.runs)
        self.plants: list[str] = []
        self.values: list[str] = []  # main-axis values in order of appearance
        for r in sweep.runs:
            v = r.labels.get(self.primary) if self.primary else None
            if isinstance(v, str) and v not in self.values:
                self.values.append(v)
        self.poses = _poses(sweep.runs)
        self.horizon = max((float(r.plain.get("duration", 0.0)) for r in sweep.runs), default=1.0) or 1.0
        self._pending: list[dict] = []
        self._records: dict[int, dict] = {}  # run index -> record, every run logged so far
        self._last_flush = time.monotonic()
        self._styled: set = set()
        self._paths: dict[str, np.ndarray] = {}  # run_id -> scene polyline
        self._bp_key = None
        self._series_seen: set[str] = set()  # series names so far (their order spreads a band's markers)
        if not self.enabled:
            return
        self._open(f"sweep-{sweep.name}", out_dir, "sweep.rrd", self.blueprint)
        self.initial_chart = self._initial_chart()
        self.settling_chart = self._settling_chart()

    # --- series, colours -----------------------------------------------------------------------
    def series(self, plant: str, labels: dict) -> str:
        v = labels.get(self.primary) if self.primary else None
        parts = [plant] + ([str(v)] if isinstance(v, str) else [])
        return "/".join(p.replace("/", "_").replace(" ", "_") for p in parts)

    def colour(self, plant: str, labels: dict) -> tuple[int, int, int]:
        v = labels.get(self.primary) if self.primary else None
        j = self.values.index(v) if v in self.values else 0
        i = self.plants.index(plant) if plant in self.plants else 0
        return SERIES_COLOURS[(i * max(1, len(self.values)) + j) % len(SERIES_COLOURS)]

    def marker(self, plant: str) -> str:
        return PLANT_MARKERS[(self.plants.index(plant) if plant in self.plants else 0) % len(PLANT_MARKERS)]

    # --- feeding -------------------------------------------------------------------------------
    def add(self, records: list[dict]) -> None:
        """Buffer a chunk of finished runs (the records :func:`ftctrl.sweep.run_task` returns);
        live sinks send at most every 2 s, a saved file when the sweep ends."""
        if not self.enabled or not records:
            return
        self._pending.extend(records)
        if self.live and time.monotonic() - self._last_flush >= LIVE_FLUSH_S:
            self._flush()

    def _flush(self) -> None:
        self._last_flush = time.monotonic()
        if not self._pending:
            return
        new = sorted(self._pending, key=lambda r: r["index"])
        self._pending = []
        for r in new:
            for row in r["rows"]:
                if row["plant"] not in self.plants:
                    self.plants.append(row["plant"])
            self._records[int(r["index"])] = r
        self._log_metrics(new)
        self._log_outcomes(new)
        self._log_docs(new)
        self._log_events(new)
        for r in new:
            self._read_path(r)
        self._log_charts()
        self._log_current(new)
        if self.live:
            self._send_blueprint()

    def _rows(self, records):
        """(record, row, series) for every row of ``records``, by run index."""
        for r in records:
            for row in r["rows"]:
                yield r, row, self.series(row["plant"], r["labels"])

    def _log_metrics(self, records) -> None:
        rec = self.rec
        by: dict[str, list] = {}
        for r, row, s in self._rows(records):
            by.setdefault(s, []).append((r, row))
        for s, items in by.items():
            idx = np.array([r["index"] for r, _ in items], dtype=np.int64)
            plant, labels = items[0][1]["plant"], items[0][0]["labels"]
            for m in SWEEP_METRICS:
                vals = np.array([finite(row["metrics"].get(m)) for _, row in items])
                keep = np.isfinite(vals)
                if not keep.any():
                    continue
                ent = f"sweep/metrics/{m}/{s}"
                if ent not in self._styled:
                    rec.log(
                        ent,
                        rr.SeriesPoints(
                            colors=[self.colour(plant, labels)], names=[s], markers=[self.marker(plant)], marker_sizes=[4.0]
                        ),
                        static=True,
                    )
                    self._styled.add(ent)
                rec.send_columns(
                    ent, indexes=[rr.TimeColumn("run", sequence=idx[keep])], columns=rr.Scalars.columns(scalars=vals[keep])
                )

    def _log_outcomes(self, records) -> None:
        """A lane per series: the outcome at each of its runs, a gap up to its next run."""
        rec = self.rec
        by: dict[str, list[tuple[int, str]]] = {}
        for r, row, s in self._rows(records):
            by.setdefault(s, []).append((int(r["index"]), outcome(row)))
        mine: dict[str, set[int]] = {}  # every logged run of each series, earlier chunks included
        for r, _, s in self._rows(self._records.values()):
            mine.setdefault(s, set()).add(int(r["index"]))
        for s, items in by.items():
            ent = s  # the lane is labelled with its entity path: the series' name itself
            if ent not in self._styled:
                rec.log(
                    ent,
                    rr.StateConfiguration(
                        values=[*OUTCOMES, ""],
                        labels=[*(OUTCOME_LABELS[o] for o in OUTCOMES), ""],
                        colors=[*(STATUS_COLOURS[o] for o in OUTCOMES), (0, 0, 0, 0)],
                        visible=[True, True, True, False],
                    ),
                    static=True,
                )
                self._styled.add(ent)
            idx, states = [], []
            for i, o in items:
                idx.append(i)
                states.append(o)
                if i + 1 not in mine[s] and i + 1 < len(self.sweep.runs):  # no index past the last run on the timeline
                    idx.append(i + 1)
                    states.append("")
            order = np.argsort(idx, kind="stable")
            rec.send_columns(
                ent,
                indexes=[rr.TimeColumn("run", sequence=np.asarray(idx, dtype=np.int64)[order])],
                columns=rr.StateChange.columns(state=[states[k] for k in order]),
            )

    def _log_docs(self, records) -> None:
        texts = [self._run_doc(r) for r in records]
        idx = np.array([r["index"] for r in records], dtype=np.int64)
        self.rec.send_columns(
            "docs/run",
            indexes=[rr.TimeColumn("run", sequence=idx)],
            columns=rr.TextDocument.columns(text=texts, media_type=[rr.MediaType.MARKDOWN] * len(texts)),
        )

    def _run_doc(self, r: dict) -> str:
        from ..tables import markdown_table

        spec = self.by_id.get(r["run_id"])
        lines = [f"# run #{r['index']} `{r['run_id']}`", ""]
        if r["labels"]:
            lines += [markdown_table(["axis", "value"], [[k, fmt_value(v)] for k, v in r["labels"].items()]), ""]
        rows = []
        for row in r["rows"]:
            m = row["metrics"]
            rows.append([row["plant"], outcome(row), m.get("settling_time"), m.get("fixed_time_bound"), m.get("energy")])
        lines += [markdown_table(["plant", "outcome", "settling [s]", "bound [s]", "energy"], rows), ""]
        # a failure's reason is a sentence: below the table, not a column cut off at the panel's edge
        lines += [f"- {row['plant']} failed at t = {fmt_value(row.get('failure_t'))} s: {row.get('failure')}"
                  for row in r["rows"] if row["status"] != "ok"]
        lines += [""] if any(row["status"] != "ok" for row in r["rows"]) else []
        if spec is not None:
            lines += [f"resolved scenario (hash `{spec.scenario_hash}`):", "", "```yaml", yaml_text(spec.plain).rstrip(), "```"]
        return "\n".join(lines) + "\n"

    def _log_events(self, records) -> None:
        idx, texts = [], []
        for r, row, s in self._rows(records):
            if row["status"] != "ok":
                idx.append(int(r["index"]))
                texts.append(
                    f"run #{r['index']} {r['run_id']} [{s}] failed at t = {fmt_value(row.get('failure_t'))} s: "
                    f"{row.get('failure')}"
                )
        if idx:
            self._styled.add("events")
            self.rec.send_columns(
                "events",
                indexes=[rr.TimeColumn("run", sequence=np.asarray(idx, dtype=np.int64))],
                columns=rr.TextLog.columns(text=texts, level=["ERROR"] * len(texts)),
            )

    # --- charts --------------------------------------------------------------------------------
    def summary(self) -> str:
        """Counts per series and per initial pose, and what the views show."""
        from ..tables import markdown_table

        runs = sorted(self._records.values(), key=lambda r: r["index"])
        per: dict[str, dict[str, int]] = {}
        for _, row, s in self._rows(runs):
            per.setdefault(s, dict.fromkeys(OUTCOMES, 0))[outcome(row)] += 1
        lines = [
            f"# sweep {self.sweep.name}",
            "",
            f"source: `{self.sweep.source}`, {len(self.sweep.runs)} runs, "
            f"{len(runs)} logged. Series: plant" + (f" / {self.primary}" if self.primary else "") + ".",
            "",
        ]
        lines += [markdown_table(["series", *OUTCOMES], [[s, *c.values()] for s, c in per.items()]), ""]
        if 2 <= len(self.poses) <= 30:
            key = {p: i for i, p in enumerate(self.poses)}
            pc = {i: dict.fromkeys(OUTCOMES, 0) for i in range(len(self.poses))}
            for r in runs:
                k = key.get(pose_key(pose_of(self.by_id.get(r["run_id"]))))
                for row in r["rows"]:
                    if k is not None:
                        pc[k][outcome(row)] += 1
            rows = [["(" + ", ".join(fmt_value(v) for v in p) + ")", *pc[i].values()] for i, p in enumerate(self.poses)]
            lines += ["Per initial pose (x, y, theta):", "", markdown_table(["pose", *OUTCOMES], rows), ""]
        lines += [
            "Views: outcome per run (a lane per series: green settled within the tolerance, orange not settled by the "
            "end, red failed); each metric against the run index (colour: " + (self.primary or "series") + ", lighter for "
            "the plants that run first; marker: plant); the initial poses with one marker per run around each pose "
            "(colour: outcome) and the paths of runs with time series; settling time against |z(0)| with the "
            "fixed-time bound of each series. The white ring marks the run under the cursor; its configuration is "
            "in 'run under the cursor'.",
        ]
        return "\n".join(lines) + "\n"

    def metric_ranges(self) -> dict[str, tuple[tuple[float, float], int]]:
        """Per metric panel: the y range (robust: 2nd-98th percentile when outliers would flatten
        the panel) and how many values lie off it. A panel is a metric (key ``<metric>``), or one
        per plant (``<metric>/<plant>``) when the plants' largest values differ more than
        :data:`SPLIT_RATIO`-fold (energy: the ideal plant's ~1e2 beside MuJoCo's up to 1e7, which
        would put every ideal run on the zero line)."""
        out = {}
        rows = list(self._rows(self._records.values()))
        n_series = len({s for _, _, s in rows})
        for m in SWEEP_METRICS:
            per: dict[str, np.ndarray] = {}
            for _, row, _ in rows:
                per.setdefault(row["plant"], []).append(finite(row["metrics"].get(m)))
            per = {p: np.asarray(v)[np.isfinite(v)] for p, v in per.items()}
            per = {p: v for p, v in per.items() if v.size}
            if not per:
                continue
            tops = [float(np.max(np.abs(v))) for v in per.values()]
            split = len(per) > 1 and max(tops) > SPLIT_RATIO * max(min(tops), 1e-12)
            groups = {f"{m}/{p}": v for p, v in per.items()} if split else {m: np.concatenate(list(per.values()))}
            for key, v in groups.items():
                out[key] = _robust_range(v, headroom=0.1 * (n_series if not split else max(1, len(self.values))))
        return out

    def _left(self) -> list:
        """The charts (initial poses, settling time against |z(0)|), stacked."""
        left = []
        if getattr(self, "initial_chart", None) is not None:
            left.append(
                rrb.Spatial2DView(
                    origin="sweep/initial",
                    name="initial poses (x right, y up): a marker per run, "
                    "green settled, orange not, red failed; white ring: run under the cursor",
                    visual_bounds=self.initial_chart.bounds(),
                    rulers=False,
                )
            )
        if getattr(self, "settling_chart", None) is not None:
            left.append(
                rrb.Spatial2DView(
                    origin="sweep/settling",
                    name="settling time against |z(0)| (lines: fixed-time bound; top bands: never settled, failed)",
                    visual_bounds=self.settling_chart.bounds(left=170.0),
                    rulers=False,
                )
            )
        return left

    def _metric_views(self, ranges) -> list:
        """One time-series view per metric panel (:meth:`metric_ranges`), the run index spanning
        one run past each end (a marker at the first or last run is drawn whole)."""
        n = max(len(self.sweep.runs), 1)
        span = rrb.TimeRange(start=rrb.TimeRangeBoundary.absolute(seq=-1), end=rrb.TimeRangeBoundary.absolute(seq=n))
        self._run_axis = rrb.TimeAxis(view_range=span, link=rrb.components.LinkAxis.Independent)
        styled = [e for e in self._styled if isinstance(e, str)]
        logged = [m for m in SWEEP_METRICS if any(e.startswith(f"sweep/metrics/{m}/") for e in styled)]
        views = []
        for m in logged:
            keys = [k for k in ranges if k == m or k.startswith(m + "/")] or [m]
            for key in keys:
                rng, off = ranges.get(key, (None, 0))
                unit = METRIC_UNITS.get(m)
                who = f" ({key.split('/', 1)[1]} only)" if "/" in key else ""
                name = f"{m}" + (f" [{unit}]" if unit else "") + f" per run{who}"
                name += f", {off} off-scale (robust range)" if off else ""
                views.append(
                    rrb.TimeSeriesView(
                        origin=f"sweep/metrics/{key}",
                        name=name,
                        axis_x=self._run_axis,
                        axis_y=rrb.ScalarAxis(range=rng, zoom_lock=False) if rng else None,
                        plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop, visible=True),
                    )
                )
        return views

    def blueprint(self, ranges=None) -> rrb.Blueprint:
        """Three columns: the charts; the outcome lanes over the metric panels (settling time in
        view, the others in tabs); the documents (run under the cursor, summary, failures) in full
        height, so that none sits below the fold."""
        ranges = ranges or {}
        metrics = self._metric_views(ranges)
        lanes = [f"+ /{p}/**" for p in self.plants] or ["+ /ideal/**"]
        right = [
            rrb.StateTimelineView(
                origin="/",
                contents=lanes,
                name="outcome per run (a lane per plant/" + (self.primary or "series") + "): "
                "ok settled (green), open not settled (orange), FAIL failed (red)",
                time_view=self._run_axis,
            )
        ]
        first = [v for v in metrics if str(v.origin).endswith("settling_time")]
        rest = [v for v in metrics if v not in first]
        right += first + ([rrb.Tabs(*rest)] if rest else [])
        docs = rrb.Tabs(
            rrb.TextDocumentView(origin="docs/run", name="run under the cursor"),
            rrb.TextDocumentView(origin="docs/sweep", name="sweep summary"),
            *([rrb.TextLogView(origin="events", name="failures")] if "events" in self._styled else []),
        )
        cols = [rrb.Vertical(*left) for left in [self._left()] if left]
        lanes_share = 0.5 + 0.35 * max(len(self.values), 1) * max(len(self.plants), 1)  # every lane in view
        cols += [rrb.Vertical(*right, row_shares=[min(lanes_share, 3.0)] + [2] * (len(right) - 1)), docs]
        return rrb.Blueprint(rrb.Horizontal(*cols, column_shares=[1.1, 1.3, 0.8][-len(cols):]), collapse_panels=True)

    def _send_blueprint(self, ranges=None) -> None:
        key = (tuple(sorted(e for e in self._styled if isinstance(e, str))), repr(ranges))
        if key != self._bp_key:
            self._bp_key = key
            self.rec.send_blueprint(self.blueprint(ranges), make_active=True, make_default=True)

    def finish(self) -> None:
        """Log what is buffered, the summary and the blueprint; close a saved file."""
        if not self.enabled:
            return
        self._flush()
        self.rec.log("docs/sweep", rr.TextDocument(self.summary(), media_type=rr.MediaType.MARKDOWN), static=True)
        self._send_blueprint(self.metric_ranges())
        self.close()


def _robust_range(v: np.ndarray, headroom: float) -> tuple[tuple[float, float], int]:
    """The y range of values ``v`` (2nd-98th percentile, padded, when outliers would flatten the
    panel) and how many lie off it."""
    lo, hi = float(v.min()), float(v.max())
    qlo, qhi = (float(q) for q in np.percentile(v, [2, 98]))
    off = 0
    if qhi > qlo and hi - lo > 3 * (qhi - qlo):
        span = qhi - qlo
        lo, hi = qlo - 0.1 * span, qhi + 0.1 * span
        off = int(np.sum((v < lo) | (v > hi)))
    return nice_range(lo, hi, headroom=headroom), off


def _poses(runs) -> list[tuple[float, float, float]]:
    return list(dict.fromkeys(pose_key(pose_of(r)) for r in runs))


def _primary_axis(runs) -> str | None:
    """The categorical axis that names the series: ``controller.name`` when it varies, else the
    first axis with text values."""
    keys = []
    for r in runs:
        for k, v in r.labels.items():
            if isinstance(v, str) and k not in keys:
                keys.append(k)
    return "controller.name" if "controller.name" in keys else (keys[0] if keys else None)
