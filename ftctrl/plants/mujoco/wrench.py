"""The disturbance wrench on the chassis: the paper's D0, D1 through the ``servo_inverse``
mapping (one function for the single and the batch plant), and raw ``mujoco.forces``.

``servo_inverse`` (rationale and measurements in models/warehouse_amr/README.md): in the
unicycle reading D0, D1 perturb the body velocities by ``v_d = D0 / cos(theta)`` and ``w_d = D1
cos^2(theta)``. Against velocity servos of gain kv the linearised body dynamics are ``m_eff dv/dt
= F - b_v (v - v_cmd)`` with ``b_v = 2 kv / R^2`` (and ``I_eff, b_w = kv L^2 / (2 R^2)`` in yaw),
so the force ``F = m_eff dv_d/dt + b_v v_d`` (torque ``I_eff dw_d/dt + b_w w_d``) makes the robot
deviate by exactly ``v_d`` (``w_d``) while the wheels neither slip nor saturate.

The wrench is written into ``xfrc_applied`` every control step and held over it; D0, D1 and
their rates are sampled at the midpoint of each hold.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import mujoco
import numpy as np

from ...config import ConfigError
from ...disturbances import Disturbance
from ...disturbances.terms import Step
from ...mathops import ARRAY, Ops
from .config import Force, Pushes
from .model import RobotGeometry


def sample_wrench(disturbance: Disturbance, dt: float, n_steps: int):
    """``((D0, D1, dD0/dt, dD1/dt) at the hold midpoints, (D0, D1) at the hold starts)``, each an
    array of shape (n_steps,): what the ``servo_inverse`` mapping needs per control step."""
    k = np.arange(n_steps, dtype=float)
    t_mid = (k + 0.5) * dt
    d0, d1 = disturbance(t_mid)
    h = 1e-6
    d0p, d1p = disturbance(t_mid + h)
    d0m, d1m = disturbance(np.maximum(t_mid - h, 0.0))
    rate0 = (d0p - d0m) / (t_mid + h - np.maximum(t_mid - h, 0.0))
    rate1 = (d1p - d1m) / (t_mid + h - np.maximum(t_mid - h, 0.0))
    return (d0, d1, rate0, rate1), disturbance(k * dt)


@dataclass(frozen=True)
class ServoInverse:
    """Coefficients of the ``servo_inverse`` mapping: effective mass ``m_eff`` [kg] and yaw
    inertia ``I_eff`` [kg m^2] (reflected wheel inertia included), servo damping ``b_v`` [N s/m]
    and ``b_w`` [N m s/rad]."""

    m_eff: float
    I_eff: float
    b_v: float
    b_w: float

    @classmethod
    def of(cls, model: mujoco.MjModel, chassis: int, geo: RobotGeometry) -> ServoInverse:
        R, L, kv = geo.radius, geo.track, geo.kv
        I_w = float(model.dof_armature[geo.dof_l] + _spin_inertia(model, geo.body_l))
        return cls(
            m_eff=float(model.body_subtreemass[chassis]) + 2.0 * I_w / R**2,
            I_eff=_yaw_inertia(model, chassis) + 2.0 * I_w * (L / 2) ** 2 / R**2,
            b_v=2.0 * kv / R**2,
            b_w=kv * L**2 / (2.0 * R**2),
        )

    def wheel_inertia(self, radius: float, track: float) -> float:
        """``J_eff`` [kg m^2]: the inertia a wheel's motor accelerates, the robot's share included:
        the larger of pure translation (both wheels alike: ``m_eff R^2 / 2``) and pure rotation
        (opposite: ``2 I_eff R^2 / L^2``). A motor torque ``tau_max`` then accelerates the wheel at
        ``tau_max / J_eff`` or more, whatever the mix (``mujoco.rate_limit``)."""
        return max(self.m_eff * radius**2 / 2.0, 2.0 * self.I_eff * radius**2 / track**2)


@dataclass(frozen=True)
class Traction:
    """What the driven wheels can carry: their normal load [N] (MuJoCo's contact forces after the
    settle), the wheel geoms' sliding friction ``mu``, the track [m]; the available chassis force
    ``mu N`` [N] and yaw torque ``mu N L / 2`` [N m] (opposite longitudinal friction forces at the
    two wheels, each at arm L/2)."""

    normal_load: float
    mu: float
    track: float

    @property
    def force(self) -> float:
        return self.mu * self.normal_load

    @property
    def torque(self) -> float:
        return self.mu * self.normal_load * self.track / 2.0

    def metrics(self) -> dict[str, float]:
        """The constants as metric keys (``metrics.Traction``)."""
        return {"traction_normal_load": self.normal_load, "traction_mu": self.mu,
                "traction_available_force": self.force, "traction_available_torque": self.torque}


def wheel_friction(model: mujoco.MjModel, geo: RobotGeometry) -> float:
    """The sliding friction of the wheel geoms (after the ``mujoco.friction`` override; the
    smallest where they differ)."""
    gids = np.flatnonzero(np.isin(model.geom_bodyid, [geo.body_l, geo.body_r]))
    return float(np.min(model.geom_friction[gids, 0]))


MIN_SETTLE = 0.2  # s: the normal load is measured after at least this long on the wheels


def wheel_normal_load(model: mujoco.MjModel, geo: RobotGeometry, settle_time: float) -> float:
    """The normal force [N] the floor puts on both wheels of the robot at rest: a fresh ``MjData``
    settled for ``max(settle_time, MIN_SETTLE)`` (as :meth:`~.plant.MujocoPlant.reset` settles,
    commands 0), summed over the wheel contacts (``mj_contactForce``, normal component)."""
    d = mujoco.MjData(model)
    mujoco.mj_resetData(model, d)
    mujoco.mj_step(model, d, nstep=max(1, int(round(max(settle_time, MIN_SETTLE) / model.opt.timestep))))
    mujoco.mj_forward(model, d)
    wheels = (geo.body_l, geo.body_r)
    total, f = 0.0, np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if int(model.geom_bodyid[c.geom1]) in wheels or int(model.geom_bodyid[c.geom2]) in wheels:
            mujoco.mj_contactForce(model, d, i, f)
            total += float(f[0])
    return total


def traction_of(model: mujoco.MjModel, geo: RobotGeometry, settle_time: float, mu: float | None = None) -> Traction:
    """:class:`Traction` of the compiled ``model`` (``mu``: instead of the wheel geoms' friction)."""
    return Traction(wheel_normal_load(model, geo, settle_time), wheel_friction(model, geo) if mu is None else mu, geo.track)


def servo_inverse(ops: Ops, theta, d0, d1, rate0, rate1, m_eff, I_eff, b_v, b_w):
    """World-frame chassis force ``(F_x, F_y)`` [N] and yaw torque ``tau`` [N m] for D0, D1 and
    their rates at heading ``theta`` (the true heading, held over the step)."""
    c, s = ops.cos(theta), ops.sin(theta)
    F = m_eff * (rate0 / c) + b_v * (d0 / c)
    tau = I_eff * (rate1 * c * c) + b_w * (d1 * c * c)
    return F * c, F * s, tau


def nominal_demand(wrench, m_eff, I_eff, b_v, b_w):
    """The ``servo_inverse`` demand at heading 0, the controller's least for the force (``|F| / |cos
    theta|``) and most for the yaw torque (``|tau| cos^2 theta``): the peaks over the horizon of
    ``|F|`` [N] and ``|tau|`` [N m], per member for ``(n_steps, batch)`` samples. ``wrench``: the
    first result of :func:`sample_wrench`."""
    d0, d1, r0, r1 = (np.asarray(w) for w in wrench)
    if d0.ndim == 1 and np.ndim(m_eff):  # one disturbance, per-member coefficients
        d0, d1, r0, r1 = (w[:, None] for w in (d0, d1, r0, r1))
    if d0.size == 0:
        return 0.0, 0.0
    fx, fy, tau = servo_inverse(ARRAY, np.zeros_like(d0), d0, d1, r0, r1, m_eff, I_eff, b_v, b_w)
    return np.max(np.hypot(fx, fy), axis=0), np.max(np.abs(tau), axis=0)


def _signal(terms, t):
    out = np.zeros_like(t)
    for term in terms:
        out = out + term(t)
    return out


def push_force(model: mujoco.MjModel, geo: RobotGeometry, chassis: int, fraction: float, mu: float | None = None) -> float:
    """``fraction x mu m g`` [N]: ``mu`` the wheel geoms' friction (or the one given: a batch
    member's own), ``m`` the robot's mass (the chassis subtree, payload included), ``g`` the norm
    of the model's gravity."""
    g = float(np.linalg.norm(model.opt.gravity))
    return fraction * (wheel_friction(model, geo) if mu is None else mu) * float(model.body_subtreemass[chassis]) * g


def push_forces(pushes: Pushes, model: mujoco.MjModel, geo: RobotGeometry, chassis: int, dt: float,
                n_steps: int, mu: float | None = None) -> tuple[Force, ...]:
    """``mujoco.pushes`` as ``mujoco.forces`` entries (world frame, at the chassis origin): one
    ``step`` term per component and push, switched on for ``round(duration / dt)`` control steps
    exactly (start and stop on the control grid; the forces are sampled at the hold midpoints).
    ``mu``: the wheel friction, where it is not the model's (:func:`push_force`)."""
    if not pushes.on:
        return ()
    lo, hi = pushes.window[0], min(pushes.window[1], n_steps * dt)
    n_on = max(1, int(round(pushes.duration / dt)))
    width = (hi - lo) / pushes.count
    if width < n_on * dt:
        raise ConfigError("mujoco.pushes.window", f"![{lo:g}, {hi:g}] s (cut at the horizon) split into "
                          f"{pushes.count} slices of {max(width, 0.0):g} s: each must hold a push of {n_on * dt:g} s")
    magnitude = push_force(model, geo, chassis, pushes.fraction, mu)
    rng = np.random.default_rng(pushes.seed)
    out = []
    for i in range(pushes.count):
        a = lo + i * width
        start = rng.uniform(a, a + width - n_on * dt)
        phi = rng.uniform(-np.pi, np.pi)
        k0 = min(int(np.ceil(start / dt - 1e-9)), int(np.floor((a + width) / dt + 1e-9)) - n_on)
        t0, t1 = k0 * dt, (k0 + n_on) * dt
        out.append(Force(frame="world", fx=(Step(magnitude * float(np.cos(phi)), t0, t1),),
                         fy=(Step(magnitude * float(np.sin(phi)), t0, t1),)))
    return tuple(out)


class RawForces:
    """``mujoco.forces``: per control step a force and torque on a body, in the world or the
    body frame, at a point of the body (the moment about the body's centre of mass added),
    sampled at the hold midpoints (a batch: :class:`BatchForces` of one per member)."""

    COMPONENTS = ("fx", "fy", "fz", "tx", "ty", "tz")

    def __init__(self, forces: tuple[Force, ...], model: mujoco.MjModel, chassis: int, dt: float, n_steps: int):
        t_mid = (np.arange(n_steps, dtype=float) + 0.5) * dt
        self.items = []
        self.bodies = sorted({chassis} | {self._body(model, f, i, chassis) for i, f in enumerate(forces)})
        for i, f in enumerate(forces):
            comps = np.stack([_signal(getattr(f, c), t_mid) for c in self.COMPONENTS], axis=1)  # (n_steps, 6)
            self.items.append((self._body(model, f, i, chassis), f.frame == "body", np.asarray(f.point, dtype=float), comps))

    @staticmethod
    def _body(model, f: Force, i: int, chassis: int) -> int:
        if not f.body:
            return chassis
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f.body)
        if bid < 0:
            raise ConfigError(f"mujoco.forces.{i}.body", "the name of a body in the model", f.body)
        return bid

    def add(self, data: mujoco.MjData, k: int) -> None:
        """Add step ``k``'s forces into ``data.xfrc_applied`` (cleared by the caller)."""
        for bid, body_frame, point, comps in self.items:
            force, torque = np.array(comps[k, :3]), np.array(comps[k, 3:])  # fresh arrays, as matmul got them before
            R = data.xmat[bid].reshape(3, 3)
            if body_frame:
                force = R @ force
                torque = R @ torque
            r = (data.xpos[bid] + R @ point - data.xipos[bid]).tolist()
            f = force.tolist()
            moment = (r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0])  # r x f
            data.xfrc_applied[bid, :3] += force
            data.xfrc_applied[bid, 3:] += torque + np.array(moment)


