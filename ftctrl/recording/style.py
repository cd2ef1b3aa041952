"""How recordings look: column metadata (panel, unit, legend label), panel titles, colours, y ranges.

One colour scheme for every recording: a plant (or a ladder's rung) has one colour, in the 3D
view and in the plots alike; within a panel of one plant the columns differ by hue; red
(:data:`FAILURE_COLOUR`) is kept for failures alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ColumnMeta:
    """How a time-series column is shown: its panel (``group``; ``""``: not a time series), its
    ``unit`` (``""`` when dimensionless or unknown) and its ``label`` in legends."""

    group: str
    unit: str = ""
    label: str = ""


def _m(group: str, unit: str = "", label: str = "") -> ColumnMeta:
    return ColumnMeta(group, unit, label)


COLUMN_META: dict[str, ColumnMeta] = {
    "t": _m(""),
    "x": _m("states", "m", "x"),
    "y": _m("states", "m", "y"),
    "theta": _m("states", "rad", "theta"),
    "z0": _m("chained", "m", "z0"),
    "z1": _m("chained", "m", "z1"),
    "z2": _m("chained", "", "z2"),
    "u0": _m("inputs", "m/s", "u0"),
    "u1": _m("inputs", "1/s", "u1"),
    "v": _m("velocities", "m/s", "v"),
    "omega": _m("velocities", "rad/s", "omega"),
    "v_cmd": _m("velocities", "m/s", "v_cmd"),
    "omega_cmd": _m("velocities", "rad/s", "omega_cmd"),
    "D0": _m("disturbance", "m/s", "D0"),
    "D1": _m("disturbance", "1/s", "D1"),
    "sigma": _m("sliding", "", "sigma"),
    "d0_hat": _m("estimates", "", "d0_hat"),
    "d1_hat": _m("estimates", "", "d1_hat"),
    "d2_hat": _m("estimates", "", "d2_hat"),
    "wheel_cmd_l": _m("wheels", "rad/s", "cmd left"),
    "wheel_cmd_r": _m("wheels", "rad/s", "cmd right"),
    "wheel_vel_l": _m("wheels", "rad/s", "left"),
    "wheel_vel_r": _m("wheels", "rad/s", "right"),
    "torque_l": _m("torques", "N m", "left"),
    "torque_r": _m("torques", "N m", "right"),
    "slip_lateral": _m("slip", "m/s", "lateral"),
    "slip_long_l": _m("slip", "m/s", "long. left"),
    "slip_long_r": _m("slip", "m/s", "long. right"),
    "saturated": _m("saturation", "", "at limit (1)"),
    "rate_limited": _m("saturation", "", "rate limited (1)"),
    "traction_force_ratio": _m("traction", "", "force / (mu N)"),
    "traction_torque_ratio": _m("traction", "", "torque / (mu N L/2)"),
    "wheel_pos_l": _m(""),
    "wheel_pos_r": _m(""),  # drive the wheels' spin in 3D
}
GROUP_TITLES = {
    "states": "states (paper Fig. 4)",
    "inputs": "control inputs (Fig. 5)",
    "estimates": "adaptive estimates (Fig. 6)",
    "chained": "chained state z",
    "velocities": "body velocities",
    "disturbance": "disturbances",
    "sliding": "sliding variable",
    "wheels": "wheel speeds",
    "torques": "wheel torques",
    "slip": "slip",
    "saturation": "servo saturation",
    "traction": "demanded / available traction",
    "signals": "controller signals",
    "memory": "controller memory",
    "other": "other columns",
}
MAIN_GROUPS = ("states", "inputs", "estimates")  # the paper's figures, stacked; the rest in tabs
PLANT_COLOURS = {"ideal": (70, 130, 220), "mujoco": (235, 120, 30)}
# one hue per column of a group (x, y, theta: blue, green, red ...); plants differ in width and lightness
SIGNAL_COLOURS = (
    (80, 150, 255),
    (60, 200, 90),
    (240, 80, 80),
    (190, 120, 255),
    (250, 190, 40),
    (40, 210, 220),
    (250, 120, 200),
    (170, 170, 170),
)
OTHER_PLANT_COLOURS = ((60, 170, 90), (200, 60, 160), (130, 90, 200), (40, 170, 190), (190, 160, 30))
# more than two plants (a ladder's rungs): one colour per plant, in order (qualitative, distinct)
OVERLAY_COLOURS = (
    (31, 119, 180),
    (23, 190, 207),
    (44, 160, 44),
    (148, 103, 189),
    (255, 127, 14),
    (120, 120, 255),
    (140, 86, 75),
    (227, 119, 194),
    (188, 189, 34),
    (235, 235, 235),
    (255, 187, 120),
    (152, 223, 138),
    (174, 199, 232),
    (197, 176, 213),
)
FAILURE_COLOUR = (230, 40, 40)
# a failure's marker in the plots: red, in a shape (and shade) of its own per failed plant
FAILURE_MARKERS = ("cross", "asterisk", "plus", "diamond", "square", "up", "down", "circle")
FAILURE_SHADES = ((230, 40, 40), (255, 110, 110), (170, 20, 20), (255, 160, 150))
ORIGIN_COLOUR = (230, 230, 230)
REFERENCE_COLOUR = (150, 150, 150)  # reference lines (traction at 1)
T1_COLOUR = (235, 235, 235)  # the T1 switch marker: neutral, apart from every plant's hues (a violet one read as u1 ideal)
OUTCOMES = ("settled", "not settled", "failed")  # of a sweep's runs
STATUS_COLOURS = {"settled": (40, 170, 70), "not settled": (240, 170, 30), "failed": FAILURE_COLOUR}


def nice_range(lo: float, hi: float, headroom: float = 0.0) -> tuple[float, float]:
    """``[lo, hi]`` padded by 5 % below and ``headroom`` (a fraction of the span) above."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return -1.0, 1.0
    span = hi - lo
    if span <= 1e-12 * max(1.0, abs(hi)):
        span = max(abs(hi), 1.0) * 0.2
        lo, hi = lo - span / 2, hi + span / 2
    return lo - 0.05 * span, hi + (0.05 + headroom) * span


