"""The registry entry of the MuJoCo plant (``plant: mujoco``), without importing mujoco.

Everything here is cheap; the modules of :mod:`ftctrl.plants.mujoco` that import mujoco are
imported when a plant is built (or, for :func:`plan` with ``mujoco.timestep`` null, when the
model is compiled once to read its timestep). The entry owns what every command needs of the
plant: its section (``mujoco:``), its timing check at load, its plan (the physics timestep it
will use, with a note when it chose one itself, and the physics steps per control step that
count against ``--limit steps``), its columns, its note on a run that failed on a MuJoCo
warning, and the robot a viewer draws.
"""

from __future__ import annotations

import os
import re

from ...config import ConfigError
from ...timing import whole_multiple
from .. import PlantEntry, PlantPlan, register
from . import members
from .columns import COLUMNS, RATE_COLUMNS, TRACTION_COLUMNS, columns_of


def check(scn) -> None:
    """Timing, at load: a ``mujoco.timestep`` the user set must divide ``control_dt`` (a null one
    is chosen to fit when the model is built, with a note)."""
    h = scn.mujoco.timestep
    if h is not None and whole_multiple(scn.control_dt, h) is None:
        raise ConfigError("control_dt", f"a whole multiple of the physics timestep {h:g} s (mujoco.timestep)", scn.control_dt)


_MODEL_TIMESTEPS: dict[str, float] = {}  # the model file's timestep, by mujoco.model (one compile each)


def _model_timestep(cfg) -> float:
    from ...robots import resolve

    _, variant = resolve(cfg.model)
    given = (variant.settings.get("timestep") if variant is not None else None)
    if given is not None:
        return float(given)
    if cfg.model not in _MODEL_TIMESTEPS:
        from . import model as mdl

        _MODEL_TIMESTEPS[cfg.model] = float(mdl.build_model(cfg).opt.timestep)
    return _MODEL_TIMESTEPS[cfg.model]


def plan(scn, plant=None) -> PlantPlan:
    """The physics timestep a run of ``scn`` uses and its physics steps per control step: from
    the built ``plant`` when given, else from the scenario (``mujoco.timestep``, or the model's,
    adapted to ``control_dt`` as the plant adapts it: :func:`.timing.adapted_timestep`)."""
    if plant is not None:
        n, note = plant.n_sub, plant.timestep_note
    elif scn.mujoco.timestep is not None:
        n, note = whole_multiple(scn.control_dt, scn.mujoco.timestep) or 1, None
    else:
        from .timing import adapted_timestep

        h, note = adapted_timestep(_model_timestep(scn.mujoco), scn.control_dt)
        n = whole_multiple(scn.control_dt, h) or 1
    return PlantPlan(steps_per_control=n, notes=(note,) if note else (), step_name="physics steps",
                     cheaper="a larger mujoco.timestep")


_WARN = re.compile(r"MuJoCo warning mjWARN_(\w+)")


def failure_note(who: str, reason: str | None, t: float | None) -> str | None:
    """ftctrl's line for a run that failed on a MuJoCo warning (MuJoCo's own message is not
    printed: :mod:`ftctrl.plants.mujoco.model` installs a handler), or ``None`` for other runs."""
    m = _WARN.match(reason or "")
    if m is None:
        return None
    kind = m.group(1)
    what = f"an unstable simulation ({kind[3:]})" if kind.startswith("BAD") else f"warning {kind}"
    at = f" at t={t:.4g} s" if t is not None else ""
    return f"note: {who}: MuJoCo reported {what}{at}; counted as a failed run"


def shape(scn, plant=None, running: bool = True) -> dict | None:
    """What a viewer draws of the robot (:func:`robot_shape`): from the built ``plant``, else
    from the scenario's model when the plant runs, else (another plant runs the scenario) only
    when ``mujoco.model`` names a robot other than the default, so an ideal run is drawn as the
    scenario's own robot."""
    from .config import DEFAULT_MODEL

    if plant is not None:
        return shape_of(plant.geo)
    if not running and scn.mujoco.model == DEFAULT_MODEL:
        return None
    try:
        return robot_shape(scn)
    except ConfigError:
        if running:
            raise
        return None


