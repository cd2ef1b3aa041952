"""The 3D scene of a run: the robots (chassis, spinning wheels), their paths so far, the floor,
and where a failed run stopped.

Entity paths (``<plant>``: a plant or a ladder's rung): ``world/<plant>/robot`` (Transform3D:
translation x, y, wheel radius; yaw) with ``.../chassis`` (Boxes3D), ``.../wheel_l`` and
``.../wheel_r`` (Transform3D spinning about the axle; ``.../geom`` Cylinders3D, ``.../spoke``
Boxes3D), at up to :data:`ROBOT_HZ` of simulated time; ``world/<plant>/path`` (LineStrips3D: the
path so far, a snapshot every 0.2 s of simulated time, every 1 s at most; longer runs: 60
snapshots); ``world/<plant>/failure`` (Points3D where a failed run stopped); ``world/floor``.
"""

from __future__ import annotations

import math

import numpy as np
import rerun as rr

from .style import mix

PATH_HZ = 25.0  # path points per second of simulated time
PATH_POINTS = 1000  # at most this many points per path snapshot
ROBOT_HZ = 100.0  # robot and wheel poses per second of simulated time (the series keep max_rate)


class RobotShape:
    """Dimensions used to draw the robot [m] (from the physics model when there is one)."""

    def __init__(self, radius=0.08, track=0.44, chassis_center=(-0.15, 0.0, 0.04), chassis_half=(0.30, 0.225, 0.09),
                 wheel_width=0.04):
        self.radius, self.track, self.wheel_width = radius, track, wheel_width
        self.chassis_center, self.chassis_half = chassis_center, chassis_half


