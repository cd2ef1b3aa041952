"""The MuJoCo physics of one episode does not depend on how it is run: the single plant
(``MujocoPlant``, what ``ftctrl run`` and the Gym env step) and the batched plant
(``MujocoPlantBatch``, what ``ftctrl bench`` steps for a group of episodes) given the same inputs
give the same poses and fed states, bit for bit, whatever the member's batch-mates. (The control
law and the metric sums are where single and batched runs differ in the last bits:
benchmarks/batch_exactness.py.)"""

from pathlib import Path

import numpy as np
import pytest

from ftctrl import plants, runner, scenario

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
