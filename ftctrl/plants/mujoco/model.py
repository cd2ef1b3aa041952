"""The model: the ``mujoco:`` overrides as small named ``MjSpec`` edits, the timestep check and
the robot's geometry read from the compiled model (the sensors: :mod:`.sensors`).

Each ``apply_*`` function makes one edit (a few lines, nothing when its setting is null) and
:func:`build_model` applies :data:`EDITS` in order, as mujoco's ``sysid`` model modifier does.
"""

from __future__ import annotations

import collections
import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np

from ... import robots
from ...config import ConfigError
from ...resources import data_dir
from ...timing import whole_multiple
from .config import MujocoSpec
from .sensors import add_missing_sensors
from .timing import adapted_timestep, compatible_timestep  # noqa: F401  (re-exported)

_INTEGRATORS = {
    "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE,
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
_CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}
WARNINGS = sorted(
    (w for w in dir(mujoco.mjtWarning) if w.startswith("mjWARN_")), key=lambda w: int(getattr(mujoco.mjtWarning, w))
)


# MuJoCo prints each warning ("WARNING: Nan, Inf or huge value in QACC ...") to stdout/stderr and
# appends it to MUJOCO_LOG.TXT in the working directory unless a handler is installed. The plants
# read the warning counters themselves (a warning fails the run, and the command prints one note
# per such run: ftctrl.plants.mujoco.entry.failure_note), so the handler only keeps the latest messages.
RECENT_WARNINGS: collections.deque[str] = collections.deque(maxlen=100)


def _on_mujoco_warning(msg: str) -> None:
    """Called by MuJoCo (any thread, e.g. ``mujoco.batch``'s workers) instead of printing."""
    RECENT_WARNINGS.append(msg)  # deque.append is atomic


mujoco.set_mju_user_warning(_on_mujoco_warning)


def resolve_model_path(model: str) -> Path:
    """``mujoco.model``: a bundled robot's name (``warehouse_amr``, ``turtlebot3_burger``, with or
    without ``:VARIANT``: :mod:`ftctrl.robots`), or a path: absolute, relative to the working
    directory, or to the ftctrl tree."""
    scene, _ = robots.resolve(model)
    if scene is not None:
        return scene
    p = Path(model)
    if p.is_absolute() or p.exists():
        return p
    parts = p.parts
    if parts and parts[0] == "models":
        q = data_dir("models").joinpath(*parts[1:])
        if q.exists():
            return q
    return p


# --- the edits, one setting each -----------------------------------------------------------------


def apply_timestep(spec: mujoco.MjSpec, cfg: MujocoSpec) -> None:
    if cfg.timestep is not None:
        spec.option.timestep = cfg.timestep


def apply_integrator(spec: mujoco.MjSpec, cfg: MujocoSpec) -> None:
    if cfg.integrator is not None:
        spec.option.integrator = _INTEGRATORS[cfg.integrator]


def apply_cone(spec: mujoco.MjSpec, cfg: MujocoSpec) -> None:
    if cfg.cone is not None:
        spec.option.cone = _CONES[cfg.cone]


def apply_impratio(spec: mujoco.MjSpec, cfg: MujocoSpec) -> None:
    if cfg.impratio is not None:
        spec.option.impratio = cfg.impratio


def apply_noslip_iterations(spec: mujoco.MjSpec, cfg: MujocoSpec) -> None:
    if cfg.noslip_iterations is not None:
        spec.option.noslip_iterations = cfg.noslip_iterations


def apply_friction(spec: mujoco.MjSpec, cfg: MujocoSpec) -> None:
    """Sliding friction of every geom of the two wheel bodies (they have contact priority)."""
    if cfg.friction is not None:
        for jname in (cfg.robot.left_joint, cfg.robot.right_joint):
            for g in spec.joint(jname).parent.geoms:
                g.friction[0] = cfg.friction


def apply_payload(spec: mujoco.MjSpec, cfg: MujocoSpec) -> None:
    """A 0.2 x 0.2 x 0.1 m box of ``payload_mass`` on the payload site (chassis origin if none),
    without contacts."""
    if cfg.payload_mass > 0:
        site = spec.site(cfg.robot.payload_site)
        spec.body(cfg.robot.chassis).add_geom(
            name="ftctrl_payload",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.1, 0.1, 0.05],
            pos=list(site.pos) if site is not None else [0.0, 0.0, 0.0],
            mass=cfg.payload_mass,
            contype=0,
            conaffinity=0,
            rgba=[0.3, 0.5, 0.9, 1.0],
        )


