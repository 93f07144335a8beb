"""Scenario files: TOML mapped onto frozen, validated dataclasses.

A scenario says everything one run needs: the arm, the plane, the initial
state, the reference circle, the gains, the integration and the verdict's
thresholds, and how to animate. Every default lives in one place, the
dataclass or constant that uses it; a key left out takes that default.

Any problem (a TOML syntax error, an unknown key, a wrong type, a missing
value, a non-physical parameter, a circle the arm cannot follow) raises
:class:`ScenarioError`, whose one-line message names the file, the key and
what is allowed.

The format, with every key (``scenarios/horizontal.toml`` is the exercise)::

    name = "horizontal"               # names the output folder
    description = "..."

    [arm]                             # SI units; defaults: the exercise's arm
    plane = "horizontal"              # or "vertical" (gravity along -y)
    g = 9.81                          # m/s^2, vertical plane only
    l1 = 1.0  l2 = 1.0  r1 = 0.5  r2 = 0.5  m1 = 1.0  m2 = 1.0  iz1 = 1.0  iz2 = 1.0
    fv1 = 0.0  fv2 = 0.0              # joint viscous friction, N m s/rad (default none)
    fc1 = 0.0  fc2 = 0.0              # joint Coulomb friction, N m: fc tanh(q'/coulomb_velocity)
    coulomb_velocity = 0.01           # rad/s

    [initial]                         # required
    q_deg = [-60.0, 120.0]            # or q_rad = [...]
    qd_deg_s = [0.0, 0.0]             # or qd_rad_s = [...]; default at rest

    [reference]
    type = "circle"
    center = [1.0, 1.0]               # m
    radius = 0.5                      # m
    omega = 1.0                       # rad/s, > 0
    phase_deg = 0.0                   # or phase_rad; angle at t = 0
    direction = "counterclockwise"    # or "clockwise"

    [controller]
    type = "operational_space"
    wn = 5.0                          # rad/s, with zeta; one number or [x, y]
    zeta = 1.0
    # or kp = [25.0, 25.0] (1/s^2) and kd = [10.0, 10.0] (1/s), not both forms

    [simulation]
    duration = 10.0  output_rate = 100.0  rtol = 1e-11  atol = 1e-12
    method = "DOP853"  singularity_threshold = 0.01

    [verification]
    tolerance = 1e-3  accuracy = 1e-8  settling_margin = 0.05  steady_state_window = 5.0

    [animation]
    fps = 25  speed = 1.0  width_px = 640  height_px = 640  trace = true

The studies' keys (all optional):

    [reference]  type = "point": point; "segment": start, end, travel_time,
                 start_time; "ellipse": center, semi_axes, omega, phase_*,
                 rotation_deg | rotation_rad, direction; "lemniscate": center,
                 half_width, half_height, omega, phase_*; "excitation": period,
                 offset_rad, sine_rad_s, cosine_rad_s (a Fourier series per
                 joint, from `rrarm excitation`)
    [controller] type = "operational_space" | "joint_computed_torque" |
                 "operational_pd" | "joint_pd" | "adaptive_operational" |
                 "adaptive_joint" (kd in N m s/rad, sliding_gain in 1/s,
                 adaptation_gain: 9 numbers or one); elbow = "up" | "down";
                 rate (Hz); torque_limit (N m); singularity_policy = "stop" |
                 "damped" with damping (m) and damping_band (m) | "damped_constant"
                 with damping (m)
    [controller.model]                 explicit parameters of the controller's arm
    [controller.model.relative_error]  m2 = 0.2 (20 % heavier), ...
    [noise]      q_std_deg | q_std_rad, qd_std_deg_s | qd_std_rad_s, seed
    [payload]    mass (kg), known (bool)
    [[variants]] name = "...", then any sections, merged over the base
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..model.arm import STANDARD_GRAVITY, RRArm
from ..control.controllers import DEFAULT_DAMPING_RATIO, DEFAULT_KD, DEFAULT_KP, DEFAULT_NATURAL_FREQUENCY, gains_from_natural_frequency
from ..control.singularity import DEFAULT_DAMPING_BAND, SINGULARITY_POLICIES, SingularityPolicy
from ..control.excitation import FourierExcitation
from ..control.references import Circle, Ellipse, FixedPoint, Lemniscate, Segment, reference_workspace_problem
from ..sim.noise import MeasurementNoise
from ..sim.continuous import EVALUATIONS_PER_SECOND
from ..sim.limits import estimate_run, run_size_problem
from ..sim.simulate import DEFAULT_PLANT_STEP, SimulationSettings
from ..model.uncertainty import ARM_PARAMETERS, with_payload, with_relative_errors
from ..analysis.verdict import VerificationSettings

__all__ = [
    "Scenario",
    "AnimationSettings",
    "ScenarioError",
    "load_scenario",
    "load_scenarios",
    "parse_scenario",
    "ControllerSettings",
]


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message is one line naming the key."""


