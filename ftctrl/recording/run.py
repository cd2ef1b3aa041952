"""The recording of one run (``ftctrl run``, ``ftctrl gap``): the robots in 3D, the time series,
the T1 switch, failures and documents.

Entity paths (one ``sim_time`` timeline, seconds; ``<plant>`` is any plant or series name:
``ideal``, ``mujoco``, a rung of a ladder); the 3D scene's are in :mod:`ftctrl.recording.scene`:

- ``world/target``: the origin;
- ``series/<group>/<plant>``: the plant's columns of one group as one multi-series Scalars entity
  (send_columns), one named, coloured series per column; the group, unit and label of a column
  come from :data:`~ftctrl.recording.style.COLUMN_META`, a controller's ``signal_names`` /
  ``memory_names`` fall back to the groups ``signals`` / ``memory``, any other column to
  ``other``; with more than two plants one entity per column, ``series/<group>/<column>/<plant>``
  (a panel per column, the plants overlaid in their colours);
- ``series/inputs/T1``: the T1 switch (SeriesPoints); ``series/<group>/failure/<plant>``: where a
  failed plant's series stop (SeriesPoints);
- ``events``: text log (the T1 switch, failures); ``docs/scenario``, ``docs/metrics``: text.

The blueprint (:mod:`ftctrl.recording.layout`) is built from what was logged, sent when the run
ends (and, live, whenever a new group appears).

Rows are logged at up to ``max_rate`` Hz of simulated time (1 kHz by default: every row when
control_dt >= 1 ms, every k-th row otherwise) and sent in large columns: a saved file gets each
plant's rows once, when its run ends (the loop hands them over in one block); a live sink every
:data:`FLUSH_ROWS` rows or :data:`FLUSH_WALL_S` of wall time.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from . import layout
from .scene import RobotScene, RobotShape
from .sinks import Sink
from .style import (
    COLUMN_META,
    FAILURE_COLOUR,
    FAILURE_MARKERS,
    FAILURE_SHADES,
    ORIGIN_COLOUR,
    OVERLAY_COLOURS,
    REFERENCE_COLOUR,
    T1_COLOUR,
    ColumnMeta,
    fit_tables,
    nice_range,
    plant_colour,
    shades,
    yaml_text,
)

FLUSH_ROWS = 5_000  # live sinks: logged rows buffered per plant before they are sent (rerun encodes them meanwhile)
FLUSH_ROWS_SAVE = 200_000  # a saved file: rows go out when the plant's run ends (fewer, larger columns; fewer calls)
FLUSH_WALL_S = 0.5  # live sinks: send at least this often [s of wall time]
METRICS_COLUMNS = 6  # the metrics document's tables: at most this many columns each (the first repeated)


class _Ranges:
    """The values logged for one entity (kept until the end, to set y ranges that can leave out
    a failure's last spike)."""

    def __init__(self):
        self.t: list[np.ndarray] = []
        self.v: list[np.ndarray] = []

    def add(self, t: np.ndarray, values: np.ndarray) -> None:
        self.t.append(t)
        self.v.append(values)

    def span(self, t_stop: float | None = None) -> tuple[float, float]:
        """(min, max) of the finite values logged before ``t_stop`` (all when None); (inf, -inf) if none."""
        lo, hi = math.inf, -math.inf
        for t, v in zip(self.t, self.v):
            if t_stop is not None:
                v = v[: int(np.searchsorted(t, t_stop))]
            if v.size:
                a, b = np.fmin.reduce(v, axis=None), np.fmax.reduce(v, axis=None)  # NaN ignored, no warning
                if np.isfinite(a):
                    lo, hi = min(lo, float(a)), max(hi, float(b))
        return lo, hi


class Recorder(Sink):
    """One rerun recording for one ``ftctrl run``: :meth:`observer` per plant, then :meth:`finish`
    (and :meth:`wait`, which keeps a ``serve`` sink serving until interrupted).

    Args:
        mode: see the module docstring. out_dir: where ``spawn`` falls back to saving.
        scn: the resolved scenario (logged as a document). plants: the plant (or series) names, in
            the order they run; all but the last are drawn as translucent ghosts. max_rate:
            logging rate limit [Hz of sim time]. announce: where one-line notices go (stderr by
            default). controller: the controller (its ``signal_names``, ``memory_names`` and, if
            it has them, ``input_names`` and ``column_meta``); built from ``scn`` when omitted.
        meta: extra :class:`ColumnMeta` by column name, over :data:`COLUMN_META`.
        kinds: the plant each name runs on (e.g. a ladder's rung -> ``"ideal"`` / ``"mujoco"``):
            with more than two names (a ladder), the ideal ones are the translucent ghosts.

    With more than two plants (:attr:`overlay`: a ladder's rungs) every plant has a colour of its
    own (:data:`OVERLAY_COLOURS`, robot, path and series alike), each robot is labelled with its
    name, and the time series get one panel per column (``series/<group>/<column>/<plant>``), the
    plants overlaid in it, a tab per group.
    """

    def __init__(
        self,
        mode: str,
        out_dir: Path,
        scn,
        plants: list[str],
        max_rate: float = 1000.0,
        announce=None,
        controller=None,
        meta: dict[str, ColumnMeta] | None = None,
        kinds: dict[str, str] | None = None,
    ):
        self._mode(mode, announce)
        self.plants = list(plants)
        self.kinds = dict(kinds or {})
        self.overlay = len(self.plants) > 2
        self.stride = max(1, int(round((1.0 / max_rate) / scn.control_dt))) if max_rate > 0 else 1
        self.T1 = getattr(scn.controller.gains, "T1", None)
        self.duration = float(scn.duration)
        self.meta = dict(COLUMN_META)
        if self.enabled:  # off: the controller is not built for its column names
            self.meta.update(_controller_meta(scn, controller))
        self.meta.update(meta or {})
        self.scene = RobotScene(self, None, (float(scn.initial.x), float(scn.initial.y)), self.duration)
        self._row0 = {p: 0 for p in plants}
        self._buf: dict[str, list[dict]] = {p: [] for p in plants}
        self._buf_rows = {p: 0 for p in plants}
        self._buf_since: dict[str, float] = {}
        for p in plants:
            self.scene.add(p)
        self._groups: dict[tuple[str, str], tuple[str, ...]] = {}  # (group, plant) -> column names, fixed at first sight
        self._legend: dict[str, list[str]] = {}  # group -> its series' names in the legend
        self._ranges: dict[tuple[str, str], _Ranges] = {}
        self._last: dict[tuple[str, str], tuple[float, np.ndarray]] = {}  # last row of each series (t, values)
        self._failures: dict[str, object] = {}
        self._t1_logged = False
        self._blueprint_key = None
        self._current: str | None = None
        if not self.enabled:
            return
        rid = f"{scn.name}-{scn.hash()}"
        if self.overlay:  # a ladder of the same scenario: a recording of its own (the viewer merges equal ids)
            import hashlib

            rid += "-" + hashlib.sha1(",".join(self.plants).encode()).hexdigest()[:8]
        self._open(rid, out_dir, "recording.rrd", self.blueprint)
        self.scene.rec = self.rec
        self._static(scn)

    @property
    def shape(self) -> RobotShape:
        return self.scene.shape

    def set_shape(self, shape: RobotShape) -> None:
        self.scene.shape = shape

    def observers(self, plants) -> dict:
        """{plant: observer} for :func:`ftctrl.runner.run`; empty when nothing is recorded."""
        return {p: self.observer(p) for p in plants} if self.enabled else {}

    # --- static content ------------------------------------------------------------------------
    def _static(self, scn):
        from ..config import to_plain  # local: keep the module's imports light

        rec = self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        if self.live:  # a file gets its floor at the end, when the paths are known
            self.scene.floor()
        rec.log("world/target", rr.Points3D([[0, 0, 0.01]], radii=[0.04], colors=[ORIGIN_COLOUR], labels=["origin"]), static=True)
        rec.set_time("sim_time", duration=0.0)
        what = f"{scn.name}: {scn.controller.name} on {', '.join(self.plants)}, {scn.duration:g} s"
        rec.log("events", rr.TextLog(what, level=rr.TextLogLevel.INFO))  # every event has a level of its own
        text = "```yaml\n" + yaml_text(to_plain(scn)) + "```\n"
        rec.log("docs/scenario", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)

    def colour(self, plant: str) -> tuple[int, int, int]:
        """The plant's colour (robot, path; its series too in :attr:`overlay` mode)."""
        if not self.overlay:
            return plant_colour(self.plants, plant)
        i = self.plants.index(plant) if plant in self.plants else len(self.plants)
        return OVERLAY_COLOURS[i % len(OVERLAY_COLOURS)]

    def ghost(self, plant: str) -> bool:
        """Drawn translucent: with several plants all but the last; in :attr:`overlay` mode the
        plants that run on the ideal model (:attr:`kinds`)."""
        if self.overlay:
            return self.kinds.get(plant, plant) == "ideal"
        return len(self.plants) > 1 and plant != self.plants[-1]

    def _style_group(self, group: str, plant: str, names: tuple[str, ...]) -> None:
        """The plant's colour (as in the 3D view), a shade of it per column; the plants that run
        first (ghosts) thinner. In :attr:`overlay` mode (one column per panel): the plant's colour,
        ghosts thinner."""
        if self.overlay:
            self.rec.log(
                f"series/{group}/{plant}",
                rr.SeriesLines(
                    colors=[self.colour(plant)], names=[plant], widths=[1.3 if self.ghost(plant) else 2.0]
                ),
                static=True,
            )
            self._legend.setdefault(group, []).append(plant)
            return
        width = 1.3 if self.ghost(plant) else 2.0
        colours, labels = shades(self.colour(plant), len(names)), []
        for n in names:  # no unit: the panel's title gives it (a narrower legend, less room past the end)
            labels.append(f"{self.meta_of(n).label or n} {plant}")
        self._legend.setdefault(group, []).extend(labels)
        self.rec.log(
            f"series/{group}/{plant}", rr.SeriesLines(colors=colours, names=labels, widths=[width] * len(names)), static=True
        )

    def meta_of(self, name: str) -> ColumnMeta:
        m = self.meta.get(name)
        if m is None:
            return ColumnMeta("other", "", name)
        return m if m.label else ColumnMeta(m.group, m.unit, name)

    # --- streaming -----------------------------------------------------------------------------
    def observer(self, plant: str):
        """A callable for :func:`ftctrl.loop.simulate`'s ``observer``: buffers each block of rows
        (decimated to ``max_rate``) and sends them in large columns."""
        if plant not in self._buf:  # a plant the constructor was not told about: draw it too
            self.plants.append(plant)
            self._row0[plant], self._buf[plant], self._buf_rows[plant] = 0, [], 0
            self.scene.add(plant)

        def observe(cols: dict) -> None:
            if self.enabled:
                self._take(plant, cols)

        observe.chunk = 10_000 if self.live else 0  # type: ignore[attr-defined]  # a file: every row at the end, in one call
        return observe

    def _take(self, plant: str, cols: dict) -> None:
        n = len(cols["t"])
        if n == 0:
            return
        if self._current is not None and self._current != plant:
            self._flush(self._current)  # plants run one after the other
        self._current = plant
        first = self._row0[plant]
        self._row0[plant] = first + n
        offset = (-first) % self.stride  # rows first + i with (first + i) % stride == 0
        if offset >= n:
            return
        sl = slice(offset, None, self.stride)
        self._buf[plant].append({k: np.ascontiguousarray(np.asarray(v)[sl]) for k, v in cols.items()})
        self._buf_rows[plant] += len(range(offset, n, self.stride))
        now = time.monotonic()
        since = self._buf_since.setdefault(plant, now)
        if self._buf_rows[plant] >= (FLUSH_ROWS if self.live else FLUSH_ROWS_SAVE) or (self.live and now - since >= FLUSH_WALL_S):
            self._flush(plant)

    def _flush(self, plant: str) -> None:
        blocks = self._buf.get(plant)
        if not blocks:
            return
        self._buf[plant], self._buf_rows[plant] = [], 0
        self._buf_since.pop(plant, None)
        names = list(blocks[0])
        cols = {k: np.concatenate([b[k] for b in blocks]) if len(blocks) > 1 else blocks[0][k] for k in names}
        new_group = self._log_series(plant, cols)
        self.scene.log_robot(plant, cols)
        self.scene.log_path(plant, cols)
        self._log_t1(cols["t"])
        if self.live and new_group:
            self._send_blueprint()

    def _log_series(self, plant: str, cols: dict) -> bool:
        rec = self.rec
        t = np.asarray(cols["t"], dtype=float)
        times = [rr.TimeColumn("sim_time", duration=t)]
        by_group: dict[str, list[str]] = {}
        for name in cols:
            g = self.meta_of(name).group
            if g:
                by_group.setdefault(f"{g}/{name}" if self.overlay else g, []).append(name)
        new = False
        for group, names in by_group.items():
            key = (group, plant)
            if key not in self._groups:
                self._groups[key] = tuple(names)
                self._ranges[key] = _Ranges()
                self._style_group(group, plant, self._groups[key])
                new = True
            fixed = self._groups[key]
            values = np.column_stack([np.asarray(cols[n], dtype=float) if n in cols else np.full(t.size, np.nan) for n in fixed])
            rec.send_columns(
                f"series/{group}/{plant}",
                indexes=times,
                columns=rr.Scalars.columns(scalars=values if values.shape[1] > 1 else values[:, 0]),
            )
            self._ranges[key].add(t, values)
            self._last[key] = (float(t[-1]), values[-1])
        return new

    def _log_t1(self, t: np.ndarray) -> None:
        if self.T1 is None or self._t1_logged or not (t[0] <= self.T1 <= t[-1] + 1e-12):
            return
        rec = self.rec
        rec.set_time("sim_time", duration=float(self.T1))
        rec.log("events", rr.TextLog(f"T1 = {self.T1:g} s: switching strategy (40)-(41) engages", level=rr.TextLogLevel.INFO))
        # overlay mode: in every input's panel (series/inputs/<column>/T1)
        panels = [g for g in dict.fromkeys(g for g, _ in self._groups) if g.startswith("inputs/")] if self.overlay else ["inputs"]
        for g in panels:
            rec.log(f"series/{g}/T1", rr.Scalars(0.0))
            rec.log(
                f"series/{g}/T1",
                rr.SeriesPoints(markers="diamond", marker_sizes=8.0, names="T1 switch", colors=[T1_COLOUR]),
                static=True,
            )
        self._t1_logged = True

    def failure(self, plant: str, failure) -> None:
        """Note that ``plant`` failed (:class:`ftctrl.plants.base.Failure`): an event now, and
        markers where its series stop (drawn by :meth:`finish`, which knows the y ranges)."""
        if not self.enabled or failure is None:
            return
        self._flush(plant)
        self.scene.log_path(plant, None)
        self._failures[plant] = failure
        rec = self.rec
        rec.set_time("sim_time", duration=float(failure.t))
        text = f"[{plant}] FAILED at t = {failure.t:.4g} s: {failure.reason}"
        rec.log("events", rr.TextLog(text, level=rr.TextLogLevel.ERROR))
        k = list(self._failures).index(plant)
        self.scene.failure(plant, failure.t, self.failure_name(plant), FAILURE_COLOUR, k)

    def failure_name(self, plant: str) -> str:
        """How a failure is named wherever it is marked: ``"<plant> failed at <t> s"``."""
        return f"{plant} failed at {float(self._failures[plant].t):.3g} s"

    def group_ranges(self) -> dict[str, tuple[float, float]]:
        """The y range of each logged group: every plant's values, except the last 2 % (at least
        50 ms) before a failure when those would more than double the range (a blow-up)."""
        out: dict[str, tuple[float, float]] = {}
        for group in dict.fromkeys(g for g, _ in self._groups):
            los, his, full_lo, full_hi = [], [], [], []
            for (g, plant), rng in self._ranges.items():
                if g != group:
                    continue
                lo, hi = rng.span()
                full_lo.append(lo)
                full_hi.append(hi)
                fl = self._failures.get(plant)
                if fl is not None:
                    clo, chi = rng.span(float(fl.t) - max(0.05, 0.02 * float(fl.t)))
                    if math.isfinite(clo) and (hi - lo) > 2.0 * (chi - clo):
                        lo, hi = clo, chi
                los.append(lo)
                his.append(hi)
            lo, hi = min(los, default=math.inf), max(his, default=-math.inf)
            if group.split("/")[0] == "traction" and math.isfinite(hi):  # the reference line at 1 on the panel
                lo, hi = min(lo, 0.0), max(hi, 1.0)
            if math.isfinite(lo) and math.isfinite(hi):  # no headroom: the legend sits right of the run's end
                out[group] = nice_range(lo, hi)
        return out

    def legend_entries(self, group: str) -> list[str]:
        """The names in ``group``'s legend: its series, the failures, the T1 switch, the traction limit."""
        parent = group.split("/")[0]
        out = list(self._legend.get(group, ()))
        out += [self.failure_name(p) for p in self._failures]
        out += ["T1 switch"] if parent == "inputs" and self._t1_logged else []
        return out + (["limit (1)"] if parent == "traction" else [])

    def legend_shown(self, group: str) -> bool:
        """Every panel has a legend; in :attr:`overlay` mode only the first panel of a tab (the
        plants' colours are the same in all of them)."""
        if not self.overlay:
            return True
        parent = group.split("/")[0]
        return next((g for g in self.logged_groups() if g.split("/")[0] == parent), group) == group

    def groups_of(self, group: str) -> tuple[str, ...]:
        for (g, _), names in self._groups.items():
            if g == group:
                return names
        return ()

    def logged_groups(self) -> list[str]:
        """Groups with at least one finite value logged, in the order they first appeared."""
        out = []
        for (g, _), rng in self._ranges.items():
            if g not in out and math.isfinite(rng.span()[0]):
                out.append(g)
        return out

    def _failure_markers(self, ranges) -> None:
        """Where each failed plant's series stop, in every panel: a red marker of a shape (and
        shade) of its own per failure, named after its plant (:meth:`failure_name`)."""
        rec = self.rec
        for k, plant in enumerate(self._failures):
            style = rr.SeriesPoints(
                markers=FAILURE_MARKERS[k % len(FAILURE_MARKERS)],
                marker_sizes=10.0,
                colors=[FAILURE_SHADES[k % len(FAILURE_SHADES)]],
                names=self.failure_name(plant),
            )
            for (group, p), (t_last, values) in self._last.items():
                if p != plant or group not in ranges:
                    continue
                finite = values[np.isfinite(values)]
                lo, hi = ranges[group]
                inset = 0.04 * (hi - lo)  # a marker at the panel's edge would be half cut off
                y = float(np.clip(finite[0], lo + inset, hi - inset)) if finite.size else (lo + hi) / 2
                ent = f"series/{group}/failure/{plant}"
                rec.log(ent, style, static=True)
                rec.set_time("sim_time", duration=t_last)
                rec.log(ent, rr.Scalars(y))

    def _traction_reference(self) -> None:
        """A line at 1 in every traction panel: above it the wheels cannot carry the demand."""
        for g in self.logged_groups():
            if g.split("/")[0] != "traction":
                continue
            ent = f"series/{g}/limit"
            self.rec.log(ent, rr.SeriesLines(colors=[REFERENCE_COLOUR], names=["limit (1)"], widths=[1.0]), static=True)
            self.rec.send_columns(
                ent,
                indexes=[rr.TimeColumn("sim_time", duration=[0.0, self.duration])],
                columns=rr.Scalars.columns(scalars=[1.0, 1.0]),
            )

    # --- blueprint -----------------------------------------------------------------------------
    def _send_blueprint(self, ranges=None) -> None:
        key = (tuple(self.logged_groups()), tuple(sorted((ranges or {}).items())))
        if key == self._blueprint_key:
            return
        self._blueprint_key = key
        self.rec.send_blueprint(self.blueprint(ranges), make_active=True, make_default=True)

    def blueprint(self, ranges: dict[str, tuple[float, float]] | None = None) -> rrb.Blueprint:
        """The viewer layout (:func:`ftctrl.recording.layout.run_blueprint`)."""
        return layout.run_blueprint(self, ranges)

    def finish(self, metrics_markdown: str, failures: dict | None = None) -> None:
        """Note ``failures`` ({plant: Failure or None}, see :meth:`failure`), send what is
        buffered, the metrics document, the failure markers and the blueprint; close a saved
        file. A ``serve`` sink keeps serving: see :meth:`wait`."""
        if not self.enabled:
            return
        for plant, fl in (failures or {}).items():
            self.failure(plant, fl)
        for plant in self.plants:
            self._flush(plant)
            self.scene.log_path(plant, None)
        text = fit_tables(metrics_markdown, max_cols=METRICS_COLUMNS)
        self.rec.log("docs/metrics", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
        self._traction_reference()
        self.scene.floor()
        self.scene.relabel()
        ranges = self.group_ranges()
        self._failure_markers(ranges)
        self._send_blueprint(ranges)
        self.close()


def _controller_meta(scn, controller) -> dict[str, ColumnMeta]:
    """Groups for the controller's own columns that :data:`COLUMN_META` does not know: its
    ``column_meta`` if it has one, else ``memory`` / ``signals`` / ``inputs`` by where it
    declares them."""
    if controller is None:
        try:
            controller = scn.controller.build()
        except Exception:  # a recording must not fail a run; unknown columns go to "other"
            return {}
    out: dict[str, ColumnMeta] = {}
    for attr, group in (("input_names", "inputs"), ("signal_names", "signals"), ("memory_names", "memory")):
        for n in getattr(controller, attr, ()) or ():
            if n not in COLUMN_META:
                out[n] = ColumnMeta(group, "", n)
    for n, m in (getattr(controller, "column_meta", None) or {}).items():
        out[n] = m if isinstance(m, ColumnMeta) else ColumnMeta(*m)
    return out