class BatchForces:
    """:class:`RawForces` of many members (``mujoco.forces`` and ``mujoco.pushes``, one per member,
    None: none), added into a batch's bound ``xfrc_applied`` with a leading member axis. Slot ``j``
    holds item ``j`` of every member with the same body, frame and point (zeros for the others), so
    each member gets the arithmetic of its single run, item by item (adding 0 changes nothing).

    A slot keeps only the steps where some member's item is not zero (a push lasts a few steps of
    the horizon), and the members are taken one at a time: ``count`` pushes of B members cost the
    pushes' own steps, not ``count x n_steps x B`` rows (about 1 MB per push and member at 20 s)."""

    def __init__(self, per_member: Iterable[RawForces | None], chassis: int, batch: int):
        parts: dict[tuple, list] = {}  # (j, body, body frame, point) -> [(member, its steps, their rows), ...]
        bodies = {chassis}
        for i, rf in enumerate(per_member):
            if rf is None:
                continue
            bodies |= set(rf.bodies)
            for j, (bid, body_frame, point, comps) in enumerate(rf.items):
                on = np.flatnonzero((comps != 0.0).any(axis=1))  # NaN counts as not zero
                parts.setdefault((j, bid, body_frame, tuple(point.tolist())), []).append((i, on, comps[on]))
        self.items = []  # (body, body frame, point, steps, rows (len(steps), batch, 6))
        self._at: dict[int, list[tuple[int, int]]] = {}  # step -> [(item, row), ...]
        for (_, bid, bf, pt), got in sorted(parts.items(), key=lambda s: s[0][0]):
            steps = np.unique(np.concatenate([on for _, on, _ in got]))
            rows = np.zeros((len(steps), batch, 6))
            for i, on, vals in got:
                rows[np.searchsorted(steps, on), i] = vals
            for r, k in enumerate(steps.tolist()):
                self._at.setdefault(k, []).append((len(self.items), r))
            self.items.append((bid, bf, np.array(pt), steps, rows))
        self.bodies = sorted(bodies)
        self.chassis = chassis

    def add(self, xfrc, xpos, xmat, xipos, k: int) -> None:
        """Add step ``k``'s forces of every member into ``xfrc`` (batch, nbody, 6), cleared by the
        caller; ``xpos``, ``xmat``, ``xipos``: the members' bound data (:meth:`RawForces.add`)."""
        for item, row in self._at.get(k, ()):  # the items not zero at step k (the others would add 0)
            bid, body_frame, point, _, rows = self.items[item]
            force, torque = rows[row, :, :3], rows[row, :, 3:]
            R = xmat[:, bid].reshape(-1, 3, 3)
            if body_frame:
                force = np.matmul(R, force[:, :, None])[:, :, 0]
                torque = np.matmul(R, torque[:, :, None])[:, :, 0]
            r = xpos[:, bid] + np.matmul(R, point) - xipos[:, bid]
            f = force
            moment = np.stack([r[:, 1] * f[:, 2] - r[:, 2] * f[:, 1], r[:, 2] * f[:, 0] - r[:, 0] * f[:, 2],
                               r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]], axis=1)  # r x f
            xfrc[:, bid, :3] += force
            xfrc[:, bid, 3:] += torque + moment

    def wrench(self, xfrc, xpos, xipos):
        """The horizontal force ``(F_x, F_y)`` [N] and yaw torque [N m] about the chassis origin
        applied to each member (as :meth:`~.plant.MujocoPlant._apply_wrench` sums them)."""
        b = self.bodies
        rows = xfrc[:, b]
        r = xipos[:, b] - xpos[:, self.chassis][:, None]
        return (rows[:, :, 0].sum(axis=1), rows[:, :, 1].sum(axis=1),
                (rows[:, :, 5] + r[:, :, 0] * rows[:, :, 1] - r[:, :, 1] * rows[:, :, 0]).sum(axis=1))


def _spin_inertia(m: mujoco.MjModel, body: int) -> float:
    """Inertia of a wheel body about its spin axis (the largest principal moment of a wheel)."""
    return float(np.max(m.body_inertia[body]))


def _yaw_inertia(m: mujoco.MjModel, root: int) -> float:
    """Yaw inertia of the subtree of ``root`` about the vertical through the root's origin
    (at the reference configuration; principal axes assumed aligned with the body frames)."""
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    origin = d.xpos[root]
    total = 0.0
    for b in range(m.nbody):
        p = b  # is b in the subtree of root?
        while p != root and p != 0:
            p = int(m.body_parentid[p])
        if p != root:
            continue
        R = d.ximat[b].reshape(3, 3)
        Iw = R @ np.diag(m.body_inertia[b]) @ R.T
        r = d.xipos[b] - origin
        total += Iw[2, 2] + m.body_mass[b] * (r[0] ** 2 + r[1] ** 2)
    return float(total)
