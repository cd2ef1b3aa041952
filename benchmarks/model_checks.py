"""Measurements behind the modelling choices of a bundled robot, models/ROBOT (integrator, wheel and
caster geometry, friction cone, traction, servo, odometry, the ``servo_inverse`` disturbance mapping,
speed).

A script, not a test (pytest never collects it). Run from the repository root:

    .venv/bin/python benchmarks/model_checks.py              # plain-text tables, warehouse_amr
    .venv/bin/python benchmarks/model_checks.py --markdown   # the same tables as Markdown
    .venv/bin/python benchmarks/model_checks.py --robot turtlebot3_burger --markdown

It prints one table per check and writes every number to ``benchmarks/results/model_checks.json``
(``model_checks_ROBOT.json`` for a robot other than warehouse_amr; versions, command, timestamp, CPU
count, per-check settings and rows). The robot is read by its part names (``base``, ``root``,
``left_wheel``/``right_wheel``, ``left_motor``/``right_motor``, ``caster``), its radius, track,
mass, servo gain and limits from the compiled scene. The commanded speeds, pushes and disturbance
amplitudes were chosen for warehouse_amr (wheel-speed limit 20 rad/s, 1.6 m/s, 7.27 rad/s); another
robot gets each of them scaled by the ratio of its own envelope (:func:`configure`), so the same
script runs unchanged on every robot and gives warehouse_amr's numbers exactly. Variants of the model are
built with ``mujoco.MjSpec.from_file`` plus edits and ``compile``; the XML files are never edited.
Checks 1-7 and 9 use mujoco directly; check 8 drives :class:`ftctrl.plants.mujoco.plant.MujocoPlant`
through :func:`ftctrl.loop.simulate`.

Conventions used throughout: every run first settles the robot on its wheels for 0.2 s with zero
commands; "forward speed" is the velocity of the chassis origin (the axle midpoint) along the
chassis x axis; "rim speed" is R (w_l + w_r) / 2; a lateral push is a world-frame force applied at
the axle midpoint (``mj_applyFT``), so it adds no yaw moment about the wheels. A run counts as
unstable when MuJoCo raises a warning, the state becomes non-finite, or the chassis tilts more than
60 degrees.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import platform
import statistics
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ftctrl import loop  # noqa: E402
from ftctrl.controllers.base import Controller  # noqa: E402
from ftctrl.disturbances import Disturbance, Sin  # noqa: E402
from ftctrl.mathops import wrap  # noqa: E402
from ftctrl.plants.mujoco.config import MujocoSpec  # noqa: E402
from ftctrl.plants.mujoco.plant import MujocoPlant  # noqa: E402

ROBOT = "warehouse_amr"
SCENE = ROOT / "models" / ROBOT / "scene.xml"
RESULTS = ROOT / "benchmarks" / "results" / "model_checks.json"
# envelope the amplitudes below were chosen for (warehouse_amr: 20 rad/s at R = 0.08 m, L = 0.44 m)
REF_W_MAX, REF_V_MAX, REF_OMEGA_MAX = 20.0, 0.08 * 20.0, 2.0 * 0.08 * 20.0 / 0.44
S_W = S_V = S_OMEGA = 1.0  # this robot's envelope over the reference one (configure)

G = 9.81
SETTLE = 0.2  # s
INTEGRATORS = {
    "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE,
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}
CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}
WHEEL_GEOMS = ("left_wheel", "right_wheel")


# --- model variants ------------------------------------------------------------------------------
def build(
    timestep: float | None = None,
    integrator: str | None = None,
    cone: str | None = None,
    impratio: float | None = None,
    noslip: int | None = None,
    friction: float | None = None,
    wheel: str = "ellipsoid",
    caster: str = "modelled",
) -> mujoco.MjModel:
    """Compile scene.xml with edits applied through MjSpec (None / defaults: as in the file)."""
    spec = mujoco.MjSpec.from_file(str(SCENE))
    opt = spec.option
    if timestep is not None:
        opt.timestep = timestep
    if integrator is not None:
        opt.integrator = INTEGRATORS[integrator]
    if cone is not None:
        opt.cone = CONES[cone]
    if impratio is not None:
        opt.impratio = impratio
    if noslip is not None:
        opt.noslip_iterations = noslip
    for name in WHEEL_GEOMS:
        g = spec.geom(name)
        if friction is not None:
            g.friction[0] = friction
        if wheel == "cylinder":
            # same radius and half-width, axis along the wheel's spin axis (y): rotate z -> y
            g.type = mujoco.mjtGeom.mjGEOM_CYLINDER
            g.size = [float(g.size[0]), float(g.size[1]), 0.0]
            g.quat = [math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0]
    if caster == "friction":
        c = spec.geom("caster")
        c.condim = 3
        c.priority = 0
    return spec.compile()


class Robot:
    """Indices into a compiled scene and small helpers (state readout, stepping, pushing)."""

    def __init__(self, m: mujoco.MjModel):
        self.m = m
        self.d = mujoco.MjData(m)
        self.chassis = int(m.body("base").id)
        self.site = int(m.site("base").id)
        root = m.joint("root")
        self.qa, self.va = int(root.qposadr[0]), int(root.dofadr[0])
        jl, jr = m.joint("left_wheel"), m.joint("right_wheel")
        self.ql, self.qr = int(jl.qposadr[0]), int(jr.qposadr[0])
        self.dl, self.dr = int(jl.dofadr[0]), int(jr.dofadr[0])
        self.al, self.ar = int(m.actuator("left_motor").id), int(m.actuator("right_motor").id)
        self.R = float(m.geom("left_wheel").size[0])
        d0 = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d0)
        self.L = float(np.linalg.norm(d0.xpos[int(jl.bodyid[0])] - d0.xpos[int(jr.bodyid[0])]))
        self.mass = float(m.body_subtreemass[self.chassis])
        self.kv = float(m.actuator_gainprm[self.al, 0])
        self.tau_max = float(m.actuator_forcerange[self.al, 1])
        self.wheel_gids = {int(m.geom(n).id) for n in WHEEL_GEOMS}
        self.caster_gid = int(m.geom("caster").id)
        self.settle()

    def settle(self):
        mujoco.mj_resetData(self.m, self.d)
        n = int(round(SETTLE / self.m.opt.timestep))
        mujoco.mj_step(self.m, self.d, nstep=n)
        self.d.time = 0.0
        self.x0 = self.pose()

    @property
    def dt(self) -> float:
        return float(self.m.opt.timestep)

    def ctrl(self, wl: float, wr: float):
        self.d.ctrl[self.al] = wl
        self.d.ctrl[self.ar] = wr

    def pose(self) -> tuple[float, float, float]:
        q = self.d.qpos[self.qa : self.qa + 7]
        w, x, y, z = q[3:]
        return float(q[0]), float(q[1]), math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))

    def body_vel(self) -> tuple[float, float, float]:
        """(forward, lateral, yaw rate) of the chassis origin, chassis frame (origin = axle midpoint)."""
        vw = self.d.qvel[self.va : self.va + 3]  # world-frame linear velocity of the free-joint origin
        Rm = self.d.xmat[self.chassis].reshape(3, 3)
        v = Rm.T @ vw
        wz = (Rm @ self.d.qvel[self.va + 3 : self.va + 6])[2]
        return float(v[0]), float(v[1]), float(wz)

    def wheel_vel(self) -> tuple[float, float]:
        return float(self.d.qvel[self.dl]), float(self.d.qvel[self.dr])

    def torques(self) -> tuple[float, float]:
        return float(self.d.actuator_force[self.al]), float(self.d.actuator_force[self.ar])

    def unstable(self) -> str:
        d = self.d
        if any(w.number for w in d.warning):
            return "warning"
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            return "non-finite"
        if d.xmat[self.chassis][8] < 0.5:
            return "flipped"
        return ""

    def push(self, force_world):
        """World-frame force at the axle midpoint (set for the next step): xfrc_applied acts at the
        chassis body's centre of mass, so the moment of the offset is added."""
        x = self.d.xfrc_applied
        x[:] = 0.0
        if force_world is not None:
            f = np.asarray(force_world, float)
            x[self.chassis, :3] = f
            x[self.chassis, 3:] = np.cross(self.d.site_xpos[self.site] - self.d.xipos[self.chassis], f)

    def normal_loads(self) -> tuple[float, float]:
        """Sum of contact normal forces on the wheels and on the caster [N]."""
        f = np.zeros(6)
        wheels = caster = 0.0
        for i in range(self.d.ncon):
            c = self.d.contact[i]
            mujoco.mj_contactForce(self.m, self.d, i, f)
            gs = {int(c.geom[0]), int(c.geom[1])}
            if gs & self.wheel_gids:
                wheels += f[0]
            elif self.caster_gid in gs:
                caster += f[0]
        return wheels, caster

    def contacts_per_wheel(self) -> float:
        con = self.d.contact
        n = sum(1 for i in range(self.d.ncon) if {int(con[i].geom[0]), int(con[i].geom[1])} & self.wheel_gids)
        return n / 2.0


