"""``mujoco.pushes`` (issue 19, section 1): seeded shoves of a fraction of mu N, as forces.

The force is checked against mu, the mass and gravity read independently of the code under test
(the wheel geoms' friction, the sum of the model's body masses, the gravity vector), its length
against the stated duration, and what it does to a robot at rest against the wheels' traction."""

import math

import numpy as np
import pytest

from ftctrl import runner, scenario
from ftctrl.config import ConfigError
from ftctrl.disturbances import Disturbance
from ftctrl.plants.mujoco.config import MujocoSpec, Pushes
from ftctrl.plants.mujoco.plant import MujocoPlant
from ftctrl.plants.mujoco.wrench import push_forces
from ftctrl.resources import resolve_scenario

DT, N = 1e-3, 4000
NONE = Disturbance((), ())


def at_rest(model: str, fraction: float, seed: int = 1, **kw) -> tuple[MujocoPlant, np.ndarray, dict]:
    """A robot at rest (commands 0) pushed 3 times for 0.3 s within [0.5, 4] s: the plant, the
    horizontal force on the chassis over each control step (N,) [N], the time series."""
    cfg = MujocoSpec(model=model, disturbance_mapping="none",
                     pushes=Pushes(fraction=fraction, duration=0.3, count=3, window=(0.5, 4.0), seed=seed), **kw)
    p = MujocoPlant(cfg, (0.0, 0.0, 0.0), NONE, DT, N)
    force = np.empty(N)
    for k in range(N):
        p.step(k, 0.0, 0.0)
        f = p.data.xfrc_applied[p.chassis]
        force[k] = math.hypot(f[0], f[1])
        assert f[2] == 0.0  # horizontal
    return p, force, p.columns(None, 0, N)


def mu_m_g(p: MujocoPlant) -> float:
    m = p.model
    wheels = [g for g in range(m.ngeom) if m.geom_bodyid[g] in (p.geo.body_l, p.geo.body_r)]
    mu = float(m.geom_friction[wheels[0], 0])
    mass = float(sum(m.body_mass[1:]))  # every body but the world: the scene holds the robot alone
    return mu * mass * float(np.linalg.norm(m.opt.gravity))


@pytest.mark.parametrize("model,kw", [("warehouse_amr", {}), ("warehouse_amr", {"friction": 0.4, "payload_mass": 20.0}),
                                      ("turtlebot3_burger", {})])
def test_push_force_is_the_fraction_of_mu_m_g_for_the_stated_duration(model, kw):
    p, force, _ = at_rest(model, 0.5, **kw)
    want = 0.5 * mu_m_g(p)
    on = force > 0
    assert np.all(np.abs(force[on] - want) <= 1e-9 * want)
    runs = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))  # switch-on/off indices
    starts, stops = runs[::2], runs[1::2]
    assert len(starts) == 3 and np.all((stops - starts) * DT == pytest.approx(0.3, abs=1e-12))  # 300 steps each
    assert 0.5 <= starts[0] * DT and stops[-1] * DT <= 4.0 and np.all(starts[1:] >= stops[:-1])  # no overlap
    # seeded: the same seed, the same pushes; another seed, others
    same = push_forces(Pushes(0.5, 0.3, 3, (0.5, 4.0), 1), p.model, p.geo, p.chassis, DT, N)
    assert same == push_forces(Pushes(0.5, 0.3, 3, (0.5, 4.0), 1), p.model, p.geo, p.chassis, DT, N)
    assert [f.fx[0].start for f in same] == [s * DT for s in starts]
    assert same != push_forces(Pushes(0.5, 0.3, 3, (0.5, 4.0), 2), p.model, p.geo, p.chassis, DT, N)


def test_a_push_within_the_wheels_traction_does_not_slide_the_robot_at_rest():
    # The AMR's wheels carry N_w = 206 N of its m g = 307 N (the caster rolls, frictionless): a push
    # of 0.5 mu m g is 0.745 mu N_w. Held by its servos (torque limit below the traction) the robot
    # rolls a few cm but its wheels do not slide: slip below 1 mm/s, MuJoCo's soft-contact creep.
    p, _, c = at_rest("warehouse_amr", 0.5)
    assert p.traction.force == pytest.approx(206.0, abs=1.0)
    assert np.max(c["traction_force_ratio"]) == pytest.approx(0.5 * mu_m_g(p) / p.traction.force, rel=1e-9)
    assert np.max(c["traction_force_ratio"]) < 0.8
    slip = max(np.max(np.abs(c[k])) for k in ("slip_lateral", "slip_long_l", "slip_long_r"))
    assert slip < 1e-3
    # the same pushes at the full mu m g, 1.49x what the wheels carry: they slide, by 30x the creep or more
    _, _, c2 = at_rest("warehouse_amr", 1.0)
    assert max(np.max(np.abs(c2[k])) for k in ("slip_lateral", "slip_long_l", "slip_long_r")) > 30 * slip


def test_pushes_run_alone_not_batched_and_bad_windows_are_one_line_errors(tmp_path):
    scn = scenario.load(resolve_scenario("physics_case1_anftsmc"), ["mujoco.pushes.fraction=0.3"])
    assert not runner.batchable(scn, "mujoco")
    assert runner.batchable(scenario.load(resolve_scenario("physics_case1_anftsmc")), "mujoco")
    with pytest.raises(ConfigError, match=r"mujoco.pushes.window: .*3 slices of 0.333333 s: each must hold a push of 0.4 s"):
        MujocoPlant(MujocoSpec(pushes=Pushes(0.3, 0.4, 3, (1.0, 2.0))), (0.0, 0.0, 0.0), NONE, DT, N)
    with pytest.raises(ConfigError, match="window"):
        Pushes(0.3, 0.3, 3, (2.0, 1.0))
