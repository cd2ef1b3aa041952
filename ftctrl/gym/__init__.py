"""Gymnasium environments of the scored suite's tasks (docs/gym.md); needs ``pip install "ftctrl[gym]"``.

``import ftctrl.gym`` registers ``ftctrl/Stabilize-v0`` (Gymnasium 1.x no longer loads plug-ins from
entry points), so both of these work::

    import ftctrl.gym, gymnasium
    env = gymnasium.make("ftctrl/Stabilize-v0", task="ideal_clean", suite="default")
    env = gymnasium.make("ftctrl.gym:ftctrl/Stabilize-v0", task="robot_clean")   # imports ftctrl.gym itself
    envs = gymnasium.make_vec("ftctrl/Stabilize-v0", num_envs=64, vectorization_mode="vector_entry_point",
                              task="robot_clean")                                # MuJoCo tasks, on mujoco.batch
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as err:  # pragma: no cover - the extra is missing
    raise ImportError('ftctrl.gym needs Gymnasium: pip install "ftctrl[gym]"') from err

ENV_ID = "ftctrl/Stabilize-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point="ftctrl.gym.env:StabilizeEnv",
                       vector_entry_point="ftctrl.gym.vector:StabilizeVectorEnv", disable_env_checker=False)

from .env import StabilizeEnv  # noqa: E402
from .policy import ControllerPolicy, load_policy, rollout  # noqa: E402

__all__ = ["ENV_ID", "ControllerPolicy", "StabilizeEnv", "load_policy", "rollout"]
