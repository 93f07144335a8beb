"""The scenario format, declared once: every table's keys, with units, defaults and docs.

The reader (:mod:`rrarm.config.scenario`) reads through these declarations
and the kinds' rows (:mod:`rrarm.kinds.controllers`,
:mod:`rrarm.kinds.references`); ``rrarm run --help``, the manual's table
of keys (:func:`keys_markdown`) and the JSON Schema (:mod:`rrarm.cli.schemas`)
are generated from the same declarations, so they cannot drift apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dataclasses import fields

from ..analysis.verdict import VerificationSettings
from ..model.arm import ARM_PARAMETERS, STANDARD_GRAVITY, RRArm
from ..model.uncertainty import LINK_ERROR_PARAMETERS
from ..model.planar import PRESETS
from ..sim.simulate import INTEGRATION_METHODS, SimulationSettings
from ..kinds.keys import Key
from ..kinds.controllers import CONTROLLERS, LOOP_KEYS
from ..kinds.redundancy import REDUNDANCY_KEYS
from ..kinds.walls import WALL_TYPE_KEY, WALLS
from ..kinds.registry import Registry
from ..kinds.references import REFERENCES

__all__ = [
    "Section",
    "SECTIONS",
    "TOP_KEYS",
    "PLANES",
    "ARM_KEYS",
    "LINK_KEYS",
    "REQUIRED_LINK_KEYS",
    "MODEL_KEYS",
    "LINK_RELATIVE_ERROR_KEYS",
    "REGISTRIES",
    "keys_markdown",
    "key_row",
    "help_text",
    "AnimationSettings",
    "DEFAULT_ANIMATION",
]

PLANES = ("horizontal", "vertical")
_DEG = math.pi / 180.0
_ARM = RRArm()

_ARM_UNITS = {
    "l1": ("length of link 1", "m"),
    "l2": ("length of link 2", "m"),
    "r1": ("joint 1 to the centre of mass of link 1", "m"),
    "r2": ("joint 2 to the centre of mass of link 2", "m"),
    "m1": ("mass of link 1", "kg"),
    "m2": ("mass of link 2", "kg"),
    "iz1": ("barycentric inertia of link 1 about z", "kg m^2"),
    "iz2": ("barycentric inertia of link 2", "kg m^2"),
    "g": (f"gravity along -y (vertical plane; default {STANDARD_GRAVITY:g} there)", "m/s^2"),
    "fv1": ("viscous friction of joint 1", "N m s/rad"),
    "fv2": ("viscous friction of joint 2", "N m s/rad"),
    "fc1": ("Coulomb friction of joint 1, fc tanh(q'/coulomb_velocity)", "N m"),
    "fc2": ("Coulomb friction of joint 2", "N m"),
    "coulomb_velocity": ("smoothing v_c of the Coulomb term", "rad/s"),
}
if set(_ARM_UNITS) != set(ARM_PARAMETERS):  # a new RRArm field must be documented here
    raise RuntimeError(f"scenario_format documents {sorted(_ARM_UNITS)}, RRArm has {sorted(ARM_PARAMETERS)}")


def _arm_key(name: str, *, default=True) -> Key:
    doc, unit = _ARM_UNITS[name]
    return Key(name, "number", doc, unit, default=getattr(_ARM, name) if default else None)


ARM_KEYS = (
    Key(
        "plane",
        "string",
        "plane of motion (vertical: gravity along -y)",
        default=PLANES[0],
        choices=PLANES,
        what="the plane of motion",
    ),
    _arm_key("g", default=False),
    *(_arm_key(name) for name in ARM_PARAMETERS if name != "g"),
    Key(
        "preset",
        "string",
        "a shipped arm instead of the two-link keys: the exercise's, or the planar 3R arm of Siciliano et al. "
        "sec. 3.7.5 (three links of 0.5 m)",
        choices=tuple(PRESETS),
        what="a shipped arm",
    ),
    Key("links", "table", "[[arm.links]]: the arm's links from the base out, 2 to 7 tables (instead of l1 .. fc2)"),
)
#: [[arm.links]]: one link of a planar arm of n links (rrarm.PlanarArm).
LINK_KEYS = (
    Key("length", "number", "the link's length", "m", what="m, > 0"),
    Key("com", "number", "its centre of mass's distance from its joint, along it", "m", what="m, 0 .. length"),
    Key("mass", "number", "its mass", "kg", what="kg, > 0"),
    Key("inertia", "number", "its barycentric moment of inertia about z", "kg m^2", what="kg m^2, >= 0"),
    Key("fv", "number", "its joint's viscous friction", "N m s/rad", default=0.0, what="N m s/rad, >= 0"),
    Key(
        "fc",
        "number",
        "its joint's Coulomb friction, fc tanh(q'/coulomb_velocity)",
        "N m",
        default=0.0,
        what="N m, >= 0",
    ),
    Key(
        "limits_deg",
        "pair",
        "its joint's range [low, high], every link's or none: checked by an n-link run's verdict and climbed "
        "from by the joint_range objective (no simulation stops a joint at it)",
        "deg",
        field="limits",
        scale=math.pi / 180.0,
        what="deg, low < high",
    ),
)
#: The keys a link must give: the rest have defaults, or (limits_deg) may be left out for an arm without limits.
REQUIRED_LINK_KEYS = tuple(k.name for k in LINK_KEYS if k.default is None and k.name != "limits_deg")
#: [controller.model]: explicit parameters of the controller's arm (default: the plant's), and relative errors.
MODEL_KEYS = (
    *(
        Key(k.name, "number", f"the controller's {k.doc}", k.unit, what="the controller's value, SI units")
        for k in ARM_KEYS
        if k.name not in ("plane", "preset", "links")  # the model of a two-link plant: its two-link keys
    ),
    Key("relative_error", "table", "[controller.model.relative_error]: p = 0.2 makes the model's p 20 % larger"),
)
RELATIVE_ERROR_KEYS = tuple(
    Key(name, "number", f"relative error of the model's {name}", "", what="relative error, 0.2 = 20 % more")
    for name in ARM_PARAMETERS
)
#: [controller.model.relative_error] of an arm of 3 to 7 links: each link parameter's error, for every link or per link.
LINK_RELATIVE_ERROR_KEYS = tuple(
    Key(
        name,
        "link_values",
        f"an arm of 3 or more links: relative error of the model's link {name}, one for every link or one per link",
        "",
        what="relative error, 0.2 = 20 % more",
    )
    for name in LINK_ERROR_PARAMETERS
)

INITIAL_KEYS = (
    Key(
        "q_deg",
        "joint_values",
        "initial joint angles, one per joint (q1 from x, each next relative to the link before)",
        "deg",
        field="q",
        scale=_DEG,
        what="initial joint angles, deg",
    ),
    Key(
        "q_rad",
        "joint_values",
        "initial joint angles (instead of q_deg)",
        "rad",
        field="q",
        what="initial joint angles, rad",
    ),
    Key(
        "tip",
        "pair",
        "the tip's initial position (instead of q_deg): the angles by inverse kinematics of the arm",
        "m",
        what="the tip's initial (x, y) in m",
    ),
    Key(
        "on_reference",
        "boolean",
        "start with the tip where the reference starts, p_ref(0) (instead of q_deg; at rest unless qd is given)",
        what="true",
    ),
    Key(
        "elbow",
        "string",
        "the inverse-kinematics branch of tip or on_reference (up: q2 in [0, 180] deg)",
        default="up",
        choices=("up", "down"),
        what="the branch of the initial angles",
    ),
    Key(
        "qd_deg_s",
        "joint_values",
        "initial joint rates (default at rest)",
        "deg/s",
        default=(0.0, 0.0),
        field="qd",
        scale=_DEG,
        what="initial joint rates, deg/s",
    ),
    Key(
        "qd_rad_s",
        "joint_values",
        "initial joint rates (instead of qd_deg_s)",
        "rad/s",
        field="qd",
        what="initial joint rates, rad/s",
    ),
)
NOISE_KEYS = (
    Key(
        "q_std_deg",
        "pair_or_number",
        "standard deviation of the measured joint angles",
        "deg",
        default=0.0,
        field="q_std",
        scale=_DEG,
        what="standard deviation per joint",
    ),
    Key("q_std_rad", "pair_or_number", "as q_std_deg", "rad", field="q_std", what="standard deviation per joint"),
    Key(
        "qd_std_deg_s",
        "pair_or_number",
        "standard deviation of the measured joint rates",
        "deg/s",
        default=0.0,
        field="qd_std",
        scale=_DEG,
        what="standard deviation per joint",
    ),
    Key(
        "qd_std_rad_s",
        "pair_or_number",
        "as qd_std_deg_s",
        "rad/s",
        field="qd_std",
        what="standard deviation per joint",
    ),
    Key(
        "seed",
        "integer",
        "seed of the noise generator, 0 to 2^64 - 1",
        default=0,
        what="seed of the noise generator, >= 0",
    ),
    Key(
        "force_std",
        "pair_or_number",
        "standard deviation of the tip's force sensor per axis (a run with walls)",
        "N",
        default=0.0,
        what="standard deviation per axis, N",
    ),
)
PAYLOAD_KEYS = (
    Key(
        "mass", "number", "a point mass at the tip of the plant", "kg", default=0.0, what="kg, a point mass at the tip"
    ),
    Key(
        "known",
        "boolean",
        "whether the controller's model includes it",
        default=False,
        what="whether the controller's model includes it",
    ),
)
_SIM = {f.name: f.default for f in fields(SimulationSettings)}
_VER = {f.name: f.default for f in fields(VerificationSettings)}
SIMULATION_KEYS = (
    Key("duration", "number", "length of the run", "s", default=_SIM["duration"], what="s, > 0"),
    Key("output_rate", "number", "samples per second of the result", "Hz", default=_SIM["output_rate"], what="Hz, > 0"),
    Key("rtol", "number", "solve_ivp's relative tolerance (continuous control)", default=_SIM["rtol"], what="> 0"),
    Key("atol", "number", "solve_ivp's absolute tolerance", default=_SIM["atol"], what="> 0"),
    Key(
        "method",
        "string",
        "solve_ivp's method, or RK4 (fixed step, the batch's integrator)",
        default=_SIM["method"],
        choices=INTEGRATION_METHODS,
        what="a solve_ivp method",
    ),
    Key(
        "singularity_threshold",
        "number",
        "|det J| at which a run stops",
        "m^2",
        default=_SIM["singularity_threshold"],
        what="m^2, >= 0",
    ),
)
VERIFICATION_KEYS = (
    Key(
        "tolerance",
        "number",
        "error band of settling, final and steady-state error",
        "m",
        default=_VER["tolerance"],
        what="m, > 0",
    ),
    Key(
        "accuracy",
        "number",
        "largest deviation from the theory's error equation",
        "m",
        default=_VER["accuracy"],
        what="m, > 0",
    ),
    Key(
        "settling_margin",
        "number",
        "allowed lateness of settling over the prediction",
        "s",
        default=_VER["settling_margin"],
        what="s, >= 0",
    ),
    Key(
        "steady_state_window",
        "number",
        "final stretch of the steady-state RMS (at most half the run)",
        "s",
        default=_VER["steady_state_window"],
        what="s, > 0",
    ),
)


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
    ellipses : bool
        Draw the velocity and force manipulability ellipses at the tip (``rrarm run --ellipses``).
    """

    fps: int = 25
    speed: float = 1.0
    width_px: int = 640
    height_px: int = 640
    trace: bool = True
    ellipses: bool = False

    def __post_init__(self):
        if not 1 <= self.fps <= 60:
            raise ValueError(f"fps must be a whole number from 1 to 60, got {self.fps!r}")
        if not (math.isfinite(self.speed) and self.speed > 0):
            raise ValueError(f"speed must be a finite number > 0, got {self.speed!r}")
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            if not (160 <= value <= 1920 and value % 2 == 0):
                raise ValueError(f"{name} must be an even whole number from 160 to 1920, got {value!r}")


