"""The single MuJoCo plant: one robot, stepped by ``mj_step`` in the calling thread.

Per control step (the maths in :mod:`.maths`, :mod:`.wrench` and
:mod:`ftctrl.plants.inverse_map`, shared with :mod:`.batch`):

1. the controller's ``(u0, u1)`` become ``(v, omega)`` through the inverse of (8) at the heading
   the controller saw (with D0, D1 added first under ``disturbance_mapping: wheel_velocity``),
   then saturated wheel speed commands, rate limited if ``mujoco.rate_limit`` is on;
2. the disturbance wrench is written on the chassis (``xfrc_applied``, held over the step), and
   the force and yaw torque it asks of the wheels logged against their traction;
3. ``control_dt / timestep`` physics steps run in one ``mj_step`` call;
4. the step fails on a MuJoCo warning, a non-finite or blown-up pose or a flipped robot, and
   the controller gets the chained state of the chosen feedback (ground truth or odometry,
   plus noise), failing at the tan(theta) singularity of that heading.

The pose is the chassis free joint, read by name (``data.joint(root).qpos``); the velocities,
wheel angles and torques are the model's own sensors where it has them (:func:`.model.find_sensors`).
"""

from __future__ import annotations

import math
from array import array

import mujoco
import numpy as np

from ...config import ConfigError
from ...disturbances import Disturbance
from ...mathops import SCALAR
from ..base import Plant, RunFailure
from ..inverse_map import DiffDrive, chained_to_unicycle, rate_limit, wheel_commands, wheel_velocity_inputs
from . import model as mdl
from .columns import RATE_COLUMNS, TRACTION_COLUMNS
from .config import MujocoSpec
from .maths import (
    chassis_pose,
    disturbance_singularity_reason,
    failure_reason,
    heading_ok,
    odometry,
    singularity_reason,
    slips,
    traction_ratios,
    warning_reason,
)
from .sensors import GZ, POS_L, POS_R, TORQUE_L, TORQUE_R, VEL_L, VEL_R, VX, VY, sensor_index
from .wrench import RawForces, ServoInverse, nominal_demand, push_forces, sample_wrench, servo_inverse, traction_of

_MJ_STEP = mujoco.mj_step  # the compiled path calls MuJoCo's C mj_step itself: only where this one is in use