@dataclass(frozen=True)
class AnimationSettings:
    """How to render the animation.

    Parameters
    ----------
    fps : int
        Frames per second of the video, 1 to 60.
    speed : float
        Simulated seconds per second of video; 1 plays in real time.
    width_px, height_px : int
        Frame size [pixels], even, 160 to 1920.
    trace : bool
        Draw the path the tip has travelled.
    """

    fps: int = 25
    speed: float = 1.0
    width_px: int = 640
    height_px: int = 640
    trace: bool = True

    def __post_init__(self):
        if not 1 <= self.fps <= 60:
            raise ValueError(f"fps must be a whole number from 1 to 60, got {self.fps!r}")
        if not (math.isfinite(self.speed) and self.speed > 0):
            raise ValueError(f"speed must be a finite number > 0, got {self.speed!r}")
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            if not (160 <= value <= 1920 and value % 2 == 0):
                raise ValueError(f"{name} must be an even whole number from 160 to 1920, got {value!r}")


@dataclass(frozen=True)
class ControllerSettings:
    """Which controller, its gains, and the loop it runs in.

    Parameters
    ----------
    type : str
        "operational_space", "joint_computed_torque", "operational_pd", "joint_pd",
        "adaptive_operational" or "adaptive_joint".
    kp, kd : tuple of float, shape (2,), or None
        Gain diagonals, in the controller's units; None takes the
        controller's own defaults (the PD and adaptive laws; these have no kp).
    elbow : str
        IK branch of the joint-space controllers.
    singularity_policy : str
        "stop" (exact J^-1; the run stops at the singularity threshold),
        "damped" (damped least squares acting below ``damping_band``; the run
        goes on) or "damped_constant" (damped everywhere).
    damping : float
        Damped least-squares lambda (lambda_max of "damped") [m].
    damping_band : float
        The band eps of "damped" [m]: the smallest singular value of J below
        which the damping acts.
    rate : float or None
        Controller rate [Hz] with zero-order hold; None for continuous control.
    torque_limit : tuple of float, shape (2,), or None
        Saturation per joint [N m].
    model : RRArm or None
        The controller's model of the arm; None means the plant's nominal arm.
        An adaptive controller's initial estimates.
    sliding_gain : tuple of float, shape (2,), or None
        Lambda of the adaptive controllers [1/s]; None: their default.
    adaptation_gain : tuple of float, shape (9,), or None
        Gamma of the adaptive controllers; None: their default.
    """

    type: str = "operational_space"
    kp: tuple[float, float] | None = DEFAULT_KP
    kd: tuple[float, float] | None = DEFAULT_KD
    elbow: str = "up"
    singularity_policy: str = "stop"
    damping: float = 0.0
    damping_band: float = DEFAULT_DAMPING_BAND
    rate: float | None = None
    torque_limit: tuple[float, float] | None = None
    model: RRArm | None = None
    sliding_gain: tuple[float, float] | None = None
    adaptation_gain: tuple[float, ...] | None = None

    @property
    def policy(self) -> SingularityPolicy:
        """The singularity policy with its parameters."""
        if self.singularity_policy == "damped":
            return SingularityPolicy.damped(self.damping, self.damping_band)
        if self.singularity_policy == "damped_constant":
            return SingularityPolicy.constant(self.damping)
        return SingularityPolicy()


