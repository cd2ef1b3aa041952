"""The registry entry of the MuJoCo plant (``plant: mujoco``), without importing mujoco.

Everything here is cheap; the package :mod:`ftctrl.plants.mujoco` (the only one that imports
mujoco) is imported when a plant is built.
"""

from __future__ import annotations

import os

from ..config import ConfigError
from . import PlantEntry, register

# model parameters a batch holds per member (one compiled model each, or a per-simulation
# geom_friction): members differing only in these share a batch
PER_MEMBER_KEYS = ("friction", "payload_mass", "servo_kv", "torque_limit", "wheel_speed_limit", "impratio", "noise")


def _whole(n: float) -> bool:
    return abs(n - round(n)) <= 1e-9 * max(1.0, abs(n)) and round(n) >= 1


def check(scn) -> None:
    """Timing, at load: a ``mujoco.timestep`` the user set must divide ``control_dt`` (a null one
    is chosen to fit when the model is built, with a note)."""
    h = scn.mujoco.timestep
    if h is not None and not _whole(scn.control_dt / h):
        raise ConfigError("control_dt", f"a whole multiple of the physics timestep {h:g} s (mujoco.timestep)", scn.control_dt)


def build(scn, coordinates: str = "chained"):
    """The MuJoCo plant of one run, built (model compiled, robot settled) and so checked."""
    from .mujoco.plant import MujocoPlant

    plant = MujocoPlant(
        scn.mujoco,
        (scn.initial.x, scn.initial.y, scn.initial.theta),
        scn.disturbance.build(),
        scn.control_dt,
        scn.n_steps,
        theta_margin=scn.failure.theta_margin,
        state_limit=scn.failure.state_limit,
        inputs=coordinates,
    )
    return plant


def build_batch(scn, initials, dists, members=None, coordinates: str = "chained", nthread: int = 0, split: bool = True,
                full_log: bool = False):
    """The batched MuJoCo plant: one single-threaded ``MujocoPlantBatch`` per thread (``split``),
    each with a contiguous share of the members, or one with ``nthread`` C threads.

    ``mujoco.batch`` releases the GIL while it steps, so one group's controller (Python, numpy)
    runs while the other groups' physics steps; one ``Batch`` with C threads instead leaves every
    core idle while the controller runs. ``members``: one scenario per pose, which may differ in
    their disturbance and in :data:`PER_MEMBER_KEYS` (each member then on its own model). ``full_log``:
    every column of a single run's time series per row (for ``loop.simulate_batch``).
    """
    from .mujoco.batch import MujocoPlantBatch

    n = nthread if nthread > 0 else (os.cpu_count() or 1)
    initials = list(initials)
    cfgs = [m.mujoco for m in members] if members else [scn.mujoco] * len(initials)
    idx = contiguous_groups(list(range(len(initials))), n if split else 1)

    def one(ix, threads):
        xs, ys, ths = zip(*(initials[i] for i in ix))
        cf = [cfgs[i] for i in ix]
        ds = [dists[i] for i in ix]
        same_cfg = all(c == cf[0] for c in cf)
        same_d = all(d is ds[0] for d in ds)
        p = MujocoPlantBatch(cf[0] if same_cfg else cf, (xs, ys, ths), ds[0] if same_d else ds, scn.control_dt,
                             scn.n_steps, scn.failure.theta_margin, scn.failure.state_limit, threads, inputs=coordinates,
                             full_log=full_log)
        return p

    if not split:
        return [one(idx[0], n)]
    return [one(g, 1) for g in idx]


def contiguous_groups(items: list, n: int) -> list[list]:
    """``items`` in ``n`` contiguous groups of nearly equal size (order kept)."""
    n = max(1, min(n, len(items)))
    q, r = divmod(len(items), n)
    out, i = [], 0
    for g in range(n):
        j = i + q + (1 if g < r else 0)
        out.append(items[i:j])
        i = j
    return out


def robot_parameters(scn) -> dict[str, float]:
    """The robot's own parameters from the scenario's compiled model (for the gap ladder's
    ``@robot.NAME`` values): ``wheel_radius``, ``track`` [m], ``wheel_speed_limit`` [rad/s],
    ``torque_limit`` [N m], and the servos' first-order time constants of the body speeds,
    ``servo_lag_v = m_eff / b_v`` and ``servo_lag_omega = I_eff / b_w`` [s] (the linearised body
    dynamics against velocity servos, ``m_eff dv/dt = -b_v (v - v_cmd)``: models/warehouse_amr/README.md)."""
    from .mujoco import model as mdl
    from .mujoco.wrench import ServoInverse

    cfg = scn.mujoco
    m = mdl.build_model(cfg)
    geo = mdl.RobotGeometry(m, cfg)
    servo = ServoInverse.of(m, int(m.body(cfg.robot.chassis).id), geo)
    w_max = cfg.wheel_speed_limit if cfg.wheel_speed_limit is not None else geo.w_max
    return {"wheel_radius": geo.radius, "track": geo.track, "wheel_speed_limit": float(w_max),
            "torque_limit": float(cfg.torque_limit if cfg.torque_limit is not None else geo.torque_limit),
            "servo_lag_v": servo.m_eff / servo.b_v, "servo_lag_omega": servo.I_eff / servo.b_w}