class MujocoPlant(Plant):
    """The physics plant. See the module docstring for what happens in a control step.

    Args:
        cfg: the ``mujoco:`` settings; initial: (x, y, theta) of the axle midpoint / chassis
        origin; disturbance: D0, D1 (applied through ``cfg.disturbance_mapping``); dt: control
        interval [s]; n_steps; theta_margin, state_limit: failure thresholds as for the ideal plant;
        model: a compiled model to use instead of building one; settle: reset (settle and place)
        now (False for :class:`~.batch.MujocoPlantBatch`'s per-config prototypes, never stepped).

    With ``mujoco.timestep`` null and a ``control_dt`` that is not a whole multiple of the model's
    timestep, the plant uses :func:`~.model.compatible_timestep` and says so in ``timestep_note``.
    """

    name = "mujoco"
    state_coordinates = "chained"  # the fed state: z of the feedback pose through (8), or the pose itself
    input_coordinates = "chained"  # or "unicycle": (v, omega) held (the constructor's ``inputs``)
    # the time-series columns, in this order (``columns`` adds D0 and D1)
    COLUMNS = ("x", "y", "theta", "v", "omega", "wheel_vel_l", "wheel_vel_r", "torque_l", "torque_r", "slip_lateral",
               "slip_long_l", "slip_long_r", "v_cmd", "omega_cmd", "wheel_cmd_l", "wheel_cmd_r", "saturated", "wheel_pos_l",
               "wheel_pos_r")
    # columns only some runs have: the traction ratios (a disturbance wrench or raw forces), the
    # rate limit's flag (``mujoco.rate_limit`` on)
    TRACTION_COLUMNS, RATE_COLUMNS = TRACTION_COLUMNS, RATE_COLUMNS

    def __init__(
        self,
        cfg: MujocoSpec,
        initial,
        disturbance: Disturbance,
        dt: float,
        n_steps: int,
        theta_margin: float = 1e-3,
        state_limit: float = 1e6,
        model: mujoco.MjModel | None = None,
        settle: bool = True,
        inputs: str = "chained",
    ):
        if inputs not in ("chained", "unicycle"):
            raise ValueError(f"unknown input coordinates {inputs!r}")
        self.input_coordinates = self.state_coordinates = inputs
        self._chained = inputs == "chained"
        self.cfg = cfg
        self.model = model if model is not None else mdl.build_model(cfg)
        self.timestep_note: str | None = None  # set when the model's timestep was adapted to dt
        if model is None and cfg.timestep is None:  # the model file's timestep, not the user's
            h, self.timestep_note = mdl.adapted_timestep(float(self.model.opt.timestep), float(dt))
            self.model.opt.timestep = h  # a runtime option: the same as compiling with it
        self.data = d = mujoco.MjData(self.model)
        self.dt = float(dt)
        self.n_steps = int(n_steps)
        self.n_sub = mdl.steps_per_control(self.model, dt)
        self.initial = tuple(float(v) for v in initial)
        self.theta_max = math.pi / 2 - theta_margin
        self.state_limit = state_limit
        self.geo = geo = mdl.RobotGeometry(self.model, cfg)
        self.drive = DiffDrive(geo.radius, geo.track, geo.w_max, cfg.saturation)
        names = cfg.robot
        self.chassis = int(self.model.body(names.chassis).id)
        root = self.model.joint(names.root_joint)
        if root.type[0] != mujoco.mjtJoint.mjJNT_FREE:
            raise ConfigError("mujoco.robot.root_joint", "the name of a free joint", names.root_joint)
        self.root_q = int(root.qposadr[0])  # (for the batch's bound qpos)
        # live views, fetched once: the free joint (by name), the measurement sensors, the warnings
        self._root = d.joint(names.root_joint).qpos
        lo, hi, self.sensor_offsets = sensor_index(self.model, names)
        self._sens = d.sensordata[lo:hi]
        self._warn = d.warning.number
        self._ctrl = d.ctrl
        self._xfrc = d.xfrc_applied
        self._xrow = d.xfrc_applied[self.chassis]
        self._act_l, self._act_r = geo.act_l, geo.act_r
        self._one_step = self.n_sub == 1
        self._odometry = cfg.feedback == "odometry"
        nz = cfg.noise
        self._noise = (nz.position_std, nz.heading_std) if (nz.position_std > 0 or nz.heading_std > 0) else None
        # the disturbance: servo_inverse wrench per step, raw forces
        servo = ServoInverse.of(self.model, self.chassis, geo)
        self.m_eff, self.I_eff, self.b_v, self.b_w = servo.m_eff, servo.I_eff, servo.b_v, servo.b_w
        self._wrench, self.D_at = sample_wrench(disturbance, self.dt, self.n_steps)
        d0, d1 = self._wrench[0], self._wrench[1]
        self._use_d = cfg.disturbance_mapping == "servo_inverse" and bool(np.any(d0) or np.any(d1))
        self._servo_args = (self.m_eff, self.I_eff, self.b_v, self.b_w)
        self._wrench_k = None  # D0, D1 and rates as array("d"): indexing gives floats (made at reset)
        forces = cfg.forces + push_forces(cfg.pushes, self.model, geo, self.chassis, self.dt, self.n_steps)
        self._forces = RawForces(forces, self.model, self.chassis, self.dt, self.n_steps) if forces else None
        # wheel_velocity: D0, D1 (at the hold starts) added to the inputs; a unicycle controller
        # then meets D0 / cos(theta), singular at +-pi/2 (a failure there, as on the ideal plant)
        self._wheel_body = cfg.disturbance_mapping == "body"
        self._wheel_d = cfg.disturbance_mapping in ("wheel_velocity", "body") and bool(
            np.any(self.D_at[0]) or np.any(self.D_at[1]))
        self._d_hold = tuple(self.D_at[i].tolist() for i in range(2)) if self._wheel_d else None
        self._d0_singular = self._wheel_d and not self._chained and not self._wheel_body and bool(np.any(self.D_at[0]))
        # the rate limit on the wheel set-points: per step at most accel * dt
        rl = cfg.rate_limit
        self._rate_mode = rl.mode
        self.rate_accel = None
        if rl.mode != "off":
            self.rate_accel = rl.accel if rl.accel is not None else geo.torque_limit / servo.wheel_inertia(geo.radius, geo.track)
            self._dw = self.rate_accel * self.dt
        self._set_traction()
        if settle:  # False only for a batch's prototypes, which are never stepped themselves
            self.reset()

    def _set_traction(self) -> None:
        """The traction: what the wheels carry, for runs with forces (measured once, after a settle),
        the metrics' constants and the extra columns (part of the set-up)."""
        cfg, geo = self.cfg, self.geo
        self.traction = traction_of(self.model, geo, cfg.settle_time) if (self._use_d or self._forces is not None) else None
        nominal = {}
        if self._use_d:  # the demand at heading 0: what the disturbance asks whatever the heading (the force's least)
            f0, t0 = nominal_demand(self._wrench, *self._servo_args)
            nominal = {"traction_force_ratio_nominal": float(f0) / self.traction.force,
                       "traction_torque_ratio_nominal": float(t0) / self.traction.torque}
        self.metric_constants = {**(self.traction.metrics() if self.traction else {}), **nominal,
                                 **({"rate_limit_accel": self.rate_accel} if self.rate_accel is not None else {})}
        self.extra_columns = ((self.TRACTION_COLUMNS if self.traction else ())
                              + (self.RATE_COLUMNS if self.rate_accel is not None else ()))

    # --- state -------------------------------------------------------------------------------
    def reset(self):
        if getattr(self, "_fresh", False):  # built (or reset) and not stepped since: nothing to redo
            return self._z
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        # settle on the wheels at the origin, then place at the initial pose (yaw about z only)
        n_settle = int(round(self.cfg.settle_time / m.opt.timestep))
        if n_settle:
            mujoco.mj_step(m, d, nstep=n_settle)
        x, y, th = self.initial
        root = self._root  # the free joint's (x, y, z, w, qx, qy, qz)
        root[0] = x
        root[1] = y
        root[3:7] = [math.cos(th / 2), 0.0, 0.0, math.sin(th / 2)]
        d.qvel[:] = 0.0
        d.time = 0.0
        if m.na:
            d.act[:] = 0.0
        mujoco.mj_forward(m, d)
        self._rng = np.random.default_rng(self.cfg.noise.seed)
        if self._use_d and self._wrench_k is None:
            self._wrench_k = tuple(array("d", w.tobytes()) for w in self._wrench)
        self._odo = (x, y, th)
        self._enc = (float(d.qpos[self.geo.qadr_l]), float(d.qpos[self.geo.qadr_r]))
        # the log, one row per step: x, y, theta, v_cmd, omega_cmd, wheel_cmd_l, wheel_cmd_r,
        # saturated (floats, appended), and the measurement sensors (rows of a preallocated array)
        # (a list: list.extend of a tuple is about 7x faster than array("d").extend's, and no tuple
        # is kept per step; np.array of the flat list is the one conversion, in columns())
        self._rows: list = []  # 8 floats a row, flat
        self._extra_rows: list[tuple] = []  # the extra_columns of each row
        self._prev_cmd = (0.0, 0.0)  # the wheel set-points of the step before (the rate limit's reference)
        self._sens_log = np.empty((max(self.n_steps, 1), self._sens.shape[0]))
        self._pose = (x, y, th)
        self._theta_fb = th
        self._z = self._feedback()
        self._fresh = True
        # per-step constants: the mj_step call (looked up here, so a wrapped mujoco.mj_step is seen),
        # its arguments, the warning counters of a clean run, whether a wrench is written each step
        self._mj_step = mujoco.mj_step
        self._mj_args = (m, d) if self._one_step else (m, d, self.n_sub)
        self._no_warn = [0] * len(self._warn)
        self._pushed = self._use_d or self._forces is not None
        plain = not (self._wheel_d or self._pushed or self._odometry) and self.rate_accel is None and self._noise is None
        self.step = self._plain_step() if plain else self._step  # (an instance attribute: the class's step is _step)
        self._plain = self.step if plain else None  # (the configuration the compiled path covers: compiled_runner)
        return self._z

    def compiled_runner(self, controller, n_steps: int):
        """The compiled per-step path of this run (:mod:`.compiled`, :mod:`ftctrl.compiled`), or
        ``None``: numba absent or switched off, a configuration other than :meth:`_plain_step`'s,
        a law that does not translate, or a run too short for the compile."""
        from ... import compiled as fast

        if self._plain is None or self.step is not self._plain or self._mj_step is not _MJ_STEP or not fast.worth(n_steps):
            return None  # (also where the step or mujoco.mj_step was replaced: the Python path sees the replacement)
        from .compiled import runner

        return runner(self, controller, n_steps)

    def _failure_after_step(self) -> RunFailure | None:
        """The failure :meth:`_plain_step` raises after its ``mj_step`` in the present state (where
        the compiled loop stopped), or ``None`` (nothing it would raise)."""
        if self._warn.tolist() != self._no_warn:
            return RunFailure(warning_reason(mdl.WARNINGS, self._warn.tolist()), self._state_dict())
        x, y, _, w, qx, qy, qz = self._root.tolist()
        th, up, ok = chassis_pose(SCALAR, x, y, w, qx, qy, qz, self.state_limit)
        if not ok:
            reason = failure_reason(x, y, up, self.state_limit)
            return RunFailure(reason, self._state_dict()) if reason else None
        self._pose = self._z = (x, y, th)
        self._theta_fb = th
        if self._chained and not heading_ok(th, self.theta_max):
            return RunFailure(singularity_reason(self.theta_max), self._state_dict())
        return None

    def true_pose(self) -> tuple[float, float, float]:
        """The free joint, read by name: (x, y) of the chassis frame, heading from its quaternion."""
        x, y, _, w, qx, qy, qz = self._root.tolist()
        return x, y, chassis_pose(SCALAR, x, y, w, qx, qy, qz, self.state_limit)[0]

    def _feedback(self):
        """Chained state from the chosen source (ground truth or odometry), plus noise."""
        x, y, th = self._odo if self._odometry else self._pose
        if self._noise is not None:
            e0, e1, e2 = self._rng.standard_normal(3).tolist()
            ps, hs = self._noise
            x, y, th = x + ps * e0, y + ps * e1, th + hs * e2
        self._theta_fb = th
        if not self._chained:  # a unicycle controller is fed the pose: nothing is singular but D0 / cos(theta)
            if self._d0_singular and not heading_ok(th, self.theta_max):
                raise RunFailure(disturbance_singularity_reason(self.theta_max), self._state_dict())
            return (x, y, th)
        if not heading_ok(th, self.theta_max):
            raise RunFailure(singularity_reason(self.theta_max), self._state_dict())
        return (x, y, math.tan(th))

    def _state_dict(self) -> dict[str, float]:
        x, y, th = self.true_pose()
        return {"x": x, "y": y, "theta": th, "theta_feedback": self._theta_fb, "t": float(self.data.time)}

    def _apply_wrench(self, k: int, theta: float):
        """Overwrite the chassis (and pushed bodies') ``xfrc_applied`` for control step k; returns
        the horizontal force ``(F_x, F_y)`` [N] and the yaw torque [N m] applied (raw forces: summed
        over the pushed bodies, the torque about the chassis origin, the axle midpoint, about which
        the wheels' traction turns the robot)."""
        forces = self._forces
        fx = fy = tau = 0.0
        if forces is not None:
            self._xfrc[forces.bodies] = 0.0
        if self._use_d:
            d0, d1, r0, r1 = self._wrench_k
            fx, fy, tau = servo_inverse(SCALAR, theta, d0[k], d1[k], r0[k], r1[k], *self._servo_args)
            row = self._xrow  # (F_x, F_y, F_z, tau_x, tau_y, tau_z); only these three are ever non-zero
            row[0] = fx
            row[1] = fy
            row[5] = tau
        if forces is not None:
            forces.add(self.data, k)
            rows = self._xfrc[forces.bodies]  # each about its body's centre of mass: the moment about the axle midpoint
            r = self.data.xipos[forces.bodies] - self.data.xpos[self.chassis]
            fx, fy = float(rows[:, 0].sum()), float(rows[:, 1].sum())
            tau = float((rows[:, 5] + r[:, 0] * rows[:, 1] - r[:, 1] * rows[:, 0]).sum())
        return fx, fy, tau

    def step(self, k, u0, u1):
        """Hold ``(u0, u1)`` over control step ``k``; the fed state after it (module docstring).
        :meth:`reset` binds the step of the run's configuration in its place."""
        self.reset()
        return self.step(k, u0, u1)

    def _plain_step(self):
        """:meth:`_step` for the common configuration (ground-truth feedback without noise, no
        wheel-velocity disturbance, no wrench or raw forces, no rate limit): the same arithmetic
        in the same order, with the per-step objects bound once here (made by :meth:`reset`:
        the log and the sensor rows are the new run's) and no branch on the configuration."""
        plant = self
        chained, drive, theta_max, lim = self._chained, self.drive, self.theta_max, self.state_limit
        ctrl, act_l, act_r, sens = self._ctrl, self._act_l, self._act_r, self._sens
        log_row, mj_step, mj_args = self._rows.extend, self._mj_step, self._mj_args
        warnings, no_warn, root = self._warn.tolist, self._no_warn, self._root.tolist
        tan = math.tan

        def step(k, u0, u1):
            plant._fresh = False
            x, y, th = plant._pose  # the row at t_k: the pose after the last step (= the feedback)
            v, om = chained_to_unicycle(SCALAR, u0, u1, th) if chained else (u0, u1)  # (8) inverted
            wl, wr, sat = wheel_commands(SCALAR, v, om, drive)
            ctrl[act_l] = wl
            ctrl[act_r] = wr
            log_row((x, y, th, v, om, wl, wr, sat))
            try:
                plant._sens_log[k] = sens  # the sensors, evaluated at the start of the last physics step
            except IndexError:  # stepped past n_steps: grow the log
                plant._sens_log = np.concatenate([plant._sens_log, np.empty_like(plant._sens_log)])
                plant._sens_log[k] = sens
            mj_step(*mj_args)
            if warnings() != no_warn:
                raise RunFailure(warning_reason(mdl.WARNINGS, warnings()), plant._state_dict())
            x, y, _, w, qx, qy, qz = root()
            th, up, ok = chassis_pose(SCALAR, x, y, w, qx, qy, qz, lim)
            if not ok:
                reason = failure_reason(x, y, up, lim)
                if reason:  # None: only the tilt is NaN (MuJoCo warns on a NaN state)
                    raise RunFailure(reason, plant._state_dict())
            plant._pose = plant._z = z = (x, y, th)
            plant._theta_fb = th
            if chained:
                if not heading_ok(th, theta_max):
                    raise RunFailure(singularity_reason(theta_max), plant._state_dict())
                plant._z = z = (x, y, tan(th))
            return z

        return step

    def _step(self, k, u0, u1):
        """The general step (every option), :meth:`_plain_step` for the common configuration."""
        self._fresh = False
        th_fb = self._theta_fb
        if self._chained:
            v, om = chained_to_unicycle(SCALAR, u0, u1, th_fb)  # (8) inverted, at the feedback heading
        else:
            v, om = u0, u1
        if self._wheel_d:  # D0, D1 as wheel-velocity errors: on the set-points, not in v_cmd, omega_cmd
            d0, d1 = self._d_hold
            wl, wr, sat = wheel_commands(SCALAR, *wheel_velocity_inputs(SCALAR, u0, u1, d0[k], d1[k], th_fb,
                                                                         self._chained, self._wheel_body), self.drive)
        else:
            wl, wr, sat = wheel_commands(SCALAR, v, om, self.drive)
        extra = ()
        if self.rate_accel is not None:
            wl, wr, limited = rate_limit(SCALAR, wl, wr, *self._prev_cmd, self._dw, self._rate_mode, self.drive.w_max)
            self._prev_cmd = (wl, wr)
            extra = (float(limited),)
        ctrl = self._ctrl
        ctrl[self._act_l] = wl
        ctrl[self._act_r] = wr
        # the row at t_k: the pose after the last step; the sensors, which MuJoCo evaluated at
        # the start of the last physics step (at most one timestep old)
        x, y, th = pose = self._pose
        self._rows.extend((*pose, v, om, wl, wr, sat))
        try:
            self._sens_log[k] = self._sens
        except IndexError:  # stepped past n_steps: grow the log
            self._sens_log = np.concatenate([self._sens_log, np.empty_like(self._sens_log)])
            self._sens_log[k] = self._sens
        if self._pushed:  # a disturbance wrench or raw forces
            fx, fy, tau = self._apply_wrench(k, th)  # overwritten every control step, held over it
            extra = (*traction_ratios(fx, fy, tau, self.traction.force, self.traction.torque), *extra)
        if extra:
            self._extra_rows.append(extra)
        self._mj_step(*self._mj_args)  # one call for the n_sub physics steps (without nstep when 1: cheaper)
        if self._warn.tolist() != self._no_warn:
            raise RunFailure(warning_reason(mdl.WARNINGS, self._warn.tolist()), self._state_dict())
        x, y, _, w, qx, qy, qz = self._root.tolist()
        th, up, ok = chassis_pose(SCALAR, x, y, w, qx, qy, qz, self.state_limit)
        if not ok:
            reason = failure_reason(x, y, up, self.state_limit)
            if reason:  # None: only the tilt is NaN, not a failure on its own (MuJoCo warns on a NaN state)
                raise RunFailure(reason, self._state_dict())
        self._pose = (x, y, th)
        if self._odometry:  # encoders: the wheel angles after the step
            q = self.data.qpos
            ql, qr = float(q[self.geo.qadr_l]), float(q[self.geo.qadr_r])
            self._odo = odometry(SCALAR, self._odo, self._enc, ql, qr, self.geo.radius, self.geo.track)
            self._enc = (ql, qr)
        elif self._noise is None and self._chained:  # ground truth, no noise: _feedback's common case, inline
            self._theta_fb = th
            if not heading_ok(th, self.theta_max):
                raise RunFailure(singularity_reason(self.theta_max), self._state_dict())
            self._z = z = (x, y, math.tan(th))
            return z
        self._z = self._feedback()
        return self._z

    def columns(self, z, start, stop):
        rows = np.array(self._rows[8 * start : 8 * stop], dtype=float).reshape(-1, 8)  # (a copy: the log grows on)
        s = self._sens_log[start : start + rows.shape[0]][:, self.sensor_offsets]
        lat, long_l, long_r = slips(s[:, VX], s[:, VY], s[:, GZ], s[:, VEL_L], s[:, VEL_R], self.geo.radius,
                                    self.geo.track)
        cols = {"x": rows[:, 0], "y": rows[:, 1], "theta": rows[:, 2], "v": s[:, VX], "omega": s[:, GZ],
                "wheel_vel_l": s[:, VEL_L], "wheel_vel_r": s[:, VEL_R], "torque_l": s[:, TORQUE_L],
                "torque_r": s[:, TORQUE_R], "slip_lateral": lat, "slip_long_l": long_l, "slip_long_r": long_r,
                "v_cmd": rows[:, 3], "omega_cmd": rows[:, 4], "wheel_cmd_l": rows[:, 5], "wheel_cmd_r": rows[:, 6],
                "saturated": rows[:, 7], "wheel_pos_l": s[:, POS_L], "wheel_pos_r": s[:, POS_R]}
        cols = {name: np.ascontiguousarray(cols[name]) for name in self.COLUMNS}
        cols["D0"] = self.D_at[0][start:stop]
        cols["D1"] = self.D_at[1][start:stop]
        if self.extra_columns:
            part = self._extra_rows[start : start + rows.shape[0]]
            ex = np.array(part, dtype=float).reshape(-1, len(self.extra_columns))
            cols.update({name: np.ascontiguousarray(ex[:, i]) for i, name in enumerate(self.extra_columns)})
        return cols

    def final_pose(self) -> dict[str, float]:
        x, y, th = self.true_pose()
        return {"x": x, "y": y, "theta": th}