def build(scn, coordinates: str = "chained"):
    """The MuJoCo plant of one run, built (model compiled, robot settled) and so checked."""
    from .plant import MujocoPlant

    plant = MujocoPlant(
        scn.mujoco,
        (scn.initial.x, scn.initial.y, scn.initial.theta),
        scn.disturbance.build(),
        scn.control_dt,
        scn.n_steps,
        theta_margin=scn.failure.theta_margin,
        state_limit=scn.failure.state_limit,
        inputs=coordinates,
    )
    return plant


def build_batch(scn, initials, dists, members=None, coordinates: str = "chained", nthread: int = 0, split: bool = True,
                full_log: bool = False):
    """The batched MuJoCo plant: one single-threaded ``MujocoPlantBatch`` per thread (``split``),
    each with a contiguous share of the members, or one with ``nthread`` C threads.

    ``mujoco.batch`` releases the GIL while it steps, so one group's controller (Python, numpy)
    runs while the other groups' physics steps; one ``Batch`` with C threads instead leaves every
    core idle while the controller runs. ``members``: one scenario per pose, which may differ in
    their disturbance and in the keys of :data:`.members.RULES`. ``full_log``:
    every column of a single run's time series per row (for ``loop.simulate_batch``).
    """
    from .batch import MujocoPlantBatch

    n = nthread if nthread > 0 else (os.cpu_count() or 1)
    initials = list(initials)
    cfgs = [m.mujoco for m in members] if members else [scn.mujoco] * len(initials)
    idx = contiguous_groups(list(range(len(initials))), n if split else 1)

    def one(ix, threads):
        xs, ys, ths = zip(*(initials[i] for i in ix))
        cf = [cfgs[i] for i in ix]
        ds = [dists[i] for i in ix]
        same_cfg = all(c == cf[0] for c in cf)
        same_d = all(d is ds[0] for d in ds)
        p = MujocoPlantBatch(cf[0] if same_cfg else cf, (xs, ys, ths), ds[0] if same_d else ds, scn.control_dt,
                             scn.n_steps, scn.failure.theta_margin, scn.failure.state_limit, threads, inputs=coordinates,
                             full_log=full_log)
        return p

    if not split:
        return [one(idx[0], n)]
    return [one(g, 1) for g in idx]


def contiguous_groups(items: list, n: int) -> list[list]:
    """``items`` in ``n`` contiguous groups of nearly equal size (order kept)."""
    n = max(1, min(n, len(items)))
    q, r = divmod(len(items), n)
    out, i = [], 0
    for g in range(n):
        j = i + q + (1 if g < r else 0)
        out.append(items[i:j])
        i = j
    return out


def robot_parameters(scn) -> dict[str, float]:
    """The robot's own parameters from the scenario's compiled model (for the gap ladder's
    ``@robot.NAME`` values): ``wheel_radius``, ``track`` [m], ``wheel_speed_limit`` [rad/s],
    ``torque_limit`` [N m], and the servos' first-order time constants of the body speeds,
    ``servo_lag_v = m_eff / b_v`` and ``servo_lag_omega = I_eff / b_w`` [s] (the linearised body
    dynamics against velocity servos, ``m_eff dv/dt = -b_v (v - v_cmd)``: models/warehouse_amr/README.md)."""
    from . import model as mdl
    from .wrench import ServoInverse

    cfg = scn.mujoco
    m = mdl.build_model(cfg)
    geo = mdl.RobotGeometry(m, cfg)
    servo = ServoInverse.of(m, int(m.body(cfg.robot.chassis).id), geo)
    w_max = cfg.wheel_speed_limit if cfg.wheel_speed_limit is not None else geo.w_max
    return {"wheel_radius": geo.radius, "track": geo.track, "wheel_speed_limit": float(w_max),
            "torque_limit": float(cfg.torque_limit if cfg.torque_limit is not None else geo.torque_limit),
            "servo_lag_v": servo.m_eff / servo.b_v, "servo_lag_omega": servo.I_eff / servo.b_w}


def robot_shape(scn) -> dict:
    """What a viewer draws of the scenario's robot, from its compiled model: ``radius``, ``track``,
    ``wheel_width`` and, where the chassis has a box geom, ``chassis_center`` and ``chassis_half`` [m]."""
    from . import model as mdl

    m = mdl.build_model(scn.mujoco)
    geo = mdl.RobotGeometry(m, scn.mujoco)
    return shape_of(geo)


