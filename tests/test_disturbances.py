"""Disturbance presets equal the printed equations; terms behave as documented."""

import numpy as np
import pytest

from ftctrl.disturbances import PRESETS, Noise, Step
from ftctrl.plants.ideal import sample_disturbance

T = np.linspace(0.0, 12.0, 1201)


@pytest.mark.parametrize(
    "case,d0,d1",
    [
        ("case1", 0.3 * np.sin(25 * T) + 0.1 * np.cos(10 * T), 0.5 * np.sin(T) + 0.3 * np.cos(15 * T)),  # (42)
        ("case2", 0.2 * np.sin(T), 0.3 * np.sin(T)),  # (43)
        ("case3", -0.2 * np.tanh(20 * T - 10) + 0.1 * np.cos(10 * T), -0.2 * np.tanh(25 * T - 10) + 0.3 * np.cos(15 * T)),
        ("none", 0 * T, 0 * T),
    ],
)
def test_presets_equal_printed_equations(case, d0, d1):
    a, b = PRESETS[case](T)
    np.testing.assert_allclose(a, d0, atol=1e-15)
    np.testing.assert_allclose(b, d1, atol=1e-15)
    b0, b1 = PRESETS[case].bounds()
    assert np.max(np.abs(d0)) <= b0 + 1e-12 and np.max(np.abs(d1)) <= b1 + 1e-12


def test_noise_is_seeded_held_and_prefix_stable():
    n = Noise(std=0.5, hold=0.1, seed=3)
    t = np.arange(0, 2.0, 0.01)
    a = n(t)
    np.testing.assert_array_equal(a, n(t))  # deterministic
    np.testing.assert_array_equal(a[:50], n(t[:50]))  # value at t does not depend on the horizon
    assert len(np.unique(a[:10])) == 1 and a[9] != a[10]  # held over 0.1 s
    assert not np.array_equal(a, Noise(std=0.5, hold=0.1, seed=4)(t))
    big = Noise(std=0.5, hold=1e-3, seed=1)(np.arange(0, 100.0, 1e-3))
    assert big.std() == pytest.approx(0.5, rel=0.02)


def test_step_and_left_limit_sampling_at_hold_boundaries():
    s = Step(amplitude=2.0, start=0.5, stop=1.0)
    np.testing.assert_array_equal(s(np.array([0.49, 0.5, 0.99, 1.0])), [0, 2, 2, 0])
    # RK4 end stage samples the left limit: the hold [0.4, 0.5) sees 0 at all three stages
    at, mid, end = sample_disturbance(PRESETS["none"].plus(type(PRESETS["none"])((s,), ())), 0.1, 12)
    assert at[0][4] == 0 and mid[0][4] == 0 and end[0][4] == 0
    assert at[0][5] == 2 and end[0][9] == 2 and at[0][10] == 0