@dataclass(frozen=True)
class Scenario:
    """One run, fully specified.

    Attributes
    ----------
    name : str
        Short name; the output folder's name.
    arm : RRArm
        The plant's nominal arm (before any payload).
    plane : str
        "horizontal" or "vertical".
    q0, qd0 : tuple of float, shape (2,)
        Initial joint angles [rad] and rates [rad/s].
    reference : callable
        A reference of :mod:`rrarm.control.references`.
    controller : ControllerSettings
    simulation : SimulationSettings
    verification : VerificationSettings
    animation : AnimationSettings
    noise : MeasurementNoise or None
    payload_mass : float
        Point mass at the tip of the plant [kg].
    payload_known : bool
        Whether the controller's model includes the payload.
    description : str
    source : str or None
        The file it was read from.
    """

    name: str
    arm: RRArm
    plane: str
    q0: tuple[float, float]
    qd0: tuple[float, float]
    reference: object
    controller: ControllerSettings = ControllerSettings()
    simulation: SimulationSettings = SimulationSettings()
    verification: VerificationSettings = VerificationSettings()
    animation: AnimationSettings = AnimationSettings()
    noise: MeasurementNoise | None = None
    payload_mass: float = 0.0
    payload_known: bool = False
    description: str = ""
    source: str | None = None

    @property
    def kp(self):
        """The controller's K_P diagonal (None: the controller's default)."""
        return self.controller.kp

    @property
    def kd(self):
        """The controller's K_D diagonal (None: the controller's default)."""
        return self.controller.kd

    @property
    def plant(self) -> RRArm:
        """The simulated arm: the nominal arm carrying the payload."""
        return with_payload(self.arm, self.payload_mass)

    @property
    def arm_hat(self) -> RRArm:
        """The controller's model: [controller.model] or the nominal arm, with the payload if known."""
        model = self.controller.model if self.controller.model is not None else self.arm
        return with_payload(model, self.payload_mass) if self.payload_known else model

    @property
    def singularity_threshold(self) -> float:
        """The |det J| at which the run stops [m^2]; 0 under the damped policies, which pass through."""
        return self.simulation.singularity_threshold if self.controller.policy.stops else 0.0


_PLANES = ("horizontal", "vertical")
_DIRECTIONS = ("counterclockwise", "clockwise")


class _Table:
    """One TOML table being read: typed getters, and unknown keys rejected at the end."""

    def __init__(self, data, where: str, origin: str):
        self.where = where
        self.origin = origin
        if not isinstance(data, dict):
            self.fail(None, f"must be a table ([{where}]), got {type(data).__name__}")
        self.data = data
        self.used: set[str] = set()

    def fail(self, key, message):
        location = f"[{self.where}]" if key is None else (f"[{self.where}].{key}" if self.where else key)
        raise ScenarioError(f"{self.origin}: {location}: {message}")

    def has(self, key):
        return key in self.data

    def _take(self, key):
        self.used.add(key)
        return self.data[key]

    def number(self, key, what):
        value = self._take(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(key, f"must be a finite number ({what}), got {value!r}")
        return float(value)

    def integer(self, key, what):
        value = self._take(key)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"must be a whole number ({what}), got {value!r}")
        return value

    def boolean(self, key, what):
        value = self._take(key)
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false ({what}), got {value!r}")
        return value

    def string(self, key, what, choices=None):
        value = self._take(key)
        if not isinstance(value, str):
            self.fail(key, f"must be a string ({what}), got {value!r}")
        if choices is not None and value not in choices:
            self.fail(key, f"must be one of {', '.join(repr(c) for c in choices)}, got {value!r}")
        return value

    def pair(self, key, what, *, scalar_ok=False):
        value = self._take(key)
        if scalar_ok and isinstance(value, (int, float)) and not isinstance(value, bool):
            value = [value, value]
        ok = (
            isinstance(value, list)
            and len(value) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
        )
        if not ok:
            form = "a number or a list of two numbers" if scalar_ok else "a list of two numbers"
            self.fail(key, f"must be {form} ({what}), got {value!r}")
        return (float(value[0]), float(value[1]))

    def rows(self, key, what):
        """Two rows of equal length K >= 1, one per joint, of finite numbers."""
        value = self._take(key)
        ok = (isinstance(value, list) and len(value) == 2
              and all(isinstance(row, list) and len(row) == len(value[0]) and len(row) >= 1 for row in value)
              and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                      for row in value for v in row))  # fmt: skip
        if not ok:
            self.fail(key, f"must be two lists of the same length, one per joint ({what}), got {value!r}")
        return tuple(tuple(float(v) for v in row) for row in value)

    def one_of(self, keys, *, required):
        """The single key of ``keys`` present (alternative units), or None."""
        present = [k for k in keys if k in self.data]
        if len(present) > 1:
            self.fail(present[1], f"give only one of {', '.join(keys)}")
        if not present and required:
            self.fail(None, f"missing value: give {' or '.join(keys)}")
        return present[0] if present else None

    def finish(self):
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            allowed = getattr(self, "allowed", None)
            hint = f"; allowed keys: {', '.join(allowed)}" if allowed else ""
            self.fail(unknown[0], f"unknown key{hint}")


def _build(table: _Table, factory, **kwargs):
    """Construct a validated object, turning its ValueError into a ScenarioError naming the key."""
    try:
        return factory(**kwargs)
    except (ValueError, TypeError) as exc:
        message = str(exc)
        key = message.split(" ", 1)[0]
        table.fail(key if key in table.data or key in kwargs else None, message)