def shape_of(geo) -> dict:
    """:func:`robot_shape` of a :class:`ftctrl.plants.mujoco.model.RobotGeometry`."""
    out = {"radius": geo.radius, "track": geo.track}
    if geo.wheel_width:
        out["wheel_width"] = geo.wheel_width
    if geo.chassis_box is not None:
        out["chassis_center"], out["chassis_half"] = geo.chassis_box
    return out


_ENVELOPES: dict[str, dict[str, float]] = {}


def robot_envelope(mujoco_data) -> dict[str, float]:
    """The wheel-speed envelope of the robot of a scenario's ``mujoco:`` data (plain, as in the
    file; None: the defaults): ``wheel_radius``, ``track`` [m] and ``wheel_speed_limit`` [rad/s]
    (``mujoco.wheel_speed_limit`` where set, else the model's ``ctrlrange``), read from the compiled
    model; for the controllers' robot-scaled presets (:class:`ftctrl.controllers.base.RobotScaled`).
    Raises :class:`ConfigError` naming the ``mujoco.*`` key of a bad section."""
    import json

    from ...config import convert
    from .config import MujocoSpec

    cfg = convert(MujocoSpec, dict(mujoco_data or {}), "mujoco")
    key = json.dumps([cfg.model, str(cfg.robot), cfg.wheel_speed_limit], sort_keys=True, default=str)
    if key not in _ENVELOPES:
        from . import model as mdl

        m = mdl.build_model(cfg)
        geo = mdl.RobotGeometry(m, mdl.with_variant(cfg))
        _ENVELOPES[key] = {"wheel_radius": geo.radius, "track": geo.track, "wheel_speed_limit": float(geo.w_max)}
    return dict(_ENVELOPES[key])


def batchable(scn) -> bool:
    """Every MuJoCo run batches (raw ``mujoco.forces`` and ``mujoco.pushes`` too: per member, in its
    own ``xfrc_applied``)."""
    return True


def batch_key(data: dict) -> dict:
    """What the members of one batch share: the ``mujoco:`` section without what a member may
    vary (:data:`.members.RULES`; a payload adds a geom, so present and absent payloads never
    share a batch)."""
    return {**data, "mujoco": members.shared_data(data.get("mujoco"))}


def robots_text() -> str:
    """``ftctrl list``'s robots: each bundled robot and variant with its key numbers, read from its
    compiled model (:func:`.model.robot_summary`)."""
    from ... import robots
    from ...tables import text_table
    from . import model as mdl
    from .config import MujocoSpec

    rows, bad = [], []
    for name in robots.bundled():
        for label in [name] + [f"{name}:{v}" for v in robots.variants(name)]:
            try:
                k = mdl.robot_summary(MujocoSpec(model=label))
            except ConfigError as err:
                bad.append(f"  {label} INVALID: {err}")
                continue
            rows.append([label, f"{k['mass']:.4g} kg", f"{k['wheel_radius']:.4g} m", f"{k['track']:.4g} m",
                         f"{k['wheel_speed_limit']:.4g} rad/s", f"{k['v_max']:.3g} m/s", f"{k['omega_max']:.3g} rad/s",
                         f"{k['torque_limit']:.3g} N m", f"{k['kv']:.4g} N m s"])
    table = text_table(["robot", "mass", "wheel radius", "track", "wheel speed limit", "speed limit", "yaw limit",
                        "torque limit", "servo kv"], rows)
    lines = ["robots (mujoco.model: NAME or NAME:VARIANT; numbers from the compiled model):"]
    lines += ["  " + ln.rstrip() for ln in table.splitlines()] + bad
    return "\n".join(lines)


ENTRY = register(
    PlantEntry(
        name="mujoco",
        doc="the MuJoCo robot: wheel contact and slip, velocity servos with torque and speed limits (mujoco:)",
        build=build,
        section="mujoco",
        build_batch=build_batch,
        batchable=batchable,
        batch_key=batch_key,
        check=check,
        plan=plan,
        columns=COLUMNS,
        columns_of=columns_of,
        bytes_per_value=48,  # time-series memory per logged value (ftctrl.limits)
        failure_note=failure_note,
        shape=shape,
        listing=robots_text,
    )
)

__all__ = ["COLUMNS", "ENTRY", "RATE_COLUMNS", "TRACTION_COLUMNS", "contiguous_groups", "plan"]
