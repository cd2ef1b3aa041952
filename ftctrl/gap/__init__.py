"""``ftctrl gap SCENARIO``: the reality gap, rung by rung, from the ideal model to the robot.

A *ladder* is an ordered list of *rungs*. Each rung is a plant and a set of scenario overrides
that adds one physical effect to the rung before it (overrides accumulate down the ladder unless
a rung says ``inherit: false``; ``reset`` restores keys to the base scenario's values). The
scenario's controller runs on every rung; each rung is compared with the one before it and with
the first, so the table says *which* effect changes the run, and by how much.

A ladder file (YAML, converted strictly like a scenario)::

    name: default
    description: ...
    rungs:
      - {name: ideal_chained, plant: ideal, set: {ideal.model: chained}, requires: chained}
      - {name: ideal_unicycle, plant: ideal, set: {ideal.model: unicycle}}
      - {name: mujoco, plant: mujoco, set: {mujoco.disturbance_mapping: wheel_velocity}}
      - {name: low_friction, plant: mujoco, set: {mujoco.friction: 0.3}}

A value ``"@robot.NAME"`` is the robot's own parameter, read from the scenario's compiled MuJoCo
model: ``wheel_radius`` [m], ``track`` [m], ``wheel_speed_limit`` [rad/s], ``torque_limit``
[N m], ``servo_lag_v`` and ``servo_lag_omega`` [s] (the servos' first-order time constants of the
forward speed and the turn rate; :func:`ftctrl.plants.mujoco.entry.robot_parameters`). The
default ladder is ``ftctrl/ladders/default.yaml``; its rungs are documented there.

What each rung changed from the rung before is listed key by key, each key in one effect group
(:data:`EFFECT_GROUPS`, :func:`changes`; ``rungs[i].changes`` in ``gap.json``), and every run has an
identity (:func:`run_identity`): two rungs (or two cases) whose runs are the same run are counted
once (``same_run_as``, the summary's ``distinct_runs``).

The package: :mod:`.ladder` (the ladder file, every rung's scenario), :mod:`.changes` (what each rung
changes, identical runs), :mod:`.run` (running the rungs, the summary), :mod:`.output` (the printed table,
gap.json and gap.parquet).
"""

from __future__ import annotations

from .changes import EFFECT_GROUPS, changes, changes_text, distinct, effect_group, groups_of, one_effect_problems, run_identity
from .ladder import LADDERS_DIR, Ladder, ResolvedRung, Rung, load_ladder, resolve, robot_parameters
from .output import FILES, file_names, table, write
from .run import ROW_KEYS, run_ladder, summarize

__all__ = ["EFFECT_GROUPS", "FILES", "LADDERS_DIR", "Ladder", "ROW_KEYS", "ResolvedRung", "Rung", "changes", "changes_text",
           "distinct", "effect_group", "file_names", "groups_of", "load_ladder", "one_effect_problems", "resolve",
           "robot_parameters", "run_identity", "run_ladder", "summarize", "table", "write"]
