"""Rerun output: stream or save a run's robot, signals and documents (``--rerun MODE``).

Only this module imports ``rerun``. It reads trajectories, finished or streaming; it is not
built into a plant. Modes:

- ``off``: nothing;
- ``save:PATH.rrd``: write a recording file;
- ``spawn``: start a local viewer and stream to it live; when no viewer can start here (no
  display, no ``rerun`` executable, or the viewer does not bind its port), say so in one line and
  save to ``<out>/recording.rrd`` instead, losing nothing;
- ``connect:URL``: stream live to a running viewer over gRPC (``rerun+http://host:port/proxy``);
- ``serve``: serve the recording over gRPC and a web viewer on localhost, print the address.

Entity paths (one ``sim_time`` timeline, seconds):

- ``world/floor``, ``world/target``: static scenery (the target is the origin);
- ``world/<plant>/robot``: the robot's pose (Transform3D; translation x, y, wheel radius; yaw);
  ``.../robot/chassis`` (Boxes3D), ``.../robot/wheel_l``, ``.../robot/wheel_r`` (Transform3D spinning
  about the axle, with ``.../geom`` Cylinders3D and ``.../spoke`` Boxes3D), ``world/<plant>/path``
  (LineStrips3D). Under ``plant: both`` the ideal robot is a translucent ghost;
- ``series/<group>/<signal>/<plant>``: scalar time series (Scalars, send_columns) with groups
  ``states`` (x, y, theta), ``chained`` (z0, z1, z2), ``inputs`` (u0, u1), ``velocities`` (v,
  omega, v_cmd, omega_cmd), ``disturbance`` (D0, D1), ``sliding`` (sigma), ``estimates``
  (d0_hat, d1_hat, d2_hat), ``wheels`` (wheel_cmd_l/r, wheel_vel_l/r), ``torques`` (torque_l/r),
  ``slip`` (slip_lateral, slip_long_l/r); ``series/inputs/T1`` marks the switch (SeriesPoints);
- ``events``: text log (the T1 switch, failures); ``docs/scenario``, ``docs/metrics``: text.

Rows are logged at up to ``max_rate`` Hz of simulated time (1 kHz by default: every row when
control_dt >= 1 ms, every k-th row otherwise).
"""

from __future__ import annotations

import math
import os
import shutil
import socket
import sys
import time
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

GROUPS: dict[str, tuple[str, ...]] = {
    "states": ("x", "y", "theta"),
    "chained": ("z0", "z1", "z2"),
    "inputs": ("u0", "u1"),
    "velocities": ("v", "omega", "v_cmd", "omega_cmd"),
    "disturbance": ("D0", "D1"),
    "sliding": ("sigma",),
    "estimates": ("d0_hat", "d1_hat", "d2_hat"),
    "wheels": ("wheel_cmd_l", "wheel_cmd_r", "wheel_vel_l", "wheel_vel_r"),
    "torques": ("torque_l", "torque_r"),
    "slip": ("slip_lateral", "slip_long_l", "slip_long_r"),
}
TITLES = {
    "states": "states x, y, theta (paper Fig. 4)",
    "inputs": "control inputs u0, u1 (Fig. 5)",
    "estimates": "adaptive estimates (Fig. 6)",
    "chained": "chained state z",
    "velocities": "body velocities",
    "disturbance": "disturbances D0, D1",
    "sliding": "sliding variable sigma",
    "wheels": "wheel speeds [rad/s]",
    "torques": "wheel torques [N m]",
    "slip": "slip [m/s]",
}
PLANT_COLOURS = {"ideal": (70, 130, 220), "mujoco": (235, 120, 30)}
SIGNAL_SHADES = (1.0, 0.7, 0.45, 0.3)


class RerunUnavailable(RuntimeError):
    pass


def parse_mode(mode: str) -> tuple[str, str | None]:
    """``"save:run.rrd"`` -> ("save", "run.rrd"); validates the mode (ValueError if bad)."""
    if mode in ("off", "spawn", "serve"):
        return mode, None
    for kind in ("save", "connect"):
        if mode.startswith(kind + ":") and len(mode) > len(kind) + 1:
            return kind, mode[len(kind) + 1 :]
    raise ValueError("off, save:PATH.rrd, spawn, connect:URL or serve")


