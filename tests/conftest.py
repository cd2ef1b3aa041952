import math

import pytest

from ftctrl import scenario

MINIMAL = {
    "name": "t",
    "plant": "ideal",
    "duration": 0.5,
    "control_dt": 1.0e-3,
    "initial": {"x": 1.0, "y": 1.0, "theta": math.atan(0.5)},
    "controller": {"name": "anftsmc", "preset": "paper"},
    "disturbance": {"preset": "case1"},
}


@pytest.fixture
def minimal_data():
    import copy

    return copy.deepcopy(MINIMAL)


@pytest.fixture
def short_scenario(minimal_data):
    return scenario.from_data(minimal_data)
