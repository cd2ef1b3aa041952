"""One of each (issue 22): one angle wrap, one whole-multiple test, one singularity wording, one
name for the body-speed reading of D0, D1."""

import math

import numpy as np
import pytest

from ftctrl import cli, mathops, scenario
from ftctrl.mathops import ARRAY, SCALAR, wrap
from ftctrl.timing import whole_multiple

PI = math.pi


@pytest.mark.parametrize("x, want", [(PI, PI), (-PI, PI), (3 * PI, PI), (-3 * PI, PI), (3 * PI / 2, -PI / 2),
                                     (-3 * PI / 2, PI / 2), (2 * PI, 0.0), (7.0, 7.0 - 2 * PI), (-7.0, 2 * PI - 7.0)])
def test_the_wrap_is_into_minus_pi_exclusive_pi_inclusive(x, want):
    """(-pi, pi]: pi stays pi and -pi becomes pi, on floats and arrays alike."""
    assert wrap(x) == pytest.approx(want, abs=1e-12)
    assert float(wrap(np.array([x]))[0]) == wrap(x) and SCALAR.wrap(x) == wrap(x) and float(ARRAY.wrap(np.array(x))) == wrap(x)
    assert -PI < wrap(x) <= PI


def test_an_angle_inside_the_range_is_unchanged_bit_for_bit():
    xs = np.random.default_rng(0).uniform(-PI, PI, 10_000)
    xs = xs[xs > -PI]
    assert np.array_equal(wrap(xs), xs) and all(wrap(float(v)) == float(v) for v in xs[:200])
    assert math.isnan(wrap(math.nan)) and math.isnan(wrap(math.inf)) and np.isnan(wrap(np.array([np.nan])))[0]


def test_there_is_one_wrap():
    from ftctrl import metrics, runner
    from ftctrl.plants.mujoco import maths

    assert mathops.Ops.wrap is wrap or SCALAR.wrap is wrap
    assert metrics.wrap is wrap and runner.wrap is wrap
    assert not hasattr(maths, "wrap") and not hasattr(metrics, "wrap_angle")


@pytest.mark.parametrize("total, step, want", [(0.01, 0.002, 5), (1.0, 1e-3, 1000), (0.05, 1e-4, 500), (1e-4, 1e-3, None),
                                               (2.5e-3, 1e-3, None), (2.5e-3, 2.5e-3 / 3, 3), (0.0, 1e-3, None)])
def test_one_whole_multiple_with_one_tolerance(total, step, want):
    assert whole_multiple(total, step) == want


def test_the_whole_multiple_tolerance_is_relative_1e_9():
    assert whole_multiple(1.0 + 1e-10, 1e-3) == 1000 and whole_multiple(1.0 + 1e-5, 1e-3) is None


def test_one_singularity_wording_for_every_plant():
    from ftctrl.plants import base, ideal
    from ftctrl.plants.mujoco import maths

    assert maths.singularity_reason is base.singularity_reason
    assert ideal._reason((0.0, 0.0, 1.6), "chained", 1e6, 1.5698, 1e6) == base.singularity_reason(1.5698)
    d0 = ideal._reason((0.0, 0.0, 1.6), "unicycle", 1e6, 1.5698, 1e6, True)
    for text in (maths.disturbance_singularity_reason(1.5698), d0):
        assert text.startswith("disturbance singularity: |theta| > pi/2 - theta_margin = 1.5698 rad, where D0 of (9) ")


BODY = {"name": "b", "duration": 0.01, "control_dt": 1e-3, "initial": {"x": 1.0, "y": 1.0, "theta": 0.3}, "plant": "mujoco",
        "controller": {"name": "aicardi1995"}}


def test_the_body_reading_has_one_name_and_the_old_one_is_read_with_a_warning(tmp_path, capsys):
    new = scenario.from_data({**BODY, "mujoco": {"disturbance_mapping": "body"}})
    old = scenario.from_data({**BODY, "mujoco": {"disturbance_mapping": "wheel_velocity_body"}})
    assert old.mujoco.disturbance_mapping == "body" and old == new and old.hash() == new.hash()
    assert scenario.warnings(new) == [] and len(scenario.warnings(old)) == 1
    p = tmp_path / "s.yaml"
    p.write_text(__import__("yaml").safe_dump({**BODY, "mujoco": {"disturbance_mapping": "wheel_velocity_body"}}))
    assert cli.main(["validate", str(p)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err == [f"warning: {p}: mujoco.disturbance_mapping: wheel_velocity_body is the old name of body (the same "
                   "body-speed reading, as ideal.disturbance_reading: body); write body"], err


def test_bundled_files_use_the_one_name():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    for p in [*(root / "ftctrl").rglob("*.yaml"), *(root / "scenarios").rglob("*.yaml"),
              *(root / "benchmarks" / "sweeps").rglob("*.yaml")]:
        assert "wheel_velocity_body" not in p.read_text(), p
