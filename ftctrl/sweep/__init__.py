"""Sweeps: many runs of one base scenario over axes, with resumable, atomic results.

A sweep file (YAML, loaded like a scenario, strictly)::

    name: fixed_time
    base: paper_case1_anftsmc        # a bundled scenario name or a path (relative to this file)
    set: {duration: 12.0}             # optional: dotted keys applied to every run
    plant: ideal                      # optional: override the base scenario's plant
    batch: 256                        # optional: max members of one batched run
    timeseries: false                 # optional: also write each run's time series (parquet)
    axes:                             # the runs are the product of the axes
      - grid: {controller.name: [anftsmc, defoort2016], disturbance.preset: [case1, case2]}
      - list: [{initial.x: 1.0}, {initial.x: 2.0}]
      - random: {n: 20, seed: 1, keys: {mujoco.friction: {uniform: [0.2, 1.0]}}}
      - initial: {radius: {logspace: [-2, 2, 9]}, directions: 8, seed: 3, theta: [-1.2, 1.2]}

``random`` draws each key independently from ``uniform: [lo, hi]``, ``loguniform: [lo, hi]``,
``normal: [mean, std]`` or ``choice: [...]``; ``initial`` places the robot at radius r (a list, or
``logspace: [e0, e1, n]`` for 10^e0 ... 10^e1) in ``directions`` seeded random directions, with
theta uniform in the given range, and labels the rows ``initial.radius`` / ``initial.direction``.

Results in DIR: ``runs/<run_id>.json`` per run (written atomically as runs finish; a rerun with
the same DIR skips runs already there with the same scenario hash), ``results.parquet`` (one row
per run and plant: run id, axis values, scenario hash, status, failure, every metric, final
state; rewritten atomically) and ``sweep.json`` (the sweep, its expansion, versions and plugins).

Runs on one plant that differ only in their initial pose, disturbance and (MuJoCo) the model
parameters of ``ftctrl.plants.mujoco.members.RULES`` are batched (at most ``batch`` members):
on the ideal plant one vectorised loop, on the MuJoCo plant ``mujoco.batch.Batch`` with a model
per distinct model (noise, pushes and raw forces applied per member), metrics streamed without a
full log; all others
(``plant: both``, ``timeseries: true``) run one by one.

Modules: :mod:`.axes` (the axis types and their registry), :mod:`.spec` (the sweep file, its
runs, :func:`load`), :mod:`.runs` (batching, the executors, resume, ``results.parquet``).
"""

from __future__ import annotations

from .axes import (  # noqa: F401
    _AXES,
    Axis,
    Distribution,
    GridAxis,
    InitialAxis,
    ListAxis,
    Radius,
    RandomAxis,
    axis_rows,
    axis_types,
    register_axis,
)
from .runs import (  # noqa: F401
    SWEEP_FILES,
    _Progress,
    execute,
    existing,
    plan,
    run_task,
    spread,
    write_table,
)
from .spec import RunSpec, Sweep, SweepSpec, apply_values, load, run_id_of  # noqa: F401