DEFAULT_ANIMATION = AnimationSettings()
ANIMATION_KEYS = (
    Key("fps", "integer", "frames per second, 1 to 60", default=DEFAULT_ANIMATION.fps, what="frames per second"),
    Key(
        "speed",
        "number",
        "simulated seconds per second of video",
        default=DEFAULT_ANIMATION.speed,
        what="simulated s per video s",
    ),
    Key(
        "width_px",
        "integer",
        "frame width, even, 160 to 1920",
        "pixels",
        default=DEFAULT_ANIMATION.width_px,
        what="pixels",
    ),
    Key(
        "height_px",
        "integer",
        "frame height, even, 160 to 1920",
        "pixels",
        default=DEFAULT_ANIMATION.height_px,
        what="pixels",
    ),
    Key(
        "trace",
        "boolean",
        "draw the path the tip has travelled",
        default=DEFAULT_ANIMATION.trace,
        what="draw the tip's path",
    ),
    Key(
        "ellipses",
        "boolean",
        "draw the velocity and force manipulability ellipses at the tip",
        default=DEFAULT_ANIMATION.ellipses,
        what="true or false",
    ),
)

TOP_KEYS = (
    Key(
        "name", "string", "short name; names the output folder (letters, digits, - _ . + %)", what="the scenario's name"
    ),
    Key("description", "string", "free text", default="", what="free text"),
)