def mix(c, towards=(255, 255, 255), f: float = 0.5) -> list[int]:
    return [int(round(a + (b - a) * f)) for a, b in zip(c, towards)]


RED_HUE_GAP = 35.0  # [deg]: a column's shade keeps this far in hue from the failure red


def shades(colour, n: int) -> list[list[int]]:
    """``n`` colours for one plant's columns in one panel: the plant's colour itself first (as in
    the 3D view), then neighbouring hues (up to 35 degrees away, never towards red: red is for
    failures) and lighter or darker ones, all distinct and all clear of the viewer's dark
    background, so that x, y and theta of one plant tell apart while the plant keeps its hue
    family (blue: blue, violet, cyan; orange: orange, gold, brown, peach)."""
    import colorsys

    h, light, sat = colorsys.rgb_to_hls(*(c / 255.0 for c in colour))
    h *= 360.0

    def near_red(x: float) -> bool:
        return min(x % 360.0, 360.0 - x % 360.0) < RED_HUE_GAP

    def hue_gap(a: float, b: float) -> float:
        return abs((a - b + 180.0) % 360.0 - 180.0)

    steps = ((0.0, 0.0), (32.0, 0.1), (-35.0, 0.05), (0.0, 0.25), (0.0, -0.17), (16.0, 0.33))
    spare = (-0.17, 0.33, -0.09, 0.17, 0.25, -0.25)  # lightness steps where a hue step is ruled out
    used: list[tuple[float, float]] = []
    out = []
    for j in range(n):
        dh, dl = steps[j % len(steps)]
        hue = h + dh if not near_red(h + dh) else h - dh
        if dh and (near_red(hue) or any(hue_gap(hue, u) < 15.0 for u, _ in used)):
            hue, dl = h, None
        if dl is None or any(hue_gap(hue, u) < 15.0 and abs(light + dl - v) < 0.05 for u, v in used):
            free = [x for x in spare if not any(hue_gap(h, u) < 15.0 and abs(light + x - v) < 0.05 for u, v in used)]
            hue, dl = h, free[0] if free else 0.1 * (j - len(steps))
        used.append((hue, light + dl))
        rgb = [int(round(255 * c)) for c in colorsys.hls_to_rgb((hue % 360.0) / 360.0, min(0.86, max(0.36, light + dl)), sat)]
        away = 1.0 if (hue % 360.0) < 180.0 else -1.0
        for turn in (12.0, 24.0):  # a dark orange reads as red: turned further from red (a brown-olive)
            if j and math.dist(rgb, FAILURE_COLOUR) < 90.0:
                lum = min(0.86, max(0.36, light + dl))
                rgb = [int(round(255 * c)) for c in colorsys.hls_to_rgb(((hue + away * turn) % 360.0) / 360.0, lum, sat)]
        out.append(list(colour) if j == 0 else rgb)
    return out


def fit_tables(markdown: str, max_cols: int = 7) -> str:
    """``markdown`` with every table wider than ``max_cols`` cells split into tables of at most
    ``max_cols`` cells, each repeating the first column (the row's name), so that a viewer panel
    shows all columns without scrolling sideways."""
    import re

    cell = re.compile(r"(?<!\\)\|")
    lines, out, i = markdown.split("\n"), [], 0
    while i < len(lines):
        if not lines[i].startswith("|"):
            out.append(lines[i])
            i += 1
            continue
        j = i
        while j < len(lines) and lines[j].startswith("|"):
            j += 1
        rows = [[c.strip() for c in cell.split(line.strip())[1:-1]] for line in lines[i:j]]
        n = len(rows[0])
        if n <= max_cols or len(rows) < 2:
            out += lines[i:j]
        else:
            parts = -(-(n - 1) // (max_cols - 1))  # as few tables as fit, of even widths
            per = -(-(n - 1) // parts)
            for k, start in enumerate(range(1, n, per)):
                cols = [0, *range(start, min(n, start + per))]
                if k:
                    out.append("")
                out += ["| " + " | ".join(r[c] for c in cols) + " |" if r is not rows[1] else
                        "|" + "|".join("---" for _ in cols) + "|" for r in rows]
        i = j
    return "\n".join(out)


def plant_colour(plants: list[str], plant: str) -> tuple[int, int, int]:
    if plant in PLANT_COLOURS:
        return PLANT_COLOURS[plant]
    others = [p for p in plants if p not in PLANT_COLOURS]
    i = others.index(plant) if plant in others else len(others)
    return OTHER_PLANT_COLOURS[i % len(OTHER_PLANT_COLOURS)]


def yaml_text(data) -> str:
    import yaml

    return yaml.dump(data, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), sort_keys=False)

