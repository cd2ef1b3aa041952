"""The physics timestep against the control interval (no MuJoCo import)."""

from __future__ import annotations

import math

from ...timing import whole_multiple


def compatible_timestep(model_timestep: float, control_dt: float) -> float:
    """The largest physics timestep [s] <= ``model_timestep`` that divides ``control_dt``:
    ``model_timestep`` itself when it does, ``control_dt`` when that is shorter, else
    ``control_dt / ceil(control_dt / model_timestep)``."""
    if whole_multiple(control_dt, model_timestep) is not None:
        return model_timestep
    return control_dt / math.ceil(control_dt / model_timestep)


def adapted_timestep(model_timestep: float, control_dt: float) -> tuple[float, str | None]:
    """The timestep a plant uses when ``mujoco.timestep`` is null (:func:`compatible_timestep`),
    with the note that says so when it differs from the model file's (else None)."""
    h = compatible_timestep(model_timestep, control_dt)
    if h == model_timestep:
        return h, None
    why = f"control_dt {control_dt:g} s is not a multiple of the model's {model_timestep:g} s"
    return h, f"mujoco.timestep set to {h:g} s ({why})"