@dataclass(frozen=True)
class Section:
    """One table of the scenario format.

    Attributes
    ----------
    name : str
        As written in the file, e.g. "arm".
    doc : str
    keys : tuple of Key
        Its keys (for a table picked by ``type``, the keys shared by every kind).
    registry : Registry or None
        The kinds whose ``type`` picks the rest of the keys.
    required : bool
    """

    name: str
    doc: str
    keys: tuple
    registry: Registry | None = None
    required: bool = False


SECTIONS = (
    Section("arm", "the plant: SI units; defaults are the exercise's arm", ARM_KEYS),
    Section("arm.links", "one link of an arm of n links, from the base out (instead of l1 .. fc2)", LINK_KEYS),
    Section(
        "initial",
        "the initial state (required): q_deg, q_rad, tip or on_reference (an arm of 3 or more links: q_deg or q_rad)",
        INITIAL_KEYS,
        required=True,
    ),
    Section(
        "reference",
        "the task reference; type picks the kind (default: the exercise's circle)",
        (
            Key(
                "type",
                "string",
                "the kind of reference",
                default=REFERENCES.default,
                choices=REFERENCES.names,
                what="the kind of reference",
            ),
        ),
        registry=REFERENCES,
    ),
    Section("controller", "the control law (type picks the kind) and its loop", LOOP_KEYS, registry=CONTROLLERS),
    Section(
        "controller.redundancy",
        "an arm of 3 to 7 links: what its spare joints do (the task law's resolution and null-space command, or a "
        "joint-space law's inverse kinematics)",
        REDUNDANCY_KEYS,
    ),
    Section("controller.model", "the controller's model of the arm (default: the plant's nominal arm)", MODEL_KEYS),
    Section(
        "controller.model.relative_error",
        "relative errors of the model's parameters (an arm of 3 or more links: its links' com, mass, inertia, fv, fc)",
        (*RELATIVE_ERROR_KEYS, *LINK_RELATIVE_ERROR_KEYS),
    ),
    Section(
        "noise", "Gaussian noise on the measured q and q', once per control tick (needs [controller].rate)", NOISE_KEYS
    ),
    Section("payload", "a point mass at the tip", PAYLOAD_KEYS),
    Section("simulation", "the run's length and the integrator", SIMULATION_KEYS),
    Section("verification", "the verdict's thresholds", VERIFICATION_KEYS),
    Section("animation", "how the animation is rendered", ANIMATION_KEYS),
    Section(
        "environment",
        "walls the tip may touch (rrarm run): one [[environment.walls]] table per wall",
        (Key("walls", "table", "[[environment.walls]]: the walls, one table each"),),
    ),
    Section(
        "environment.walls",
        "one wall: its surface, normal, stiffness, damping, friction; type picks its normal force law",
        (WALL_TYPE_KEY,),
        registry=WALLS,
    ),
)
#: The registries whose rows pick a table's keys, by table.
REGISTRIES = {s.name: s.registry for s in SECTIONS if s.registry is not None}


