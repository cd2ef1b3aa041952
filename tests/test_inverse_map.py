"""The inverse map (8)^-1 and differential drive, with explicit saturation rules."""

import math

import numpy as np
import pytest

from ftctrl.plants.inverse_map import DiffDrive

R, L = 0.08, 0.44


@pytest.mark.parametrize("theta", [0.0, 0.7, -1.2, math.pi / 2 - 1e-2])
def test_round_trip_chained_wheels_chained(theta):
    dd = DiffDrive(R, L)
    rng = np.random.default_rng(1)
    for u0, u1 in rng.normal(size=(20, 2)) * 2:
        v, om = dd.chained_to_body(u0, u1, theta)
        wl, wr, sat = dd.wheel_commands(v, om)
        assert not sat
        v2, om2 = dd.wheels_to_body(wl, wr)
        u0b, u1b = dd.body_to_chained(v2, om2, theta)
        assert u0b == pytest.approx(u0, rel=1e-12, abs=1e-12)
        assert u1b == pytest.approx(u1, rel=1e-6, abs=1e-12)  # near pi/2, omega is ~1e-4 of v/R: digits are lost


def test_wheel_kinematics_by_hand():
    dd = DiffDrive(R, L)
    # v = 1 m/s, omega = 1 rad/s: w_l = (1 - 0.22)/0.08 = 9.75, w_r = (1 + 0.22)/0.08 = 15.25
    assert dd.body_to_wheels(1.0, 1.0) == pytest.approx((9.75, 15.25))
    assert dd.chained_to_body(1.0, 2.0, math.pi / 3) == pytest.approx((2.0, 0.5))  # (8): 1/cos, cos^2


@pytest.mark.parametrize("rule", ["scale", "omega_first", "v_first"])
def test_saturation_rules(rule):
    dd = DiffDrive(R, L, w_max=20.0, saturation=rule)
    v, om = 1.2, 4.0  # w_l = 4, w_r = 26: too fast; v alone (15 rad/s) and omega alone (11 rad/s) fit
    wl, wr, sat = dd.wheel_commands(v, om)
    assert sat and max(abs(wl), abs(wr)) <= 20.0 + 1e-12
    v2, om2 = dd.wheels_to_body(wl, wr)
    if rule == "scale":
        assert om2 / v2 == pytest.approx(om / v)  # curvature kept
        assert max(abs(wl), abs(wr)) == pytest.approx(20.0)
    elif rule == "omega_first":
        assert om2 == pytest.approx(om)  # rotation kept, speed reduced
        assert v2 == pytest.approx(20.0 * R - om * L / 2)
    else:
        assert v2 == pytest.approx(v)  # speed kept, rotation reduced
        assert om2 == pytest.approx((20.0 * R - v) / (L / 2))
    # a pure rotation beyond the limit keeps as much rotation as fits under omega_first
    dd2 = DiffDrive(R, L, w_max=20.0, saturation="omega_first")
    wl, wr, sat = dd2.wheel_commands(0.5, 100.0)
    assert sat and dd2.wheels_to_body(wl, wr)[1] == pytest.approx(20.0 * R / (L / 2))
    assert dd2.wheels_to_body(wl, wr)[0] == pytest.approx(0.0, abs=1e-12)