def _read_arm(table: _Table):
    table.allowed = ("plane", "g", "l1", "l2", "r1", "r2", "m1", "m2", "iz1", "iz2", "fv1", "fv2", "fc1", "fc2",
                     "coulomb_velocity")  # fmt: skip
    plane = table.string("plane", "the plane of motion", _PLANES) if table.has("plane") else _PLANES[0]
    params = {}
    for key in ("l1", "l2", "r1", "r2"):
        if table.has(key):
            params[key] = table.number(key, "m")
    for key in ("m1", "m2"):
        if table.has(key):
            params[key] = table.number(key, "kg")
    for key, unit in (("iz1", "kg m^2"), ("iz2", "kg m^2"), ("fv1", "N m s/rad"), ("fv2", "N m s/rad"),
                      ("fc1", "N m"), ("fc2", "N m"), ("coulomb_velocity", "rad/s")):  # fmt: skip
        if table.has(key):
            params[key] = table.number(key, unit)
    if table.has("g"):
        g = table.number("g", "m/s^2")
        if plane == "horizontal" and g != 0.0:
            table.fail("g", "gravity acts only in the vertical plane; set plane = 'vertical' or remove g")
        params["g"] = g
    elif plane == "vertical":
        params["g"] = STANDARD_GRAVITY
    table.finish()
    return _build(table, RRArm, **params), plane


def _read_initial(table: _Table):
    table.allowed = ("q_deg", "q_rad", "qd_deg_s", "qd_rad_s")
    key = table.one_of(("q_deg", "q_rad"), required=True)
    q0 = table.pair(key, "initial joint angles, " + ("deg" if key == "q_deg" else "rad"))
    if key == "q_deg":
        q0 = tuple(math.radians(v) for v in q0)
    key = table.one_of(("qd_deg_s", "qd_rad_s"), required=False)
    qd0 = (0.0, 0.0)
    if key is not None:
        qd0 = table.pair(key, "initial joint rates, " + ("deg/s" if key == "qd_deg_s" else "rad/s"))
        if key == "qd_deg_s":
            qd0 = tuple(math.radians(v) for v in qd0)
    table.finish()
    return q0, qd0


def _angle(table: _Table, stem: str, what: str):
    """An angle given as ``stem_deg`` or ``stem_rad``, in radians, or None."""
    key = table.one_of((f"{stem}_deg", f"{stem}_rad"), required=False)
    if key is None:
        return None
    value = table.number(key, what + (", deg" if key.endswith("_deg") else ", rad"))
    return math.radians(value) if key.endswith("_deg") else value


_REFERENCE_KEYS = {
    "circle": ("center", "radius", "omega", "phase_deg", "phase_rad", "direction"),
    "point": ("point",),
    "segment": ("start", "end", "travel_time", "start_time"),
    "ellipse": ("center", "semi_axes", "omega", "phase_deg", "phase_rad", "rotation_deg", "rotation_rad", "direction"),
    "lemniscate": ("center", "half_width", "half_height", "omega", "phase_deg", "phase_rad"),
    "excitation": ("period", "offset_rad", "sine_rad_s", "cosine_rad_s"),
}


def _read_excitation(table: _Table, arm: RRArm) -> FourierExcitation:
    for key in _REFERENCE_KEYS["excitation"]:
        if not table.has(key):
            table.fail(None, f"missing value: an excitation needs {', '.join(_REFERENCE_KEYS['excitation'])} "
                             "(`rrarm excitation` designs them)")  # fmt: skip
    period = table.number("period", "base period in s")
    offset = table.pair("offset_rad", "q_i0 in rad")
    sine = table.rows("sine_rad_s", "a_ik, amplitudes of q_i' in rad/s")
    cosine = table.rows("cosine_rad_s", "b_ik, amplitudes of q_i' in rad/s")
    if len(cosine[0]) != len(sine[0]):
        table.fail("cosine_rad_s", f"must have as many harmonics as sine_rad_s ({len(sine[0])}), got {len(cosine[0])}")
    table.finish()
    try:
        return FourierExcitation(arm.l1, arm.l2, period, offset, sine, cosine)
    except ValueError as exc:
        table.fail(str(exc).split(" ", 1)[0], str(exc))


