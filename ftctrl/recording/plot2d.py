"""A 2D chart drawn with rerun's primitives (frame, grid, ticks, axis labels), and the small
helpers the sweep's recording shares: number formats, a run's outcome, its initial pose.
"""

from __future__ import annotations

import math

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

INK = (200, 200, 200)
CANVAS = 1000.0  # chart size in scene units


class Chart:
    """A 2D chart drawn with rerun primitives: data (x, y) -> scene (X, -Y), so that y grows
    upwards in rerun's 2D view, whose y axis points down. ``xlog``: log10 x axis."""

    def __init__(self, x: tuple[float, float], y: tuple[float, float], width: float, height: float, xlog: bool = False):
        self.xlog = xlog
        self.x0, self.x1 = (math.log10(x[0]), math.log10(x[1])) if xlog else x
        self.y0, self.y1 = y
        self.width, self.height = width, height

    def to(self, x, y) -> np.ndarray:
        """Scene coordinates (n, 2) of data points."""
        x = np.log10(np.asarray(x, dtype=float)) if self.xlog else np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        sx = (x - self.x0) / (self.x1 - self.x0) * self.width
        sy = (y - self.y0) / (self.y1 - self.y0) * self.height
        return np.column_stack([sx, -sy])

    def bounds(self, left: float = 150.0) -> rrb.VisualBounds2D:
        return rrb.VisualBounds2D(x_range=[-left, self.width + 260.0], y_range=[-self.height - 140.0, 130.0])

    def furniture(self, rec, root: str, xlabel: str, ylabel: str, yticks=None, title: str = "") -> None:
        """Frame, grid, tick labels and axis labels under ``root/axes`` (static)."""
        W, H = self.width, self.height
        frame = [[(0, 0), (W, 0), (W, -H), (0, -H), (0, 0)]]
        xt = decade_ticks(self.x0, self.x1) if self.xlog else nice_ticks(self.x0, self.x1)
        yt = yticks if yticks is not None else nice_ticks(self.y0, self.y1)
        grid, pos, labels = [], [], []
        for v in xt:
            p = self.to([10**v if self.xlog else v], [self.y0])[0]
            grid.append([(p[0], 0), (p[0], -H)])
            pos.append((p[0], 18.0))
            labels.append(num(10**v) if self.xlog else num(v))
        for v in yt:
            p = self.to([10**self.x0 if self.xlog else self.x0], [v])[0]
            grid.append([(0, p[1]), (W, p[1])])
            pos.append((-45.0, p[1] - 8.0))
            labels.append(num(v))
        # axis labels clear of the tick labels: x below them, y above the frame's top-left corner
        pos += [(W / 2, 80.0), (60.0, -H - 90.0)] + ([(W / 2, -H - 120.0)] if title else [])
        labels += [xlabel, ylabel] + ([title] if title else [])
        rec.log(f"{root}/axes/grid", rr.LineStrips2D(grid, colors=[(70, 70, 70)], radii=rr.Radius.ui_points(0.5)), static=True)
        rec.log(f"{root}/axes/frame", rr.LineStrips2D(frame, colors=[INK], radii=rr.Radius.ui_points(1.0)), static=True)
        rec.log(
            f"{root}/axes/labels",
            rr.Points2D(pos, labels=labels, colors=[INK], radii=rr.Radius.ui_points(0.1), show_labels=True),
            static=True,
        )


def nice_ticks(lo: float, hi: float, n: int = 5) -> list[float]:
    """About ``n`` round tick values (1, 2, 5 x 10^k) within [lo, hi]."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return [lo] if math.isfinite(lo) else []
    raw = (hi - lo) / n
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 5, 10) if m * mag >= raw)
    first = math.ceil(lo / step - 1e-9) * step
    out, v = [], first
    while v <= hi + 1e-9 * step:
        out.append(round(v, 12))
        v += step
    return out


def decade_ticks(lo: float, hi: float) -> list[float]:
    """The integer exponents within [lo, hi] (log10 units)."""
    return [float(k) for k in range(math.ceil(lo - 1e-9), math.floor(hi + 1e-9) + 1)]


def num(v: float) -> str:
    if v == 0:
        return "0"
    if abs(v) >= 1e4 or abs(v) < 1e-3:
        return f"{v:.0e}"
    return f"{v:.4g}"


def fmt_value(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def finite(v) -> float:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


def outcome(row: dict) -> str:
    """``settled`` (within the tolerance by the end), ``not settled`` or ``failed``."""
    if row["status"] != "ok":
        return "failed"
    return "settled" if row["metrics"].get("settling_time") is not None else "not settled"


def z0_magnitude(x0: float, y0: float, th0: float) -> float:
    """|z(0)| of the chained state (8): |(x0, y0, tan theta0)|."""
    return math.sqrt(x0 * x0 + y0 * y0 + math.tan(th0) ** 2)


def pose_of(spec) -> tuple[float, float, float]:
    ini = (spec.plain.get("initial") if spec is not None else None) or {}
    return tuple(float(ini.get(k, 0.0)) for k in ("x", "y", "theta"))


def pose_key(p) -> tuple[float, float, float]:
    return tuple(round(v, 9) for v in p)
