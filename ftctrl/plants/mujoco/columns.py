"""The time-series columns of the MuJoCo plant (no MuJoCo import: read by the registry entry for
the memory estimate and by the plants)."""

from __future__ import annotations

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
