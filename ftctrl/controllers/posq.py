"""POSQ (Palmieri and Arras 2014): a bounded-speed polar-coordinate stabiliser of the unicycle.

Reference: L. Palmieri, K. O. Arras, "A novel RRT extend function for efficient and smooth mobile
robot motion planning", IEEE/RSJ International Conference on Intelligent Robots and Systems (IROS)
2014. The law is the extend (steer) function of their RRT, and the POSQ steer
function of the bench-mr planners benchmark (E. Heiden, L. Palmieri, et al., "Bench-MR: A motion
planning benchmark for wheeled mobile robots", IEEE RA-L 2021; github.com/robot-motion/bench-mr,
``steer_functions/POSQ/POSQ.hpp``, ``posControlStep``), from which the signs, angle conventions
and gains below are taken.

A calibration baseline in unicycle coordinates, like aicardi1995: it reads the pose ``(x, y,
phi)`` (the plant's ``theta``) and returns ``(v, omega)`` of (7); nothing in it is singular at
phi = pi/2. The goal is the origin with heading 0. With ``(dx, dy) = (-x, -y)`` the offset from
the robot to the goal (POSQ.hpp's ``x_end - x_c``):

- ``rho = sqrt(x^2 + y^2)``;
- ``alpha = wrap(atan2(-y, -x) - phi)``: the bearing of the goal from the robot's heading (the
  same angle as aicardi1995's alpha);
- ``beta = wrap(phi_goal - phi - alpha) = wrap(-phi - alpha)``: the goal heading seen from the
  line to the goal (minus aicardi1995's theta);

    v     = K_rho tanh(K_v rho)
    omega = K_alpha alpha + K_beta beta

``|v| <= K_rho`` whatever the distance: the bounded-speed part (the tanh), where the classic
move-to-pose law (R. Siegwart, I. Nourbakhsh, "Introduction to Autonomous Mobile Robots", MIT
Press 2004, chapter 3, kinematic position control) has ``v = k_rho rho``. Near the goal ``v ~ K_rho K_v rho`` and the law is
the move-to-pose law with ``k_rho = K_rho K_v``; POSQ.hpp warns unless ``K_alpha + K_beta - K_rho
K_v > 0`` and ``K_alpha + 2 K_beta - (2 / pi) K_rho K_v > 0`` (the paper's conditions; checked
for every preset in tests/test_bounded_baselines.py).

Choices (docs/interpretations.md, B9):

- Forward only: POSQ.hpp's ``dir = 1`` (what its ``steer`` uses; ``dir = 0`` reverses when the
  goal is behind).
- ``beta`` is held across a jump of more than pi (POSQ.hpp: ``if (abs(oldBeta - beta) > M_PI)
  beta = oldBeta``), so the wrap of beta at +-pi does not flip omega; the held value is the
  controller's memory (``beta_held``, 0 at the start, as POSQ.hpp resets ``oldBeta`` at t = 0).
- No end condition: POSQ.hpp sets ``omega = 0`` and ends the steer once ``rho < RhoEndCondition``
  (0.1 m), a planner's segment end; as a stabiliser the law runs to the end of the run.
- Angles wrap to (-pi, pi] (POSQ.hpp's ``normAngle(a, -pi)`` to [-pi, pi); they differ at pi only).
- POSQ.hpp clips each wheel speed at ``Vmax`` (2000, i.e. never, with the gains below); preset
  ``robot`` uses aicardi1995's envelope instead (scaling v and omega together).

Gains. Preset ``bench_mr``: the values the bench-mr source labels as the POSQ author's ("Luigi's
values": ``K_alpha = 3``, ``K_beta = -1``, ``K_rho = 1.2``, ``K_v = 1``); the IROS paper's own
values could not be checked from this project's sources, so there is no ``paper`` preset.
Preset ``robot``: the same gains inside the robot's wheel-speed envelope at 80 %, scaled from the
scenario's robot when the scenario is built (as aicardi1995's ``robot``; on the warehouse AMR
``v_max = 1.28 m/s``, ``omega_max = 5.82 rad/s``); ``|v| <= K_rho =
1.2 m/s`` already fits, ``|omega|`` up to ``(K_alpha + |K_beta|) pi = 12.6 rad/s`` does not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..config import param
from .aicardi1995 import _ROBOT_MARGIN
from .base import Controller, RobotScaled, Tunable
from .registry import register


def _envelope(e) -> dict[str, float]:
    """``v_max = 0.8 R w_max``, ``omega_max = 0.8 (2 R w_max / L)`` of a robot envelope (as aicardi1995's ``robot``)."""
    R, L, w_max = (float(e[k]) for k in ("wheel_radius", "track", "wheel_speed_limit"))
    return {"v_max": _ROBOT_MARGIN * R * w_max, "omega_max": _ROBOT_MARGIN * 2.0 * R * w_max / L}


@dataclass(frozen=True)
class POSQGains:
    """Gains of POSQ and the optional wheel-speed envelope."""

    K_rho: float = param(1.2, "v = K_rho tanh(K_v rho): the speed bound [m/s] (bench-mr's POSQ.hpp)", gt=0.0)
    K_v: float = param(1.0, "v = K_rho tanh(K_v rho) [1/m] (bench-mr's POSQ.hpp)", gt=0.0)
    K_alpha: float = param(3.0, "omega = K_alpha alpha + K_beta beta [1/s] (bench-mr's POSQ.hpp)", gt=0.0)
    K_beta: float = param(-1.0, "omega = K_alpha alpha + K_beta beta [1/s], negative (bench-mr's POSQ.hpp)", lt=0.0)
    v_max: float = param(0.0, "envelope |v|/v_max + |omega|/omega_max <= 1 by scaling (v, omega) [m/s]; 0: off", ge=0.0)
    omega_max: float = param(0.0, "envelope omega_max [rad/s]; 0: off", ge=0.0)

    def conditions(self) -> tuple[float, float]:
        """POSQ.hpp's two stability conditions, each > 0: ``K_alpha + K_beta - K_rho K_v`` and
        ``K_alpha + 2 K_beta - (2 / pi) K_rho K_v``."""
        k = self.K_rho * self.K_v
        return self.K_alpha + self.K_beta - k, self.K_alpha + 2.0 * self.K_beta - 2.0 / math.pi * k


@register
class POSQ(Controller):
    """Palmieri and Arras (2014): ``v = K_rho tanh(K_v rho)``, ``omega = K_alpha alpha + K_beta beta``."""

    name = "posq"
    coordinates = "unicycle"
    Gains = POSQGains
    default_preset = "bench_mr"
    presets = {
        "bench_mr": POSQGains(),
        # the robot's wheel-speed envelope at 80 % (module docstring), scaled from the scenario's robot
        "robot": RobotScaled(lambda e: POSQGains(**_envelope(e)), "bench_mr gains inside 80 % of the robot envelope"),
    }
    # ftctrl tune's search space (the envelope v_max, omega_max comes from the robot, not searched)
    tunable = (
        Tunable("K_rho", 0.1, 2.0, log=True, doc="speed bound of v = K_rho tanh(K_v rho) [m/s] (1.2)"),
        Tunable("K_v", 0.2, 10.0, log=True, doc="v = K_rho tanh(K_v rho) [1/m] (1.0)"),
        Tunable("K_alpha", 0.5, 15.0, log=True, doc="omega = K_alpha alpha + K_beta beta [1/s] (3.0)"),
        Tunable("K_beta", -5.0, -0.1, doc="omega = K_alpha alpha + K_beta beta [1/s] (-1.0), negative: a linear range"),
    )
    signal_names = ("rho", "alpha", "beta")
    memory_names = ("beta_held",)

    def initial_memory(self) -> tuple[float, ...]:
        return (0.0,)

    def law(self, t, x, y, phi, memory, dt, ops):
        g = self.gains
        (old,) = memory
        rho = ops.sqrt(x * x + y * y)
        alpha = ops.wrap(ops.atan2(-y + 0.0, -x + 0.0) - phi)  # + 0.0: no -0.0 (atan2(0, 0) = 0 at the goal)
        beta = ops.wrap(-phi - alpha)
        beta = ops.where(abs(old - beta) > math.pi, old, beta)  # POSQ.hpp's oldBeta
        v = g.K_rho * ops.tanh(g.K_v * rho)
        omega = g.K_alpha * alpha + g.K_beta * beta
        if g.v_max > 0.0 or g.omega_max > 0.0:
            r = (abs(v) / g.v_max if g.v_max > 0.0 else 0.0) + (abs(omega) / g.omega_max if g.omega_max > 0.0 else 0.0)
            s = 2.0 / (1.0 + r + abs(r - 1.0))  # 1 / max(1, r)
            v, omega = s * v, s * omega
        return v, omega, (beta + 0.0 * rho,), (rho, alpha, beta)