def rms(a) -> float:
    a = np.asarray(a, float)
    return float(np.sqrt(np.mean(a * a))) if a.size else float("nan")


def fnum(x) -> str:
    """Table cell: 4 significant digits for floats."""
    if isinstance(x, str):
        return x
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if x is None or not math.isfinite(x):
        return "-"
    return f"{x:.4g}"


MD_TABLES: list[str] = []  # Markdown form of every table rendered by the current check (stored in the JSON)


def table(title: str, headers: list[str], rows: list[list], markdown: bool) -> str:
    """Render a table as plain text (or Markdown); the Markdown form is also kept in MD_TABLES."""
    cells = [[fnum(c) for c in r] for r in rows]
    md = [f"**{title}**", "", "| " + " | ".join(h.replace("|", "\\|") for h in headers) + " |", "|" + "---|" * len(headers)]
    md += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in cells]
    md_text = "\n".join(md) + "\n"
    MD_TABLES.append(md_text)
    if markdown:
        return md_text
    widths = [max(len(h), *(len(r[i]) for r in cells)) for i, h in enumerate(headers)]
    line = "  ".join(h.rjust(w) for h, w in zip(headers, widths))
    out = [title, "-" * len(line), line, "-" * len(line)]
    out += ["  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in cells]
    return "\n".join(out) + "\n"


def timed_steps(m: mujoco.MjModel, setup, n: int, reps: int) -> list[float]:
    """Wall seconds of ``mj_step(m, d, nstep=n)`` after ``setup(robot)``, ``reps`` times."""
    out = []
    for _ in range(reps):
        r = Robot(m)
        setup(r)
        t0 = time.perf_counter()
        mujoco.mj_step(m, r.d, nstep=n)
        out.append(time.perf_counter() - t0)
    return out


# --- 1. integrator -------------------------------------------------------------------------------
RAMP_W, RAMP_T, RAMP_END = 15.0, 1.0, 2.0  # RAMP_W: times S_W (configure)


def ramp_run(m: mujoco.MjModel) -> dict:
    r = Robot(m)
    sinkage = r.R - float(r.d.qpos[r.qa + 2])  # settled axle height below R: contact penetration
    n = int(round(RAMP_END / r.dt))
    slip, status, t_fail = [], "", None
    slip_hold = []
    for k in range(n):
        t = k * r.dt
        w = RAMP_W * min(t / RAMP_T, 1.0)
        r.ctrl(w, w)
        mujoco.mj_step(m, r.d)
        status = r.unstable()
        if status:
            t_fail = (k + 1) * r.dt
            break
        v = r.body_vel()[0]
        wl, wr = r.wheel_vel()
        s = r.R * 0.5 * (wl + wr) - v
        if (k + 1) * r.dt <= RAMP_T + 1e-12:
            slip.append(s)
        elif (k + 1) * r.dt >= 1.5:
            slip_hold.append(s)
    x, y, th = r.pose()
    return {
        "status": status or "ok",
        "t_fail": t_fail,
        "sinkage_m": sinkage,
        "slip_max": float(np.max(np.abs(slip))) if slip else float("nan"),
        "slip_rms": rms(slip),
        "slip_hold_mean": float(np.mean(slip_hold)) if slip_hold else float("nan"),
        "dx": x - r.x0[0] if not status else float("nan"),
        "dy": y - r.x0[1] if not status else float("nan"),
    }


def check_integrator(md: bool) -> tuple[dict, str]:
    variants = [("euler", 5e-5)] + [(i, h) for h in (1e-3, 2e-3) for i in ("discrete", "implicitfast", "implicit")]
    variants += [("euler", 1e-3), ("euler", 2e-3)]
    rows = []
    for integ, h in variants:
        res = ramp_run(build(timestep=h, integrator=integ))
        rows.append({"integrator": integ, "timestep": h, **res})
    ref = rows[0]
    for row in rows:
        ok = row["status"] == "ok"
        row["pos_err_vs_ref_mm"] = 1e3 * math.hypot(row["dx"] - ref["dx"], row["dy"] - ref["dy"]) if ok else None
    sink = ref["sinkage_m"]
    text = table(
        f"1. Integrator: wheel command ramp 0 -> {RAMP_W:.4g} rad/s over 1 s, hold to 2 s; slip = R*w_mean - v_forward; settled "
        f"sinkage (R - axle height) {1e3 * sink:.3f} mm, w_hold*sinkage/2 = {1e3 * RAMP_W * sink / 2:.2f} mm/s",
        ["integrator", "dt [ms]", "max |slip| ramp [mm/s]", "RMS slip ramp [mm/s]", "mean slip hold [mm/s]",
         "x(2 s) [m]", "|pos - ref| at 2 s [mm]", "status"],
        [[r_["integrator"] + (" (ref)" if r_ is ref else ""), r_["timestep"] * 1e3, 1e3 * r_["slip_max"], 1e3 * r_["slip_rms"],
          1e3 * r_["slip_hold_mean"], r_["dx"], r_["pos_err_vs_ref_mm"],
          r_["status"] + (f" at {r_['t_fail']:.3f} s" if r_["t_fail"] else "")] for r_ in rows],
        md,
    )
    return {"settings": {"ramp_to_rad_s": RAMP_W, "ramp_time_s": RAMP_T, "end_s": RAMP_END, "reference": "euler 0.05 ms",
                         "hold_window_s": [1.5, 2.0]},
            "rows": rows}, text


# --- 2./3. spin and drive torque ----------------------------------------------------------------
def steady_torque(m: mujoco.MjModel, wl: float, wr: float, t_end: float = 2.0, t_avg: float = 1.0) -> dict:
    """Mean |actuator torque| (both wheels) over [t_avg, t_end] with constant wheel commands."""
    r = Robot(m)
    n = int(round(t_end / r.dt))
    tau, common, diff, vel, ncon = [], [], [], [], []
    status = ""
    for k in range(n):
        r.ctrl(wl, wr)
        mujoco.mj_step(m, r.d)
        status = r.unstable()
        if status:
            break
        if (k + 1) * r.dt >= t_avg:
            tl, tr = r.torques()
            tau.append(0.5 * (abs(tl) + abs(tr)))
            common.append(0.5 * (tl + tr))
            diff.append(0.5 * abs(tl - tr))
            vel.append(r.body_vel())
            ncon.append(r.contacts_per_wheel())
    vel = np.array(vel) if vel else np.full((1, 3), np.nan)
    return {
        "status": status or "ok",
        "mean_abs_torque": float(np.mean(tau)) if tau else float("nan"),
        "common_torque": float(np.mean(common)) if common else float("nan"),
        "differential_torque": float(np.mean(diff)) if diff else float("nan"),
        "yaw_rate": float(np.mean(vel[:, 2])),
        "forward_speed": float(np.mean(vel[:, 0])),
        "contacts_per_wheel": float(np.mean(ncon)) if ncon else float("nan"),
        "at_limit": bool(tau and max(tau) >= r.tau_max - 1e-9),
    }


SPIN_W = 5.0  # times S_W


def check_wheels(md: bool) -> tuple[dict, str]:
    rows = []
    for wheel in ("ellipsoid", "cylinder"):
        m = build(wheel=wheel)
        a = steady_torque(m, SPIN_W, -SPIN_W)
        b = steady_torque(m, -SPIN_W, SPIN_W)
        damping = float(m.dof_damping[Robot(m).dl]) * SPIN_W
        rows.append({
            "wheel": wheel,
            "mean_abs_torque": 0.5 * (a["mean_abs_torque"] + b["mean_abs_torque"]),
            "common_torque": 0.5 * (a["common_torque"] + b["common_torque"]),
            "differential_torque": 0.5 * (a["differential_torque"] + b["differential_torque"]),
            "yaw_rate_cw": a["yaw_rate"], "yaw_rate_ccw": b["yaw_rate"],
            "contacts_per_wheel": a["contacts_per_wheel"], "joint_damping_torque": damping,
            "status": a["status"] if a["status"] != "ok" else b["status"],
        })
    r0 = Robot(build())
    ideal_rate = 2 * r0.R * SPIN_W / r0.L
    text = table(
        f"2. Wheel geometry: spin in place, commands +/-{SPIN_W:g} rad/s, mean over 1-2 s "
        f"(kinematic yaw rate 2*R*w/L = {ideal_rate:.3f} rad/s)",
        ["wheel", "mean |torque| [N m]", "differential |tl - tr|/2 [N m]", "common (tl + tr)/2 [N m]",
         "joint damping torque [N m]", "yaw rate cw [rad/s]", "yaw rate ccw [rad/s]", "contacts / wheel", "status"],
        [[r_["wheel"], r_["mean_abs_torque"], r_["differential_torque"], r_["common_torque"], r_["joint_damping_torque"],
          r_["yaw_rate_cw"], r_["yaw_rate_ccw"], r_["contacts_per_wheel"], r_["status"]] for r_ in rows],
        md,
    )
    return {"settings": {"spin_cmd_rad_s": SPIN_W, "average_window_s": [1.0, 2.0], "kinematic_yaw_rate": ideal_rate},
            "rows": rows}, text


DRIVE_V = 1.0  # m/s, times S_V


def check_caster(md: bool) -> tuple[dict, str]:
    rows = []
    for caster in ("modelled", "friction"):
        m = build(caster=caster)
        r = Robot(m)
        spin = [steady_torque(m, SPIN_W, -SPIN_W), steady_torque(m, -SPIN_W, SPIN_W)]
        w = DRIVE_V / r.R
        drive = steady_torque(m, w, w, t_end=3.0, t_avg=2.0)
        damp = float(m.dof_damping[r.dl])
        wheels, cast = r.normal_loads()
        rows.append({
            "caster": caster, "condim": int(m.geom_condim[r.caster_gid]), "priority": int(m.geom_priority[r.caster_gid]),
            "spin_torque": 0.5 * (spin[0]["mean_abs_torque"] + spin[1]["mean_abs_torque"]),
            "spin_yaw_rate": 0.5 * (abs(spin[0]["yaw_rate"]) + abs(spin[1]["yaw_rate"])),
            "drive_torque": drive["mean_abs_torque"], "drive_speed": drive["forward_speed"],
            "damping_spin": damp * SPIN_W, "damping_drive": damp * w, "caster_load_N": cast, "wheel_load_N": wheels,
            "at_limit": bool(spin[0]["at_limit"] or spin[1]["at_limit"] or drive["at_limit"]),
        })
    text = table(
        f"3. Caster: spin in place +/-{SPIN_W:g} rad/s (mean 1-2 s) and straight at {DRIVE_V:g} m/s (mean 2-3 s); "
        "torque per wheel",
        ["caster", "condim", "priority", "spin |torque| [N m]", "spin yaw rate [rad/s]", "drive |torque| [N m]",
         "drive speed [m/s]", "joint damping torque spin/drive [N m]", "caster load [N]", "torque limit hit"],
        [[r_["caster"], r_["condim"], r_["priority"], r_["spin_torque"], r_["spin_yaw_rate"], r_["drive_torque"],
          r_["drive_speed"], f"{r_['damping_spin']:.3f} / {r_['damping_drive']:.3f}", r_["caster_load_N"], r_["at_limit"]]
         for r_ in rows],
        md,
    )
    return {"settings": {"spin_cmd_rad_s": SPIN_W, "drive_speed_m_s": DRIVE_V}, "rows": rows}, text


# --- 4./5. lateral push ---------------------------------------------------------------------------
def push_run(m: mujoco.MjModel, force_y: float, t_end: float = 1.0) -> dict:
    """Park (ctrl 0), push along world y at the axle midpoint; lateral speed at t_end (mean of the last 0.1 s)."""
    r = Robot(m)
    wheels, _ = r.normal_loads()
    n = int(round(t_end / r.dt))
    vy, status, off = [], "", 0
    for k in range(n):
        r.ctrl(0.0, 0.0)
        r.push((0.0, force_y, 0.0))
        mujoco.mj_step(m, r.d)
        status = r.unstable()
        if status:
            break
        off += r.contacts_per_wheel() < 1.0  # fewer than 2 wheel contacts: a wheel is off the ground
        if (k + 1) * r.dt > t_end - 0.1 + 1e-12:
            vy.append(float(r.d.qvel[r.va + 1]))
    x, y, th = r.pose()
    return {
        "status": status or "ok",
        "vy": float(np.mean(vy)) if vy else float("nan"),
        "dy": y - r.x0[1],
        "wheel_load_N": wheels,
        "yaw_deg": math.degrees(th - r.x0[2]),
        "wheel_off_ground_s": off * r.dt,
    }


TIMING_STEPS = 5000


def check_cone(md: bool) -> tuple[dict, str]:
    mu = 1.0
    m_ref = build()
    r = Robot(m_ref)
    F = 0.3 * mu * r.mass * G
    wheel_load, _ = r.normal_loads()
    variants = [
        ("pyramidal, impratio 1", dict(cone="pyramidal", impratio=1.0)),
        ("pyramidal, impratio 10", dict(cone="pyramidal", impratio=10.0)),
        ("elliptic, impratio 1", dict(cone="elliptic", impratio=1.0)),
        ("elliptic, impratio 10 (modelled)", dict(cone="elliptic", impratio=10.0)),
        ("elliptic, impratio 10, noslip 3", dict(cone="elliptic", impratio=10.0, noslip=3)),
    ]
    rows = []
    for name, kw in variants:
        m = build(**kw)
        res = push_run(m, F)

        def setup(rb, F=F):
            rb.ctrl(0.0, 0.0)
            rb.push((0.0, F, 0.0))

        times = timed_steps(m, setup, TIMING_STEPS, 5)
        rows.append({"setting": name, **kw, **res, "us_per_step": 1e6 * statistics.median(times) / TIMING_STEPS,
                     "us_per_step_best": 1e6 * min(times) / TIMING_STEPS, "times_s": times})
    text = table(
        f"4. Friction cone and creep: parked (ctrl 0), lateral push {F:.1f} N = 0.3*mu*m*g (mu {mu:g}; "
        f"{F / (mu * wheel_load):.2f} of mu*wheel load {wheel_load:.0f} N) at the axle midpoint",
        ["setting", "creep speed at 1 s [mm/s]", "lateral displacement at 1 s [mm]", "cost median [us/mj_step]",
         "cost best [us/mj_step]", "status"],
        [[r_["setting"], 1e3 * r_["vy"], 1e3 * r_["dy"], r_["us_per_step"], r_["us_per_step_best"], r_["status"]] for r_ in rows],
        md,
    )
    return {"settings": {"force_N": F, "mu": mu, "mass_kg": r.mass, "wheel_load_N": wheel_load, "timing_steps": TIMING_STEPS,
                         "timing_reps": 5}, "rows": rows}, text


def check_traction(md: bool) -> tuple[dict, str]:
    rows = []
    for mu in (1.0, 0.3):
        m = build(friction=mu)
        r = Robot(m)
        W = r.mass * G
        wheel_load, _ = r.normal_loads()
        for frac in (0.5, 1.5):
            F = frac * mu * W
            res = push_run(m, F)
            pred = max(0.0, F - mu * wheel_load) / r.mass  # Coulomb sliding acceleration, frictionless caster
            rows.append({"mu": mu, "fraction_of_mu_W": frac, "force_N": F, "mu_wheel_load_N": mu * wheel_load,
                         "coulomb_accel_m_s2": pred, **res})
    text = table(
        "5. Traction limit: parked (ctrl 0), lateral push at the axle midpoint for 1 s; W = total weight",
        ["mu", "push / (mu W)", "push [N]", "mu * wheel load [N]", "lateral speed at 1 s [m/s]", "displacement [m]",
         "Coulomb (F - mu N_wheels)/m [m/s^2]", "yaw at 1 s [deg]", "wheel off ground [s]", "status"],
        [[r_["mu"], r_["fraction_of_mu_W"], r_["force_N"], r_["mu_wheel_load_N"], r_["vy"], r_["dy"], r_["coulomb_accel_m_s2"],
          r_["yaw_deg"], r_["wheel_off_ground_s"], r_["status"]] for r_ in rows],
        md,
    )
    return {"settings": {"duration_s": 1.0, "speed_window_s": [0.9, 1.0]}, "rows": rows}, text


# --- 6. servo step -------------------------------------------------------------------------------
STEP_W = 10.0  # times S_W


def check_servo(md: bool) -> tuple[dict, str]:
    m = build()
    r = Robot(m)
    n = int(round(3.0 / r.dt))
    t, w, tau, v = [], [], [], []
    for k in range(n):
        r.ctrl(STEP_W, STEP_W)
        mujoco.mj_step(m, r.d)
        wl, wr = r.wheel_vel()
        tl, tr = r.torques()
        t.append((k + 1) * r.dt)
        w.append(0.5 * (wl + wr))
        tau.append(0.5 * (tl + tr))
        v.append(r.body_vel()[0])
    t, w, tau, v = map(np.array, (t, w, tau, v))
    steady = t >= 2.0
    w_ss = float(np.mean(w[steady]))
    t63 = float(t[np.argmax(w >= 0.632 * w_ss)])
    sat = np.abs(tau) >= r.tau_max - 1e-9
    # reflected inertia per wheel (wheel spin + armature + half the rest of the robot at the rim)
    I_w = float(np.max(m.body_inertia[int(m.joint("left_wheel").bodyid[0])]) + m.dof_armature[r.dl])
    J = I_w + 0.5 * r.mass * r.R**2  # estimate: half the whole robot mass at each rim
    row = {
        "cmd": STEP_W, "steady_speed": w_ss, "t63_s": t63, "droop": STEP_W - w_ss,
        "steady_torque": float(np.mean(tau[steady])), "torque_over_kv": float(np.mean(tau[steady])) / r.kv,
        "peak_torque": float(np.max(np.abs(tau))), "torque_limit": r.tau_max, "saturated_s": float(np.sum(sat) * r.dt),
        "saturated_until_s": float(t[sat][-1]) if sat.any() else 0.0, "steady_forward_speed": float(np.mean(v[steady])),
        "linear_time_constant_s": J / r.kv, "reflected_inertia_kg_m2": J,
    }
    text = table(
        f"6. Servo: wheel command step 0 -> {STEP_W:g} rad/s on the ground (kv {r.kv:g} N m s/rad, limit {r.tau_max:g} N m); "
        "steady = mean over 2-3 s",
        ["63% rise [s]", "linear J/kv [s]", "steady w [rad/s]", "droop cmd - w [rad/s]", "steady torque/kv [rad/s]",
         "peak |torque| [N m]", "time at limit [s]", "v steady [m/s]"],
        [[row["t63_s"], row["linear_time_constant_s"], row["steady_speed"], row["droop"], row["torque_over_kv"],
          row["peak_torque"], row["saturated_s"], row["steady_forward_speed"]]],
        md,
    )
    return {"settings": {"duration_s": 3.0, "steady_window_s": [2.0, 3.0]}, "rows": [row]}, text


# --- 7. odometry ---------------------------------------------------------------------------------
ARC_V, ARC_W, ARC_T = 0.5, 0.5, 5.0  # ARC_V times S_V, ARC_W times S_OMEGA


def check_odometry(md: bool) -> tuple[dict, str]:
    rows = []
    for mu in (1.0, 0.05):
        m = build(friction=mu)
        r = Robot(m)
        wl_c = (ARC_V - 0.5 * ARC_W * r.L) / r.R
        wr_c = (ARC_V + 0.5 * ARC_W * r.L) / r.R
        x, y, th = r.pose()
        odo = [x, y, th]
        enc = (float(r.d.qpos[r.ql]), float(r.d.qpos[r.qr]))
        n = int(round(ARC_T / r.dt))
        path, status, slip_peak = 0.0, "", 0.0
        for _ in range(n):
            r.ctrl(wl_c, wr_c)
            p0 = r.pose()
            mujoco.mj_step(m, r.d)
            status = r.unstable()
            if status:
                break
            ql, qr = float(r.d.qpos[r.ql]), float(r.d.qpos[r.qr])
            dl, dr = ql - enc[0], qr - enc[1]
            enc = (ql, qr)
            ds = 0.5 * r.R * (dl + dr)
            dth = r.R * (dr - dl) / r.L
            mid = odo[2] + 0.5 * dth
            odo = [odo[0] + ds * math.cos(mid), odo[1] + ds * math.sin(mid), odo[2] + dth]
            p1 = r.pose()
            path += math.hypot(p1[0] - p0[0], p1[1] - p0[1])
            v, _, wz = r.body_vel()
            wl, wr = r.wheel_vel()
            slip_peak = max(slip_peak, abs(r.R * wl - (v - 0.5 * r.L * wz)), abs(r.R * wr - (v + 0.5 * r.L * wz)))
        xt, yt, tht = r.pose()
        dth = wrap(odo[2] - tht)
        rows.append({"mu": mu, "status": status or "ok", "true_final": [xt, yt, tht], "odometry_final": odo,
                     "pos_err_m": math.hypot(odo[0] - xt, odo[1] - yt), "heading_err_deg": math.degrees(dth),
                     "true_path_m": path, "peak_long_slip_m_s": slip_peak,
                     "wheel_cmd": [wl_c, wr_c]})
    text = table(
        f"7. Odometry vs ground truth: arc v = {ARC_V:g} m/s, omega = {ARC_W:g} rad/s (constant wheel commands) for {ARC_T:g} s",
        ["mu", "final |pos err| [m]", "heading err [deg]", "true path length [m]", "peak |long. slip| [m/s]", "status"],
        [[r_["mu"], r_["pos_err_m"], r_["heading_err_deg"], r_["true_path_m"], r_["peak_long_slip_m_s"], r_["status"]]
         for r_ in rows],
        md,
    )
    return {"settings": {"v": ARC_V, "omega": ARC_W, "duration_s": ARC_T, "odometry": "per 1 ms step, midpoint heading"},
            "rows": rows}, text


# --- 8. servo_inverse mapping --------------------------------------------------------------------
class ConstantInput(Controller):
    """u0 = 0.5 (or the given value), u1 = 0 for every t."""

    name = "constant_input"

    def __init__(self, u0: float = 0.5):
        self.gains = {}
        self.u0 = u0

    def law(self, t, z0, z1, z2, memory, dt, ops):
        return (self.u0, 0.0, memory, ())


MAP_DT, MAP_T, MAP_T0 = 0.01, 4 * math.pi, 2.0
MAP_U0 = 0.5  # m/s, times S_V
MAP_D0, MAP_D1 = (0.02, 0.1, 0.3), (0.05, 0.2, 0.5)  # amplitudes [m/s], [rad/s]: times S_V, S_OMEGA
SPEED_CTRL = (6.0, 7.0)  # rad/s, times S_W


def mapping_run(channel: str, A: float, wheel_load: float, baseline: dict | None = None, u0: float | None = None) -> dict:
    """One MujocoPlant run; ``baseline``: the A = 0 run's deviation (servo droop etc.) to subtract."""
    u0 = MAP_U0 if u0 is None else u0
    d0 = (Sin(A, 1.0),) if channel == "D0" and A else ()
    d1 = (Sin(A, 1.0),) if channel == "D1" and A else ()
    n = int(round(MAP_T / MAP_DT))
    plant = MujocoPlant(MujocoSpec(model=str(SCENE)), (0.0, 0.0, 0.0), Disturbance(d0, d1), MAP_DT, n)
    traj = loop.simulate(ConstantInput(u0), plant, n)
    c = traj.columns
    t = c["t"]
    th = c["theta"]
    R, L = plant.geo.radius, plant.geo.track
    if channel == "D0":
        ideal = c["D0"] / np.cos(th)
        dev = c["v"] - c["v_cmd"]
        applied = plant.m_eff * np.gradient(ideal, t) + plant.b_v * ideal if len(t) > 1 else np.zeros_like(t)  # N
        nominal = A * math.hypot(plant.m_eff, plant.b_v)  # peak at theta = 0
        traction = 1.0 * wheel_load  # N, mu = 1
        wheel_tau_needed = plant.geo.kv * np.abs(ideal) / R  # per wheel: servo reaction to a speed offset v_d
    else:
        ideal = c["D1"] * np.cos(th) ** 2
        dev = c["omega"] - c["omega_cmd"]
        applied = plant.I_eff * np.gradient(ideal, t) + plant.b_w * ideal if len(t) > 1 else np.zeros_like(t)  # N m
        nominal = A * math.hypot(plant.I_eff, plant.b_w)
        traction = 1.0 * wheel_load * L / 2  # N m: both wheels' longitudinal friction at arm L/2
        wheel_tau_needed = plant.geo.kv * np.abs(ideal) * L / (2 * R)
    ok = traj.failure is None
    sel = t >= MAP_T0
    dev_s, ideal_s = dev[sel], ideal[sel]
    out = {
        "channel": channel, "A": A, "u0": u0, "completed": ok, "t_end": float(t[-1]) if len(t) else 0.0,
        "failure": traj.failure.reason if traj.failure else "",
        "rms_dev": rms(dev_s), "rms_ideal": rms(ideal_s),
        "peak_slip_long_l": float(np.max(np.abs(c["slip_long_l"][sel]))) if sel.any() else float("nan"),
        "peak_slip_lateral": float(np.max(np.abs(c["slip_lateral"][sel]))) if sel.any() else float("nan"),
        "peak_applied": float(np.max(np.abs(applied[sel]))) if sel.any() else float("nan"),
        "nominal_peak_applied": nominal, "traction": traction,
        "peak_wheel_torque": float(np.max(np.maximum(np.abs(c["torque_l"]), np.abs(c["torque_r"]))[sel])) if sel.any() else 0.0,
        "peak_wheel_torque_needed": float(np.max(wheel_tau_needed[sel])) if sel.any() else 0.0,
        "time_at_torque_limit_s": float(np.sum(np.maximum(np.abs(c["torque_l"]), np.abs(c["torque_r"]))[sel]
                                               >= plant.geo.torque_limit - 1e-9) * MAP_DT),
        "theta_range": [float(np.min(th)), float(np.max(th))] if len(th) else [],
        "m_eff": plant.m_eff, "b_v": plant.b_v, "I_eff": plant.I_eff, "b_w": plant.b_w,
        "dev": dev, "t": t,
    }
    nan = float("nan")
    out["corr"] = out["rms_ratio"] = out["rel_residual"] = out["gain_corrected"] = out["rel_residual_corrected"] = nan
    if ok and out["rms_ideal"] > 0:
        out["corr"] = float(np.corrcoef(dev_s, ideal_s)[0, 1])
        out["rms_ratio"] = out["rms_dev"] / out["rms_ideal"]
        out["rel_residual"] = rms(dev_s - ideal_s) / out["rms_ideal"]
        if baseline is not None and len(baseline["dev"]) == len(dev):
            e = dev_s - baseline["dev"][sel]
            out["gain_corrected"] = float(np.dot(e, ideal_s) / np.dot(ideal_s, ideal_s))  # least-squares slope
            out["rel_residual_corrected"] = rms(e - ideal_s) / out["rms_ideal"]
    return out


def check_mapping(md: bool) -> tuple[dict, str]:
    rb = Robot(build())
    wheel_load, _ = rb.normal_loads()
    base = mapping_run("D0", 0.0, wheel_load)
    rows = [base] + [mapping_run("D0", A, wheel_load, base) for A in MAP_D0]
    base1 = mapping_run("D1", 0.0, wheel_load)
    rows += [base1] + [mapping_run("D1", A, wheel_load, base1) for A in MAP_D1]
    base_still = mapping_run("D1", 0.0, wheel_load, u0=0.0)
    rows += [base_still, mapping_run("D1", MAP_D1[0], wheel_load, base_still, u0=0.0)]  # robot not driving
    # yaw coupling of a centre of mass a distance d behind the axle, per unit yaw rate at forward speed v: m d v
    com_d = float(rb.d.xpos[rb.chassis][0] - rb.d.subtree_com[rb.chassis][0])
    for r_ in rows:
        del r_["dev"], r_["t"]
    p = rows[0]

    def fail(r_):
        return f"{r_['failure'].split(':')[0]} at t = {r_['t_end']:.2f} s" if r_["failure"] else "-"

    text = table(
        f"8. servo_inverse mapping: MujocoPlant, u0 = {MAP_U0:.4g} (last two rows: 0), u1 = 0, D = A sin(t), "
        f"control_dt {MAP_DT:g} s, {MAP_T:.2f} s, "
        f"stats over t >= {MAP_T0:g} s; dev = v - v_cmd (D0) or omega - omega_cmd (D1); "
        "ideal = D0/cos(theta) or D1 cos^2(theta); "
        f"corrected = dev minus the A = 0 run's dev. Applied = m_eff dv_d/dt + b_v v_d (m_eff {p['m_eff']:.2f} kg, b_v "
        f"{p['b_v']:.1f} N s/m) or I_eff dw_d/dt + b_w w_d (I_eff {p['I_eff']:.3f} kg m^2, b_w {p['b_w']:.2f} N m s); "
        f"traction = mu * wheel load (x L/2 for yaw), mu = 1; torque limit {rb.tau_max:g} N m",
        ["channel", "A", "u0", "corr", "RMS dev / RMS ideal", "RMS(dev - ideal) / RMS ideal", "gain (corrected)",
         "RMS(dev - ideal) / RMS ideal (corrected)", "peak slip_long_l [m/s]", "nominal peak applied [N, N m]",
         "peak applied [N, N m]", "traction [N, N m]", "peak wheel torque [N m]", "servo torque needed [N m]",
         "time at torque limit [s]", "failure"],
        [[r_["channel"], r_["A"], r_["u0"], f"{r_['corr']:.5f}" if math.isfinite(r_["corr"]) else "-", r_["rms_ratio"],
          r_["rel_residual"], r_["gain_corrected"],
          r_["rel_residual_corrected"], r_["peak_slip_long_l"], r_["nominal_peak_applied"], r_["peak_applied"], r_["traction"],
          r_["peak_wheel_torque"], r_["peak_wheel_torque_needed"], r_["time_at_torque_limit_s"], fail(r_)] for r_ in rows],
        md,
    )
    return {"settings": {"control_dt": MAP_DT, "duration_s": MAP_T, "stats_from_s": MAP_T0, "u0": MAP_U0, "u1": 0.0,
                         "initial": [0.0, 0.0, 0.0], "wheel_load_N": wheel_load, "mu": 1.0, "com_behind_axle_m": com_d,
                         "m_d_v_over_b_w": rb.mass * com_d * MAP_U0 / p["b_w"]}, "rows": rows}, text + (
        f"COM {com_d:.4f} m behind the axle: m d v / b_w at v = {MAP_U0:.4g} m/s = {rb.mass * com_d * MAP_U0 / p['b_w']:.4f}\n")


# --- 9. raw speed --------------------------------------------------------------------------------
def check_speed(md: bool) -> tuple[dict, str]:
    m = build()
    n, reps = 20_000, 5

    def setup(rb):
        rb.ctrl(*SPEED_CTRL)

    bulk = timed_steps(m, setup, n, reps)
    loop_times = []
    for _ in range(reps):
        r = Robot(m)
        setup(r)
        d = r.d
        step = mujoco.mj_step
        t0 = time.perf_counter()
        for _ in range(n):
            step(m, d)
        loop_times.append(time.perf_counter() - t0)
    rows = [
        {"mode": "mj_step(m, d, nstep=20000)", "median_s": statistics.median(bulk), "times_s": bulk},
        {"mode": "20000 x mj_step(m, d) from Python", "median_s": statistics.median(loop_times), "times_s": loop_times},
    ]
    for r_ in rows:
        r_["steps_per_s"] = n / r_["median_s"]
        r_["steps_per_s_best"] = n / min(r_["times_s"])
        r_["us_per_step"] = 1e6 * r_["median_s"] / n
    text = table(
        f"9. Raw speed: scene as modelled, robot driving (ctrl {SPEED_CTRL[0]:.4g}, {SPEED_CTRL[1]:.4g} rad/s), {n} steps, "
        f"median of {reps} runs",
        ["mode", "median [s]", "steps/s (median)", "steps/s (best)", "us/step (median)"],
        [[r_["mode"], r_["median_s"], r_["steps_per_s"], r_["steps_per_s_best"], r_["us_per_step"]] for r_ in rows],
        md,
    )
    return {"settings": {"steps": n, "reps": reps}, "rows": rows}, text


CHECKS = (
    ("1_integrator", check_integrator),
    ("2_wheel_geometry", check_wheels),
    ("3_caster", check_caster),
    ("4_friction_cone", check_cone),
    ("5_traction", check_traction),
    ("6_servo", check_servo),
    ("7_odometry", check_odometry),
    ("8_servo_inverse", check_mapping),
    ("9_speed", check_speed),
)


def _plain(x):
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def configure(robot: str) -> None:
    """Point the checks at ``models/ROBOT/scene.xml`` and scale the commanded speeds, pushes and
    disturbance amplitudes by the robot's envelope over warehouse_amr's (1.0 for warehouse_amr)."""
    global ROBOT, SCENE, RESULTS, S_W, S_V, S_OMEGA, RAMP_W, SPIN_W, DRIVE_V, STEP_W, ARC_V, ARC_W, MAP_U0, MAP_D0, MAP_D1
    global SPEED_CTRL
    ROBOT = robot
    SCENE = ROOT / "models" / robot / "scene.xml"
    name = "model_checks.json" if robot == "warehouse_amr" else f"model_checks_{robot}.json"
    RESULTS = ROOT / "benchmarks" / "results" / name
    r = Robot(build())
    w_max = float(r.m.actuator_ctrlrange[r.al, 1])
    S_W, S_V, S_OMEGA = w_max / REF_W_MAX, r.R * w_max / REF_V_MAX, 2.0 * r.R * w_max / r.L / REF_OMEGA_MAX
    RAMP_W, SPIN_W, STEP_W = 15.0 * S_W, 5.0 * S_W, 10.0 * S_W
    SPEED_CTRL = (6.0 * S_W, 7.0 * S_W)
    DRIVE_V, ARC_V, MAP_U0 = 1.0 * S_V, 0.5 * S_V, 0.5 * S_V
    ARC_W = 0.5 * S_OMEGA
    MAP_D0 = tuple(a * S_V for a in (0.02, 0.1, 0.3))
    MAP_D1 = tuple(a * S_OMEGA for a in (0.05, 0.2, 0.5))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="warehouse_amr", help="a bundled robot: a folder of models/ (default warehouse_amr)")
    ap.add_argument("--markdown", action="store_true", help="print the tables as Markdown")
    ap.add_argument("--only", default="", help="comma-separated check numbers to run (default: all); JSON is not written")
    args = ap.parse_args(argv)
    only = {s.strip() for s in args.only.split(",") if s.strip()}
    if not (ROOT / "models" / args.robot / "scene.xml").is_file():
        print(f"model_checks.py: --robot: expected a folder of models/ with a scene.xml, got {args.robot!r}", file=sys.stderr)
        return 2
    configure(args.robot)
    t_start = time.perf_counter()
    out = {
        "command": " ".join([".venv/bin/python", "benchmarks/model_checks.py", *(argv if argv is not None else sys.argv[1:])]),
        "timestamp": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "versions": {"python": platform.python_version(), "mujoco": mujoco.__version__, "numpy": np.__version__},
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "robot": ROBOT,
        "scene": str(SCENE.relative_to(ROOT)),
        "envelope_scale": {"wheel_speed": S_W, "forward_speed": S_V, "yaw_rate": S_OMEGA},
        "source_sha256": {
            str(f.relative_to(ROOT)): hashlib.sha256(f.read_bytes()).hexdigest()
            for f in (SCENE, SCENE.with_name(f"{ROBOT}.xml"), ROOT / "ftctrl" / "plants" / "inverse_map.py",
                      *sorted((ROOT / "ftctrl" / "plants" / "mujoco").glob("*.py")))
        },
        "checks": {},
    }
    for key, fn in CHECKS:
        if only and key.split("_")[0] not in only:
            continue
        t0 = time.perf_counter()
        MD_TABLES.clear()
        res, text = fn(args.markdown)
        res["table_markdown"] = "\n".join(MD_TABLES)
        res["wall_s"] = time.perf_counter() - t0
        out["checks"][key] = res
        print(text)
        print(f"({key}: {res['wall_s']:.1f} s)\n", flush=True)
    out["total_wall_s"] = time.perf_counter() - t_start
    print(f"total wall time: {out['total_wall_s']:.1f} s")
    if not only:
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        RESULTS.write_text(json.dumps(_plain(out), indent=1) + "\n")
        print(f"wrote {RESULTS.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
