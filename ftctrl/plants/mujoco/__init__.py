"""The MuJoCo plant: a differential-drive robot with real wheel contact, driven by wheel
velocity servos through the inverse map of (8).

Only this package imports ``mujoco`` (and importing the package itself, or its ``config``,
does not: scenarios load without it). Its modules:

- ``config``: the typed ``mujoco:`` settings (no MuJoCo import);
- ``model``: the ``MjSpec`` edits as small named ``apply_*`` functions, the
  timestep check, the robot's geometry; ``sensors``: what the plant measures every step;
- ``maths``: the per-step maths (odometry, feedback noise, failure checks, slip), written once
  against :mod:`ftctrl.mathops` for the single and the batch plant; the inverse map and the
  wheel commands are :mod:`ftctrl.plants.inverse_map`'s;
- ``wrench``: D0, D1 as a chassis force and yaw torque (``servo_inverse``), raw ``forces``;
- ``plant``: :class:`~.plant.MujocoPlant`, one robot; ``batch``: :class:`~.batch.MujocoPlantBatch`,
  many robots in ``mujoco.batch.Batch``;
- ``entry``: the registry entry (no MuJoCo import), with ``columns``, ``members`` (what a
  batch member may vary: one rule table) and ``timing`` (the timestep against control_dt).
"""