def _read_reference(table: _Table, arm: RRArm):
    kind = table.string("type", "the kind of reference", tuple(_REFERENCE_KEYS)) if table.has("type") else "circle"
    table.allowed = ("type",) + _REFERENCE_KEYS[kind]
    if kind == "excitation":
        return _read_excitation(table, arm)
    params = {}
    for key, field, what in (("center", "center", "centre (x, y) in m"), ("point", "point", "target (x, y) in m"),
                             ("start", "start", "start point (x, y) in m"), ("end", "end", "end point (x, y) in m"),
                             ("semi_axes", "semi_axes", "semi-axes (a, b) in m")):  # fmt: skip
        if key in _REFERENCE_KEYS[kind] and table.has(key):
            params[field] = table.pair(key, what)
    for key, field, what in (("radius", "radius", "m"), ("omega", "omega", "rad/s"),
                             ("travel_time", "duration", "s"), ("start_time", "t0", "s"),
                             ("half_width", "half_width", "m"), ("half_height", "half_height", "m")):  # fmt: skip
        if key in _REFERENCE_KEYS[kind] and table.has(key):
            params[field] = table.number(key, what)
    if "phase_deg" in _REFERENCE_KEYS[kind]:
        phase = _angle(table, "phase", "angle at t = 0")
        if phase is not None:
            params["phase"] = phase
    if "rotation_deg" in _REFERENCE_KEYS[kind]:
        rotation = _angle(table, "rotation", "angle of the ellipse's axis")
        if rotation is not None:
            params["rotation"] = rotation
    if "direction" in _REFERENCE_KEYS[kind] and table.has("direction"):
        params["clockwise"] = table.string("direction", "direction of travel", _DIRECTIONS) == "clockwise"
    table.finish()
    factory = {"circle": Circle, "point": FixedPoint, "segment": Segment, "ellipse": Ellipse,
               "lemniscate": Lemniscate}[kind]  # fmt: skip
    # Keep the scenario-file key in messages (travel_time, not Segment's duration).
    aliases = {"duration": "travel_time", "t0": "start_time"}
    try:
        return factory(**params)
    except ValueError as exc:
        first, rest = str(exc).split(" ", 1)
        key = aliases.get(first, first)
        table.fail(key if key in table.data else None, f"{key} {rest}")


_CONTROLLER_TYPES = ("operational_space", "joint_computed_torque", "operational_pd", "joint_pd", "adaptive_operational",
                     "adaptive_joint")  # fmt: skip
_PD_UNITS = {"operational_pd": ("N/m", "N s/m"), "joint_pd": ("N m/rad", "N m s/rad")}
_ADAPTIVE = ("adaptive_operational", "adaptive_joint")


def _read_adaptive_gains(table: _Table, kind: str) -> dict:
    """kd (K_D, N m s/rad), sliding_gain (Lambda, 1/s), adaptation_gain (Gamma, 9 numbers or one)."""
    for key in ("wn", "zeta", "kp"):
        if table.has(key):
            table.fail(key, f"an {kind} controller takes kd (K_D, N m s/rad), sliding_gain (Lambda, 1/s) and "
                            "adaptation_gain (Gamma), not wn, zeta or kp")  # fmt: skip
    params = {}
    for key, unit in (("kd", "N m s/rad"), ("sliding_gain", "1/s")):
        if table.has(key):
            value = table.pair(key, f"diagonal in {unit}", scalar_ok=True)
            if min(value) <= 0.0:
                table.fail(key, f"must be > 0 {unit}, got {list(value)}")
            params[key] = value
    if table.has("adaptation_gain"):
        value = table._take("adaptation_gain")
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            value = [value] * 9
        ok = isinstance(value, list) and len(value) == 9 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0 for v in value)
        if not ok:
            table.fail("adaptation_gain", "must be one number > 0 or nine, one per base parameter (alpha, beta, delta, "
                                          f"gamma1, gamma2, fv1, fv2, fc1, fc2), got {value!r}")  # fmt: skip
        params["adaptation_gain"] = tuple(float(v) for v in value)
    return params


