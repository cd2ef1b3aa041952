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


BATCH_COMMON = ["plant=mujoco", "duration=2.5", "disturbance.preset=none", "mujoco.disturbance_mapping=none",
                "mujoco.pushes.fraction=0.6", "mujoco.pushes.duration=0.3", "mujoco.pushes.count=2",
                "mujoco.pushes.window=[0.3, 2.4]", "controller.preset=bench_tuned"]


def _members(extra: list[list[str]]):
    return [scenario.load(resolve_scenario("physics_case1_anftsmc"), [*BATCH_COMMON, *e]) for e in extra]


@pytest.mark.parametrize("nthread,split", [(1, False), (2, True)])
def test_a_batch_of_pushed_members_equals_their_single_runs_bit_for_bit(nthread, split):
    # each member its own pushes (seed: times and directions) and friction (a per-simulation field,
    # so the force fraction x mu m g is the member's own); one member also carries a raw body-frame
    # force at a point off the origin: the batch's xfrc_applied per member against the single plant's
    extra = [["mujoco.pushes.seed=1", "mujoco.friction=0.9"], ["mujoco.pushes.seed=2", "mujoco.friction=0.5"],
             ["mujoco.pushes.seed=3", "mujoco.friction=0.7"]]
    scns = _members(extra)
    assert all(runner.batchable(s, "mujoco") for s in scns)
    ics = [(0.8, 0.4, 0.3), (0.6, -0.3, -0.2), (1.0, 0.2, 0.1)]
    scns = [scenario.from_data({**s.to_dict(), "initial": dict(zip(("x", "y", "theta"), ic))}) for s, ic in zip(scns, ics)]
    groups = runner.make_batch(scns[0], "mujoco", ics, members=scns, nthread=nthread, split=split)
    assert sum(g.batch for g in groups) == 3
    assert all(g.sim.models is None for g in groups)  # friction and pushes only: one model, no copies
    batch = runner.run_batch_metrics(scns[0], "mujoco", ics, members=scns, groups=groups)
    finals = set()
    for one, res in zip(scns, batch):
        (single,) = runner.run(one)
        assert single.status == "ok" and res["failure"] is None
        assert res["final"] == single.trajectory.final  # bit for bit: the same arithmetic
        # the metrics: the batch accumulates its sums block by block (metrics.BatchMetrics), so its
        # energies and variations may differ from the single run's whole-array sums in the last bits
        assert res["metrics"].keys() == single.metrics.keys()
        for k, v in single.metrics.items():
            assert res["metrics"][k] == (v if v is None or isinstance(v, (bool, str)) else pytest.approx(v, rel=1e-12)), k
        assert single.metrics["traction_force_ratio"] > 0.3  # pushed (its peak over mu N)
        finals.add(round(res["final"]["x"], 9))
    assert len(finals) == 3  # the members really differ


def test_a_batch_with_raw_forces_in_the_body_frame_equals_single_runs():
    # raw mujoco.forces, body frame, off the origin (a moment about the COM) on one member, another
    # without: R @ f per member (within 1e-12 of the single plant's, bit for bit where numpy's
    # stacked matmul does the single's arithmetic)
    force = "mujoco.forces=[{frame: body, point: [0.1, 0.05, 0.0], fy: [{type: constant, value: 30.0}]}]"
    scns = _members([["mujoco.pushes.seed=4", force], ["mujoco.pushes.seed=5", force.replace("30.0", "-20.0")]])
    ics = [(0.8, 0.4, 0.3), (0.6, -0.3, -0.2)]
    batch = runner.run_batch_metrics(scns[0], "mujoco", ics, members=scns, nthread=1, split=False)
    for one, ic, res in zip(scns, ics, batch):
        (single,) = runner.run(scenario.from_data({**one.to_dict(), "initial": dict(zip(("x", "y", "theta"), ic))}))
        assert (res["failure"] is None) == (single.status == "ok")
        for k, v in single.trajectory.final.items():
            assert abs(res["final"][k] - v) <= 1e-12 * max(1.0, abs(v)), k


def test_the_batch_applies_each_members_push_of_fraction_mu_m_g():
    # robots at rest (commands 0) in one batch, members differing in push seed, friction and
    # payload (a model each): the horizontal force on each chassis is 0.5 x its own mu m g (mu, m
    # and g read from its model as mu_m_g does), switched on 3 times for 0.3 s, at its own times
    from ftctrl.plants.mujoco.batch import MujocoPlantBatch

    cfgs = [MujocoSpec(disturbance_mapping="none", friction=mu, payload_mass=mass,
                       pushes=Pushes(fraction=0.5, duration=0.3, count=3, window=(0.5, 4.0), seed=seed))
            for mu, mass, seed in ((0.8, 5.0, 1), (0.4, 20.0, 2), (0.8, 5.0, 3))]
    p = MujocoPlantBatch(cfgs, ((0.0,) * 3, (0.0,) * 3, (0.0,) * 3), NONE, DT, N)
    want = np.array([0.5 * mu_m_g(MujocoPlant(c, (0.0, 0.0, 0.0), NONE, DT, N)) for c in cfgs])
    force = np.empty((N, 3))
    alive = np.ones(3, dtype=bool)
    for k in range(N):
        p.step(k, np.zeros(3), np.zeros(3), alive)
        f = p.xfrc[:, p.proto.chassis]
        force[k] = np.hypot(f[:, 0], f[:, 1])
        assert np.all(f[:, 2] == 0.0)
    for i in range(3):
        on = force[:, i] > 0
        assert np.all(np.abs(force[on, i] - want[i]) <= 1e-9 * want[i])
        assert np.count_nonzero(on) == 3 * 300
    assert want[1] != want[0]  # friction and payload change the force
    assert not np.array_equal(force[:, 0] > 0, force[:, 2] > 0)  # another seed, other times


def test_bad_push_windows_are_one_line_errors():
    with pytest.raises(ConfigError, match=r"mujoco.pushes.window: .*3 slices of 0.333333 s: each must hold a push of 0.4 s"):
        MujocoPlant(MujocoSpec(pushes=Pushes(0.3, 0.4, 3, (1.0, 2.0))), (0.0, 0.0, 0.0), NONE, DT, N)
    with pytest.raises(ConfigError, match="window"):
        Pushes(0.3, 0.3, 3, (2.0, 1.0))
