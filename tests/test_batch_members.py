"""What a MuJoCo batch member may vary is written once (ftctrl.plants.mujoco.members.RULES): the
batch's check, the sweep's grouping key and the docs all read that table."""

import dataclasses

import pytest

from ftctrl import scenario
from ftctrl.config import to_plain
from ftctrl.disturbances import Constant
from ftctrl.plants.mujoco import members
from ftctrl.plants.mujoco.config import Force, MujocoSpec, Pushes, SensorNoise
from ftctrl.plants.mujoco.entry import batch_key

VARIANTS = {"friction": 0.4, "payload_mass": 2.0, "servo_kv": 3.0, "torque_limit": 4.0, "wheel_speed_limit": 12.0,
            "impratio": 2.0, "noise": SensorNoise(position_std=0.01, seed=3), "pushes": Pushes(fraction=0.3, seed=2),
            "forces": (Force(fy=(Constant(5.0),)),)}
# keys whose kept part is whether there is one (a payload's geom; pushes' and forces' traction columns)
PRESENCE = {"payload_mass", "pushes", "forces"}
OTHERS = {"feedback": "odometry", "motor_lag": 0.05, "disturbance_mapping": "wheel_velocity", "settle_time": 0.1}


def test_every_rule_names_a_mujoco_key_with_a_known_kind():
    fields = {f.name for f in dataclasses.fields(MujocoSpec)}
    assert set(members.RULES) <= fields and set(VARIANTS) == set(members.RULES)
    assert {r.how for r in members.RULES.values()} <= {"field", "model", "plant"}


def _plain(cfg: MujocoSpec) -> dict:
    data = scenario.from_data({"name": "m", "duration": 0.01, "control_dt": 0.001, "initial": {"x": 1, "y": 1, "theta": 0},
                               "plant": "mujoco", "mujoco": to_plain(cfg)}).to_dict()
    return {k: v for k, v in data.items() if k not in ("initial", "name", "disturbance")}


@pytest.mark.parametrize("key", [*VARIANTS, *OTHERS])
def test_typed_and_plain_forms_agree_on_what_members_share(key):
    """One member changed in one key: the typed check (the batch's) and the plain key (the sweep's
    grouping) say the same thing, and it is "shared" exactly for the keys outside the table (and a
    payload, pushes or raw forces appearing: a geom, the traction columns)."""
    base = MujocoSpec()
    other = dataclasses.replace(base, **{key: VARIANTS.get(key, OTHERS.get(key))})
    same_typed = members.shared(base) == members.shared(other)
    same_plain = batch_key(_plain(base)) == batch_key(_plain(other))
    assert same_typed == same_plain
    assert same_typed == (key in VARIANTS and key not in PRESENCE)
    assert members.varying([base, other]) == ({key: [getattr(base, key), getattr(other, key)]} if key in VARIANTS else {})
    assert members.differs([base, other]) == ([] if key in VARIANTS else [key])


def test_payloads_of_different_masses_share_a_batch():
    a, b = (dataclasses.replace(MujocoSpec(), payload_mass=m) for m in (1.0, 3.0))
    assert members.shared(a) == members.shared(b) and batch_key(_plain(a)) == batch_key(_plain(b))


@pytest.mark.parametrize("key,a,b", [("pushes", Pushes(fraction=0.3, seed=1), Pushes(fraction=0.6, seed=2)),
                                     ("forces", VARIANTS["forces"], (Force(frame="world", fx=(Constant(1.0),)),))])
def test_pushes_and_forces_of_different_values_share_a_batch_and_leave_the_model_alone(key, a, b):
    x, y = (dataclasses.replace(MujocoSpec(), **{key: v}) for v in (a, b))
    assert members.shared(x) == members.shared(y) and batch_key(_plain(x)) == batch_key(_plain(y))
    assert members.model_part(x) == members.model_part(y) == MujocoSpec()  # applied by the plant: one model


def test_a_batch_refuses_members_that_differ_elsewhere_naming_the_key():
    pytest.importorskip("mujoco")
    from ftctrl.disturbances import Disturbance
    from ftctrl.plants.mujoco.batch import MujocoPlantBatch

    cfgs = [MujocoSpec(), dataclasses.replace(MujocoSpec(), motor_lag=0.05)]
    with pytest.raises(ValueError, match=r"differ in mujoco\.motor_lag: a batch holds per member only friction, "):
        MujocoPlantBatch(cfgs, ([1.0, 1.0], [1.0, 1.0], [0.0, 0.0]), Disturbance(), 1e-3, 10)