class RobotScene:
    """The robots of one recording (``rec``), drawn for ``owner`` (a :class:`ftctrl.recording.Recorder`:
    its ``plants``, ``colour(plant)``, ``ghost(plant)`` and ``overlay``)."""

    def __init__(self, owner, rec, initial: tuple[float, float], duration: float):
        self.r = owner
        self.rec = rec
        self.initial = initial
        self.shape = RobotShape()
        self._styled: set = set()
        self._pose: dict[str, tuple[float, float, float, float]] = {}  # plant -> last (t, x, y, theta)
        self._wheel: dict[tuple[str, str], float] = {}
        self._robot_k: dict[str, int] = {}
        self._path: dict[str, list[np.ndarray]] = {}  # (n, 3): t, x, y
        self._path_next: dict[str, float] = {}
        self._path_every = min(1.0, max(0.2, duration / 60.0))

    def add(self, plant: str) -> None:
        self._path.setdefault(plant, [])
        self._path_next.setdefault(plant, 0.0)

    def pose(self, plant: str) -> tuple[float, float, float, float] | None:
        """The plant's last logged (t, x, y, theta), None before its first row."""
        return self._pose.get(plant)

    def box(self) -> tuple[float, float, float]:
        """Centre (x, y) and half size [m] of where the robots are (the origin, the start, the
        paths so far), at least 1 m. A path that strays more than twice as far from the origin as
        the median path (a rung drifting on odometry) is left out, so that it cannot shrink the
        other robots to a few pixels."""
        paths = [a[0][:, 1:3] for a in self._path.values() if a]
        paths = [p[np.isfinite(p).all(axis=1)] for p in paths]
        paths = [p for p in paths if p.size]
        if len(paths) > 2:
            reach = np.array([float(np.max(np.hypot(p[:, 0], p[:, 1]))) for p in paths])
            limit = 2.0 * max(float(np.median(reach)), 0.5)
            paths = [p for p, r in zip(paths, reach) if r <= limit]
        xy = np.concatenate([np.array([[0.0, 0.0], self.initial]), *paths])
        xy = xy[np.isfinite(xy).all(axis=1)]
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        c = (lo + hi) / 2
        return float(c[0]), float(c[1]), max(1.0, 0.5 * float(np.max(hi - lo)) + 0.4)

    def lift(self) -> float:
        """Height [m] of a robot's label (and of a failure's marker) above the ground: a label is
        drawn at a fixed size in pixels, just below its point, so the point goes higher the farther
        the default eye stands (about a third of the view's half size) to keep the text clear of
        the chassis as that eye sees it."""
        return 0.3 + 0.3 * self.box()[2]

    def floor(self) -> None:
        """A dark floor under what the robots covered (logged again at the end)."""
        cx, cy, half = self.box()
        self.rec.log(
            "world/floor",
            rr.Boxes3D(
                centers=[[round(cx), round(cy), -0.02]],
                half_sizes=[[math.ceil(half + 1.0), math.ceil(half + 1.0), 0.01]],
                colors=[[45, 45, 45, 255]],
                fill_mode=rr.components.FillMode.Solid,
            ),
            static=True,
        )

    def _style(self, plant: str) -> None:
        if (plant, "robot") in self._styled:
            return
        rec = self.rec
        alpha = 90 if self.r.ghost(plant) else 255
        col = list(self.r.colour(plant)) + [alpha]
        sh = self.shape
        root = f"world/{plant}/robot"
        label = {"labels": [plant], "show_labels": False} if len(self.r.plants) > 1 else {}
        if len(self.r.plants) > 1 and not self.r.overlay:  # hidden labels would still draw their point
            self._label(plant, shown=True)
        rec.log(
            f"{root}/chassis",
            rr.Boxes3D(
                centers=[sh.chassis_center],
                half_sizes=[sh.chassis_half],
                colors=[col],
                fill_mode=rr.components.FillMode.Solid,
                **label,
            ),
            static=True,
        )
        for side, y in (("wheel_l", sh.track / 2), ("wheel_r", -sh.track / 2)):
            rec.log(
                f"{root}/{side}/geom",
                rr.Cylinders3D(
                    lengths=[sh.wheel_width],
                    radii=[sh.radius],
                    colors=[[30, 30, 30, alpha]],
                    rotation_axis_angles=[rr.RotationAxisAngle(axis=[1, 0, 0], angle=math.pi / 2)],
                ),
                static=True,
            )
            rec.log(
                f"{root}/{side}/spoke",
                rr.Boxes3D(
                    centers=[[0, (0.025 if y > 0 else -0.025), 0]],
                    half_sizes=[[sh.radius * 0.9, 0.004, 0.01]],
                    colors=[[240, 240, 240, alpha]],
                ),
                static=True,
            )
        self._styled.add((plant, "robot"))

    def _label(self, plant: str, shown: bool, t: float = 0.0) -> None:
        """The robot's name, above it (not on its chassis, where it sat in the chassis' colour),
        in a light shade of the plant's colour; from ``t`` on shown or not. With more than two
        plants (a ladder) no robot is labelled: their failure markers name the failed ones."""
        self.rec.set_time("sim_time", duration=float(t))
        self.rec.log(
            f"world/{plant}/robot/label",
            rr.Points3D(
                [[0.0, 0.0, max(2.0 * self.shape.chassis_half[2] + 0.25, self.lift() - self.shape.radius)]],
                radii=[0.015],
                colors=[mix(self.r.colour(plant), f=0.45)],
                labels=[plant],
                show_labels=shown,
            ),
        )
    def relabel(self) -> None:
        """The robots' labels once more from the start, at the height the whole scene asks for
        (:meth:`lift` grows with the paths, which a saved file gets only as each plant ends)."""
        if len(self.r.plants) > 1 and not self.r.overlay:
            for plant in [p for p, what in self._styled if what == "robot"]:
                self._label(plant, shown=True)

    def log_robot(self, plant: str, cols: dict) -> None:
        if not all(k in cols for k in ("x", "y", "theta")):
            return
        self._style(plant)
        rec = self.rec
        t = np.asarray(cols["t"], dtype=float)
        k = np.floor(t * ROBOT_HZ + 1e-9).astype(np.int64)
        keep = np.r_[k[0] != self._robot_k.get(plant, -1), k[1:] != k[:-1]]
        if not keep.any():
            return
        self._robot_k[plant] = int(k[-1])
        t = t[keep]
        cols = {n: np.asarray(cols[n])[keep] for n in ("x", "y", "theta", "wheel_pos_l", "wheel_pos_r") if n in cols}
        times = [rr.TimeColumn("sim_time", duration=t)]
        x, y, th = (np.asarray(cols[k], dtype=float) for k in ("x", "y", "theta"))
        sh = self.shape
        zero = np.zeros_like(th)
        quat = np.column_stack([zero, zero, np.sin(th / 2), np.cos(th / 2)])  # xyzw
        trans = np.column_stack([x, y, np.full_like(x, sh.radius)])
        rec.send_columns(
            f"world/{plant}/robot", indexes=times, columns=rr.Transform3D.columns(translation=trans, quaternion=quat)
        )
        angles = None if "wheel_pos_l" in cols else self._wheel_angles(plant, t, x, y, th)
        for i, (side, ysign, key) in enumerate((("wheel_l", 1.0, "wheel_pos_l"), ("wheel_r", -1.0, "wheel_pos_r"))):
            ang = np.asarray(cols[key], dtype=float) if angles is None else angles[i]
            half = 0.5 * ang
            spin = np.column_stack([zero, np.sin(half), zero, np.cos(half)])  # xyzw, about the axle (y)
            offset = np.tile([0.0, ysign * sh.track / 2, 0.0], (t.size, 1))
            rec.send_columns(
                f"world/{plant}/robot/{side}", indexes=times, columns=rr.Transform3D.columns(translation=offset, quaternion=spin)
            )
        self._pose[plant] = (float(t[-1]), float(x[-1]), float(y[-1]), float(th[-1]))

    def _wheel_angles(self, plant, t, x, y, th) -> tuple[np.ndarray, np.ndarray]:
        """Wheel angles [rad] of a plant without encoders (ideal): the rolling distance of each
        wheel over its radius, continuing from the previous block."""
        prev = self._pose.get(plant)
        if prev is not None:
            x, y, th = (np.r_[p, a] for p, a in zip(prev[1:], (x, y, th)))
        ds = np.nan_to_num(np.diff(x) * np.cos(th[:-1]) + np.diff(y) * np.sin(th[:-1]))
        dth = np.nan_to_num(np.diff(np.unwrap(th)))
        out = []
        for side, ysign in (("l", 1.0), ("r", -1.0)):
            start = self._wheel.get((plant, side), 0.0)
            ang = start + np.r_[0.0, np.cumsum((ds - ysign * dth * self.shape.track / 2) / self.shape.radius)]
            self._wheel[(plant, side)] = float(ang[-1])
            out.append(ang[1:] if prev is not None else ang)
        return out[0], out[1]

    def log_path(self, plant: str, cols: dict | None) -> None:
        """The path so far, as snapshots every ``_path_every`` s of simulated time (points at
        ``PATH_HZ``): the viewer shows the path up to the time under the cursor. ``cols=None``:
        the plant has ended, one last snapshot at its last point."""
        pts = self._path[plant]
        if cols is not None:
            if not all(k in cols for k in ("x", "y")):
                return
            t = np.asarray(cols["t"], dtype=float)
            k = np.floor(t * PATH_HZ).astype(np.int64)
            keep = np.r_[True, k[1:] != k[:-1]]
            if pts and int(np.floor(pts[-1][-1, 0] * PATH_HZ)) == k[0]:
                keep[0] = False
            new = np.column_stack([t[keep], np.asarray(cols["x"], float)[keep], np.asarray(cols["y"], float)[keep]])
            new = new[np.isfinite(new).all(axis=1)]
            if new.size:
                pts.append(new)
            t_end = float(t[-1])
        elif pts and math.isfinite(self._path_next[plant]):
            t_end = float(pts[-1][-1, 0])
        else:
            return
        if not pts:
            return
        if len(pts) > 1:
            pts[:] = [np.concatenate(pts)]
        allp = pts[0]
        snaps = []
        while self._path_next[plant] <= t_end + 1e-12:
            snaps.append(self._path_next[plant])
            self._path_next[plant] += self._path_every
        if cols is None and (not snaps or snaps[-1] < t_end):
            snaps.append(t_end)
            self._path_next[plant] = math.inf
        if not snaps:
            return
        xyz = np.column_stack([allp[:, 1:], np.full(allp.shape[0], 0.005)]).astype(np.float32)
        ends = np.maximum(1, np.searchsorted(allp[:, 0], np.asarray(snaps) + 1e-12, side="right"))
        strips = []
        for n in ends:
            step = math.ceil(n / PATH_POINTS)
            strips.append(xyz[:n] if step == 1 else np.concatenate([xyz[:n:step], xyz[n - 1 : n]]))
        if ("path", plant) not in self._styled:
            self.rec.log(
                f"world/{plant}/path",
                rr.LineStrips3D.from_fields(colors=[self.r.colour(plant)], radii=[0.01]),
                static=True,
            )
            self._styled.add(("path", plant))
        self.rec.send_columns(
            f"world/{plant}/path",
            indexes=[rr.TimeColumn("sim_time", duration=snaps)],
            columns=rr.LineStrips3D.columns(strips=strips).partition([1] * len(strips)),
        )

    def failure(self, plant: str, t: float, label: str, colour, k: int = 0) -> None:
        """A marker where ``plant`` stopped (its last logged pose), labelled ``label`` (which names
        the plant), at :meth:`lift` above it; the ``k``-th failure of the recording sits a label's
        height (at least 0.35 m) higher than the one before, so that labels of robots that stop
        close together stay apart. From ``t`` on, the robot's own label is hidden (the marker's
        names it)."""
        pose = self._pose.get(plant)
        if pose is None:
            return
        z = self.lift() + max(0.35, 0.1 * self.box()[2]) * k
        if len(self.r.plants) > 1 and not self.r.overlay:
            self._label(plant, shown=False, t=t)
        self.rec.set_time("sim_time", duration=float(t))
        self.rec.log(
            f"world/{plant}/failure",
            rr.Points3D([[pose[1], pose[2], z]], radii=[0.07], colors=[colour], labels=[label], show_labels=True),
        )
        self.rec.log(
            f"world/{plant}/failure/stem",
            rr.LineStrips3D([[[pose[1], pose[2], 0.0], [pose[1], pose[2], z]]], colors=[colour], radii=[0.01]),
        )
