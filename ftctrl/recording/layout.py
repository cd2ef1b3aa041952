"""The viewer layout of a run's recording (a blueprint built from what was logged).

``rec`` in these functions is the :class:`ftctrl.recording.Recorder` whose layout is built.
"""

from __future__ import annotations

import rerun.blueprint as rrb

from .style import GROUP_TITLES, MAIN_GROUPS

# The legend (top right) sits right of the run's end: the time axis runs past the end by what the
# widest legend needs in a 1600 px wide viewer (the time-series column about 925 px wide; a legend
# line about 6 px per character plus 40 px of marker and padding, as measured on its screenshots), at least LEGEND_ROOM_MIN of the
# duration, at most LEGEND_ROOM_MAX.
PLOT_PX, LEGEND_CHAR_PX, LEGEND_PAD_PX = 925.0, 6.0, 40.0
LEGEND_ROOM_MIN, LEGEND_ROOM_MAX = 0.15, 0.6


def legend_room(rec, groups: list[str]) -> float:
    """How far past the run's end (a fraction of its duration) the time axes run, so that the
    widest shown legend of ``groups`` covers neither the last second nor a failure's marker."""
    chars = max((len(n) for g in groups if rec.legend_shown(g) for n in rec.legend_entries(g)), default=0)
    f = min(0.4, (LEGEND_CHAR_PX * chars + LEGEND_PAD_PX) / PLOT_PX)  # the legend's share of the axis
    return min(LEGEND_ROOM_MAX, max(LEGEND_ROOM_MIN, f / (1.0 - f) + 0.03))


def run_blueprint(rec, ranges: dict[str, tuple[float, float]] | None = None) -> rrb.Blueprint:
    """3D view beside one time-series panel per logged group (the paper's figures stacked,
    the rest in tabs); plants overlaid in the same panels."""
    groups = rec.logged_groups() if rec.enabled else []
    ranges = ranges or {}
    main = [g for g in MAIN_GROUPS if g in groups]
    if "estimates" not in main and "memory" in groups:
        main.append("memory")
    rest = [g for g in groups if g not in main]

    # every panel spans the whole run (a failed plant's panels too), with room on the right for the
    # legend, so that it covers neither the last second nor a failure's marker
    span = rrb.TimeRange(
        start=rrb.TimeRangeBoundary.absolute(seconds=0.0),
        end=rrb.TimeRangeBoundary.absolute(seconds=rec.duration * (1.0 + legend_room(rec, groups))),
    )
    time_axis = rrb.TimeAxis(view_range=span, link=rrb.components.LinkAxis.Independent)

    def view(g):
        axis = rrb.ScalarAxis(range=ranges[g], zoom_lock=False) if g in ranges else None
        return rrb.TimeSeriesView(
            origin=f"series/{g}",
            name=panel_title(rec, g),
            axis_x=time_axis,
            axis_y=axis,
            plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop, visible=rec.legend_shown(g)),
        )

    cx, cy, half = rec.scene.box()  # looking north-east from the south-west, from above
    eye = rrb.EyeControls3D(
        position=(cx - 0.7 * half, cy - 1.8 * half, 1.5 * half), look_target=(cx, cy, 0.0), eye_up=(0.0, 0.0, 1.0)
    )
    names = ", ".join(rec.plants)
    heading = f"robot ({names}; " + ("earlier plants translucent; " if len(rec.plants) > 1 else "") + "red: a failure, named)"
    if rec.overlay:
        heading = f"{len(rec.plants)} robots, colours as in the plots (ideal-model ones translucent; red: a failure, named)"
    left = rrb.Vertical(
        rrb.Spatial3DView(origin="world", name=heading, eye_controls=eye, line_grid=rrb.LineGrid3D(visible=True, spacing=1.0)),
        rrb.Tabs(
            rrb.TextDocumentView(origin="docs/metrics", name="metrics"),
            rrb.TextDocumentView(origin="docs/scenario", name="scenario"),
            rrb.TextLogView(origin="events", name="events"),
        ),
        row_shares=[3, 2],
    )
    series = [view(g) for g in main]
    if rest:
        series.append(rrb.Tabs(*[view(g) for g in rest]))
    right = rrb.Vertical(*series) if series else rrb.TextLogView(origin="events", name="events")
    if rec.overlay and groups:  # a tab per group, one panel per column, the plants overlaid
        parents = list(dict.fromkeys(g.split("/")[0] for g in groups))
        first = (*MAIN_GROUPS, "memory")
        parents = [p for p in first if p in parents] + [p for p in parents if p not in first]
        right = rrb.Tabs(
            *[
                rrb.Vertical(*views, name=GROUP_TITLES.get(p, p), row_shares=[2.0] + [1.0] * (len(views) - 1))
                for p in parents
                for views in [[view(g) for g in groups if g.split("/")[0] == p]]
            ],
            active_tab=0,
        )
    return rrb.Blueprint(rrb.Horizontal(left, right, column_shares=[2, 3]), collapse_panels=True)

def panel_title(rec, group: str) -> str:
    if rec.overlay and "/" in group:  # one column: "states: x [m]"
        parent, col = group.split("/", 1)
        m = rec.meta_of(col)
        return f"{parent}: {m.label or col}" + (f" [{m.unit}]" if m.unit else "")
    names = rec.groups_of(group)
    units = []
    for n in names:
        m = rec.meta_of(n)
        units.append(f"{m.label or n} [{m.unit}]" if m.unit else (m.label or n))
    base = GROUP_TITLES.get(group, group)
    return f"{base}: {', '.join(units)}" if units else base
