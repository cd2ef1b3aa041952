"""Rerun recordings of env episodes: :class:`RerunRecord` wraps an env and, when an episode ends,
saves it with ftctrl's recorder (:class:`ftctrl.recording.run.Recorder`, the entities of ``ftctrl run
--rerun save``: the robot, its path, the time series, the episode's scores as a document)."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym


class RerunRecord(gym.Wrapper):
    """Save every finished episode to ``pattern`` (``{task}``, ``{seed}``, ``{episode}`` filled in,
    e.g. ``runs/{task}-seed{seed}.rrd``). An existing file is never replaced (FileExistsError)."""

    def __init__(self, env, pattern: str = "{task}-seed{seed}.rrd"):
        super().__init__(env)
        self.pattern = pattern
        self.episode = 0
        self.paths: list[Path] = []

    def step(self, action):
        out = self.env.step(action)
        if out[2] or out[3]:
            self.paths.append(self.save(out[4]))
            self.episode += 1
        return out

    def save(self, info: dict) -> Path:
        from .. import plants
        from ..recording.run import Recorder
        from ..recording.scene import RobotShape

        e = self.env.unwrapped
        path = Path(self.pattern.format(task=e.task.name, seed=e.seed_used, episode=self.episode))
        if path.exists():
            raise FileExistsError(f"{path} exists: RerunRecord never replaces a file")
        path.parent.mkdir(parents=True, exist_ok=True)
        traj = e.trajectory()
        plant = e.task.plant
        rec = Recorder(f"save:{path}", path.parent, e.scn, [plant], controller=e.inputs, announce=lambda msg: None)
        shape = plants.robot_shape(e.scn, [plant], {plant: e._plant})
        if shape is not None:
            rec.set_shape(RobotShape(**shape))
        rec.observer(plant)(traj.columns)
        rec.failure(plant, traj.failure)
        bench = info.get("bench") or {}
        text = "```json\n" + json.dumps({k: v for k, v in bench.items() if k not in ("metrics", "final")}, indent=1,
                                        default=str) + "\n```\n"
        rec.finish(text)
        return path
