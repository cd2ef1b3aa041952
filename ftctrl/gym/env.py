"""``ftctrl/Stabilize-v0``: one episode of a scored-suite task as a Gymnasium environment (docs/gym.md).

An episode is the suite's episode for a seed: :func:`ftctrl.bench.seeds.public_seed` turns the
seed into the integer the bench draws the start pose and the task's ``random`` keys from (a
``dev_seeds`` entry gives exactly that dev episode of ``ftctrl bench run``), and
:func:`ftctrl.bench.run.episode_scenario` builds the same scenario (plant, robot, disturbance,
feedback, noise, odometry). The plant is built in unicycle coordinates, as for a unicycle
controller (``aicardi1995``, ``posq``), so the action is what such a controller returns.

- **observation** ``(x, y, theta)`` float64: the pose the controller is fed [m, m, rad] in the
  world frame, goal at the origin, in a box of +-failure.state_limit (MuJoCo tasks: ground truth
  or wheel odometry, plus noise, as the task says; theta as the plant returns it: unwrapped on the
  ideal plant, in (-pi, pi] on MuJoCo).
- **action** ``(v, omega)``: the body speeds [m/s, rad/s], held for one control step
  (``control_dt``), passed to the plant exactly as a unicycle controller's output is (on MuJoCo:
  the inverse map to wheel speed commands, saturation, the velocity servos; on the ideal plant:
  (7) with the task's disturbances). The box is +-v_max and +-2 v_max / track of the task's robot;
  actions outside it are not clipped here (MuJoCo saturates the wheel commands, as it does a
  controller's).
- **reward** per step: ``scores.tolerance(e, 0, tolerance, margin=r_max)`` of the true pose error
  e = max(|x|, |y|, |wrap(theta)|) after the step (1 inside the task's band, 0.1 at r_max, the largest
  start distance, beyond the band), 0 on a failure step. It is a shaping term, never the score:
  episodes are scored by the suite (``info["bench"]`` at the end of a full episode).
- **terminated** on a failure (singularity, flip, non-finite state, left the arena, a MuJoCo
  warning) and, with ``success_hold`` set, once e has stayed inside the band for that long (that
  step's reward then adds the remaining steps' reward at 1: ending early never pays less than
  holding); **truncated** at the task's horizon.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import plants, runner
from ..bench import run as bench_run
from ..bench import scores as scores_mod
from ..bench import seeds as seeds_mod
from ..bench import suite as suite_mod
from ..config import ConfigError
from ..controllers.base import Controller
from ..loop import _assemble, log_names, state_map
from ..mathops import wrap
from ..plants.base import Failure, RunFailure

# the scenario needs a controller section; the env never builds one (a unicycle law, so that no
# chained-form domain check refuses a start pose)
SCENARIO_CONTROLLER = {"name": "aicardi1995"}


@dataclass(frozen=True)
class _NoGains:
    pass


class PolicyInputs(Controller):
    """What the env logs in a controller's place: unicycle coordinates, inputs ``v_cmd, omega_cmd``,
    no signals, no memory (the time series and metrics of a unicycle controller's run)."""

    name = "policy"
    coordinates = "unicycle"
    default_preset = "none"
    Gains = _NoGains
    presets = {"none": _NoGains()}


def pose_error(x: float, y: float, theta: float) -> float:
    """max(|x|, |y|, |theta|) with theta wrapped to (-pi, pi]: the suite's settling criterion."""
    return max(abs(x), abs(y), abs(float(wrap(theta))))


class EpisodeBuilder:
    """The suite's episodes of one task: scenario, plant and scoring constants per seed."""

    def __init__(self, task: str, suite: str | suite_mod.Suite = "default"):
        self.suite = suite if isinstance(suite, suite_mod.Suite) else suite_mod.load(suite)
        names = [t.name for t in self.suite.tasks]
        if task not in names:
            raise ConfigError("task", "one of " + ", ".join(names), task, source=self.suite.source)
        self.task = next(t for t in self.suite.tasks if t.name == task)
        self.base, self.common = bench_run.task_base(self.suite, self.task, SCENARIO_CONTROLLER)
        self.dt = self.suite.spec.control_dt
        self._robot: dict[str, dict] = {}

    def episode(self, seed: int, index: int | None = None):
        """(episode, scenario) of a public seed (a ``dev_seeds`` entry: that bench episode)."""
        dev = self.suite.spec.dev_seeds
        split, idx = ("dev", dev.index(seed)) if seed in dev else ("", -1)
        ep = seeds_mod.episode_of_seed(self.task, seeds_mod.public_seed(self.suite, self.task, seed), split, idx)
        return ep, self.scenario(ep)

    def scenario(self, ep):
        """The scenario of episode ``ep`` (:func:`ftctrl.bench.run.episode_scenario`)."""
        return bench_run.episode_scenario(self.suite, self.task, self.base, {**self.common, **ep.overrides()})

    def robot(self, scn) -> dict:
        """The scenario's robot (wheel radius, track, wheel speed limit), compiled once per robot."""
        from ..gap import robot_parameters

        key = repr((scn.mujoco.model, scn.mujoco.robot, scn.mujoco.wheel_speed_limit))
        if key not in self._robot:
            self._robot[key] = robot_parameters(scn)
        return self._robot[key]

    def v_max(self, scn) -> float:
        """The task's speed for T_ref (:func:`ftctrl.bench.run._v_max`, the robot's read once)."""
        if self.task.v_max is not None:
            return self.task.v_max
        p = self.robot(scn)
        return p["wheel_speed_limit"] * p["wheel_radius"]

    def action_bounds(self, scn) -> tuple[float, float]:
        v = self.v_max(scn)
        return v, 2.0 * v / self.robot(scn)["track"]

    def score(self, row: dict, ep, v_max: float) -> dict:
        """The bench's episode record of a finished episode (``run_tasks``' fields, scores included)."""
        sc = scores_mod.episode_scores(row, ep.r, v_max, self.task, self.suite.spec.weights)
        m = row.get("metrics") or {}
        return {"task": self.task.name, "tier": self.task.tier, "status": row["status"], "failure": row.get("failure"),
                "failure_t": row.get("failure_t"), "settling_time": m.get("settling_time"),
                "final_window_error": m.get("final_window_error"), "energy_body": m.get("energy_body"),
                "tv_body": m.get("tv_body"), "v_max": v_max, **sc}


class StabilizeEnv(gym.Env):
    """One task of a scored suite (module docstring; docs/gym.md).

    Args:
        task: a task name of the suite (``ideal_clean``, ``robot_clean``, ...).
        suite: a bundled suite name or a suite YAML file.
        success_hold: None (default: the suite's episode, to the horizon), or seconds inside the
            band after which the episode terminates as a success.
        render_mode: None or ``"rgb_array"`` (MuJoCo's renderer; needs a GL backend, e.g. MUJOCO_GL=egl).
        width, height: the rendered frame [px].
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, task: str = "ideal_clean", suite: str | suite_mod.Suite = "default", success_hold: float | None = None,
                 render_mode: str | None = None, width: int = 480, height: int = 360):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r}: one of None, 'rgb_array'")
        self.episodes = EpisodeBuilder(task, suite)
        self.task = self.episodes.task
        self.dt = self.episodes.dt
        self.success_hold = success_hold
        self.render_mode = render_mode
        self.width, self.height = int(width), int(height)
        _, scn = self.episodes.episode(self.episodes.suite.spec.dev_seeds[0])
        v, w = self.episodes.action_bounds(scn)
        self.action_space = spaces.Box(np.array([-v, -w]), np.array([v, w]), dtype=np.float64)
        lim = scn.failure.state_limit  # the plant fails beyond it (a finite box: Gymnasium's checker asks for one)
        self.observation_space = spaces.Box(-lim, lim, shape=(3,), dtype=np.float64)
        self.n_steps = scn.n_steps
        self.margin = self.task.start.radius[1]
        self.inputs = PolicyInputs()
        self._names = log_names(self.inputs)
        self._plant = None
        self._renderer = None
        self.spec_info = {"task": self.task.name, "plant": self.task.plant, "control_dt": self.dt,
                          "horizon": self.task.horizon, "tolerance": self.task.tolerance}

    # --- episodes ----------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        given = (options or {}).get("episode")  # a seeds.Episode (ftctrl bench run --policy: either split)
        if given is not None:
            self.seed_used = None
            self.ep, self.scn = given, self.episodes.scenario(given)
        else:
            if seed is None:
                seed = int(self.np_random.integers(0, 2**31 - 1))  # the next episode of the env's generator
            self.seed_used = int(seed)
            self.ep, self.scn = self.episodes.episode(self.seed_used)
        self.v_max = self.episodes.v_max(self.scn)
        self._plant = plants.get(self.task.plant).build(self.scn, "unicycle")
        self._feed = state_map(self._plant.state_coordinates, "unicycle")
        z = self._plant.reset()
        self._z = self._feed(z) if self._feed is not None else z
        self._rows: list[tuple] = []
        self._k = 0
        self._failure: Failure | None = None
        self._done = False
        self._inside = 0  # consecutive steps inside the band
        self._prev = None
        self.record: dict | None = None
        return self._obs(), {"seed": self.seed_used, "t": 0.0, "episode_index": self.ep.index,
                             "start": {"x": self.ep.x, "y": self.ep.y, "theta": self.ep.theta, "r": self.ep.r},
                             "drawn": dict(self.ep.drawn)}

    def _obs(self) -> np.ndarray:
        return np.array(self._z, dtype=np.float64)

    def step(self, action):
        if self._plant is None or self._done:
            raise RuntimeError("call reset() before step() (the episode has ended)")
        a = np.asarray(action, dtype=np.float64).reshape(2)
        v, om = float(a[0]), float(a[1])
        k = self._k
        # the loop's row and hold (ftctrl.loop.simulate): the state at t_k, the inputs on [t_k, t_k + dt)
        self._rows.append((k * self.dt, self._z[0], self._z[1], self._z[2], v, om))
        try:
            z = self._plant.step(k, v, om)
            self._z = self._feed(z) if self._feed is not None else z
        except RunFailure as err:
            self._failure = Failure(err.reason, (k + 1) * self.dt, err.state)
        self._k = k + 1
        pose = self._plant.final_pose() if self._failure is None else self._failure.state
        e = pose_error(pose.get("x", math.nan), pose.get("y", math.nan), pose.get("theta", math.nan))
        inside = e <= self.task.tolerance
        self._inside = self._inside + 1 if inside else 0
        variation = 0.0 if self._prev is None else abs(v - self._prev[0]) + abs(om - self._prev[1])
        self._prev = (v, om)
        info = {"t": self._k * self.dt, "error": e, "within_tolerance": bool(inside), "effort": (v * v + om * om) * self.dt,
                "variation": variation, "pose": {k_: float(pose[k_]) for k_ in ("x", "y", "theta") if k_ in pose}}
        terminated = truncated = False
        reward = 0.0
        if self._failure is not None:
            terminated = True
            info["failure"] = self._failure.reason
        else:
            reward = scores_mod.tolerance(e, 0.0, self.task.tolerance, self.margin)
            held = self.success_hold is not None and self._inside * self.dt >= self.success_hold - 1e-12
            if held and self._k < self.n_steps:
                terminated = True
                info["is_success"] = True
                reward += float(self.n_steps - self._k)  # the rest of the horizon at reward 1
            elif self._k >= self.n_steps:
                truncated = True
        if terminated or truncated:
            self._done = True
            if not info.get("is_success"):  # a suite episode (to the horizon, or failed): scored by the suite
                self.record = self.finish()
                info["bench"] = self.record
                info["is_success"] = bool(self.record["success"])
        obs = self._obs() if self._failure is None else np.array(self._rows[-1][1:4], dtype=np.float64)
        return obs, float(reward), terminated, truncated, info

    # --- the episode as the loop and the bench see it ----------------------------------------
    def trajectory(self):
        """The episode so far as a :class:`ftctrl.loop.Trajectory` (what ``simulate`` returns)."""
        n_rows = len(self._rows)
        data = np.array(self._rows, dtype=float).reshape(n_rows, len(self._names))
        if self._failure is None or not n_rows:
            zf, memf, tf = self._z, (), self._k * self.dt
        else:
            zf = memf = tf = None
        plant_cols = self._plant.columns(data[:, 1:4], 0, n_rows)
        return _assemble(self.inputs, self._plant, self._names, data, plant_cols, self._failure, self.dt, self.n_steps,
                         zf, memf, tf)

    def finish(self) -> dict:
        """The bench's record of the episode (metrics of :func:`ftctrl.runner._metrics`, the suite's
        scores), with its final state and seed."""
        traj = self.trajectory()
        self.last_trajectory = traj
        m = runner._metrics(self.scn, traj, self.inputs, getattr(self._plant, "metric_constants", None))
        f = traj.failure
        row = {"status": "ok" if f is None else "failed", "failure": None if f is None else f.reason,
               "failure_t": None if f is None else f.t, "metrics": m}
        rec = self.episodes.score(row, self.ep, self.v_max)
        rec.update({"seed": self.seed_used, "index": self.ep.index, "final": dict(traj.final), "metrics": m})
        return rec

    # --- rendering ---------------------------------------------------------------------------
    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._plant is None:
            raise RuntimeError("call reset() before render()")
        from .render import frame

        self._renderer = frame(self, self._renderer)
        return self._renderer.last

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self._plant = None


def task_names(suite: str = "default") -> list[str]:
    return [t.name for t in suite_mod.load(suite).tasks]


def suite_path(suite: str) -> Path:
    return suite_mod.resolve(suite)