def _read_gains(table: _Table, kind: str):
    uses_gains = table.has("kp") or table.has("kd")
    uses_design = table.has("wn") or table.has("zeta")
    if kind in _PD_UNITS and uses_design:
        table.fail("wn" if table.has("wn") else "zeta",
                   f"a {kind} controller has no natural frequency and damping ratio; give kp and kd "
                   f"({_PD_UNITS[kind][0]}, {_PD_UNITS[kind][1]})")  # fmt: skip
    if uses_gains and uses_design:
        table.fail("kp" if table.has("kp") else "kd", "give either kp and kd, or wn and zeta, not both")
    if uses_gains:
        for key, other in (("kp", "kd"), ("kd", "kp")):
            if not table.has(key):
                table.fail(None, f"missing value: {other} is given, so give {key} too")
        units = _PD_UNITS.get(kind, ("1/s^2", "1/s"))
        kp = table.pair("kp", f"diagonal of K_P in {units[0]}", scalar_ok=True)
        kd = table.pair("kd", f"diagonal of K_D in {units[1]}", scalar_ok=True)
        for key, gain in (("kp", kp), ("kd", kd)):
            if min(gain) <= 0.0:
                table.fail(key, f"must be > 0 (a positive-definite diagonal gain), got {list(gain)}")
        return kp, kd
    if kind in _PD_UNITS:
        return None, None  # the controller's own defaults
    wn = table.pair("wn", "natural frequency in rad/s", scalar_ok=True) if table.has("wn") else DEFAULT_NATURAL_FREQUENCY
    zeta = table.pair("zeta", "damping ratio", scalar_ok=True) if table.has("zeta") else DEFAULT_DAMPING_RATIO
    for key, value in (("wn", wn), ("zeta", zeta)):
        if min(value if isinstance(value, tuple) else (value,)) <= 0.0:
            table.fail(key, f"must be > 0, got {value!r}")
    return gains_from_natural_frequency(wn, zeta)


def _read_model(table: _Table, nominal: RRArm):
    """[controller.model]: the controller's arm, as explicit parameters and/or relative errors."""
    table.allowed = ARM_PARAMETERS + ("relative_error",)
    explicit = {}
    for key in ARM_PARAMETERS:
        if table.has(key):
            explicit[key] = table.number(key, "the controller's value, SI units")
    errors = {}
    if table.has("relative_error"):
        sub = _Table(table._take("relative_error"), f"{table.where}.relative_error", table.origin)
        sub.allowed = ARM_PARAMETERS
        for key in ARM_PARAMETERS:
            if sub.has(key):
                if key in explicit:
                    sub.fail(key, "is also given explicitly in [controller.model]; give one or the other")
                errors[key] = sub.number(key, "relative error, 0.2 = 20 % more")
        sub.finish()  # names the first unknown key
    table.finish()
    base = _build(table, lambda **kw: dataclasses.replace(nominal, **kw), **explicit) if explicit else nominal
    try:
        return with_relative_errors(base, errors)
    except ValueError as exc:
        raise ScenarioError(f"{table.origin}: [{table.where}.relative_error]: {exc}") from None


def _read_controller(table: _Table, nominal: RRArm):
    table.allowed = ("type", "wn", "zeta", "kp", "kd", "elbow", "singularity_policy", "damping", "damping_band",
                     "rate", "torque_limit", "model", "sliding_gain", "adaptation_gain")  # fmt: skip
    kind = table.string("type", "the controller", _CONTROLLER_TYPES) if table.has("type") else _CONTROLLER_TYPES[0]
    if kind in _ADAPTIVE:
        params = {"type": kind, "kp": None, "kd": None, **_read_adaptive_gains(table, kind)}
        if table.has("rate"):
            table.fail("rate", f"an {kind} controller runs under continuous control here (its estimates are "
                               "integrated with the arm); remove rate")  # fmt: skip
    else:
        for key in ("sliding_gain", "adaptation_gain"):
            if table.has(key):
                table.fail(key, "is used only by the adaptive controllers (adaptive_operational, adaptive_joint)")
        kp, kd = _read_gains(table, kind)
        params = {"type": kind, "kp": kp, "kd": kd}
    if table.has("elbow"):
        if kind not in ("joint_computed_torque", "joint_pd", "adaptive_joint"):
            table.fail("elbow", "only joint-space controllers (joint_computed_torque, joint_pd, adaptive_joint) use an "
                                "IK branch")  # fmt: skip
        params["elbow"] = table.string("elbow", "inverse-kinematics branch", ("up", "down"))
    policy = table.string("singularity_policy", "what to do near det J = 0", SINGULARITY_POLICIES) \
        if table.has("singularity_policy") else "stop"  # fmt: skip
    if policy != "stop":
        if kind != "operational_space":
            table.fail("singularity_policy", "only the operational_space controller inverts J")
        if not table.has("damping"):
            table.fail(None, f"missing value: singularity_policy = {policy!r} needs damping (lambda, m)")
        params["damping"] = table.number("damping", "damped least-squares lambda in m")
        if params["damping"] <= 0.0:
            table.fail("damping", f"must be > 0 m, got {params['damping']!r}")
    elif table.has("damping"):
        table.fail("damping", "is used only with singularity_policy = 'damped' or 'damped_constant'")
    if table.has("damping_band"):
        if policy != "damped":
            table.fail("damping_band", "is used only with singularity_policy = 'damped' (the band where damping acts)")
        params["damping_band"] = table.number("damping_band", "m, the smallest singular value below which damping acts")
        if params["damping_band"] <= 0.0:
            table.fail("damping_band", f"must be > 0 m, got {params['damping_band']!r}")
    params["singularity_policy"] = policy
    if table.has("rate"):
        params["rate"] = table.number("rate", "controller rate in Hz, sampled-data control")
        if params["rate"] <= 0.0:
            table.fail("rate", f"must be > 0 Hz, got {params['rate']!r}")
    if table.has("torque_limit"):
        limit = table.pair("torque_limit", "N m per joint", scalar_ok=True)
        if min(limit) <= 0.0:
            table.fail("torque_limit", f"must be > 0 N m, got {list(limit)}")
        params["torque_limit"] = limit
    if table.has("model"):
        table.used.add("model")
        params["model"] = _read_model(_Table(table.data["model"], f"{table.where}.model", table.origin), nominal)
    table.finish()
    return ControllerSettings(**params)


