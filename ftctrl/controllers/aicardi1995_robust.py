"""A robust calibration baseline: the Aicardi et al. (1995) polar law behind a pose filter, with a goal-hold region.

The law far from the goal is :mod:`ftctrl.controllers.aicardi1995` unchanged (preset ``robot``:
the Robotarium gains inside the warehouse AMR's wheel-speed envelope at 80 %). Two additions,
each a standard part of deployed pose regulators, make it survive what the robot adds to the
kinematic model (feedback noise, a persistent body-speed disturbance, wheels that do not creep by
micrometres):

1. **Pose filter.** A first-order low pass on the fed-back pose, time constant ``filter_tau``
   (10 ms), discretised exactly over the control hold: ``p_f <- p_f + a (p - p_f)`` with
   ``a = 1 - exp(-dt / filter_tau)``; the heading on the wrapped difference, ``phi_f <- wrap(phi_f
   + a wrap(phi - phi_f))``. At dt = 1 ms, ``a = 0.095`` and white noise of standard deviation
   sigma leaves ``sigma sqrt(a / (2 - a)) = 0.22 sigma`` (1.1 mm for the sweep's largest 5 mm);
   the filter's lag, 10 ms, is short against the law's time constants (its slowest pole is 0.44
   1/s, the hold's fastest 25 1/s). The first call starts the filter at the measured pose. The
   filter state is the controller's memory (``x_f, y_f, phi_f``), as a deployed robot keeps it in
   its state estimator; the law sees the filtered pose only. (A standard first-order measurement
   filter, not part of the 1995 law.)
2. **Goal-hold region.** The polar coordinates are singular at the goal (``alpha``, ``theta`` are
   the direction of a vanishing offset), so noise of a few millimetres turns the law's heading
   command at random there (measured: aicardi1995 ``robot`` settles in 3 of the 200 draws of
   ``robustness_aicardi``). Inside ``goal_radius`` (entered at the radius, left beyond twice it:
   hysteresis against noise at the border) a linear hold replaces it: ``v = -k1 e_x``, ``omega =
   -k2 wrap(phi)``, with ``e_x = x cos(phi) + y sin(phi)`` the goal offset along the heading. This
   is the linearisation of the unicycle (7) at the goal along its heading, a proportional regulator
   of the two directions the wheels can move in (the lateral offset, which no wheel speed changes
   at heading 0, is held at what it was on entry, below ``goal_radius``). Against a constant body-
   speed error ``D0`` [m/s], ``D1`` [rad/s] it leaves ``e_x = D0 / k1`` and ``phi = D1 / k2``: 3.3 mm
   and 3.2 mrad for the sweep's largest 0.05 m/s and 0.08 rad/s at ``k1 = 15``, ``k2 = 25``
   1/s, inside the 0.01 settling band. Why a switch and not one smooth law: by Brockett's
   condition (R. W. Brockett, "Asymptotic stability and feedback stabilization", in Differential
   Geometric Control Theory, Birkhaeuser 1983, pp. 181-191) no smooth static feedback stabilises
   the unicycle's pose, so the local law regulates only the directions the wheels reach, within a
   goal tolerance, as deployed navigation stacks accept a goal within ``xy_goal_tolerance`` and
   ``yaw_goal_tolerance`` (ROS 2 Nav2's ``SimpleGoalChecker``) instead of converging to a point.

The zone's radius is a fixed 4 mm (the controller cannot know the plant's noise, and a sweep
draws it per run): above the filtered noise (0.22 x 5 mm = 1.1 mm at the sweep's largest
feedback noise, so the 4 mm in / 8 mm out hysteresis band is about 4 filtered standard
deviations wide) and below the 0.01 m settling band. A robot with more feedback noise needs a
larger ``goal_radius``: about 4 x 0.22 sigma at a 1 ms control step, and at most the settling
tolerance. The gains (``filter_tau = 10 ms``, ``goal_radius = 4 mm``, ``k1 = 15``, ``k2 = 25``)
are those of issue 18's plug-in, tuned there on one draw outside the evaluated set; they were
checked here on 20 draws of seed 12 of the same distribution (``benchmarks/baselines_robot.py``
evaluates seed 11). Not the published law: a separately named controller with its own presets.

Inside the wheel-speed envelope of aicardi1995's ``robot`` preset (both the law and the hold are
scaled by it). Preset ``robust`` (the default): all of the above. Preset ``robust_nofilter``: the hold region
without the pose filter (an ablation). Preset ``robust_wide``: a 7 mm region (left beyond 14 mm).
Why: on 30 draws of seed 13 (outside the evaluated set) ``robust`` missed 3, each stalled 6-7 mm
behind the goal with the heading 0.3-0.6 rad off, outside the 4 mm region (the polar law's
command there, about gamma e = 7 mm/s, no longer moves the robot against the wheels' contact and
the disturbance); with 7 mm 29 of the 30 settle. 7 mm is still below the 0.01 m band, but a
lateral offset up to 7 mm at entry is kept by the hold, so the margin to the band is smaller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..config import param
from .aicardi1995 import _ROBOT_MARGIN, Aicardi1995, AicardiGains
from .base import Controller, RobotScaled, Tunable
from .registry import register


@dataclass(frozen=True)
class AicardiRobustGains:
    """The Aicardi et al. (1995) gains and envelope, the pose filter and the goal-hold region."""

    gamma: float = param(1.0, "v = gamma cos(alpha) e [1/s] (aicardi1995's robotarium gains)", gt=0.0)
    k: float = param(2.7, "omega = k alpha + ... [1/s]", gt=0.0)
    h: float = param(1.0, "weight of theta in omega [-]", gt=0.0)
    v_max: float = param(0.0, "envelope |v|/v_max + |omega|/omega_max <= 1 [m/s] (the robust presets: 80 % of the "
                         "robot's, scaled from the scenario's robot); 0: off", ge=0.0)
    omega_max: float = param(0.0, "envelope omega_max [rad/s]; 0: off", ge=0.0)
    filter_tau: float = param(0.01, "time constant of the first-order low pass on the fed-back pose [s]; 0: none", ge=0.0)
    goal_radius: float = param(0.004, "goal-hold region: the linear hold inside this distance [m] (left beyond twice "
                                      "it); 0: none", ge=0.0)
    k1: float = param(15.0, "hold: v = -k1 (x cos(phi) + y sin(phi)) [1/s]", gt=0.0)
    k2: float = param(25.0, "hold: omega = -k2 wrap(phi) [1/s]", gt=0.0)


def _scaled(e, **over) -> AicardiRobustGains:
    """The robust gains inside 80 % of a robot envelope: v_max = 0.8 R w_max, omega_max = 0.8 (2 R w_max / L)."""
    R, L, w_max = (float(e[k]) for k in ("wheel_radius", "track", "wheel_speed_limit"))
    return AicardiRobustGains(v_max=_ROBOT_MARGIN * R * w_max, omega_max=_ROBOT_MARGIN * 2.0 * R * w_max / L, **over)


@register
class Aicardi1995Robust(Controller):
    """aicardi1995 (``robot``) on a low-passed pose, with a linear hold inside a goal region."""

    name = "aicardi1995_robust"
    coordinates = "unicycle"
    Gains = AicardiRobustGains
    default_preset = "unbounded"
    presets = {
        # the law without an envelope (the default: a preset scaled from a robot cannot be one)
        "unbounded": AicardiRobustGains(),
        # inside 80 % of the scenario's robot's wheel-speed envelope (as aicardi1995's robot preset)
        "robust": RobotScaled(lambda e: _scaled(e), "pose filter + 4 mm goal hold inside 80 % of the robot's envelope"),
        "robust_nofilter": RobotScaled(lambda e: _scaled(e, filter_tau=0.0), "robust without the pose filter (ablation)"),
        # a 7 mm region: tuned on 30 draws of seed 13 (module docstring), not on the evaluated seed 11
        "robust_wide": RobotScaled(lambda e: _scaled(e, goal_radius=0.007), "robust with a 7 mm goal region"),
    }
    # ftctrl tune's search space (the envelope v_max, omega_max comes from the robot, not searched)
    tunable = (
        Tunable("gamma", 0.2, 5.0, log=True, doc="v = gamma cos(alpha) e [1/s] (1.0)"),
        Tunable("k", 0.5, 10.0, log=True, doc="omega = k alpha + ... [1/s] (2.7); k > 0 for the Lyapunov argument"),
        Tunable("h", 0.2, 5.0, log=True, doc="weight of theta in omega [-] (1.0)"),
        Tunable("filter_tau", 1e-3, 0.1, log=True, doc="pose low-pass time constant [s] (0.01; 0 = off is outside)"),
        Tunable("goal_radius", 1e-3, 0.02, log=True, doc="goal-hold region [m] (0.004), inside the 0.02 m tolerance"),
        Tunable("k1", 1.0, 50.0, log=True, doc="hold gain on the along-heading error [1/s] (15)"),
        Tunable("k2", 1.0, 50.0, log=True, doc="hold gain on the heading [1/s] (25)"),
    )
    signal_names = ("e", "alpha", "theta_goal")
    memory_names = ("x_f", "y_f", "phi_f", "filter_started", "in_goal_zone")

    def __init__(self, gains=None):
        super().__init__(gains)
        g = self.gains
        self._polar = Aicardi1995(AicardiGains(gamma=g.gamma, k=g.k, h=g.h))  # the envelope is applied below

    def initial_memory(self) -> tuple[float, ...]:
        return (0.0, 0.0, 0.0, 0.0, 0.0)

    def law(self, t, x, y, phi, memory, dt, ops):
        g = self.gains
        xf, yf, pf, started, zone = memory
        if g.filter_tau > 0.0:  # first-order low pass, exact over the hold; the first call starts it at the measurement
            a = 1.0 - math.exp(-dt / g.filter_tau) if dt > 0.0 else 1.0
            go = started > 0.5
            x = ops.where(go, xf + a * (x - xf), x)
            y = ops.where(go, yf + a * (y - yf), y)
            phi = ops.where(go, ops.wrap(pf + a * ops.wrap(phi - pf)), phi + 0.0)
        v, omega, _, signals = self._polar.law(t, x, y, phi, (), dt, ops)
        e = signals[0]
        if g.goal_radius > 0.0:  # the hold region (hysteresis: in at r, out at 2 r)
            inside = ops.where((e <= g.goal_radius) | ((zone > 0.5) & (e <= 2.0 * g.goal_radius)), 1.0, 0.0)
            ph = ops.wrap(phi + 0.0)
            hold = inside > 0.5
            v = ops.where(hold, -g.k1 * (x * ops.cos(phi) + y * ops.sin(phi)), v)
            omega = ops.where(hold, -g.k2 * ph, omega)
            zone = inside
        if g.v_max > 0.0 or g.omega_max > 0.0:  # the envelope of aicardi1995, on the law and the hold alike
            r = (abs(v) / g.v_max if g.v_max > 0.0 else 0.0) + (abs(omega) / g.omega_max if g.omega_max > 0.0 else 0.0)
            s = 2.0 / (1.0 + r + abs(r - 1.0))  # 1 / max(1, r)
            v, omega = s * v, s * omega
        one = 1.0 + 0.0 * x  # an array over a batch, a float alone
        return v, omega, (x + 0.0, y + 0.0, phi + 0.0, one, zone + 0.0 * x), signals