def viewer_can_start() -> tuple[bool, str]:
    """Whether ``rr.spawn`` can work here: a viewer executable and a display are needed."""
    if shutil.which("rerun") is None and not (Path(sys.executable).parent / "rerun").exists():
        return False, "no 'rerun' viewer executable"
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return False, "no display (DISPLAY / WAYLAND_DISPLAY unset)"
    return True, ""


def _port_bound(port: int, timeout: float, host: str = "127.0.0.1") -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as s:
            s.settimeout(0.2)
            if s.connect_ex((host, port)) == 0:
                return True
        time.sleep(0.1)
    return False


def _host_port(url: str) -> tuple[str, int]:
    """``rerun+http://127.0.0.1:9876/proxy`` -> ("127.0.0.1", 9876)."""
    from urllib.parse import urlparse

    u = urlparse(url.replace("rerun+", "", 1))
    return (u.hostname or "127.0.0.1"), (u.port or 9876)


def blueprint(plants: list[str], groups: list[str]) -> rrb.Blueprint:
    """3D view beside grouped time series mirroring the paper's figures; ideal and physics overlaid."""
    main = [g for g in ("states", "inputs", "estimates") if g in groups]
    rest = [g for g in groups if g not in main]
    series = [rrb.TimeSeriesView(origin=f"series/{g}", name=TITLES[g]) for g in main]
    if rest:
        series.append(rrb.Tabs(*[rrb.TimeSeriesView(origin=f"series/{g}", name=TITLES[g]) for g in rest]))
    left = rrb.Vertical(
        rrb.Spatial3DView(origin="world", name="robot" + (" (ideal ghost, physics solid)" if len(plants) > 1 else "")),
        rrb.Tabs(
            rrb.TextDocumentView(origin="docs/metrics", name="metrics"),
            rrb.TextDocumentView(origin="docs/scenario", name="scenario"),
            rrb.TextLogView(origin="events", name="events"),
        ),
        row_shares=[3, 1],
    )
    return rrb.Blueprint(rrb.Horizontal(left, rrb.Vertical(*series), column_shares=[2, 3]), collapse_panels=True)


class RobotShape:
    """Dimensions used to draw the robot [m] (from the physics model when there is one)."""

    def __init__(self, radius=0.08, track=0.44, chassis_center=(-0.15, 0.0, 0.04), chassis_half=(0.30, 0.225, 0.09)):
        self.radius, self.track = radius, track
        self.chassis_center, self.chassis_half = chassis_center, chassis_half


