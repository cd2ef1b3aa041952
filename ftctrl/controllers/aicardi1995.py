"""Aicardi, Casalino, Bicchi, Balestrino (1995): Lyapunov steering of the unicycle in polar coordinates.

Reference: M. Aicardi, G. Casalino, A. Bicchi, A. Balestrino, "Closed loop steering of
unicycle-like vehicles via Lyapunov techniques", IEEE Robotics & Automation Magazine 2(1),
1995, pp. 27-35. The same law is the posture regulator of Siciliano, Sciavicco, Villani, Oriolo,
"Robotics: Modelling, Planning and Control" (2009), section 11.6.2, with rho = e, gamma = alpha,
delta = theta and gains k1 = gamma, k2 = k, k3 = h.

A calibration baseline in unicycle coordinates: it reads the pose ``(x, y, phi)`` (the plant's
``theta`` is called ``phi`` here, to keep the paper's ``theta``) and returns ``(v, omega)`` of (7);
there is no tan(theta) and no singularity at phi = pi/2.

Coordinates (the goal is the origin with heading 0, the x axis):

- ``e = sqrt(x^2 + y^2)``: the distance to the goal;
- ``theta = atan2(-y, -x)`` in (-pi, pi]: the bearing of the error vector, from the robot to the
  goal, measured from the goal's heading (the x axis);
- ``alpha = wrap(theta - phi)`` in (-pi, pi]: the bearing of the goal seen from the robot's
  heading.

With (7) they obey ``de/dt = -v cos(alpha)``, ``dalpha/dt = -omega + v sin(alpha)/e``,
``dtheta/dt = v sin(alpha)/e``. The law

    v     = gamma cos(alpha) e
    omega = k alpha + gamma (cos(alpha) sin(alpha) / alpha) (alpha + h theta)

gives the closed loop ``de/dt = -gamma e cos^2(alpha)``,
``dalpha/dt = -k alpha - gamma h theta cos(alpha) sin(alpha)/alpha``,
``dtheta/dt = gamma cos(alpha) sin(alpha)``, along which
``V = (lambda e^2 + alpha^2 + h theta^2) / 2`` (any lambda > 0) has
``dV/dt = -lambda gamma cos^2(alpha) e^2 - k alpha^2 <= 0`` for gamma, k, h > 0 (zero only at
e = 0, alpha = 0; LaSalle then gives theta -> 0). The origin is reached asymptotically
(exponentially near it: e decays at rate gamma cos^2(alpha)), not in finite or fixed time.
``tests/test_baselines.py`` checks dV/dt at random states through the Cartesian kinematics.

Implementation choices (docs/interpretations.md, rows B1-B5):

- ``cos(alpha) sin(alpha)/alpha`` is ``cos(alpha) sinc(alpha)``, with ``sinc(0) = 1`` (its limit).
- Angles are wrapped to (-pi, pi]. ``theta`` is discontinuous where the robot is on the goal's
  +x half-line (robot in front of the goal), where it is pi; ``alpha`` where the goal is straight
  behind the robot. V is continuous across both (it holds alpha^2 and theta^2, equal at -pi and pi),
  so it keeps decreasing through a wrap.
- At e = 0 the bearing is undefined; ``atan2(0, 0) = 0`` makes theta = 0 there, and the robot turns
  on the spot to heading 0 (``omega = -k phi - gamma cos(phi) sin(phi)`` for |phi| < pi).
- The plant's heading is not wrapped (a robot may settle at phi = 2 pi n); alpha is.
- Optional wheel-speed envelope (``v_max``, ``omega_max``, off in ``robotarium``): both inputs are
  scaled by ``s = 1 / max(1, |v|/v_max + |omega|/omega_max)``. For a differential drive with wheel
  radius R, track L and wheel-speed limit w_max, ``|v|/v_max + |omega|/omega_max <= 1`` with
  ``v_max = R w_max`` and ``omega_max = 2 R w_max / L`` is exactly ``|wheel speed| <= w_max`` for
  both wheels; scaling (v, omega) together keeps the commanded curvature (as ROS 2's
  diff_drive_controller limiters do). The kinematics are driftless and dV/dt is linear in
  (v, omega), so the scaled law has ``dV/dt = s (-lambda gamma cos^2(alpha) e^2 - k alpha^2)``: the
  same Lyapunov function still decreases, only more slowly far from the goal.

Gains. The published simulation gains of Aicardi et al. (1995) could not be checked: the paper
(IEEE RAM 2(1)) was not reachable from this project's sources, and no reproduction found quoted
them. There is therefore no ``paper`` preset: preset ``robotarium`` (the default) holds the
defaults of a widely used implementation of this exact law on real robots, the Georgia Tech
Robotarium's ``create_clf_unicycle_pose_controller``
(github.com/robotarium/robotarium_python_simulator, ``rps/utilities/controllers.py``:
``approach_angle_gain = 1`` (gamma), ``desired_angle_gain = 2.7`` (k), ``rotation_error_gain =
1`` (h)); these are NOT verified as the 1995 paper's values. Near the goal the linearised
angular loop is ``s^2 + k s + gamma^2 h``: poles at -0.443 and -2.257 1/s for these gains, so
the heading settles more slowly than e (rate gamma = 1).

Goal zone (preset ``robot_goal``). At the goal the polar coordinates are singular: with ``e``
near 0, ``alpha`` and ``theta`` are the direction of a vanishing offset, and the heading
converges only through the coupling with ``e``. The kinematic model keeps that coupling down to
any scale; the robot on its wheels does not (it does not creep by micrometres), and measured on the
MuJoCo robot the position reaches 1e-7 m while the heading drifts away from 0 with ``omega`` still
commanded (``benchmarks/baselines_robot.py``). Deployed polar regulators therefore turn in place
inside a small goal radius (e.g. the pose controllers that stop translating once the position is
reached, then correct the heading). ``goal_radius`` does that: inside it ``v = 0`` and ``omega =
-k phi`` (wrapped); the robot leaves the zone again only beyond twice the radius. Preset
``robot_goal`` is ``robot`` with ``goal_radius = 4 mm`` (below the 0.01 settling tolerance), a
separately named preset, not the published law.

Preset ``robot``: the ``robotarium`` gains inside the robot's wheel-speed envelope at 80 %:
``v_max = 0.8 R w_max``, ``omega_max = 0.8 (2 R w_max / L)``, scaled from the scenario's robot when
the scenario is built (a :class:`~ftctrl.controllers.base.RobotScaled` preset: R, L and w_max read
from the compiled ``mujoco.model``). On warehouse_amr (R = 0.08 m, L = 0.44 m, 20 rad/s, i.e.
1.6 m/s and 7.27 rad/s) that is ``v_max = 1.28 m/s``, ``omega_max = 5.82 rad/s``; on
turtlebot3_burger (0.033 m, 0.16 m, 5.969 rad/s: 0.197 m/s, 2.46 rad/s) 0.158 m/s and 1.97 rad/s.
Why: with the ``robotarium`` gains the law asks for v = gamma e (2.0 m/s at e = 2 m) and omega up
to k pi = 8.5 rad/s, beyond the wheels; the inverse map would then clip the wheel set-points and
change the curvature, which no longer follows the Lyapunov design. The 20 % margin is left for the
servos to reject disturbances and feedback noise. The torque limit is not modelled by the
controller: its commands are continuous after t = 0, and the step at t = 0 is absorbed by the servo
lag.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..config import param
from .base import Controller, RobotScaled
from .registry import register

_ROBOT_MARGIN = 0.8  # share of the robot's wheel-speed envelope the preset ``robot`` may use


@dataclass(frozen=True)
class AicardiGains:
    """Gains of the Aicardi et al. (1995) law and the optional wheel-speed envelope."""

    gamma: float = param(1.0, "v = gamma cos(alpha) e; rate of e [1/s] (Robotarium default, not verified as the paper's)", gt=0.0)
    k: float = param(2.7, "omega = k alpha + ... [1/s] (Robotarium default, not verified as the paper's)", gt=0.0)
    h: float = param(1.0, "weight of theta in omega and V [-] (Robotarium default, not verified as the paper's)", gt=0.0)
    v_max: float = param(0.0, "envelope |v|/v_max + |omega|/omega_max <= 1 by scaling (v, omega) [m/s]; 0: off", ge=0.0)
    omega_max: float = param(0.0, "envelope omega_max [rad/s]; 0: off", ge=0.0)
    goal_radius: float = param(0.0, "inside this distance [m] the robot only turns to the goal heading, omega = -k phi, "
                                    "v = 0 (leaving again beyond twice it); 0: the pure law", ge=0.0)


def _in_envelope(envelope, goal_radius: float = 0.0) -> AicardiGains:
    """The ``robotarium`` gains with ``v_max = 0.8 R w_max``, ``omega_max = 0.8 (2 R w_max / L)``."""
    R, L, w_max = (float(envelope[k]) for k in ("wheel_radius", "track", "wheel_speed_limit"))
    return AicardiGains(v_max=_ROBOT_MARGIN * R * w_max, omega_max=_ROBOT_MARGIN * 2.0 * R * w_max / L,
                        goal_radius=goal_radius)


@register
class Aicardi1995(Controller):
    """Aicardi et al. (1995): ``v = gamma cos(alpha) e``, ``omega = k alpha + gamma cos(alpha) sinc(alpha) (alpha + h theta)``."""

    name = "aicardi1995"
    coordinates = "unicycle"
    Gains = AicardiGains
    default_preset = "robotarium"
    presets = {
        "robotarium": AicardiGains(),
        # the robot's wheel-speed envelope at 80 % (module docstring), scaled from the scenario's robot
        "robot": RobotScaled(lambda e: _in_envelope(e), "robotarium gains inside 80 % of the robot's wheel-speed envelope"),
        # robot + the goal zone of deployed polar-coordinate regulators (module docstring, "Goal zone")
        "robot_goal": RobotScaled(lambda e: _in_envelope(e, goal_radius=0.004), "robot + a 4 mm goal zone"),
    }
    signal_names = ("e", "alpha", "theta_goal")
    memory_names = ("in_goal_zone",)

    def initial_memory(self) -> tuple[float, ...]:
        return (0.0,)

    def law(self, t, x, y, phi, memory, dt, ops):
        g = self.gains
        e = ops.sqrt(x * x + y * y)
        theta = ops.atan2(-y + 0.0, -x + 0.0)  # + 0.0: no -0.0, so theta is in (-pi, pi] and 0 at e = 0
        alpha = ops.wrap(theta - phi)
        ca = ops.cos(alpha)
        v = g.gamma * ca * e
        omega = g.k * alpha + g.gamma * ca * ops.sinc(alpha) * (alpha + g.h * theta)
        if g.v_max > 0.0 or g.omega_max > 0.0:
            r = (abs(v) / g.v_max if g.v_max > 0.0 else 0.0) + (abs(omega) / g.omega_max if g.omega_max > 0.0 else 0.0)
            s = 2.0 / (1.0 + r + abs(r - 1.0))  # 1 / max(1, r)
            v, omega = s * v, s * omega
        if g.goal_radius > 0.0:  # the goal zone: turn in place to the goal heading (hysteresis: in at r, out at 2 r)
            (zone,) = memory
            inside = ops.where((e <= g.goal_radius) | ((zone > 0.5) & (e <= 2.0 * g.goal_radius)), 1.0, 0.0)
            v = ops.where(inside > 0.5, 0.0, v)
            omega = ops.where(inside > 0.5, -g.k * ops.wrap(phi + 0.0), omega)
            memory = (inside,)
        return v, omega, memory, (e, alpha, theta)
