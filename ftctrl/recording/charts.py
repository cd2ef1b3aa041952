"""Charts drawn with rerun's 2D primitives for a sweep's recording: the initial poses (a marker
per run around each pose) and settling time against |z(0)| with the fixed-time bounds.

:class:`SweepCharts` is the drawing half of :class:`ftctrl.recording.SweepRecorder`.
"""

from __future__ import annotations

import math

import numpy as np
import rerun as rr

from .plot2d import CANVAS, INK, Chart, finite, fmt_value, nice_ticks, num, outcome, pose_key, pose_of, z0_magnitude
from .style import OUTCOMES, STATUS_COLOURS


class SweepCharts:
    """The charts of a :class:`ftctrl.recording.SweepRecorder` (a base class of it: it reads the
    recorder's runs, poses, series and colours)."""

    def _initial_chart(self):
        """The initial-pose chart (None with fewer than two poses): equal axes, or radii on a log
        scale when they span more than two decades."""
        if len(self.poses) < 2:
            return None
        xy = np.array([(p[0], p[1]) for p in self.poses])
        r = np.hypot(xy[:, 0], xy[:, 1])
        pos = r[r > 0]
        log = pos.size >= 2 and pos.max() / pos.min() > 100
        if log:
            self.rmin = 10 ** math.floor(math.log10(pos.min()))
            self.decades = math.ceil(math.log10(pos.max() / self.rmin))
            chart = Chart((-1.0, 1.0), (-1.0, 1.0), CANVAS, CANVAS)
        else:
            lo = np.minimum(xy.min(axis=0), 0.0)
            hi = np.maximum(xy.max(axis=0), 0.0)
            span = float(max(hi - lo)) or 1.0
            lo, hi = lo - 0.12 * span, hi + 0.12 * span
            w = (hi[0] - lo[0]) / (max(hi - lo)) * CANVAS
            h = (hi[1] - lo[1]) / (max(hi - lo)) * CANVAS
            chart = Chart((lo[0], hi[0]), (lo[1], hi[1]), w, h)
        chart.log_radial = log
        rec = self.rec
        if log:
            self._radial_furniture(chart)
        else:
            chart.furniture(rec, "sweep/initial", "x [m]", "y [m]")
        # the poses: a dot and the initial heading
        pts = self._pose_xy(chart, xy)
        th = np.array([p[2] for p in self.poses])
        rec.log(
            "sweep/initial/poses",
            rr.Arrows2D(
                origins=pts,
                vectors=np.column_stack([np.cos(th), -np.sin(th)]) * 28.0,
                colors=[INK],
                radii=rr.Radius.ui_points(1.0),
            ),
            static=True,
        )
        rec.log(
            "sweep/initial/target",
            rr.Points2D(self._pose_xy(chart, np.zeros((1, 2))), colors=[(220, 30, 30)], radii=rr.Radius.ui_points(3.0)),
            static=True,
        )
        return chart

    def _radial_furniture(self, chart) -> None:
        """Log-radial axes: rings at each decade of the radius, the x and y axes through the origin."""
        rings, pos, labels = [], [], []
        ang = np.linspace(0, 2 * np.pi, 121)
        for k in range(self.decades + 1):
            rho = self._rho(self.rmin * 10**k)
            rings.append(np.column_stack([rho * np.cos(ang), -rho * np.sin(ang)]) * CANVAS / 2 + [CANVAS / 2, -CANVAS / 2])
            pos.append((CANVAS / 2 + 40.0, -CANVAS / 2 + rho * CANVAS / 2 - 12.0))  # on the -y axis, one below the other
            labels.append(f"{num(self.rmin * 10**k)} m")
        c = (CANVAS / 2, -CANVAS / 2)
        axes = [[(0, c[1]), (CANVAS, c[1])], [(c[0], 0), (c[0], -CANVAS)]]
        pos += [(CANVAS + 25, c[1]), (c[0], -CANVAS - 25), (CANVAS / 2, 55.0)]
        labels += ["+x", "+y", "radius on a log scale (rings: decades); direction true"]
        rec = self.rec
        rec.log(
            "sweep/initial/axes/grid", rr.LineStrips2D(rings, colors=[(70, 70, 70)], radii=rr.Radius.ui_points(0.5)), static=True
        )
        rec.log("sweep/initial/axes/frame", rr.LineStrips2D(axes, colors=[INK], radii=rr.Radius.ui_points(1.0)), static=True)
        rec.log(
            "sweep/initial/axes/labels",
            rr.Points2D(pos, labels=labels, colors=[INK], radii=rr.Radius.ui_points(0.1), show_labels=True),
            static=True,
        )

    def _rho(self, r: np.ndarray) -> np.ndarray:
        """Radius on the log-radial chart, 0 .. 1 (0 at the origin, 1/(decades+1) at rmin)."""
        r = np.asarray(r, dtype=float)
        with np.errstate(divide="ignore"):
            rho = (np.log10(np.maximum(r, 1e-300) / self.rmin) + 1.0) / (self.decades + 1.0)
        return np.where(r > 0, np.clip(rho, 0.0, 1.0), 0.0)

    def _pose_xy(self, chart, xy) -> np.ndarray:
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if not getattr(chart, "log_radial", False):
            return chart.to(xy[:, 0], xy[:, 1])
        r = np.hypot(xy[:, 0], xy[:, 1])
        rho = self._rho(r)
        with np.errstate(invalid="ignore", divide="ignore"):
            u = np.where(r[:, None] > 0, xy / np.where(r > 0, r, 1.0)[:, None], 0.0)
        return np.column_stack([u[:, 0] * rho, -u[:, 1] * rho]) * CANVAS / 2 + [CANVAS / 2, -CANVAS / 2]

    def _settling_chart(self):
        mags = [z0_magnitude(*pose_of(r)) for r in self.sweep.runs]
        mags = [m for m in mags if m > 0]
        if not mags:
            return None
        lo, hi = min(mags), max(mags)
        xlog = hi / lo > 10
        if xlog:
            x = (10 ** (math.floor(math.log10(lo) * 4) / 4 - 0.1), 10 ** (math.ceil(math.log10(hi) * 4) / 4 + 0.1))
        else:
            pad = 0.1 * (hi - lo) or 0.5 * hi
            x = (max(0.0, lo - pad), hi + pad)
        chart = Chart(x, (0.0, 1.2 * self.horizon), CANVAS, 0.6 * CANVAS, xlog=xlog)
        ticks = [t for t in nice_ticks(0.0, self.horizon) if t <= self.horizon]
        chart.furniture(
            self.rec,
            "sweep/settling",
            "|z(0)| = |(x0, y0, tan theta0)|" + (" (log scale)" if xlog else ""),
            "settling time [s]",
            yticks=ticks,
        )
        W = chart.width
        bands = [(self.horizon * 1.07, "never settled"), (self.horizon * 1.15, "failed")]
        lines = [[(0, chart.to([x[0]], [y])[0][1]), (W, chart.to([x[0]], [y])[0][1])] for y, _ in bands]
        self.rec.log(
            "sweep/settling/axes/bands",
            rr.LineStrips2D(lines, colors=[(110, 110, 110)], radii=rr.Radius.ui_points(0.5)),
            static=True,
        )
        self._band_labels(chart, {})
        return chart

    def _band_labels(self, chart, totals: dict[str, int]) -> None:
        """"never settled (n)" and "failed (n)" right of the chart, beside their bands."""
        bands = [(self.horizon * 1.07, "never settled", "not settled"), (self.horizon * 1.15, "failed", "failed")]
        self.rec.log(
            "sweep/settling/axes/band_labels",
            rr.Points2D(
                [(chart.width + 85.0, chart.to([10**chart.x0 if chart.xlog else chart.x0], [y])[0][1]) for y, _, _ in bands],
                labels=[f"{t} ({totals.get(o, 0)})" for _, t, o in bands],
                colors=[STATUS_COLOURS["not settled"], STATUS_COLOURS["failed"]],
                radii=rr.Radius.ui_points(0.1),
                show_labels=True,
            ),
            static=True,
        )

    def _read_path(self, r: dict) -> None:
        if len(self._paths) >= self.max_paths or self.initial_chart is None:
            return
        for row in r["rows"]:
            f = self.out_dir / "runs" / r["run_id"] / f"{row['plant']}.parquet"
            if not f.exists():
                continue
            import pyarrow.parquet as pq

            tab = pq.read_table(f, columns=["x", "y"])
            x, y = tab.column("x").to_numpy(), tab.column("y").to_numpy()
            step = max(1, x.size // 500)
            key = f"{self.series(row['plant'], r['labels'])}/{r['run_id']}"
            self._paths[key] = (
                self._pose_xy(self.initial_chart, np.column_stack([x[::step], y[::step]])),
                self.colour(row["plant"], r["labels"]),
            )

    def _log_charts(self) -> None:
        """The charts with every run logged so far (static: redrawn when more runs arrive)."""
        runs = sorted(self._records.values(), key=lambda r: r["index"])
        if self.initial_chart is not None:
            self._log_initial(runs)
        if self.settling_chart is not None:
            self._log_settling(runs)

    def _log_initial(self, runs) -> None:
        """Around each initial pose one marker per run (colour: outcome), a count per pose, the paths."""
        rec = self.rec
        ch = self.initial_chart
        key = {p: i for i, p in enumerate(self.poses)}
        slots: dict[int, list] = {}
        for r in runs:
            k = key.get(pose_key(pose_of(self.by_id.get(r["run_id"]))))
            for row in r["rows"]:
                slots.setdefault(k, []).append((r, row))
        centre = self._pose_xy(ch, np.array([(p[0], p[1]) for p in self.poses]))
        ring = self._ring_radius(centre)
        by: dict[str, dict[str, list]] = {}
        counts_pos, counts_txt = [], []
        for k, items in slots.items():
            if k is None:
                continue
            n = len(items)
            for j, (r, row) in enumerate(items):
                a = math.pi / 2 - 2 * math.pi * j / n
                p = centre[k] + (ring * math.cos(a), -ring * math.sin(a)) if n > 1 else centre[k]
                p = tuple(p)
                s = self.series(row["plant"], r["labels"])
                d = by.setdefault(s, {"xy": [], "c": [], "l": []})
                d["xy"].append(p)
                o = outcome(row)
                d["c"].append(STATUS_COLOURS[o])
                st = row["metrics"].get("settling_time")
                extra = ", ".join(f"{a}={fmt_value(v)}" for a, v in r["labels"].items() if a != self.primary)
                d["l"].append(f"#{r['index']} {s} {extra}: {o}" + (f" ({st:.3g} s)" if st is not None else ""))
            c = {o: sum(outcome(row) == o for _, row in items) for o in OUTCOMES}
            above = self.poses[k][1] >= np.median([q[1] for q in self.poses])  # upper poses above, lower below
            counts_pos.append(tuple(centre[k] + (0.0, -ring - 34.0 if above else ring + 6.0)))  # labels hang below
            counts_txt.append(f"settled {c['settled']}/{n}" + (f", failed {c['failed']}" if c["failed"] else ""))
        for s, d in by.items():
            rec.log(
                f"sweep/initial/{s}",
                rr.Points2D(d["xy"], colors=d["c"], labels=d["l"], radii=rr.Radius.ui_points(4.0), show_labels=False),
                static=True,
            )
        if counts_pos and len(self.poses) <= 30:
            rec.log(
                "sweep/initial/counts",
                rr.Points2D(counts_pos, labels=counts_txt, colors=[INK], radii=rr.Radius.ui_points(0.1), show_labels=True),
                static=True,
            )
        for key_, (pts, colour) in self._paths.items():
            if ("path", key_) not in self._styled:
                rec.log(
                    f"sweep/initial/paths/{key_}",
                    rr.LineStrips2D([pts], colors=[colour], radii=rr.Radius.ui_points(1.0)),
                    static=True,
                )
                self._styled.add(("path", key_))

    def _log_settling(self, runs) -> None:
        """Settling time against |z(0)| per series, and the fixed-time bound of each series."""
        rec = self.rec
        sc = self.settling_chart
        self._series_seen.update(self.series(row["plant"], r["labels"]) for r in runs for row in r["rows"])
        by2: dict[str, list] = {}
        bounds: dict[str, set] = {}
        colours: dict[str, tuple] = {}
        for r in runs:
            spec = self.by_id.get(r["run_id"])
            mag = z0_magnitude(*pose_of(spec))
            if mag <= 0:
                continue
            for row in r["rows"]:
                s = self.series(row["plant"], r["labels"])
                st = row["metrics"].get("settling_time")
                o = outcome(row)
                y = st if o == "settled" else self._band_y(o, s)
                by2.setdefault(s, []).append((mag, y, self.colour(row["plant"], r["labels"]), f"#{r['index']} {s}: {o}"))
                colours[s] = self.colour(row["plant"], r["labels"])
                b = finite(row["metrics"].get("fixed_time_bound"))
                if math.isfinite(b) and b <= 1.2 * self.horizon:
                    bounds.setdefault(s, set()).add(round(b, 3))
        for s, items in by2.items():
            arr = np.array([(m, y) for m, y, _, _ in items])
            rec.log(
                f"sweep/settling/{s}/runs",
                rr.Points2D(
                    sc.to(arr[:, 0], arr[:, 1]),
                    colors=[items[0][2]],
                    labels=[t for *_, t in items],
                    radii=rr.Radius.ui_points(3.5),
                    show_labels=False,
                ),
                static=True,
            )
        self._band_counts(sc, by2)
        self._bound_lines(sc, bounds, colours)

    def _band_y(self, o: str, s: str) -> float:
        """Height of a run that never settled or failed: its band, a series a little apart from
        the next so that the series' markers do not hide one another."""
        names = sorted({*self._series_seen})
        k = names.index(s) if s in names else 0
        spread = 0.012 * self.horizon * (k - (len(names) - 1) / 2)
        return self.horizon * (1.07 if o == "not settled" else 1.15) + spread

    def _band_counts(self, sc, by2) -> None:
        """How many runs lie in each band: a total beside the band, and a count at each |z(0)|
        (up to 12 of them) so that markers drawn on top of one another are still counted."""
        totals: dict[str, int] = {}
        at: dict[tuple[str, float], int] = {}
        for items in by2.values():
            for mag, _, _, text in items:
                o = text.rsplit(": ", 1)[1]
                if o != "settled":
                    totals[o] = totals.get(o, 0) + 1
                    at[(o, round(mag, 9))] = at.get((o, round(mag, 9)), 0) + 1
        self._band_labels(sc, totals)
        mags = {m for _, m in at}
        pos, labels = [], []
        if len(mags) <= 12:
            for (o, mag), n in sorted(at.items()):
                y = self.horizon * (1.07 if o == "not settled" else 1.15)
                p = sc.to([mag], [y])[0]
                pos.append((p[0] + 28.0, p[1]))
                labels.append(f"x{n}")
        self.rec.log(
            "sweep/settling/band_counts",
            rr.Points2D(pos, labels=labels, colors=[INK], radii=rr.Radius.ui_points(0.1), show_labels=True),
            static=True,
        )

    def _bound_lines(self, sc, bounds, colours) -> None:
        """The fixed-time bound of each series as a line, the series sharing a bound named on it."""
        rec = self.rec
        by_value: dict[float, list[str]] = {}
        for s_, bs in bounds.items():
            who = s_.split("/", 1)[1] if "/" in s_ else s_
            for b in bs:
                if who not in by_value.setdefault(b, []):
                    by_value[b].append(who)
        groups: list[list[float]] = []  # bounds within 30 scene units share one label
        for b in sorted(by_value):
            if groups and abs(sc.to([1.0], [b])[0][1] - sc.to([1.0], [groups[-1][0]])[0][1]) < 30:
                groups[-1].append(b)
            else:
                groups.append([b])
        pos, labels = [], []
        for g in groups:
            who = list(dict.fromkeys(w for b in g for w in by_value[b]))
            pos.append((sc.width / 2, sc.to([1.0], [g[-1]])[0][1] - 24.0))
            vals = f"{g[0]:.3g} s" if len(g) == 1 else f"{g[0]:.3g} to {g[-1]:.3g} s"
            labels.append(f"bound {vals}: " + ", ".join(who))
        if pos:
            rec.log(
                "sweep/settling/bound_labels",
                rr.Points2D(pos, labels=labels, colors=[(200, 200, 200)], radii=rr.Radius.ui_points(0.1), show_labels=True),
                static=True,
            )
        for s_, bs in bounds.items():
            ys = [sc.to([10**sc.x0 if sc.xlog else sc.x0], [b])[0][1] for b in sorted(bs)]
            rec.log(
                f"sweep/settling/{s_}/bound",
                rr.LineStrips2D(
                    [[(0.0, y), (sc.width, y)] for y in ys], colors=[colours[s_]], radii=rr.Radius.ui_points(1.0)
                ),
                static=True,
            )

    def _ring_radius(self, centre: np.ndarray) -> float:
        """Markers sit on a ring around their pose: 0.4 of the distance to the nearest other pose, 6-60 units."""
        if len(centre) < 2:
            return 12.0
        d = np.hypot(*(centre[:, None, :] - centre[None, :, :]).transpose(2, 0, 1)) if len(centre) <= 2000 else None
        if d is None:
            return 6.0
        d[d == 0] = np.inf
        return float(np.clip(0.4 * np.min(d), 6.0, 60.0))

    def _log_current(self, records) -> None:
        """A ring around the run under the cursor, on both charts (one row per run index)."""
        ang = np.linspace(0, 2 * np.pi, 25)
        circle = np.column_stack([np.cos(ang), -np.sin(ang)])
        for ch, root in ((self.initial_chart, "sweep/initial/current"), (self.settling_chart, "sweep/settling/current")):
            if ch is None:
                continue
            idx, strips, lengths = [], [], []
            for r in records:
                spec = self.by_id.get(r["run_id"])
                if spec is None:
                    continue
                if root.startswith("sweep/initial"):
                    centres = self._pose_xy(ch, np.array([pose_of(spec)[:2]]))
                    rad = 30.0
                else:
                    mag = z0_magnitude(*pose_of(spec))
                    if mag <= 0:
                        continue
                    ys = []
                    for row in r["rows"]:
                        st = row["metrics"].get("settling_time")
                        o = outcome(row)
                        ys.append(st if o == "settled" else self._band_y(o, self.series(row["plant"], r["labels"])))
                    centres = ch.to([mag] * len(ys), ys)
                    rad = 12.0
                idx.append(int(r["index"]))
                strips += [c + rad * circle for c in centres]
                lengths.append(len(centres))
            if not idx:
                continue
            if ("current", root) not in self._styled:
                self.rec.log(
                    root, rr.LineStrips2D.from_fields(colors=[(255, 255, 255)], radii=rr.Radius.ui_points(1.5)), static=True
                )
                self._styled.add(("current", root))
            self.rec.send_columns(
                root,
                indexes=[rr.TimeColumn("run", sequence=np.asarray(idx, dtype=np.int64))],
                columns=rr.LineStrips2D.columns(strips=strips).partition(lengths),
            )

    # --- summary, blueprint --------------------------------------------------------------------