class Recorder:
    """One rerun recording for one ``ftctrl run``: :meth:`observer` per plant, then :meth:`finish`.

    Args:
        mode: see the module docstring. out_dir: where ``spawn`` falls back to saving.
        scn: the resolved scenario (logged as a document). plants: ``["ideal"]``, ``["mujoco"]``
        or both. max_rate: logging rate limit [Hz of sim time]. announce: where one-line
        notices go (stderr by default).
    """

    def __init__(self, mode: str, out_dir: Path, scn, plants: list[str], max_rate: float = 1000.0, announce=None):
        self.kind, self.target = parse_mode(mode)
        self.enabled = self.kind != "off"
        self.plants = list(plants)
        self.announce = announce or (lambda msg: print(msg, file=sys.stderr))
        self.path: Path | None = None
        self.url: str | None = None
        self.stride = max(1, int(round((1.0 / max_rate) / scn.control_dt))) if max_rate > 0 else 1
        self.T1 = getattr(scn.controller.gains, "T1", None)
        self.shape = RobotShape()
        self._wheel_angle = {}
        self._path_pts = {p: [] for p in plants}
        self._styled = set()
        self._row0 = {p: 0 for p in plants}
        if not self.enabled:
            return
        self.rec = rr.RecordingStream("ftctrl", recording_id=f"{scn.name}-{scn.hash()}")
        groups = [g for g in GROUPS]
        bp = blueprint(self.plants, groups)
        if self.kind == "spawn":
            ok, why = viewer_can_start()
            if ok:
                self.rec.spawn(default_blueprint=bp)
                ok = _port_bound(9876, 5.0)
                why = why or "the viewer did not bind port 9876"
            if not ok:
                self.kind, self.target = "save", str(Path(out_dir) / "recording.rrd")
                self.announce(f"rerun: cannot start a viewer here ({why}); saving to {self.target} instead")
        if self.kind == "save":
            self.path = Path(self.target)
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.rec.save(self.path, default_blueprint=bp)
        elif self.kind == "connect":
            host, port = _host_port(self.target)
            if _port_bound(port, 2.0, host):
                self.rec.connect_grpc(self.target, default_blueprint=bp)
            else:
                url, self.kind, self.target = self.target, "save", str(Path(out_dir) / "recording.rrd")
                self.announce(f"rerun: no viewer listening at {url}; saving to {self.target} instead")
                self.path = Path(self.target)
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self.rec.save(self.path, default_blueprint=bp)
        elif self.kind == "serve":
            self.url = self.rec.serve_grpc(default_blueprint=bp)
            rr.serve_web_viewer(connect_to=self.url, open_browser=False)
            self.announce(f"rerun: serving; open http://127.0.0.1:9090/?url={self.url}")
        self._static(scn)

    # --- static content ------------------------------------------------------------------------
    def set_shape(self, shape: RobotShape) -> None:
        self.shape = shape

    def _static(self, scn):
        from .config import to_plain  # local: keep the module's imports light

        rec = self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("world/floor", rr.Boxes3D(centers=[[0, 0, -0.005]], half_sizes=[[6, 6, 0.005]], colors=[[90, 90, 90, 255]]),
                static=True)  # fmt: skip
        rec.log("world/target", rr.Points3D([[0, 0, 0.01]], radii=[0.04], colors=[[220, 30, 30]], labels=["origin"]),
                static=True)  # fmt: skip
        text = "```yaml\n" + _yaml(to_plain(scn)) + "```\n"
        rec.log("docs/scenario", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)

    def _style(self, plant: str, names: list[str]) -> None:
        rec = self.rec
        base = PLANT_COLOURS.get(plant, (120, 120, 120))
        for group, sigs in GROUPS.items():
            for i, sig in enumerate(sigs):
                if sig not in names or (plant, sig) in self._styled:
                    continue
                shade = SIGNAL_SHADES[i % len(SIGNAL_SHADES)]
                colour = [int(c * shade + 255 * (1 - shade) * 0.3) for c in base]
                rec.log(f"series/{group}/{sig}/{plant}", rr.SeriesLines(colors=[colour], names=[f"{sig} ({plant})"]),
                        static=True)  # fmt: skip
                self._styled.add((plant, sig))
        if (plant, "robot") not in self._styled:
            alpha = 90 if (plant == "ideal" and len(self.plants) > 1) else 255
            col = list(base) + [alpha]
            sh = self.shape
            root = f"world/{plant}/robot"
            rec.log(f"{root}/chassis", rr.Boxes3D(centers=[sh.chassis_center], half_sizes=[sh.chassis_half], colors=[col],
                                                  fill_mode=rr.components.FillMode.Solid), static=True)  # fmt: skip
            for side, y in (("wheel_l", sh.track / 2), ("wheel_r", -sh.track / 2)):
                rec.log(f"{root}/{side}/geom", rr.Cylinders3D(lengths=[0.04], radii=[sh.radius], colors=[[30, 30, 30, alpha]],
                        rotation_axis_angles=[rr.RotationAxisAngle(axis=[1, 0, 0], angle=math.pi / 2)]), static=True)  # fmt: skip
                rec.log(f"{root}/{side}/spoke", rr.Boxes3D(centers=[[0, (0.025 if y > 0 else -0.025), 0]],
                        half_sizes=[[sh.radius * 0.9, 0.004, 0.01]], colors=[[240, 240, 240, alpha]]), static=True)  # fmt: skip
            self._styled.add((plant, "robot"))

    # --- streaming -----------------------------------------------------------------------------
    def observer(self, plant: str):
        """A callable for :func:`ftctrl.loop.simulate`'s ``observer``: logs each block of rows."""

        def observe(cols: dict) -> None:
            if self.enabled:
                self._log_block(plant, cols)

        return observe

    def _log_block(self, plant: str, cols: dict) -> None:
        rec = self.rec
        n = len(cols["t"])
        if n == 0:
            return
        first = self._row0[plant]
        self._row0[plant] = first + n
        # rows first + i with (first + i) % stride == 0
        offset = (-first) % self.stride
        idx = np.arange(offset, n, self.stride)
        if idx.size == 0:
            return
        self._style(plant, list(cols))
        t = np.asarray(cols["t"])[idx]
        times = [rr.TimeColumn("sim_time", duration=t)]
        for group, sigs in GROUPS.items():
            for sig in sigs:
                if sig in cols:
                    rec.send_columns(f"series/{group}/{sig}/{plant}", indexes=times,
                                     columns=rr.Scalars.columns(scalars=np.asarray(cols[sig], dtype=float)[idx]))  # fmt: skip
        x, y, th = (np.asarray(cols[k], dtype=float)[idx] for k in ("x", "y", "theta"))
        sh = self.shape
        quat = np.column_stack([np.zeros_like(th), np.zeros_like(th), np.sin(th / 2), np.cos(th / 2)])  # xyzw
        trans = np.column_stack([x, y, np.full_like(x, sh.radius)])
        rec.send_columns(
            f"world/{plant}/robot", indexes=times, columns=rr.Transform3D.columns(translation=trans, quaternion=quat)
        )
        for side, ysign, key in (("wheel_l", 1.0, "wheel_pos_l"), ("wheel_r", -1.0, "wheel_pos_r")):
            ang = self._wheel_angles(plant, side, cols, ysign)[idx] if key not in cols else np.asarray(cols[key])[idx]
            half = 0.5 * ang
            spin = np.column_stack([np.zeros_like(half), np.sin(half), np.zeros_like(half), np.cos(half)])  # xyzw, about y
            offset = np.tile([0.0, ysign * sh.track / 2, 0.0], (idx.size, 1))
            rec.send_columns(
                f"world/{plant}/robot/{side}", indexes=times, columns=rr.Transform3D.columns(translation=offset, quaternion=spin)
            )
        pts = self._path_pts[plant]
        pts.append(np.column_stack([x, y, np.full_like(x, 0.005)])[:: max(1, idx.size // 500)])
        rec.set_time("sim_time", duration=float(t[-1]))
        colour = list(PLANT_COLOURS.get(plant, (150, 150, 150)))
        rec.log(f"world/{plant}/path", rr.LineStrips3D([np.concatenate(pts)], colors=[colour], radii=[0.01]))
        if self.T1 is not None and t[0] <= self.T1 <= t[-1] + 1e-12:
            rec.set_time("sim_time", duration=float(self.T1))
            rec.log("events", rr.TextLog(f"T1 = {self.T1:g} s: switching strategy (40)-(41) engages [{plant}]"))
            if "T1" not in self._styled:  # one marker for all plants
                rec.log("series/inputs/T1", rr.Scalars(0.0))
                rec.log("series/inputs/T1", rr.SeriesPoints(markers="diamond", marker_sizes=8.0, names="T1 switch"), static=True)
                self._styled.add("T1")

    def _wheel_angles(self, plant, side, cols, ysign):
        """Wheel angles for a plant without encoders (ideal): integrate the rolling speed."""
        t = np.asarray(cols["t"])
        x, y, th = (np.asarray(cols[k], dtype=float) for k in ("x", "y", "theta"))
        if t.size < 2:
            return np.zeros_like(t) + self._wheel_angle.get((plant, side), 0.0)
        dt = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
        vx = np.gradient(x, t) if t.size > 2 else np.zeros_like(x)
        vy = np.gradient(y, t) if t.size > 2 else np.zeros_like(y)
        v = vx * np.cos(th) + vy * np.sin(th)
        om = np.gradient(np.unwrap(th), t) if t.size > 2 else np.zeros_like(th)
        rate = (v - ysign * om * self.shape.track / 2) / self.shape.radius
        start = self._wheel_angle.get((plant, side), 0.0)
        ang = start + np.concatenate([[0.0], np.cumsum(rate[:-1] * dt[:-1])])
        self._wheel_angle[(plant, side)] = float(ang[-1] + rate[-1] * dt[-1])
        return ang

    def failure(self, plant: str, failure) -> None:
        if self.enabled and failure is not None:
            self.rec.set_time("sim_time", duration=float(failure.t))
            self.rec.log("events", rr.TextLog(f"[{plant}] FAILED: {failure.reason}", level=rr.TextLogLevel.ERROR))

    def finish(self, metrics_markdown: str) -> None:
        if not self.enabled:
            return
        self.rec.log("docs/metrics", rr.TextDocument(metrics_markdown, media_type=rr.MediaType.MARKDOWN), static=True)
        self.rec.flush()
        if self.kind == "serve" and sys.stdin.isatty():
            self.announce("rerun: serving until Ctrl-C")
            try:
                while True:
                    time.sleep(1.0)
            except KeyboardInterrupt:
                pass
        if self.kind == "save":
            self.rec.disconnect()


def _yaml(data) -> str:
    import yaml

    return yaml.safe_dump(data, sort_keys=False)
