"""``render_mode="rgb_array"``: frames through ``mujoco.Renderer`` (needs a GL backend: set
``MUJOCO_GL=egl`` before mujoco is first imported on a machine without a display).

MuJoCo tasks draw the plant's own model and data (reading them changes nothing in the
simulation); ideal tasks draw the scenario's robot model placed kinematically at the ideal pose.
A free camera looks down at the goal from the side, far enough to see the start circle.
"""

from __future__ import annotations

import math


class Frames:
    """One renderer for the env's current model; rebuilt when a reset builds a new plant."""

    def __init__(self, env):
        import mujoco

        from ..plants.mujoco import model as mdl

        self.plant = env._plant
        if env.task.plant == "mujoco":
            self.model, self.data, self.kinematic = env._plant.model, env._plant.data, False
        else:
            self.model = mdl.build_model(env.scn.mujoco)
            self.data = mujoco.MjData(self.model)
            mujoco.mj_forward(self.model, self.data)
            self.root = int(self.model.joint(env.scn.mujoco.robot.root_joint).qposadr[0])
            self.kinematic = True
        self.renderer = mujoco.Renderer(self.model, env.height, env.width)
        cam = self.cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = (0.0, 0.0, 0.0)
        cam.distance = 2.2 * env.margin + 1.0
        cam.elevation = -60.0
        cam.azimuth = 90.0
        self.last = None

    def draw(self, env):
        import mujoco

        if self.kinematic:
            p = env._plant.final_pose()
            q = self.data.qpos
            q[self.root], q[self.root + 1] = p["x"], p["y"]
            q[self.root + 3 : self.root + 7] = (math.cos(p["theta"] / 2), 0.0, 0.0, math.sin(p["theta"] / 2))
            mujoco.mj_forward(self.model, self.data)
        self.renderer.update_scene(self.data, camera=self.cam)
        self.last = self.renderer.render()
        return self.last

    def close(self):
        self.renderer.close()


def frame(env, frames: Frames | None) -> Frames:
    """Draw the env's current state; returns the (possibly new) :class:`Frames` holding it in ``last``."""
    if frames is None or frames.plant is not env._plant:
        if frames is not None:
            frames.close()
        frames = Frames(env)
    frames.draw(env)
    return frames
