"""A scripted policy for ``ftctrl bench run --policy examples/gym_policy.py:policy`` (docs/gym.md).

The textbook polar-coordinate regulator (Siegwart, Nourbakhsh and Scaramuzza, *Introduction to
Autonomous Mobile Robots*, section 3.6.2): with rho the distance to the goal, alpha the bearing of
the goal from the heading and beta = -theta - alpha,

    v = k_rho rho,   omega = k_alpha alpha + k_beta beta,

driving backwards when the goal is behind (|alpha| > pi/2). It reads only the observation
``(x, y, theta)`` and returns ``(v, omega)``, clipped to 0.5 m/s and 2 rad/s. Not a built-in
controller: an example of a policy of your own on the board.
"""

import math

import numpy as np

K_RHO, K_ALPHA, K_BETA = 0.6, 2.0, -0.8
V_MAX, W_MAX = 0.5, 2.0


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def policy(obs):
    x, y, theta = (float(v) for v in obs)
    rho = math.hypot(x, y)
    alpha = _wrap(math.atan2(-y, -x) - theta)
    sign = 1.0
    if abs(alpha) > math.pi / 2:  # the goal is behind: drive backwards
        sign = -1.0
        alpha = _wrap(alpha + math.pi)
    beta = _wrap(-theta - alpha) if sign > 0 else _wrap(-theta - alpha + math.pi) - math.pi
    beta = _wrap(beta)
    v = sign * K_RHO * rho
    w = K_ALPHA * alpha + K_BETA * beta
    return np.array([max(-V_MAX, min(V_MAX, v)), max(-W_MAX, min(W_MAX, w))])
