"""Typed settings of the MuJoCo plant (the ``mujoco:`` section of a scenario). No MuJoCo import.

Every ``None`` means "as in the model file". Overrides are applied through ``mujoco.MjSpec``
when the model is compiled, never by editing XML.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

from ...config import ConfigError, param
from ...disturbances import Term

DEFAULT_MODEL = "models/warehouse_amr/scene.xml"


@dataclass(frozen=True)
class RobotNames:
    """``mujoco.robot``: which parts of the model are the robot (bring your own robot)."""

    chassis: str = param("base", "chassis body (must carry a free joint)")
    root_joint: str = param("root", "the chassis free joint (ground-truth pose)")
    left_joint: str = param("left_wheel", "left wheel hinge joint")
    right_joint: str = param("right_wheel", "right wheel hinge joint")
    left_actuator: str = param("left_motor", "left wheel velocity actuator")
    right_actuator: str = param("right_motor", "right wheel velocity actuator")
    wheel_radius: float | None = param(None, "wheel radius [m]; null: read from the wheel geom", gt=0.0)
    track: float | None = param(None, "wheel separation [m]; null: distance between the wheel joints", gt=0.0)
    payload_site: str = param("payload", "site where payload_mass is mounted (chassis origin if absent)")


@dataclass(frozen=True)
class SensorNoise:
    """``mujoco.noise``: seeded Gaussian noise on the feedback pose."""

    position_std: float = param(0.0, "std of x, y noise [m]", ge=0.0)
    heading_std: float = param(0.0, "std of theta noise [rad]", ge=0.0)
    seed: int = param(0, "seed of numpy.random.default_rng", ge=0)


@dataclass(frozen=True)
class RateLimit:
    """``mujoco.rate_limit``: an acceleration limit on the wheel set-points (the inverse map's last
    stage, as deployed drive stacks ramp their commands; :func:`ftctrl.plants.inverse_map.rate_limit`).

    Each control step a wheel set-point may change by at most ``accel * control_dt`` from the one
    before (the robot starts from rest: 0). ``mode`` says what gives when the limit binds:
    ``wheel`` clips each wheel on its own (a motor drive's ramp; the curvature changes),
    ``yaw_first`` spends the budget on the wheels' difference (the rotation) first, then on their
    mean (the forward speed), ``curvature`` scales the commanded wheel pair by the largest factor in
    [0, 1] that fits (the commanded curvature kept) and falls back to ``yaw_first`` where no factor
    fits (a reversal). ``accel`` null: ``torque_limit / J_eff``, with ``J_eff`` the larger of the
    wheel's reflected inertia in pure translation (``m_eff R^2 / 2``) and in pure rotation
    (``2 I_eff R^2 / L^2``): the servo torque a set-point ramp needs stays within the limit.
    """

    mode: Literal["off", "wheel", "yaw_first", "curvature"] = param(
        "off", "off, or what gives when the limit binds: each wheel alone, the rotation kept first, or the curvature kept")
    accel: float | None = param(None, "wheel set-point acceleration limit [rad/s^2]; null: torque_limit / J_eff", gt=0.0)


@dataclass(frozen=True)
class Force:
    """``mujoco.forces`` entry: a force/torque on a body as time signals (N, N m).

    Each component is a list of disturbance terms (same ``{type: ...}`` entries as D0/D1).
    ``frame: body`` rotates the vector with the body's heading; ``point`` is where the force
    acts, in the body frame relative to the body origin [m] (it adds the moment about the COM).
    """

    body: str = param("", "body to push; empty: the chassis")
    frame: Literal["world", "body"] = param("body", "frame of the force and torque vectors")
    point: tuple[float, float, float] = param((0.0, 0.0, 0.0), "application point in the body frame [m]")
    fx: tuple[Term, ...] = param((), "force x terms [N]")
    fy: tuple[Term, ...] = param((), "force y terms [N]")
    fz: tuple[Term, ...] = param((), "force z terms [N]")
    tx: tuple[Term, ...] = param((), "torque x terms [N m]")
    ty: tuple[Term, ...] = param((), "torque y terms [N m]")
    tz: tuple[Term, ...] = param((), "torque z terms [N m]")


@dataclass(frozen=True)
class Pushes:
    """``mujoco.pushes``: shoves on the robot within its traction, as forces (``mujoco.forces``'s
    path, :func:`~ftctrl.plants.mujoco.wrench.push_forces`).

    ``count`` horizontal forces of magnitude ``fraction x mu N`` [N], with ``mu`` the wheel-floor
    sliding friction (after ``mujoco.friction``) and ``N = m g`` the robot's weight (its mass and
    gravity from the compiled model, a payload included), each held for ``duration`` [s] at the
    chassis origin (the axle midpoint: no yaw moment about it). The window ``[lo, hi]`` [s] (``hi``
    cut at the horizon) is split into ``count`` equal slices; push i starts uniformly at random in
    slice i (so that it ends inside it: pushes never overlap), on the control grid, in a world
    direction uniform in (-pi, pi]: drawn by ``numpy.random.default_rng(seed)``, start then
    direction, push by push."""

    fraction: float = param(0.0, "force as a fraction of mu N (mu: wheel friction, N: the robot's weight m g); 0: no "
                            "pushes", ge=0.0)
    duration: float = param(0.3, "length of each push [s]", gt=0.0)
    count: int = param(3, "number of pushes", ge=1, le=1000)
    window: tuple[float, float] = param((1.0, 15.0), "[lo, hi]: when the pushes happen [s]; hi cut at the horizon")
    seed: int = param(0, "seed of numpy.random.default_rng (times, directions)", ge=0)

    def __post_init__(self):
        lo, hi = self.window
        if not (0.0 <= lo < hi):
            raise ConfigError("window", "[lo, hi] with 0 <= lo < hi [s]", list(self.window))

    @property
    def on(self) -> bool:
        return self.fraction > 0.0


@dataclass(frozen=True)
class MujocoSpec:
    """``mujoco:``: the physics plant."""

    model: str = param(DEFAULT_MODEL, "a bundled robot by name (warehouse_amr, turtlebot3_burger; NAME:VARIANT for a "
                       "variant; `ftctrl list`), or an MJCF scene; relative: to the file that names it (--set: the "
                       "working directory), then the bundled models/", path=True)
    robot: RobotNames = param(RobotNames(), "names of the robot's parts")
    timestep: float | None = param(
        None, "physics timestep [s]; control_dt must be a whole multiple; null: the model's, or if control_dt is not "
        "a multiple of it the largest step below it that divides control_dt (a note on stderr says so)", gt=0.0)
    integrator: Literal["discrete", "euler", "implicit", "implicitfast", "rk4"] | None = param(None, "integrator")
    cone: Literal["pyramidal", "elliptic"] | None = param(None, "friction cone")
    impratio: float | None = param(None, "frictional-to-normal impedance ratio", gt=0.0)
    noslip_iterations: int | None = param(None, "noslip solver iterations", ge=0)
    friction: float | None = param(None, "wheel-floor sliding friction (set on the wheel geoms, which have priority)", ge=0.0)
    payload_mass: float = param(0.0, "extra mass on the payload site [kg]", ge=0.0)
    servo_kv: float | None = param(None, "wheel velocity servo gain [N m s/rad]", gt=0.0)
    torque_limit: float | None = param(None, "wheel torque limit [N m]", gt=0.0)
    wheel_speed_limit: float | None = param(None, "wheel speed limit [rad/s] (inverse map saturation)", gt=0.0)
    motor_lag: float = param(0.0, "first-order motor lag time constant [s]; 0: none", ge=0.0)
    saturation: Literal["scale", "omega_first", "v_first"] = param(
        "omega_first", "how the inverse map saturates (omega_first keeps the heading loop, which the map (8) needs)"
    )
    feedback: Literal["ground_truth", "odometry"] = param("ground_truth", "source of the controller's state")
    noise: SensorNoise = param(SensorNoise(), "feedback noise")
    disturbance_mapping: Literal["servo_inverse", "wheel_velocity", "body", "wheel_velocity_body", "none"] = param(
        "servo_inverse", "how D0, D1 reach the robot: servo_inverse: a force and yaw torque on the chassis; wheel_velocity: "
        "added to the inputs before the inverse map, as wheel-speed errors; body: added to the body speeds v [m/s] and "
        "omega [rad/s], the reading of ideal.disturbance_reading: body (README of the model; wheel_velocity_body: its "
        "old name, still read, with a warning)"
    )
    forces: tuple[Force, ...] = param((), "extra applied forces/torques")
    pushes: Pushes = param(Pushes(), "seeded pushes of a fraction of mu N (off by default)")
    rate_limit: RateLimit = param(RateLimit(), "acceleration limit on the wheel set-points (off by default)")
    settle_time: float = param(0.2, "time the robot settles on its wheels before t = 0 [s]", ge=0.0)

    def __post_init__(self):
        if not self.model:
            raise ConfigError("model", "a bundled robot's name or a path to an MJCF file", self.model)
        if self.disturbance_mapping in DEPRECATED_MAPPINGS:  # the old spelling: the same reading
            object.__setattr__(self, "disturbance_mapping", DEPRECATED_MAPPINGS[self.disturbance_mapping])
            object.__setattr__(self, "_old_mapping", True)

    def n_terms(self) -> int:
        """Terms of the raw ``forces`` (counted against ``--limit terms`` with the disturbance's)."""
        return sum(len(getattr(f, c)) for f in self.forces for c in ("fx", "fy", "fz", "tx", "ty", "tz"))

    def _to_mapping(self) -> dict:
        """Plain data; settings added after a scenario's hash was first recorded are left out
        while they hold their defaults (``rate_limit`` off), so those hashes do not change."""
        from ...config import to_plain

        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name in _LATER_KEYS and v == f.default:
                continue
            out[f.name] = to_plain(v)
        return out


_LATER_KEYS = ("rate_limit", "pushes")
# old spellings of a disturbance_mapping, read as the new one (scenario.warnings says so)
DEPRECATED_MAPPINGS = {"wheel_velocity_body": "body"}