def _default(key: Key) -> str:
    if key.default is None:
        return ""
    value = key.default
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, tuple):
        return "[" + ", ".join(f'"{v}"' if isinstance(v, str) else f"{v:g}" for v in value) + "]"
    return f"{value:g}" if isinstance(value, float) else str(value)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")  # a pipe (|e|) would split the Markdown cell


def key_row(key: Key) -> str:
    """One key as a row of a Markdown table: ``| `name` | unit | default | meaning (choices) |``."""
    choices = " (" + " \\| ".join(f'"{c}"' for c in key.choices) + ")" if key.choices and key.name != "type" else ""
    return f"| `{key.name}` | {key.unit or '-'} | {_default(key) or '-'} | {_cell(key.doc)}{choices} |"


def keys_markdown() -> str:
    """The manual's table of scenario keys, generated from the declarations and the kinds' rows."""
    lines = ["| key | unit | default | meaning |", "|---|---|---|---|"]
    for key in TOP_KEYS:
        lines.append(key_row(key))
    for section in SECTIONS:
        lines.append(f"| **[{section.name}]** | | | {_cell(section.doc)} |")
        lines += [key_row(k) for k in section.keys if k.type != "table"]
        if section.registry is not None:
            for kind in section.registry:
                lines.append(f'| *type = "{kind.name}"* | | | {_cell(kind.title)}: {_cell(kind.doc)} |')
                lines += [key_row(k) for k in kind.keys]
    return "\n".join(lines) + "\n"