def _wheel_actuators(spec: mujoco.MjSpec, cfg: MujocoSpec):
    return [spec.actuator(cfg.robot.left_actuator), spec.actuator(cfg.robot.right_actuator)]


def apply_servo_kv(spec: mujoco.MjSpec, cfg: MujocoSpec) -> None:
    """Velocity servo gain: ``gainprm[0] = kv``, ``biasprm[2] = -kv`` (what ``<velocity kv>`` compiles to)."""
    if cfg.servo_kv is not None:
        for act in _wheel_actuators(spec, cfg):
            act.gainprm[0] = cfg.servo_kv
            act.biasprm[2] = -cfg.servo_kv


def apply_torque_limit(spec: mujoco.MjSpec, cfg: MujocoSpec) -> None:
    if cfg.torque_limit is not None:
        for act in _wheel_actuators(spec, cfg):
            act.forcerange = [-cfg.torque_limit, cfg.torque_limit]
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE


def apply_wheel_speed_limit(spec: mujoco.MjSpec, cfg: MujocoSpec) -> None:
    if cfg.wheel_speed_limit is not None:
        for act in _wheel_actuators(spec, cfg):
            act.ctrlrange = [-cfg.wheel_speed_limit, cfg.wheel_speed_limit]
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE


def apply_motor_lag(spec: mujoco.MjSpec, cfg: MujocoSpec) -> None:
    """First-order motor lag of time constant ``motor_lag`` [s] (``dyntype="filterexact"``)."""
    if cfg.motor_lag > 0:
        for act in _wheel_actuators(spec, cfg):
            act.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
            act.dynprm[0] = cfg.motor_lag


EDITS = (apply_timestep, apply_integrator, apply_cone, apply_impratio, apply_noslip_iterations, apply_friction, apply_payload,
         apply_servo_kv, apply_torque_limit, apply_wheel_speed_limit, apply_motor_lag)


def _first_line(err: Exception) -> str:
    text = str(err).strip().splitlines()
    return text[0] if text else type(err).__name__


def load_spec(cfg: MujocoSpec) -> mujoco.MjSpec:
    """The scene's ``MjSpec``, with every part named in ``mujoco.robot`` checked (ConfigError
    naming the key otherwise)."""
    path = resolve_model_path(cfg.model)
    if not path.exists():
        names = ", ".join(robots.bundled())
        raise ConfigError("mujoco.model", f"!expected an existing MJCF file or a bundled robot ({names}), got {path}")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as err:  # MuJoCo raises ValueError with its parser message
        raise ConfigError("mujoco.model", f"a valid MJCF file ({_first_line(err)})", cfg.model) from None
    names = cfg.robot
    for key, kind, getter in (
        ("chassis", "body", spec.body),
        ("root_joint", "joint", spec.joint),
        ("left_joint", "joint", spec.joint),
        ("right_joint", "joint", spec.joint),
        ("left_actuator", "actuator", spec.actuator),
        ("right_actuator", "actuator", spec.actuator),
    ):
        if getter(getattr(names, key)) is None:
            raise ConfigError(f"mujoco.robot.{key}", f"the name of a {kind} in {path.name}", getattr(names, key))
    return spec


def with_variant(cfg: MujocoSpec) -> MujocoSpec:
    """``cfg`` with the settings of its robot's variant (``mujoco.model: NAME:VARIANT``) filled in
    where it leaves them null."""
    _, variant = robots.resolve(cfg.model)
    if variant is None:
        return cfg
    return dataclasses.replace(cfg, **{k: v for k, v in variant.settings.items() if getattr(cfg, k) is None})


def build_model(cfg: MujocoSpec) -> mujoco.MjModel:
    """Compile the scene with the ``mujoco:`` overrides (:data:`EDITS`) applied through ``MjSpec``,
    and the sensors of :data:`.sensors.SENSORS` the model does not have added.

    Raises :class:`ConfigError` naming the ``mujoco.*`` key when the model or a named part is
    missing or the model does not compile.
    """
    cfg = with_variant(cfg)
    spec = load_spec(cfg)
    for edit in EDITS:
        edit(spec, cfg)
    try:
        model = spec.compile()
    except Exception as err:
        raise ConfigError("mujoco", f"a model that compiles ({_first_line(err)})") from None
    if add_missing_sensors(spec, model, cfg.robot):
        model = spec.compile()
    return model