def _read_noise(table: _Table):
    table.allowed = ("q_std_deg", "q_std_rad", "qd_std_deg_s", "qd_std_rad_s", "seed")
    params = {}
    for stem, field, unit in (("q_std", "q_std", ("deg", "rad")), ("qd_std", "qd_std", ("deg_s", "rad_s"))):
        key = table.one_of((f"{stem}_{unit[0]}", f"{stem}_{unit[1]}"), required=False)
        if key is not None:
            value = table.pair(key, "standard deviation per joint", scalar_ok=True)
            if min(value) < 0.0:
                table.fail(key, f"must be >= 0, got {list(value)}")
            params[field] = tuple(math.radians(v) for v in value) if "deg" in key else value
    if table.has("seed"):
        params["seed"] = table.integer("seed", "seed of the noise generator, >= 0")
    table.finish()
    return _build(table, MeasurementNoise, **params)


def _read_payload(table: _Table):
    table.allowed = ("mass", "known")
    mass = table.number("mass", "kg, a point mass at the tip") if table.has("mass") else 0.0
    if mass < 0.0:
        table.fail("mass", f"must be >= 0 kg, got {mass!r}")
    known = table.boolean("known", "whether the controller's model includes it") if table.has("known") else False
    table.finish()
    return mass, known


def _read_settings(table: _Table, cls, units: dict[str, str]):
    """Read a flat table of a settings dataclass; keys are its field names."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    table.allowed = tuple(fields)
    params = {}
    for key in fields:
        if not table.has(key):
            continue
        kind = fields[key].type
        if kind in ("float", float):
            params[key] = table.number(key, units.get(key, ""))
        elif kind in ("int", int):
            params[key] = table.integer(key, units.get(key, ""))
        elif kind in ("bool", bool):
            params[key] = table.boolean(key, units.get(key, ""))
        else:
            params[key] = table.string(key, units.get(key, ""))
    table.finish()
    return _build(table, cls, **params)


_TOP_LEVEL = ("name", "description", "arm", "initial", "reference", "controller", "simulation", "verification",
              "animation", "noise", "payload")  # fmt: skip


def parse_scenario(data: dict, *, origin: str = "scenario", default_name: str = "scenario") -> Scenario:
    """Validate a scenario given as a dict (parsed TOML).

    Parameters
    ----------
    data : dict
        The TOML document.
    origin : str
        What to call it in messages (usually the file name).
    default_name : str
        The name if the document gives none.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        With a one-line message naming the key and what is allowed.
    """
    top = _Table(data, "", origin)
    top.allowed = _TOP_LEVEL
    name = top.string("name", "the scenario's name") if top.has("name") else default_name
    if not name or not all(ch.isalnum() or ch in "-_.+%" for ch in name) or name.startswith("."):
        top.fail("name", f"must be letters, digits, '-', '_', '.', '+' or '%', as it names a folder, got {name!r}")
    description = top.string("description", "free text") if top.has("description") else ""

    def section(key):
        top.used.add(key)
        return _Table(data.get(key, {}), key, origin)

    if "initial" not in data:
        top.fail(None, "missing value: [initial] with q_deg or q_rad (the initial joint angles) is required")
    arm, plane = _read_arm(section("arm"))
    q0, qd0 = _read_initial(section("initial"))
    reference = _read_reference(section("reference"), arm)
    controller = _read_controller(section("controller"), arm)
    noise = _read_noise(section("noise")) if "noise" in data else None
    payload_mass, payload_known = _read_payload(section("payload"))
    simulation = _read_settings(
        section("simulation"), SimulationSettings,
        {"duration": "s, > 0", "output_rate": "Hz, > 0", "rtol": "> 0", "atol": "> 0",
         "method": "a solve_ivp method", "singularity_threshold": "m^2, >= 0"},
    )  # fmt: skip
    verification = _read_settings(
        section("verification"), VerificationSettings,
        {"tolerance": "m, > 0", "accuracy": "m, > 0", "settling_margin": "s, >= 0", "steady_state_window": "s, > 0"},
    )
    animation = _read_settings(
        section("animation"), AnimationSettings,
        {"fps": "frames per second", "speed": "simulated s per video s", "width_px": "pixels",
         "height_px": "pixels", "trace": "draw the tip's path"},
    )  # fmt: skip
    top.finish()
    if noise is not None and controller.rate is None:
        raise ScenarioError(f"{origin}: [noise]: measurement noise needs sampled-data control; set [controller].rate (Hz)")

    adaptive = controller.rate is None and simulation.method != "RK4"
    size = run_size_problem(estimate_run(simulation.duration, simulation.output_rate, adaptive=adaptive,
                                         step=DEFAULT_PLANT_STEP, evaluations_per_second=EVALUATIONS_PER_SECOND))  # fmt: skip
    if size is not None:
        too_fast = size[0] == "output_rate" and simulation.output_rate > SimulationSettings().output_rate
        raise ScenarioError(f"{origin}: [simulation].{'output_rate' if too_fast else 'duration'}: {size[1]}")
    threshold = simulation.singularity_threshold if controller.policy.stops else 0.0
    problem = reference_workspace_problem(arm, reference, simulation.duration, threshold)
    if problem is not None:
        raise ScenarioError(f"{origin}: [reference]: {problem}")
    det0 = abs(float(arm.jacobian_det(q0)))
    if det0 <= max(threshold, 1e-12):
        key = "[initial].q_deg" if "q_deg" in data["initial"] else "[initial].q_rad"
        raise ScenarioError(
            f"{origin}: {key}: the initial configuration is singular (|det J| = {det0:.3g} m^2 <= "
            f"{threshold:g}); move q2 away from 0 and 180 deg"
        )
    return Scenario(
        name=name,
        arm=arm,
        plane=plane,
        q0=q0,
        qd0=qd0,
        reference=reference,
        controller=controller,
        noise=noise,
        payload_mass=payload_mass,
        payload_known=payload_known,
        simulation=simulation,
        verification=verification,
        animation=animation,
        description=description,
        source=origin,
    )


def _read_toml(path: Path) -> dict:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such file; give the path of a scenario .toml file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read it: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None


def _merged(base: dict, override: dict) -> dict:
    """``base`` with ``override`` laid over it, tables merged key by key."""
    out = dict(base)
    for key, value in override.items():
        out[key] = _merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def load_scenarios(path) -> list[Scenario]:
    """Read a scenario file, expanding its ``[[variants]]`` into one scenario each.

    A variant is a table with a ``name`` and any sections of the scenario
    format; each is the base document with the variant's tables merged over
    it key by key. A file without variants gives one scenario.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    list of Scenario

    Raises
    ------
    ScenarioError
        As :func:`load_scenario`, naming the variant in which a key is wrong.
    """
    path = Path(path)
    data = _read_toml(path)
    variants = data.pop("variants", None)
    if variants is None:
        return [parse_scenario(data, origin=str(path), default_name=path.stem)]
    if not isinstance(variants, list) or not variants or not all(isinstance(v, dict) for v in variants):
        raise ScenarioError(f"{path}: variants: must be one or more [[variants]] tables")
    scenarios, names = [], set()
    for k, variant in enumerate(variants):
        variant = dict(variant)
        name = variant.pop("name", None)
        if not isinstance(name, str):
            raise ScenarioError(f"{path}: [[variants]] number {k + 1}: missing value: name (a string)")
        if name in names:
            raise ScenarioError(f"{path}: [[variants]] {name!r}: the name is used twice")
        names.add(name)
        merged = _merged(data, variant)
        merged["name"] = name
        scenarios.append(parse_scenario(merged, origin=f"{path} [[variants]] {name!r}", default_name=name))
    return scenarios


def load_scenario(path) -> Scenario:
    """Read and validate a scenario TOML file without variants.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Scenario
        Its name defaults to the file's stem.

    Raises
    ------
    ScenarioError
        If the file is missing, unreadable, not TOML, has variants (use
        :func:`load_scenarios`) or is not a valid scenario.
    """
    path = Path(path)
    data = _read_toml(path)
    if "variants" in data:
        raise ScenarioError(f"{path}: variants: this file has [[variants]]; run it with `rrarm compare {path}`")
    return parse_scenario(data, origin=str(path), default_name=path.stem)
