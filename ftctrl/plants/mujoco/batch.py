"""Many copies of the MuJoCo plant stepped together by ``mujoco.batch.Batch`` (C threads, bound
arrays), for sweeps. The per-step maths is the single plant's (:mod:`.maths`, :mod:`.wrench`,
:mod:`ftctrl.plants.inverse_map`) on arrays with a leading member axis.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ...mathops import ARRAY
from ..inverse_map import DiffDrive, chained_to_unicycle, rate_limit, wheel_commands, wheel_velocity_inputs
from . import members
from . import model as mdl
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
from .plant import MujocoPlant
from .sensors import GZ, POS_L, POS_R, TORQUE_L, TORQUE_R, VEL_L, VEL_R, VX, VY, sensor_index
from .wrench import BatchForces, RawForces, Traction, nominal_demand, push_forces, sample_wrench, servo_inverse, traction_of


def _check_members(cfgs: list, dists: list, B: int) -> None:
    """What a batch cannot hold: a count that is not the batch's, members that differ in more than
    :data:`~ftctrl.plants.mujoco.members.RULES` allows."""
    if len(cfgs) != B or len(dists) != B:
        raise ValueError(f"{B} members but {len(cfgs)} mujoco configs and {len(dists)} disturbances")
    if len({members.shared(c) for c in cfgs}) > 1:
        bad = members.differs(cfgs) or [k for k, r in members.RULES.items() if r.keep]
        raise ValueError(f"batch members differ in mujoco.{', mujoco.'.join(bad)}: a batch holds per member only "
                         f"{', '.join(members.RULES)} (ftctrl.plants.mujoco.members.RULES)")


class MujocoPlantBatch:
    """Many copies of :class:`~.plant.MujocoPlant` stepped together; the controller runs
    vectorised over the members.

    Same arguments as :class:`~.plant.MujocoPlant`, with ``initial`` three arrays of shape
    (batch,), and ``nthread`` threads (0: all CPUs). ``cfg`` and ``disturbance`` may be one for
    all members or a list, one per member: members then differ in the :data:`~.members.RULES`
    model parameters (each runs on its own compiled model, ``Batch.set_models``), in what the plant
    applies per member (noise, raw ``mujoco.forces`` and ``mujoco.pushes``: each member's own
    ``xfrc_applied``, :class:`~.wrench.BatchForces`) and in their disturbance; every other
    ``mujoco:`` setting must be equal (ValueError otherwise). ``step`` returns the new chained
    state and a mask of the members that failed this step (as
    :class:`~ftctrl.plants.ideal.IdealPlantBatch`). Physics metrics (peak torque, saturation time,
    slip) are accumulated as the members run.
    """

    name = "mujoco"
    state_coordinates = "chained"  # the fed state: z of the feedback pose through (8), or the pose itself
    input_coordinates = "chained"  # or "unicycle": (v, omega) held (set by the constructor's ``inputs``)
    # per-row columns the plant produces in a step, for the metrics (ftctrl.metrics.Physics)
    step_columns = ("torque_l", "torque_r", "saturated", "slip_lateral", "slip_long_l", "slip_long_r")

    # the rest of MujocoPlant.COLUMNS, logged per row with ``full_log`` (for loop.simulate_batch)
    FULL_COLUMNS = ("x", "y", "theta", "v", "omega", "wheel_vel_l", "wheel_vel_r", "v_cmd", "omega_cmd", "wheel_cmd_l",
                    "wheel_cmd_r", "wheel_pos_l", "wheel_pos_r", "D0", "D1")

    def __init__(self, cfg, initial, disturbance, dt, n_steps, theta_margin=1e-3, state_limit=1e6, nthread=0,
                 inputs: str = "chained", full_log: bool = False):
        if inputs not in ("chained", "unicycle"):
            raise ValueError(f"unknown input coordinates {inputs!r}")
        self.input_coordinates = self.state_coordinates = inputs

        self.x0, self.y0, self.th0 = (np.asarray(v, dtype=float) for v in initial)
        B = self.batch = self.x0.shape[0]
        cfgs = list(cfg) if isinstance(cfg, (list, tuple)) else [cfg] * B
        dists = list(disturbance) if isinstance(disturbance, (list, tuple)) else [disturbance] * B
        _check_members(cfgs, dists, B)
        # what the plant applies per member (members.RULES, how "plant": noise, pushes, forces) is
        # read from each member's own config; the models from the rest (members.model_part)
        mine, cfgs = cfgs, [members.model_part(c) for c in cfgs]
        # members that differ only in a per-simulation field (members.RULES, how "field": the
        # wheel friction) share one model and get it per simulation (Batch.expand: no model copies);
        # others get a model each
        friction = None
        only_friction = set(members.varying(cfgs)) == {"friction"} and not members.differs(cfgs)
        if all(c.friction is not None for c in cfgs) and only_friction:
            friction = np.array([c.friction for c in cfgs])
            cfgs = [cfgs[0]] * B
        protos: dict = {}  # one plant (compiled model) per distinct model config
        for c, dist in zip(cfgs, dists):
            if c not in protos:
                protos[c] = MujocoPlant(c, (0.0, 0.0, 0.0), dist, dt, n_steps, theta_margin, state_limit, settle=False)
        self.proto = p = protos[cfgs[0]]
        sig = mdl.layout(p.model)
        if any(mdl.layout(q.model) != sig or q.n_sub != p.n_sub for q in protos.values()):
            raise ValueError("batch members' models differ in layout or timestep (e.g. payload_mass 0 and > 0)")
        self.cfg, self.dt, self.n_steps, self.n_sub = cfgs[0], p.dt, p.n_steps, p.n_sub
        self.theta_max, self.state_limit = p.theta_max, state_limit
        # per-member constants (scalars when every member shares one config)
        each = [protos[c] for c in cfgs]

        def per_member(get):
            return get(p) if len(protos) == 1 else np.array([get(q) for q in each])

        self.m_eff, self.I_eff = per_member(lambda q: q.m_eff), per_member(lambda q: q.I_eff)
        self.b_v, self.b_w = per_member(lambda q: q.b_v), per_member(lambda q: q.b_w)
        self.radius, self.track = per_member(lambda q: q.geo.radius), per_member(lambda q: q.geo.track)
        self.w_max = per_member(lambda q: q.drive.w_max)
        self.drive = DiffDrive(self.radius, self.track, self.w_max, self.cfg.saturation)  # per-member arrays or floats
        self._set_disturbance(p, dists, dt, n_steps)
        # wheel_velocity: D0, D1 added to the inputs (as MujocoPlant); D0 / cos(theta) for a unicycle controller
        any_d = bool(np.any(self.D_at[0]) or np.any(self.D_at[1]))
        self._wheel_body = self.cfg.disturbance_mapping == "body"
        self._wheel_d = self.cfg.disturbance_mapping in ("wheel_velocity", "body") and any_d
        self._d0_singular = self._wheel_d and inputs == "unicycle" and not self._wheel_body and bool(np.any(self.D_at[0]))
        self._singular_reason = (disturbance_singularity_reason if inputs == "unicycle" else singularity_reason)(self.theta_max)
        # the rate limit (per member: the torque limit and the inertias may differ)
        self._rate_mode = self.cfg.rate_limit.mode
        self.rate_accel = per_member(lambda q: q.rate_accel) if self._rate_mode != "off" else None
        self._dw = self.rate_accel * self.dt if self.rate_accel is not None else None
        consts = self._traction_constants(protos, each, friction, mine)
        if self.rate_accel is not None:
            consts = [{**c, "rate_limit_accel": float(a)} for c, a in zip(consts, np.broadcast_to(self.rate_accel, (B,)))]
        self.metric_constants = consts[0] if all(c == consts[0] for c in consts) else consts
        self.step_columns = (*self.step_columns, *(p.TRACTION_COLUMNS if self.traction is not None else ()),
                             *(p.RATE_COLUMNS if self.rate_accel is not None else ()))
        self._set_noise(mine)
        # the controller sees something other than the true pose: the loop also logs the pose
        self.metric_columns = ("x", "y", "theta") if (self._noisy or self.cfg.feedback == "odometry") else ()
        # full_log: every column of MujocoPlant's time series, per row, so that loop.simulate_batch gives each
        # member the trajectory a single run gives (the pose only once where metric_columns logs it)
        self._full = tuple(c for c in self.FULL_COLUMNS if c not in self.metric_columns) if full_log else ()
        self.step_columns = (*self.step_columns, *self._full)
        self._bind(p, protos, each, friction, nthread)
        self.reset()

    def _set_disturbance(self, p, dists, dt, n_steps) -> None:
        """Per-member disturbance wrench: (n_steps,) arrays when shared, (n_steps, batch) otherwise."""
        if all(d is dists[0] for d in dists):
            self._wrench, self._use_d, self.D_at = p._wrench, p._use_d, p.D_at
            self.d_bounds = dists[0].bounds()
        else:
            cache: dict = {}  # one sample per distinct disturbance object
            for d in dists:
                if id(d) not in cache:
                    cache[id(d)] = sample_wrench(d, dt, n_steps)
            parts = [cache[id(d)] for d in dists]
            self._wrench = tuple(np.stack([w[j] for w, _ in parts], axis=1) for j in range(4))
            self.D_at = tuple(np.stack([a[j] for _, a in parts], axis=1) for j in range(2))
            any_d = bool(np.any(self._wrench[0]) or np.any(self._wrench[1]))
            self._use_d = self.cfg.disturbance_mapping == "servo_inverse" and any_d
            self.d_bounds = [d.bounds() for d in dists]  # per member, for the metrics

    def _traction_constants(self, protos: dict, each: list, friction, mine: list) -> list[dict]:
        """Raw forces and pushes per member (its seed, its friction and mass, into xfrc_applied);
        traction per member (the normal load of its model, the friction of its model or its own)
        and each member's metric constants from it."""
        B, p = self.batch, self.proto
        raw = (_raw_forces(c, q, None if friction is None else float(mu)) for c, q, mu in
               zip(mine, each, friction if friction is not None else [None] * B))  # one member at a time
        forces = BatchForces(raw, p.chassis, B)
        self._forces = forces if any(c.forces or c.pushes.on for c in mine) else None
        self.traction = None
        consts = [{} for _ in range(B)]
        if self._use_d or self._forces is not None:
            for q in protos.values():  # a prototype without a disturbance of its own has not measured it
                if q.traction is None:
                    q.traction = traction_of(q.model, q.geo, q.cfg.settle_time)
            mus = friction if friction is not None else [q.traction.mu for q in each]
            tr = [Traction(q.traction.normal_load, float(mu), q.traction.track) for q, mu in zip(each, mus)]
            self.traction = (np.array([t.force for t in tr]), np.array([t.torque for t in tr]))
            consts = [t.metrics() for t in tr]
        if self._use_d:
            f0, t0 = (np.broadcast_to(v, (B,)) for v in nominal_demand(self._wrench, self.m_eff, self.I_eff, self.b_v, self.b_w))
            consts = [{**c, "traction_force_ratio_nominal": float(f) / t.force,
                       "traction_torque_ratio_nominal": float(m) / t.torque} for c, t, f, m in zip(consts, tr, f0, t0)]
        return consts

    def _set_noise(self, mine: list) -> None:
        """Feedback noise per member (its own config): each draws what a single run with its seed draws."""
        self.pos_std = np.array([c.noise.position_std for c in mine])
        self.head_std = np.array([c.noise.heading_std for c in mine])
        self._noisy = bool(np.any(self.pos_std > 0) or np.any(self.head_std > 0))
        seeds = sorted({c.noise.seed for c in mine})
        self._seeds = seeds
        self._seed_of = np.array([seeds.index(c.noise.seed) for c in mine])

    def _bind(self, p, protos: dict, each: list, friction, nthread: int) -> None:
        """The batch of simulations (one thread: step in the calling thread; no worker to hand off
        to, see runner's threaded split) and the arrays bound to it."""
        import mujoco.batch

        B = self.batch
        self.sim = mujoco.batch.Batch(p.model, B, nthread=nthread, persistent=nthread != 1)
        if len(protos) > 1:
            self.sim.set_models([q.model for q in each])
        if friction is not None:  # the geoms build_model sets: every geom of the two wheel bodies
            gids = np.flatnonzero(np.isin(p.model.geom_bodyid, [p.geo.body_l, p.geo.body_r]))
            self.sim.expand("geom_friction")[:, gids, 0] = friction[:, None]
        self.qpos, self.qvel, self.ctrl = self.sim.bind("qpos"), self.sim.bind("qvel"), self.sim.bind("ctrl")
        self.xfrc, self.sens, self.time = self.sim.bind("xfrc_applied"), self.sim.bind("sensordata"), self.sim.bind("time")
        self.act = self.sim.bind("act") if p.model.na else None
        if self._forces is not None:  # what RawForces reads of the bodies (their pose before the step)
            self.xpos, self.xmat, self.xipos = self.sim.bind("xpos"), self.sim.bind("xmat"), self.sim.bind("xipos")
        self._warn = self.sim.warning[:, :, 1]  # live (batch, mjNWARNING) warning counters
        lo, hi, offsets = sensor_index(p.model, p.cfg.robot)
        self._sens_cols = slice(lo, hi) if offsets == list(range(hi - lo)) else [lo + i for i in offsets]

    def reset(self):
        if getattr(self, "_fresh", False):
            return self._z0
        p, sim = self.proto, self.sim
        sim.reset()
        self.ctrl[:] = 0.0
        n_settle = int(round(self.cfg.settle_time / p.model.opt.timestep))
        if n_settle:
            sim.step(nstep=n_settle)
        a = p.root_q
        self.qpos[:, a] = self.x0
        self.qpos[:, a + 1] = self.y0
        self.qpos[:, a + 3] = np.cos(self.th0 / 2)
        self.qpos[:, a + 4] = 0.0
        self.qpos[:, a + 5] = 0.0
        self.qpos[:, a + 6] = np.sin(self.th0 / 2)
        self.qvel[:] = 0.0
        self.time[:] = 0.0
        if self.act is not None:
            self.act[:] = 0.0
        sim.forward()
        B = self.batch
        self._odo = (self.x0.copy(), self.y0.copy(), self.th0.copy())
        self._enc = (self.qpos[:, p.geo.qadr_l].copy(), self.qpos[:, p.geo.qadr_r].copy())
        self._rngs = [np.random.default_rng(sd) for sd in self._seeds]
        self._noise_block, self._noise_next = None, 0
        self._pose = (self.x0.copy(), self.y0.copy(), self.th0.copy())
        self._bad = np.full((3, B), np.nan)
        self._reasons = [""] * B
        self._theta_fb = self.th0.copy()
        self._prev_cmd = (np.zeros(B), np.zeros(B))  # the rate limit's reference: at rest
        self._z0 = self._feedback(np.ones(B, dtype=bool))[0]
        self._fresh = True
        return self._z0

    def _feedback(self, alive):
        """The chained state of the chosen feedback (plus noise), and the mask of the members
        ``alive`` whose feedback heading is at the tan(theta) singularity."""
        x, y, th = self._odo if self.cfg.feedback == "odometry" else self._pose
        if self._noisy:
            e = self._draw()
            x = x + self.pos_std * e[:, 0]
            y = y + self.pos_std * e[:, 1]
            th = th + self.head_std * e[:, 2]
        self._theta_fb = th if alive.all() else np.where(alive, th, self._theta_fb)
        if self.input_coordinates == "unicycle":  # the pose itself: nothing is singular but D0 / cos(theta)
            if self._d0_singular:
                return (x, y, th), alive & ~heading_ok(th, self.theta_max)
            return (x, y, th), np.zeros_like(alive)
        singular = alive & ~heading_ok(th, self.theta_max)
        return (x, y, np.tan(th)), singular

    def _draw(self, chunk: int = 1024):
        """This call's three standard normals for every member, (batch, 3): the ``k``-th call
        gives the ``k``-th ``standard_normal(3)`` of its seed's generator, as in a single run
        (drawn ``chunk`` calls at a time per distinct seed: the same sequence)."""
        if self._noise_block is None or self._noise_next >= self._noise_block.shape[1]:
            self._noise_block = np.stack([g.standard_normal((chunk, 3)) for g in self._rngs])
            self._noise_next = 0
        e = self._noise_block[self._seed_of, self._noise_next]
        self._noise_next += 1
        return e

    def metric_values(self):
        """The true pose at the current row (the loop logs it when ``metric_columns`` is set)."""
        return self._pose

    def step(self, k, u0, u1, alive):
        self._fresh = False
        p = self.proto
        full = bool(alive.all())  # the common case: no member has failed, so no masking
        if self.input_coordinates == "chained":
            v_cmd, om_cmd = chained_to_unicycle(ARRAY, u0, u1, self._theta_fb)  # (8) inverted, at the feedback heading
        else:
            v_cmd, om_cmd = u0, u1
        if self._wheel_d:  # D0, D1 as wheel-velocity errors: on the set-points (MujocoPlant.step)
            vw, omw = wheel_velocity_inputs(ARRAY, u0, u1, self.D_at[0][k], self.D_at[1][k], self._theta_fb,
                                            self.input_coordinates == "chained", self._wheel_body)
            wl_c, wr_c, sat = wheel_commands(ARRAY, vw, omw, self.drive)
        else:
            wl_c, wr_c, sat = wheel_commands(ARRAY, v_cmd, om_cmd, self.drive)
        if self._dw is not None:
            wl_c, wr_c, limited = rate_limit(ARRAY, wl_c, wr_c, *self._prev_cmd, self._dw, self._rate_mode, self.w_max)
            self._prev_cmd = (wl_c, wr_c)
        self.ctrl[:, p.geo.act_l] = wl_c
        self.ctrl[:, p.geo.act_r] = wr_c
        self._record(sat)
        forces = self._forces
        if forces is not None:  # as MujocoPlant._apply_wrench: cleared, the servo_inverse wrench, the forces added
            self.xfrc[:, forces.bodies] = 0.0
        if self._use_d:
            d0, d1, r0, r1 = (w[k] for w in self._wrench)
            fx, fy, tau = servo_inverse(ARRAY, self._pose[2], d0, d1, r0, r1, self.m_eff, self.I_eff, self.b_v, self.b_w)
            self.xfrc[:, p.chassis, 0] = fx
            self.xfrc[:, p.chassis, 1] = fy
            self.xfrc[:, p.chassis, 5] = tau
        if forces is not None:
            forces.add(self.xfrc, self.xpos, self.xmat, self.xipos, k)
            fx, fy, tau = forces.wrench(self.xfrc, self.xpos, self.xipos)
        if self.traction is not None:
            self._step_values += traction_ratios(fx, fy, tau, *self.traction)
        if self._dw is not None:
            self._step_values += (np.asarray(limited, dtype=float),)
        if self._full:  # the row at t_k as MujocoPlant logs it: the pose before the step, the sensors, the commands
            self._step_values += self._full_values(k, v_cmd, om_cmd, wl_c, wr_c)
        failed_now, error = self._advance(alive, full)
        q, a = self.qpos, p.root_q
        x, y, qw, qx, qy, qz = q[:, a].copy(), q[:, a + 1].copy(), q[:, a + 3], q[:, a + 4], q[:, a + 5], q[:, a + 6]
        lim = self.state_limit
        th, up, ok = chassis_pose(ARRAY, x, y, qw, qx, qy, qz, lim)  # one combined check (NaN fails every comparison)
        if error or not (ok | ~alive).all():
            for i in np.flatnonzero(alive & ~failed_now & ~ok):  # the reasons only where it fails
                reason = failure_reason(float(x[i]), float(y[i]), float(up[i]), lim)
                if reason:
                    self._reasons[i] = reason
                    failed_now[i] = True
            keep = alive & ~failed_now
            full = False
        else:
            keep = alive
        self._pose = (x, y, th) if full else tuple(np.where(keep, new, old) for new, old in zip((x, y, th), self._pose))
        if self.cfg.feedback == "odometry":
            ql, qr = self.qpos[:, p.geo.qadr_l].copy(), self.qpos[:, p.geo.qadr_r].copy()
            new = odometry(ARRAY, self._odo, self._enc, ql, qr, self.radius, self.track)
            self._odo = tuple(np.where(keep, n, o) for n, o in zip(new, self._odo))
            self._enc = (ql, qr)
        z, singular = self._feedback(keep)
        if singular.any():
            singular &= keep
            for i in np.flatnonzero(singular):
                self._reasons[i] = self._singular_reason
            failed_now |= singular
        if failed_now.any():  # (flatnonzero costs more than any when, as nearly always, none failed)
            for i in np.flatnonzero(failed_now):
                self._bad[:, i] = (x[i], y[i], th[i])
        return z, failed_now

    def _advance(self, alive, full: bool):
        """Step the members ``n_sub`` physics steps: the mask of the members that failed there (a
        MuJoCo error or warning, its reason recorded) and whether any did."""
        failed_now = np.zeros(self.batch, dtype=bool)
        error = False
        try:
            # stepping every member is ~1.5x faster than passing ids, so finished members keep
            # stepping (their results are ignored) until a quarter of the batch has failed
            if full or np.count_nonzero(alive) * 4 >= 3 * self.batch:
                self.sim.step(nstep=self.n_sub)
            else:
                self.sim.step(np.flatnonzero(alive), nstep=self.n_sub)
        except mujoco.batch.SimulationError as err:
            error = True
            for i in err.ids:
                if alive[i]:
                    failed_now[i] = True
                    self._reasons[i] = f"MuJoCo error: {self.sim.error(i)}"
        wn = self._warn
        if wn.any():  # MuJoCo warned (and reset that member's data): a failed run, as in MujocoPlant
            warned = alive & ~failed_now & wn.any(axis=1)
            for i in np.flatnonzero(warned):
                self._reasons[i] = warning_reason(mdl.WARNINGS, wn[i].tolist())
            failed_now |= warned
            error = error or bool(warned.any())
        return failed_now, error

    def _record(self, sat) -> None:
        """The row's physics columns (:attr:`step_columns`) from the sensors, as
        :class:`~.plant.MujocoPlant` logs them: the torques and slips at the start of the step, and
        whether this step's wheel commands saturated."""
        s = self._s = self.sens[:, self._sens_cols].T  # (12, batch); kept for the full log's columns
        lat, long_l, long_r = slips(s[VX], s[VY], s[GZ], s[VEL_L], s[VEL_R], self.radius, self.track)
        self._step_values = (s[TORQUE_L].copy(), s[TORQUE_R].copy(), np.asarray(sat, dtype=float), lat.copy(), long_l, long_r)

    def _full_values(self, k, v_cmd, om_cmd, wl_c, wr_c) -> tuple:
        s = self._s  # this row's sensors, read by _record
        B = self.batch
        d0, d1 = (np.broadcast_to(d[k], (B,)) for d in self.D_at)
        x, y, th = self._pose
        vals = {"x": x, "y": y, "theta": th, "v": s[VX], "omega": s[GZ], "wheel_vel_l": s[VEL_L], "wheel_vel_r": s[VEL_R],
                "v_cmd": v_cmd, "omega_cmd": om_cmd, "wheel_cmd_l": wl_c, "wheel_cmd_r": wr_c, "wheel_pos_l": s[POS_L],
                "wheel_pos_r": s[POS_R], "D0": d0, "D1": d1}
        return tuple(np.broadcast_to(vals[c], (B,)).copy() for c in self._full)

    def columns(self, states, start: int, stop: int, member: int) -> dict:
        """Per-step columns of member ``member`` beyond the logged ones: none (``full_log`` logs them all)."""
        if not self._full:
            raise ValueError("MujocoPlantBatch keeps a full time series only with full_log=True")
        return {}

    def step_values(self) -> tuple:
        """The :attr:`step_columns` of the row the last :meth:`step` ran (the loop logs them)."""
        return self._step_values

    def failure_state(self, i: int) -> tuple[str, dict]:
        x, y, th = (float(v) for v in self._bad[:, i])
        return self._reasons[i], {"x": x, "y": y, "theta": th, "theta_feedback": float(self._theta_fb[i])}

    def true_final(self, i: int) -> dict[str, float]:
        return {"x": float(self._pose[0][i]), "y": float(self._pose[1][i]), "theta": float(self._pose[2][i])}


def _raw_forces(cfg, proto: MujocoPlant, mu: float | None) -> RawForces | None:
    """A member's raw forces and pushes as its single run builds them (:class:`~.plant.MujocoPlant`),
    on its prototype's model (``mu``: its own wheel friction, a per-simulation field)."""
    forces = cfg.forces + push_forces(cfg.pushes, proto.model, proto.geo, proto.chassis, proto.dt, proto.n_steps, mu)
    return RawForces(forces, proto.model, proto.chassis, proto.dt, proto.n_steps) if forces else None