# --- timing and geometry -------------------------------------------------------------------------


def steps_per_control(model: mujoco.MjModel, control_dt: float) -> int:
    """Physics steps per control step; ``control_dt`` must be a whole multiple of the timestep."""
    n = whole_multiple(control_dt, float(model.opt.timestep))
    if n is None:
        raise ConfigError("control_dt", f"a whole multiple of the physics timestep {model.opt.timestep:g} s", control_dt)
    return n


class RobotGeometry:
    """Radius, track, limits and servo gain read from a compiled model (or given)."""

    def __init__(self, model: mujoco.MjModel, cfg: MujocoSpec):
        names = cfg.robot
        jl, jr = model.joint(names.left_joint), model.joint(names.right_joint)
        self.body_l, self.body_r = int(jl.bodyid[0]), int(jr.bodyid[0])
        gid = int(model.body_geomadr[self.body_l])
        if names.wheel_radius is not None:
            self.radius = names.wheel_radius
        else:
            if gid < 0:
                raise ConfigError("mujoco.robot.wheel_radius", "a number (the left wheel body has no geom to read)")
            self.radius = float(model.geom_size[gid][0])
        # the wheel's width [m] for a viewer: twice the half-width of an ellipsoid or cylinder tyre
        self.wheel_width = 2.0 * float(model.geom_size[gid][1]) if gid >= 0 else None
        if names.track is not None:
            self.track = names.track
        else:
            d = mujoco.MjData(model)
            mujoco.mj_kinematics(model, d)
            self.track = float(np.linalg.norm(d.xpos[self.body_l] - d.xpos[self.body_r]))
        al, ar = model.actuator(names.left_actuator), model.actuator(names.right_actuator)
        self.act_l, self.act_r = int(al.id), int(ar.id)
        self.kv = float(al.gainprm[0])
        self.w_max = float(al.ctrlrange[1]) if model.actuator_ctrllimited[self.act_l] else math.inf
        self.torque_limit = float(al.forcerange[1]) if model.actuator_forcelimited[self.act_l] else math.inf
        self.chassis_box = chassis_box(model, int(model.body(names.chassis).id))
        self.dof_l = int(jl.dofadr[0])
        self.qadr_l = int(jl.qposadr[0])
        self.qadr_r = int(jr.qposadr[0])


def chassis_box(model: mujoco.MjModel, body: int) -> tuple[tuple[float, ...], tuple[float, ...]] | None:
    """(centre, half sizes) [m] in the chassis frame of the chassis body's largest box geom (what
    a viewer draws as the chassis), or None when it has none."""
    best, vol = None, 0.0
    for g in range(int(model.body_geomadr[body]), int(model.body_geomadr[body] + model.body_geomnum[body])):
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX and float(np.prod(model.geom_size[g])) > vol:
            best, vol = g, float(np.prod(model.geom_size[g]))
    if best is None:
        return None
    return tuple(float(v) for v in model.geom_pos[best]), tuple(float(v) for v in model.geom_size[best])


def layout(model: mujoco.MjModel) -> tuple:
    """Every size of ``model`` (its ``n*`` integers): equal tuples give MjData the same layout."""
    return tuple((k, getattr(model, k)) for k in sorted(dir(model)) if k.startswith("n") and isinstance(getattr(model, k), int))


def robot_summary(cfg: MujocoSpec) -> dict[str, float]:
    """The key numbers of the robot of ``cfg``, from its compiled model: ``mass`` [kg] (the chassis
    subtree), ``wheel_radius``, ``track`` [m], ``wheel_speed_limit`` [rad/s], the speed and yaw-rate
    limits they give, ``v_max = R w_max`` [m/s] and ``omega_max = 2 R w_max / L`` [rad/s],
    ``torque_limit`` [N m] and the servo gain ``kv`` [N m s/rad] (``ftctrl list``)."""
    m = build_model(cfg)
    geo = RobotGeometry(m, cfg)
    return {"mass": float(m.body_subtreemass[m.body(cfg.robot.chassis).id]), "wheel_radius": geo.radius,
            "track": geo.track, "wheel_speed_limit": geo.w_max, "v_max": geo.radius * geo.w_max,
            "omega_max": 2.0 * geo.radius * geo.w_max / geo.track, "torque_limit": geo.torque_limit, "kv": geo.kv}
