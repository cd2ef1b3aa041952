"""One episode does not depend on how it is run, bit for bit. The MuJoCo physics: the single plant
(``MujocoPlant``, what ``ftctrl run`` and the Gym env step) and the batched plant
(``MujocoPlantBatch``, what ``ftctrl bench`` steps for a group of episodes) given the same inputs
give the same poses and fed states, whatever the member's batch-mates. The whole episode: its
trajectory and its metrics alone (``runner.run``: the scalar law, ``metrics.compute``) equal
those of the same episode in a batch of one, of five, and of five with a failing batch-mate (the
batched law, the streamed metrics), with ``==`` (benchmarks/batch_exactness.py counts it on
suite episodes)."""

from pathlib import Path

import numpy as np
import pytest

from ftctrl import loop, plants, runner, scenario

ROOT = Path(__file__).resolve().parents[1]
SETS = ["plant=mujoco", "duration=0.4", "controller.name=aicardi1995", "controller.preset=robot",
        "mujoco.feedback=odometry", "mujoco.noise.position_std=0.005",
        "mujoco.noise.heading_std=0.005", "mujoco.noise.seed=3", "mujoco.disturbance_mapping=body"]


@pytest.mark.parametrize("mates", [0, 2])
def test_the_batched_plant_steps_a_member_as_the_single_plant_does(mates):
    # member 0 in a batch of 1 or 3 (its mates on other models: more payload, lower friction),
    # driven by one random (v, omega) sequence; its mates get other inputs
    base = ROOT / "scenarios" / "physics_case1_anftsmc.yaml"
    scn = scenario.load(base, [*SETS, "mujoco.payload_mass=0.5"])  # (a payload in every member: one model layout)
    members = [scn] + [scenario.load(base, [*SETS, f"mujoco.payload_mass={5 + i}", "mujoco.friction=0.5"])
                       for i in range(mates)]
    ics = [(scn.initial.x, scn.initial.y, scn.initial.theta)] + [(0.5, -0.4, 0.3 * i) for i in range(mates)]
    single = plants.get("mujoco").build(scn, "unicycle")
    (batch,) = runner.make_batch(scn, "mujoco", ics, members=members, nthread=1, split=False)
    assert batch.batch == 1 + mates and batch.input_coordinates == "unicycle"
    rng = np.random.default_rng(5)
    z1 = single.reset()
    zb = batch.reset()
    alive = np.ones(batch.batch, dtype=bool)
    for k in range(scn.n_steps):
        assert tuple(z1) == tuple(float(v[0]) for v in zb), k
        v, w = rng.uniform(-0.8, 0.8, size=(2, batch.batch))
        z1 = single.step(k, float(v[0]), float(w[0]))
        zb, failed = batch.step(k, v, w, alive)
        assert not failed.any()
        assert single.final_pose() == batch.true_final(0), k


LAWS = [("anftsmc", "physics"), ("aicardi1995", "robot"), ("posq", "robot"), ("defoort2016", "tuned")]
MATES = [(1.2, 0.8, 0.3), (0.9, 1.1, 0.5), (-1.0, 0.5, 0.2), (0.7, -0.9, -0.3)]
PUSH = "disturbance.D0=[{type: step, amplitude: 1.0e8, start: 0.15}]"  # the failing mate: pushed off at 0.15 s


def _episode(plant, name, preset, *extra):
    base = ROOT / "scenarios" / ("physics_case1_anftsmc.yaml" if plant == "mujoco" else "paper_case1_anftsmc.yaml")
    # the unicycle (7), only the failing mate has a D0; the heading passes pi/2 - theta_margin, a failure only
    # where the member's own D0 makes (8) singular (the ideal batch checks that per member)
    if plant == "ideal, undisturbed":
        plant, extra = "ideal", ("ideal.model=unicycle", "disturbance.preset=none", "initial.theta=1.55", *extra)
    sets = [f"plant={plant}", "duration=0.35", "control_dt=1.0e-3", f"controller.name={name}", f"controller.preset={preset}"]
    return scenario.load(base, [*sets, *extra])  # 350 steps: three full blocks of 100 rows and a partial one


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


@pytest.mark.parametrize("setting", ["ideal", "ideal, undisturbed", "mujoco"])
@pytest.mark.parametrize(("name", "preset"), LAWS)
def test_an_episode_alone_equals_it_in_a_batch_of_any_size_with_failing_mates_or_not(setting, name, preset):
    me, pushed = _episode(setting, name, preset), _episode(setting, name, preset, PUSH)
    plant = setting.split(",")[0]
    ic = (me.initial.x, me.initial.y, me.initial.theta)
    one = runner.run(me)[0]
    assert one.trajectory.failure is None and one.trajectory.n_rows == me.n_steps
    groups = {"alone": [me], "of five": [me] * 5, "of five, one failing": [me, me, pushed, me, me]}
    for label, members in groups.items():
        ics = [ic, *MATES][: len(members)]
        res = runner.run_batch_metrics(me, plant, ics, members=members, nthread=1)  # streamed: blocks of 100 rows
        assert res[0]["failure"] is None and res[0]["metrics"] == one.metrics, label
        assert all(res[0]["final"][k] == v for k, v in one.trajectory.final.items()), label
        assert [r["failure"] is None for r in res[1:]] == [m is me for m in members[1:]], label
        if pushed in members:  # fails inside the second block, while the others go on
            assert 150 < round(res[2]["failure"].t / me.control_dt) < 200
        opts = {"split": False, "full_log": True} if plant == "mujoco" else {}
        (batch,) = runner.make_batch(me, plant, ics, members=members, nthread=1, **opts)
        tr = loop.simulate_batch(me.controller.build(), batch, me.n_steps)[0]  # the full log
        assert set(tr.columns) == set(one.trajectory.columns)
        for k, col in one.trajectory.columns.items():
            assert _same(tr.columns[k], col), (label, k)
