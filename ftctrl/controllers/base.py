"""The controller interface: plant-agnostic math from (t, state) to inputs, in its own coordinates.

A controller declares its :attr:`Controller.coordinates`:

- ``chained`` (the paper's laws): time ``t`` (s) and the chained state ``(z0, z1, z2)`` of eq. (9)
  in, the chained inputs ``(u0, u1)`` out;
- ``unicycle`` (classical laws): the pose ``(x, y, theta)`` in, ``(v, omega)`` of eq. (7) out.

It never sees a plant: the ideal model and the MuJoCo robot drive the same object, and the loop
converts through (8) only where the plant's coordinates differ from the controller's (so the
tan(theta) singularity of (8) ends a run only for a chained controller or the chained plant).
Gains are a frozen dataclass fixed at construction. Anything the controller integrates (the
adaptive estimates of ANFTSMC) is its *memory*, passed in and returned explicitly, so one
controller object can serve a single run and a batch of runs at once.

To add a controller, subclass :class:`Controller`, give it a ``Gains`` dataclass and a
``presets`` dict, implement :meth:`Controller.law`, and decorate it with
:func:`ftctrl.controllers.register`. To make it tunable by ``ftctrl tune`` (:mod:`ftctrl.tune`),
declare its search space next to its presets: ``tunable = (Tunable("a", 0.05, 5.0, log=True), ...)``.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

from ..mathops import ARRAY, SCALAR, Ops


@dataclasses.dataclass(frozen=True)
class RobotScaled:
    """A preset whose gains are scaled from the robot at scenario build time.

    ``gains(envelope)`` returns the preset's Gains for a robot ``envelope``: a mapping with the
    robot's ``wheel_radius`` R [m], ``track`` L [m] and ``wheel_speed_limit`` w_max [rad/s]. A
    scenario passes its own robot's envelope (``mujoco.model``, read from the compiled model, with
    ``mujoco.wheel_speed_limit`` where set: :func:`ftctrl.plants.mujoco.entry.robot_envelope`), also
    when it runs on the ideal plant, so a preset means the same on every robot; a program calls
    ``Controller.from_preset(name, envelope=...)``.
    """

    gains: Any  # Callable[[Mapping[str, float]], Gains]
    doc: str = ""

    def __call__(self, envelope) -> Any:
        return self.gains(envelope)


@dataclasses.dataclass(frozen=True)
class Tunable:
    """One gain ``ftctrl tune`` may search: a field of the controller's ``Gains``, its range
    ``[low, high]`` (in the gain's own unit), searched on a log or a linear scale, as a float or an
    integer (Optuna's ``suggest_float(..., log=)`` / ``suggest_int``). ``doc`` says why the range."""

    name: str
    low: float
    high: float
    log: bool = False
    integer: bool = False
    doc: str = ""

    def __post_init__(self):
        if not self.low < self.high:
            raise ValueError(f"tunable {self.name}: low {self.low!r} must be < high {self.high!r}")
        if self.log and self.low <= 0.0:
            raise ValueError(f"tunable {self.name}: a log scale needs low > 0, got {self.low!r}")

    def contains(self, value: float) -> bool:
        return self.low <= value <= self.high and (not self.integer or float(value).is_integer())


STATE_NAMES = {"chained": ("z0", "z1", "z2"), "unicycle": ("x_fb", "y_fb", "theta_fb")}
INPUT_NAMES = {"chained": ("u0", "u1"), "unicycle": ("v_cmd", "omega_cmd")}


class Controller:
    """Base class. Subclasses set the class attributes and implement :meth:`law`.

    Class attributes:
        name: registry name used in scenarios (``controller.name``).
        Gains: frozen dataclass of gains, every field a number with a doc string.
        presets: ``{preset name: Gains instance}``; ``"paper"`` holds the printed values (a law whose
            published gains could not be checked has no ``paper`` preset, and names its
            ``default_preset``). A preset scaled from the robot is a :class:`RobotScaled`
            (never the default preset).
        memory_names: names of the controller's own integrated states (logged per step).
        signal_names: names of extra per-step outputs, e.g. ``("sigma",)``.
        tunable: the gains ``ftctrl tune`` searches, each a :class:`Tunable` (empty: not tunable).
        claims_fixed_time: whether the paper claims a fixed-time bound for this law.
        coordinates: ``"chained"`` or ``"unicycle"`` (module docstring); it names the logged
            state and input columns (:attr:`state_names`, :attr:`input_names`).
    """

    name: ClassVar[str] = ""
    coordinates: ClassVar[str] = "chained"
    default_preset: ClassVar[str] = "paper"  # the preset a scenario gets when it names none
    Gains: ClassVar[type]
    presets: ClassVar[dict[str, Any]] = {}
    tunable: ClassVar[tuple[Tunable, ...]] = ()
    memory_names: ClassVar[tuple[str, ...]] = ()
    signal_names: ClassVar[tuple[str, ...]] = ()
    claims_fixed_time: ClassVar[bool] = False

    def __init__(self, gains: Any | None = None):
        if gains is None:
            gains = self.presets[self.default_preset]
        if not isinstance(gains, self.Gains):
            raise TypeError(f"{type(self).__name__} needs {self.Gains.__name__}, got {type(gains).__name__}")
        self.gains = gains

    @classmethod
    def from_preset(cls, preset: str = "paper", envelope=None, **overrides: float) -> Controller:
        """The controller with preset ``preset`` and ``overrides``; a :class:`RobotScaled` preset
        needs the robot's ``envelope``."""
        return cls(dataclasses.replace(cls.preset_gains(preset, envelope), **overrides))

    @classmethod
    def preset_gains(cls, preset: str, envelope=None) -> Any:
        """The Gains of ``preset`` (scaled to ``envelope`` for a :class:`RobotScaled` one)."""
        p = cls.presets[preset]
        if isinstance(p, RobotScaled):
            if envelope is None:
                raise TypeError(f"{cls.name} preset {preset!r} is scaled from a robot: pass envelope="
                                "{'wheel_radius': R, 'track': L, 'wheel_speed_limit': w_max}")
            return p(envelope)
        return p

    @property
    def state_names(self) -> tuple[str, str, str]:
        """Columns of the state the controller is fed: ``z0, z1, z2`` or ``x_fb, y_fb, theta_fb``."""
        return STATE_NAMES[self.coordinates]

    @property
    def input_names(self) -> tuple[str, str]:
        """Columns of its inputs: ``u0, u1`` (chained) or ``v_cmd, omega_cmd`` (unicycle)."""
        return INPUT_NAMES[self.coordinates]

    # --- the law -----------------------------------------------------------------------------
    def initial_memory(self) -> tuple[float, ...]:
        """Initial values of :attr:`memory_names` (floats; broadcast over a batch)."""
        return ()

    def law(self, t: float, z0, z1, z2, memory: tuple, dt: float, ops: Ops):
        """Evaluate the control law once.

        Args:
            t: time in s (a float, shared by every member of a batch).
            z0, z1, z2: the state in the controller's coordinates (chained ``z``, or the pose
                ``x, y, theta`` for a unicycle controller), floats or arrays of shape (batch,).
            memory: the controller's integrated states at ``t`` (tuple, same layout as
                :meth:`initial_memory`).
            dt: the hold until the next call, in s (for integrating memory).
            ops: math backend, :data:`~ftctrl.mathops.SCALAR` or :data:`~ftctrl.mathops.ARRAY`.

        Returns:
            ``(u0, u1, memory_next, signals)`` (``u0, u1`` are ``v, omega`` for a unicycle
            controller) with ``signals`` ordered as :attr:`signal_names`.
        """
        raise NotImplementedError

    def step(self, t: float, z: tuple, memory: tuple, dt: float):
        """Scalar fast path: ``z`` is three floats."""
        return self.law(t, z[0], z[1], z[2], memory, dt, SCALAR)

    def step_batch(self, t: float, z: tuple, memory: tuple, dt: float):
        """Batched path: ``z`` is three arrays of shape (batch,)."""
        return self.law(t, z[0], z[1], z[2], memory, dt, ARRAY)

    # --- theory hooks ------------------------------------------------------------------------
    @property
    def switch_time(self) -> float | None:
        """Time of the switching strategy (T1), if the law has one."""
        return getattr(self.gains, "T1", None)

    def z0_comparison(self) -> tuple[tuple[tuple[float, float], ...], float] | None:
        """The z0 law after T1 as ``u0 = -sum(c * sig(z0)^p) - k sign(z0)``.

        Returns ``(((c, p), ...), k)`` so :mod:`ftctrl.theory` can bound its settling time, or
        ``None`` if the controller makes no fixed-time claim for the z0 subsystem.
        """
        return None

    def z2_hold_gain(self) -> float | None:
        """Gain of the post-switch law ``U1 = -K sign(Z2)`` (K2, v_i), if any: it must exceed
        sup|D1| to hold Z2 at 0 after T1."""
        return None