def _help_line(key: Key) -> str:
    unit = f" ({key.unit})" if key.unit else ""
    default = _default(key)
    return f"{key.name}{unit}" + (f" = {default}" if default else "")


def _wrap(items, width: int, first: str, rest: str) -> str:
    """``items`` joined by ", " into lines of at most ``width``, never breaking inside an item."""
    lines, line = [], first
    for k, item in enumerate(items):
        piece = item + ("," if k < len(items) - 1 else "")
        if len(line) + len(piece) + 1 > width and line.strip():
            lines.append(line.rstrip())
            line = rest
        line += piece + " "
    lines.append(line.rstrip())
    return "\n".join(lines)


def help_text(width: int = 110) -> str:
    """The scenario format in a screenful, for ``rrarm run --help``."""
    lines = [
        "A scenario is a TOML file (scenarios/horizontal.toml and vertical.toml are the exercise).",
        "Every key, by table, with its unit and default (`rrarm schema` prints them as a JSON Schema):",
        "  " + ", ".join(_help_line(k) for k in TOP_KEYS),
    ]
    for section in SECTIONS:
        keys = [k for k in section.keys if k.type != "table" and k.name != "type"]
        label = f"  [{section.name}]"
        items = [_help_line(k) for k in keys] or [section.doc]
        lines.append(_wrap(items, width, label.ljust(26) if len(label) < 26 else label + " ", " " * 26))
        if section.registry is not None:
            for kind in section.registry:
                own = [_help_line(k) for k in kind.keys] or ["no keys of its own"]
                lines.append(_wrap(own, width, f'    type = "{kind.name}": ', " " * 8))
    return "\n".join(lines)
