"""Controllers in their own coordinates: a unicycle controller turns through theta = pi/2 where
nothing is singular; the tan(theta) singularity of (8) ends a run only for a chained controller
or the chained plant."""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from ftctrl import controllers, runner, scenario
from ftctrl.config import param
from ftctrl.controllers.base import Controller

V, OMEGA = 0.2, 1.0  # m/s, rad/s


@dataclass(frozen=True)
class SpinGains:
    v: float = param(V, "forward speed [m/s]")
    omega: float = param(OMEGA, "turn rate [rad/s]")


class Spin(Controller):
    """A toy unicycle law: constant (v, omega), so the robot drives a circle through pi/2."""

    name = "spin_test"
    coordinates = "unicycle"
    Gains = SpinGains
    presets = {"paper": SpinGains()}

    def law(self, t, x, y, theta, memory, dt, ops):
        return self.gains.v + 0.0 * x, self.gains.omega + 0.0 * x, memory, ()


@pytest.fixture(autouse=True)
def spin():
    controllers.register(Spin)
    yield
    controllers.unregister("spin_test")


def scn(plant="ideal", model="unicycle", controller="spin_test", disturbance="none", duration=3.0):
    return scenario.from_data({
        "name": "spin", "plant": plant, "duration": duration, "control_dt": 1e-3,
        "initial": {"x": 0.5, "y": -0.3, "theta": 0.4}, "controller": {"name": controller},
        "disturbance": {"preset": disturbance}, "ideal": {"model": model},
    })


def circle(t, x0=0.5, y0=-0.3, th0=0.4):
    th = th0 + OMEGA * t
    r = V / OMEGA
    return x0 + r * (math.sin(th) - math.sin(th0)), y0 - r * (math.cos(th) - math.cos(th0)), th


def test_unicycle_controller_turns_through_pi_half_on_the_unicycle_plant():
    (r,) = runner.run(scn())
    assert r.status == "ok"
    f = r.trajectory.final
    x, y, th = circle(3.0)
    assert th > math.pi / 2 + 1.0  # it went through pi/2
    assert (f["x"], f["y"], f["theta"]) == pytest.approx((x, y, th), abs=1e-9)  # RK4 on a circle
    cols = r.trajectory.columns
    assert {"x_fb", "y_fb", "theta_fb", "v_cmd", "omega_cmd"} <= set(cols) and "z2" not in cols
    assert r.metrics["peak_v_cmd"] == pytest.approx(V) and r.metrics["peak_omega_cmd"] == pytest.approx(OMEGA)


def test_batched_unicycle_controller_equals_the_single_run():
    s = scn()
    (single,) = runner.run(s)
    (res,) = runner.run_ideal_batch_metrics(s, [(0.5, -0.3, 0.4)])
    assert res["failure"] is None
    assert res["final"]["theta"] == pytest.approx(single.trajectory.final["theta"], abs=1e-12)
    assert res["metrics"]["peak_omega_cmd"] == pytest.approx(single.metrics["peak_omega_cmd"])


def test_unicycle_controller_on_the_chained_plant_meets_its_singularity():
    (r,) = runner.run(scn(model="chained"))
    fl = r.trajectory.failure
    assert fl is not None and "tan(theta) singularity" in fl.reason
    assert fl.t == pytest.approx(math.pi / 2 - 0.4, abs=0.01)  # where theta(t) = 0.4 + t reaches pi/2


def test_chained_controller_on_the_unicycle_plant_meets_the_singularity_of_8():
    s = scenario.from_data({**scn().to_dict(), "controller": {"name": "anftsmc"}, "initial": {"x": 100.0, "y": 100.0,
                                                                                               "theta": 0.4636476}})
    (r,) = runner.run(s)
    assert r.trajectory.failure is not None and "tan(theta) singularity" in r.trajectory.failure.reason


def test_d0_on_the_unicycle_plant_in_v_omega_is_singular_at_pi_half():
    """D0 of (9) perturbs dx/dt; in (v, omega) it enters as D0 / cos(theta), which no robot can
    produce heading along y: an honest failure, named as such."""
    (r,) = runner.run(scn(disturbance="case2"))
    fl = r.trajectory.failure
    assert fl is not None and fl.reason.startswith("disturbance singularity")
    assert fl.t == pytest.approx(math.pi / 2 - 0.4, abs=0.05)


def test_unicycle_inputs_on_the_chained_plant_match_the_unicycle_plant_before_pi_half():
    a = runner.run(scn(model="chained", duration=1.0))[0].trajectory.final
    b = runner.run(scn(model="unicycle", duration=1.0))[0].trajectory.final
    assert (a["x"], a["y"], a["theta"]) == pytest.approx((b["x"], b["y"], b["theta"]), abs=1e-9)


def test_unicycle_controller_turns_through_pi_half_on_the_mujoco_robot():
    """The robot drives the same circle (slow: 0.2 m/s, 1 rad/s) through pi/2 and beyond to the
    end of the run: no tan(theta) anywhere; a chained controller would have failed there."""
    s = scenario.from_data({**scn().to_dict(), "plant": "mujoco", "mujoco": {"disturbance_mapping": "none"}})
    (r,) = runner.run(s)
    assert r.status == "ok", r.trajectory.failure
    th = r.trajectory.columns["theta"]  # the true heading, wrapped by atan2
    assert np.max(np.unwrap(th)) > math.pi / 2 + 1.0
    f = r.trajectory.final
    x, y, _ = circle(3.0)
    assert math.hypot(f["x"] - x, f["y"] - y) < 0.05  # the servos follow (v, omega) on the floor
    assert r.trajectory.columns["v_cmd"][-1] == pytest.approx(V) and "z2" not in r.trajectory.columns


def test_unicycle_controller_batched_on_mujoco_equals_the_single_run():
    s = scenario.from_data({**scn(duration=1.0).to_dict(), "plant": "mujoco", "mujoco": {"disturbance_mapping": "none"}})
    (single,) = runner.run(s)
    (res,) = runner.run_batch_metrics(s, "mujoco", [(0.5, -0.3, 0.4)], nthread=1)
    assert res["failure"] is None
    for k in ("x", "y", "theta"):
        assert res["final"][k] == pytest.approx(single.trajectory.final[k], abs=1e-9)
    for k in ("peak_torque", "saturation_fraction", "peak_slip_lateral", "peak_v_cmd"):
        assert res["metrics"][k] == pytest.approx(single.metrics[k], rel=1e-9, abs=1e-12), k
