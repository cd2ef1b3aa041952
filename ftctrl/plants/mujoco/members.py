"""What the members of one MuJoCo batch may vary (no MuJoCo import)."""

from __future__ import annotations

# model parameters a batch holds per member (one compiled model each, or a per-simulation
# geom_friction): members differing only in these share a batch
PER_MEMBER_KEYS = ("friction", "payload_mass", "servo_kv", "torque_limit", "wheel_speed_limit", "impratio", "noise")