def robot_shape(scn) -> dict:
    """What a viewer draws of the scenario's robot, from its compiled model: ``radius``, ``track``,
    ``wheel_width`` and, where the chassis has a box geom, ``chassis_center`` and ``chassis_half`` [m]."""
    from .mujoco import model as mdl

    m = mdl.build_model(scn.mujoco)
    geo = mdl.RobotGeometry(m, scn.mujoco)
    return shape_of(geo)


def shape_of(geo) -> dict:
    """:func:`robot_shape` of a :class:`ftctrl.plants.mujoco.model.RobotGeometry`."""
    out = {"radius": geo.radius, "track": geo.track}
    if geo.wheel_width:
        out["wheel_width"] = geo.wheel_width
    if geo.chassis_box is not None:
        out["chassis_center"], out["chassis_half"] = geo.chassis_box
    return out


_ENVELOPES: dict[str, dict[str, float]] = {}


def robot_envelope(mujoco_data) -> dict[str, float]:
    """The wheel-speed envelope of the robot of a scenario's ``mujoco:`` data (plain, as in the
    file; None: the defaults): ``wheel_radius``, ``track`` [m] and ``wheel_speed_limit`` [rad/s]
    (``mujoco.wheel_speed_limit`` where set, else the model's ``ctrlrange``), read from the compiled
    model; for the controllers' robot-scaled presets (:class:`ftctrl.controllers.base.RobotScaled`).
    Raises :class:`ConfigError` naming the ``mujoco.*`` key of a bad section."""
    import json

    from ..config import convert
    from .mujoco.config import MujocoSpec

    cfg = convert(MujocoSpec, dict(mujoco_data or {}), "mujoco")
    key = json.dumps([cfg.model, str(cfg.robot), cfg.wheel_speed_limit], sort_keys=True, default=str)
    if key not in _ENVELOPES:
        from .mujoco import model as mdl

        m = mdl.build_model(cfg)
        geo = mdl.RobotGeometry(m, mdl.with_variant(cfg))
        _ENVELOPES[key] = {"wheel_radius": geo.radius, "track": geo.track, "wheel_speed_limit": float(geo.w_max)}
    return dict(_ENVELOPES[key])


def batchable(scn) -> bool:
    """Raw ``mujoco.forces`` and ``mujoco.pushes`` are applied one run at a time; everything else batches."""
    return not scn.mujoco.forces and not scn.mujoco.pushes.on


def batch_key(data: dict) -> dict:
    """What the members of one batch share: the ``mujoco:`` section without the per-member keys
    (a payload adds a geom, so present and absent payloads never share a batch)."""
    m = dict(data.get("mujoco") or {})
    for k in PER_MEMBER_KEYS:
        m.pop(k, None)
    m["payload"] = bool((data.get("mujoco") or {}).get("payload_mass", 0.0))
    return {**data, "mujoco": m}


COLUMNS = ("x", "y", "theta", "v", "omega", "wheel_vel_l", "wheel_vel_r", "torque_l", "torque_r", "slip_lateral",
           "slip_long_l", "slip_long_r", "v_cmd", "omega_cmd", "wheel_cmd_l", "wheel_cmd_r", "saturated", "wheel_pos_l",
           "wheel_pos_r", "D0", "D1")

TRACTION_COLUMNS = ("traction_force_ratio", "traction_torque_ratio")  # runs with forces
RATE_COLUMNS = ("rate_limited",)  # mujoco.rate_limit on


def columns_of(scn) -> tuple[str, ...]:
    """The time-series columns of a run of ``scn``: :data:`COLUMNS`, the traction ratios where the
    disturbance is a wrench (``servo_inverse``, a disturbance with terms) or raw forces are applied,
    the rate limit's flag where it is on."""
    m = scn.mujoco
    d = scn.disturbance.build().bounds()
    wrench = (m.disturbance_mapping == "servo_inverse" and any(b > 0 for b in d)) or bool(m.forces) or m.pushes.on
    return COLUMNS + (TRACTION_COLUMNS if wrench else ()) + (RATE_COLUMNS if m.rate_limit.mode != "off" else ())


ENTRY = register(
    PlantEntry(
        name="mujoco",
        doc="the MuJoCo robot: wheel contact and slip, velocity servos with torque and speed limits (mujoco:)",
        build=build,
        section="mujoco",
        build_batch=build_batch,
        batchable=batchable,
        batch_key=batch_key,
        check=check,
        columns=COLUMNS,
        meta={"bytes_per_value": 48, "columns_of": columns_of},  # time-series memory per logged value (ftctrl.limits)
    )
)

__all__ = ["ENTRY", "PER_MEMBER_KEYS", "contiguous_groups"]
