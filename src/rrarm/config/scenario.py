"""Scenario files: TOML mapped onto frozen, validated dataclasses.

A scenario says everything one run needs: the arm, the plane, the initial
state, the reference, the controller and its loop, the integration, the
verdict's thresholds and how to animate. Its keys are declared once, in
:mod:`rrarm.config.scenario_format` and in the rows of the controller and
reference kinds (:mod:`rrarm.kinds.controllers`,
:mod:`rrarm.kinds.references`); this module reads through them, and
``rrarm run --help``, the manual's table and ``rrarm schema`` are generated
from the same rows. A key left out takes its declared default.

Any problem (a TOML syntax error, an unknown key, a wrong type, a missing
value, a non-physical parameter, a circle the arm cannot follow) raises
:class:`ScenarioError`, whose one-line message names the file, the key and
what is allowed. A study file adds ``[[variants]]``: each a ``name`` and any
tables, merged over the base key by key.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.arm import ARM_PARAMETERS, DEFAULT_COULOMB_VELOCITY, STANDARD_GRAVITY, RRArm
from ..model.planar import MAX_LINKS, MIN_LINKS, Link, PlanarArm, preset
from ..control.references import reference_workspace_problem
from ..sim.noise import MeasurementNoise
from ..sim.continuous import EVALUATIONS_PER_SECOND
from ..sim.limits import RunEstimate, estimate_run, run_size_problem
from ..sim.simulate import DEFAULT_PLANT_STEP, SimulationSettings
from ..model.uncertainty import with_payload, with_relative_errors
from .run_time import run_seconds
from .planar_scenario import PlanarScenario, parse_planar_scenario
from ..analysis.verdict import VerificationSettings
from .toml import ConfigError, Table, merged, read_toml
from ..kinds.keys import FieldError, Key
from ..model.environment import Environment
from ..kinds.controllers import CONTROLLERS, LOOP_KEYS, ControllerSettings
from ..kinds.walls import WALL_TYPE_KEY, WALLS
from ..kinds.registry import Kind, Registry
from ..kinds.references import REFERENCES
from .scenario_format import (
    LINK_KEYS,
    REQUIRED_LINK_KEYS,
    ANIMATION_KEYS,
    ARM_KEYS,
    INITIAL_KEYS,
    MODEL_KEYS,
    NOISE_KEYS,
    PAYLOAD_KEYS,
    PLANES,
    RELATIVE_ERROR_KEYS,
    SECTIONS,
    SIMULATION_KEYS,
    TOP_KEYS,
    VERIFICATION_KEYS,
    AnimationSettings,
)

__all__ = [
    "load_arm",
    "Scenario",
    "PlanarScenario",
    "AnimationSettings",
    "ScenarioError",
    "load_scenario",
    "load_scenarios",
    "parse_scenario",
    "source_file",
    "ControllerSettings",
    "scenario_estimate",
    "two_link_only",
    "load_two_link_scenario",
]


class ScenarioError(ConfigError):
    """A scenario that cannot be run; the message is one line naming the key."""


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
    environment : Environment or None
        The walls the tip may touch ([environment]); None: free space.
    document : dict or None
        The TOML document it was parsed from (a variant's merged over its base, with its name), which a run's
        folder keeps as ``scenario.toml``; None for a scenario built in Python. Not compared: two scenarios
        are equal when they run the same, however they were written.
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
    environment: Environment | None = None
    document: dict | None = dataclasses.field(default=None, compare=False, repr=False)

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


def _table(data, where: str, origin: str, keys=()) -> Table:
    table = Table(data, where, origin, ScenarioError)
    table.allowed = tuple(k.name for k in keys)
    return table


def _key_for(table: Table, keys, field: str | None) -> str | None:
    """The key of ``keys`` that set ``field`` (the one present, else the first declared), or None."""
    if field is None:
        return None
    candidates = [k.name for k in keys if k.target == field]
    present = [name for name in candidates if table.has(name)]
    return (present or candidates or [field])[0]


def _build(table: Table, factory, params: dict, keys=()):
    """Construct validated settings, turning their error into a ScenarioError naming the key that set the field."""
    try:
        return factory(**params)
    except FieldError as exc:
        table.fail(_key_for(table, keys, exc.field), exc.message)
    except (ValueError, TypeError) as exc:
        # A class of the model layer names the field as its message's first word ("m1 must be > 0 kg").
        first, _, rest = str(exc).partition(" ")
        key = _key_for(table, keys, first) if any(k.target == first for k in keys) else first
        table.fail(key if key in table.data or first in params else None, f"{key} {rest}" if rest else str(exc))


def _read_arm(table: Table):
    """[arm] as the plant: an RRArm (the two-link keys, a preset of two links or two [[arm.links]]) or a PlanarArm
    of 3 to 7 links (:mod:`rrarm.config.planar_scenario` reads the rest of its scenario), and its plane."""
    arm, plane = read_planar_arm(table)
    if isinstance(arm, RRArm) or arm.n > 2:
        return arm, plane
    if arm.joint_limits is not None:
        # RRArm has no limits and the two-link paths do not check them: simulating the arm without would drop a key.
        table.fail(
            "links",
            "limits_deg: joint limits are checked on arms of 3 or more links; a two-link arm's runs do not check "
            "them yet: drop limits_deg from [[arm.links]] to simulate",
        )
    return arm.two_link(), plane


def read_planar_arm(table: Table):
    """[arm] as written: an RRArm from the two-link keys, or a PlanarArm from ``preset`` or ``[[arm.links]]``.

    Parameters
    ----------
    table : Table
        The ``[arm]`` table.

    Returns
    -------
    arm : RRArm or PlanarArm
    plane : str

    Raises
    ------
    ScenarioError
        Naming the key: a two-link key beside ``links`` or ``preset``, a link list of the wrong length, a value
        out of range (``[arm.links[i]].mass``).
    """
    plane = table.read(ARM_KEYS[0]) if table.has("plane") else PLANES[0]
    params = table.read_keys(ARM_KEYS, skip=("plane", "preset", "links"))
    if "g" in params:
        if plane == "horizontal" and params["g"] != 0.0:
            table.fail("g", "gravity acts only in the vertical plane; set plane = 'vertical' or remove g")
    elif plane == "vertical":
        params["g"] = STANDARD_GRAVITY
    given = [k for k in ("preset", "links") if table.has(k)]
    if not given:
        table.finish()
        return _build(table, RRArm, params, ARM_KEYS), plane
    if len(given) == 2:
        table.fail("links", "give the arm as a preset or as [[arm.links]], not both")
    two_link = [k for k in params if k not in ("g", "coulomb_velocity")]
    if two_link:
        table.fail(two_link[0], f"the arm is given by {given[0]}: drop the two-link keys (l1 .. fc2) or {given[0]}")
    gravity, smoothing = params.get("g", 0.0), params.get("coulomb_velocity", DEFAULT_COULOMB_VELOCITY)
    if given[0] == "preset":
        name = table.read(next(k for k in ARM_KEYS if k.name == "preset"))
        table.finish()
        base = preset(name)
        return _build(table, PlanarArm, {"links": base.links, "g": gravity, "coulomb_velocity": smoothing}), plane
    entries = table.take("links")
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        table.fail("links", "must be [[arm.links]] tables, one per link, each with length, com, mass and inertia")
    if not MIN_LINKS <= len(entries) <= MAX_LINKS:
        table.fail("links", f"an arm has {MIN_LINKS} to {MAX_LINKS} links, got {len(entries)}")
    table.finish()
    links, limits = [], []
    for i, entry in enumerate(entries):
        link = Table(entry, f"arm.links[{i}]", table.origin, ScenarioError)
        link.allowed = tuple(k.name for k in LINK_KEYS)
        missing = [name for name in REQUIRED_LINK_KEYS if not link.has(name)]
        if missing:
            link.fail(None, f"missing value: a link needs {', '.join(missing)}")
        values = link.read_keys(LINK_KEYS)
        link.finish()
        limits.append(values.pop("limits", None))
        if (limits[-1] is None) != (limits[0] is None):  # an arm's joint limits are every joint's or none
            link.fail(
                "limits_deg" if limits[0] is None else None,
                "give limits_deg in every link or in none"
                + ("" if limits[0] is None else ": missing value: limits_deg, as [arm.links[0]] gives it"),
            )
        if limits[-1] is not None and not limits[-1][0] < limits[-1][1]:
            link.fail(
                "limits_deg",
                f"must be [low, high] with low < high deg, got {entry['limits_deg']}",
            )
        links.append(_build(link, Link, values, LINK_KEYS))
    joint_limits = None if limits[0] is None else tuple(limits)
    return PlanarArm(tuple(links), g=gravity, coulomb_velocity=smoothing, joint_limits=joint_limits), plane


#: The ways ``[initial]`` may give the start: the angles, or where the tip is (by inverse kinematics).
INITIAL_POSITIONS = ("q_deg", "q_rad", "tip", "on_reference")


def _read_initial(table: Table, arm: RRArm, reference) -> tuple[tuple, tuple, str]:
    """(q0, qd0, the key that gave q0): the angles as given, or by inverse kinematics of the arm from ``tip`` or
    from the reference's start ``on_reference``, on the ``elbow`` branch."""
    given = table.one_of(INITIAL_POSITIONS, required=True)
    params = table.read_keys(INITIAL_KEYS)
    qd = params.get("qd", (0.0, 0.0))
    if given in ("q_deg", "q_rad"):
        if table.has("elbow"):
            table.fail("elbow", f"is the branch of tip or on_reference; {given} gives the angles themselves")
        table.finish()
        return params["q"], qd, given
    if given == "on_reference":
        if not params["on_reference"]:
            table.fail("on_reference", "must be true where given (or give q_deg, q_rad or tip instead)")
        tip = np.asarray(reference(0.0)[0], dtype=float).reshape(2)
        where = "the reference's start"
    else:
        tip = np.asarray(params["tip"], dtype=float)
        where = "the tip"
    try:  # the inverse kinematics' own refusal of a point out of reach, told with the figures
        q = arm.inverse_kinematics(tip, elbow=params.get("elbow", "up"))
    except ValueError:
        inner, outer = arm.reach
        table.fail(
            given,
            f"{where} ({tip[0]:.4g}, {tip[1]:.4g}) m is {np.hypot(*tip):.4g} m from the base, outside the arm's "
            f"reach [{inner:.4g}, {outer:.4g}] m",
        )
    table.finish()
    return (float(q[0]), float(q[1])), qd, given


def _kind_of(table: Table, registry: Registry, type_key: Key) -> Kind:
    name = table.read(type_key) if table.has("type") else registry.default
    try:
        return registry[name]
    except ValueError as exc:
        table.fail("type", str(exc).removeprefix("type "))


def _refuse_foreign_keys(table: Table, registry: Registry, kind: Kind, shared=()):
    """A key another kind takes gets a message saying which kinds do; any other key is unknown."""
    own = {k.name for k in (*shared, *kind.keys)}
    for key in table.data:
        if key in own:
            continue
        takers = registry.kinds_with_key(key)
        if takers:
            doc = next(k for other in registry for k in other.keys if k.name == key).doc
            article = "an" if kind.name[0] in "aeiou" else "a"
            table.fail(
                key,
                f"{article} {kind.name} {registry.section} does not take {key} ({doc}, used by "
                f"{', '.join(takers)}); allowed keys: {', '.join(table.allowed)}",
            )


def _read_reference(table: Table, arm: RRArm):
    type_key = next(s for s in SECTIONS if s.name == "reference").keys[0]
    kind = _kind_of(table, REFERENCES, type_key)
    table.allowed = ("type", *kind.key_names)
    _refuse_foreign_keys(table, REFERENCES, kind, (type_key,))
    required = kind.file.required
    missing = [k for k in required if not table.has(k)]
    if missing:
        table.fail(
            None,
            f"missing value: {'an' if kind.name[0] in 'aeiou' else 'a'} {kind.name} needs "
            f"{', '.join(required)} {kind.file.required_hint}".rstrip(),
        )
    params = table.read_keys(kind.keys)
    convert = kind.file.convert
    if convert is not None:
        params = convert(params)
    table.finish()
    return _build(
        table,
        lambda **p: kind.builder.build(kind.file.settings(**p) if kind.file.settings is not dict else p, arm=arm),
        params,
        kind.keys,
    )


def _read_model(table: Table, nominal: RRArm):
    table.allowed = tuple(k.name for k in MODEL_KEYS)
    explicit = table.read_keys(MODEL_KEYS)
    errors = {}
    if table.has("relative_error"):
        sub = table.sub("relative_error")
        sub.allowed = ARM_PARAMETERS
        for key in ARM_PARAMETERS:
            if sub.has(key) and key in explicit:
                sub.fail(key, "is also given explicitly in [controller.model]; give one or the other")
        errors = sub.read_keys(RELATIVE_ERROR_KEYS)
        sub.finish()  # names the first unknown key
    table.finish()
    base = _build(table, lambda **kw: dataclasses.replace(nominal, **kw), explicit, MODEL_KEYS) if explicit else nominal
    try:
        return with_relative_errors(base, errors)
    except ValueError as exc:
        raise ScenarioError(f"{table.origin}: [{table.where}.relative_error]: {exc}") from None


def _read_controller(table: Table, nominal: RRArm):
    kind = _kind_of(table, CONTROLLERS, LOOP_KEYS[0])
    if table.has("redundancy"):
        table.fail(
            "redundancy",
            "an arm of 2 links has no spare joint (the tip task takes both): [controller.redundancy] is for arms of "
            "3 or more links ([[arm.links]] or preset); drop it",
        )
    table.allowed = (*(k.name for k in LOOP_KEYS), *kind.key_names)
    _refuse_foreign_keys(table, CONTROLLERS, kind, LOOP_KEYS)
    law = _build(table, kind.file.settings, table.read_keys(kind.keys), kind.keys)
    loop = table.read_keys(LOOP_KEYS, skip=("type",))
    model = _read_model(table.sub("model"), nominal) if table.has("model") else None
    table.finish()
    return _build(table, ControllerSettings, {"type": kind.name, "law": law, **loop, "model": model}, LOOP_KEYS)


def _read_noise(table: Table):
    params = table.read_keys(NOISE_KEYS)
    for field in ("q_std", "qd_std", "force_std"):
        if field in params and min(params[field]) < 0.0:
            name = _key_for(table, NOISE_KEYS, field)
            table.fail(name, f"must be >= 0, got {table.data[name]!r}")
    table.finish()
    return _build(table, MeasurementNoise, params, NOISE_KEYS)


def _read_payload(table: Table):
    params = table.read_keys(PAYLOAD_KEYS)
    mass = params.get("mass", 0.0)
    if mass < 0.0:
        table.fail("mass", f"must be >= 0 kg, got {mass!r}")
    table.finish()
    return mass, params.get("known", False)


def _read_walls(table: Table, arm: RRArm) -> Environment:
    """[environment] and its [[environment.walls]] tables, each through its wall kind's row."""
    table.allowed = ("walls",)
    entries = table.take("walls") if table.has("walls") else None
    if not isinstance(entries, list) or not entries or not all(isinstance(w, dict) for w in entries):
        table.fail("walls", "must be one or more [[environment.walls]] tables, each with point, normal and stiffness")
    table.finish()
    walls = []
    for i, entry in enumerate(entries):
        wall = Table(entry, f"environment.walls[{i}]", table.origin, ScenarioError)
        kind = _kind_of(wall, WALLS, WALL_TYPE_KEY)
        wall.allowed = ("type", *kind.key_names)
        _refuse_foreign_keys(wall, WALLS, kind, (WALL_TYPE_KEY,))
        missing = [k for k in kind.file.required if not wall.has(k)]
        if missing:
            wall.fail(None, f"missing value: a wall needs {', '.join(missing)} {kind.file.required_hint}")
        params = wall.read_keys(kind.keys)
        wall.finish()
        walls.append(_build(wall, lambda **p: kind.builder.build(p), params, kind.keys))
    environment = Environment(tuple(walls))
    problem = environment.problem(arm.l1 + arm.l2)
    if problem is not None:
        index, _, message = problem.partition(": ")
        raise ScenarioError(f"{table.origin}: [environment.{index}]: {message}")
    return environment


def _read_settings(table: Table, cls, keys):
    """Read a flat table of a settings dataclass through its declared keys."""
    params = table.read_keys(keys)
    table.finish()
    return _build(table, cls, params, keys)


_TOP_LEVEL = (*(k.name for k in TOP_KEYS), *(s.name for s in SECTIONS if "." not in s.name))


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
    top = _table(data, "", origin)
    top.allowed = _TOP_LEVEL
    name = top.read(TOP_KEYS[0]) if top.has("name") else default_name
    if not name or not all(ch.isalnum() or ch in "-_.+%" for ch in name) or name.startswith("."):
        top.fail("name", f"must be letters, digits, '-', '_', '.', '+' or '%', as it names a folder, got {name!r}")
    description = top.read(TOP_KEYS[1]) if top.has("description") else ""

    def section(key, keys=()):
        table = top.sub(key)
        table.allowed = tuple(k.name for k in keys)
        return table

    if "initial" not in data:
        top.fail(
            None,
            "missing value: [initial] with q_deg or q_rad (the initial joint angles), tip or on_reference is required",
        )
    arm, plane = _read_arm(section("arm", ARM_KEYS))
    if isinstance(arm, PlanarArm):
        helpers = {
            "kind_of": _kind_of,
            "refuse_foreign_keys": _refuse_foreign_keys,
            "build": _build,
            "read_settings": _read_settings,
            "read_reference": _read_reference,
        }
        return parse_planar_scenario(top, data, arm, plane, name=name, description=description, helpers=helpers)
    reference = _read_reference(section("reference"), arm)
    q0, qd0, initial_key = _read_initial(section("initial", INITIAL_KEYS), arm, reference)
    controller = _read_controller(section("controller"), arm)
    noise = _read_noise(section("noise", NOISE_KEYS)) if "noise" in data else None
    payload_mass, payload_known = _read_payload(section("payload", PAYLOAD_KEYS))
    simulation = _read_settings(section("simulation", SIMULATION_KEYS), SimulationSettings, SIMULATION_KEYS)
    verification = _read_settings(section("verification", VERIFICATION_KEYS), VerificationSettings, VERIFICATION_KEYS)
    animation = _read_settings(section("animation", ANIMATION_KEYS), AnimationSettings, ANIMATION_KEYS)
    environment = _read_walls(top.sub("environment"), arm) if "environment" in data else None
    top.finish()
    if environment is not None:
        _refuse_with_walls(origin, controller, simulation)
    premise = controller.kind.theory.premise
    problem = premise(controller.law, environment) if premise is not None else None
    if problem is not None:
        raise ScenarioError(f"{origin}: [controller].{problem[0]}: {problem[1]}")
    if noise is not None and controller.rate is None:
        raise ScenarioError(
            f"{origin}: [noise]: measurement noise needs sampled-data control; set [controller].rate (Hz)"
        )
    if noise is not None and any(noise.force_std) and environment is None:
        raise ScenarioError(
            f"{origin}: [noise].force_std: the force sensor reads the walls' force: the scenario has no "
            "[[environment.walls]]"
        )

    size = run_size_problem(_estimate(simulation, controller))
    if size is not None:
        too_fast = size[0] == "output_rate" and simulation.output_rate > SimulationSettings().output_rate
        raise ScenarioError(f"{origin}: [simulation].{'output_rate' if too_fast else 'duration'}: {size[1]}")
    threshold = simulation.singularity_threshold if controller.policy.stops else 0.0
    problem = reference_workspace_problem(arm, reference, simulation.duration, threshold)
    if problem is not None:
        raise ScenarioError(f"{origin}: [reference]: {problem}")
    det0 = abs(float(arm.jacobian_det(q0)))
    if det0 <= max(threshold, 1e-12):
        raise ScenarioError(
            f"{origin}: [initial].{initial_key}: the initial configuration is singular (|det J| = {det0:.3g} m^2 <= "
            f"{threshold:g}); move q2 away from 0 and 180 deg"
            + (
                ""
                if initial_key in ("q_deg", "q_rad")
                else " (a tip at the edge of the reach stretches or folds the arm)"
            )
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
        environment=environment,
        document=copy.deepcopy({**data, "name": name}),
    )


def _refuse_with_walls(origin: str, controller: ControllerSettings, simulation: SimulationSettings) -> None:
    """What a run with walls cannot do: fixed-step integration (contact events are located by the adaptive
    solvers, which integrate the plant between the ticks of sampled-data control too)."""
    if simulation.method == "RK4":
        raise ScenarioError(
            f"{origin}: [simulation].method: walls need an adaptive method (DOP853, RK45, ...), "
            "which locates each contact onset and loss; RK4 would step over them"
        )


def _estimate(simulation: SimulationSettings, controller: ControllerSettings) -> RunEstimate:
    adaptive = controller.rate is None and simulation.method != "RK4"
    return estimate_run(
        simulation.duration,
        simulation.output_rate,
        adaptive=adaptive,
        step=DEFAULT_PLANT_STEP,
        evaluations_per_second=EVALUATIONS_PER_SECOND,
    )


def scenario_estimate(scenario: Scenario) -> RunEstimate:
    """What one run of ``scenario`` will cost before it runs: samples, memory, integrator work, rough seconds.

    The integrator's work is taken at the exercise's rate of evaluations (a stiff law, such as sliding mode with
    a thin boundary layer, takes more); the seconds are :func:`rrarm.config.run_time.run_seconds`: this machine's
    own rate for runs like it, where it recorded any, else the project machine's for the controller kind.
    """
    return dataclasses.replace(_estimate(scenario.simulation, scenario.controller), seconds=run_seconds(scenario))


def _read_toml(path: Path) -> dict:
    return read_toml(path, ScenarioError)


#: How a variant's origin names it after its file (``load_scenarios``); :func:`source_file` reads it back.
_VARIANT_ORIGIN = "{path} [[variants]] {name!r}"


def source_file(origin: str | None) -> Path | None:
    """The file a scenario was read from, given its ``source`` (a variant's names the file first), or None.

    Parameters
    ----------
    origin : str or None
        A scenario's ``source``.

    Returns
    -------
    Path or None
        None where there is no such file (a scenario built in Python, a file since removed).
    """
    if origin is None:
        return None
    path = Path(origin.split(" [[variants]] ")[0])
    return path if path.is_file() else None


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
        document = merged(data, variant)
        document["name"] = name
        origin = _VARIANT_ORIGIN.format(path=path, name=name)
        scenarios.append(parse_scenario(document, origin=origin, default_name=name))
    return scenarios


def load_arm(path) -> tuple:
    """The arm of a scenario file alone: its ``[arm]``, read and checked as a scenario reads it.

    What ``rrarm export`` writes of an arm of 3 or more links, which no scenario runs yet (only the library does),
    so that a scenario reading it whole would refuse it (:func:`read_planar_arm`).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    arm : RRArm or PlanarArm
    plane : str
    name : str
        The file's ``name``, else its stem.
    has_walls : bool
        Whether the file has ``[environment]``.

    Raises
    ------
    ScenarioError
        A wrong ``[arm]``, naming the key.
    """
    path = Path(path)
    data = _read_toml(path)
    if "variants" in data:
        raise ScenarioError(f"{path}: variants: this file has [[variants]]; export one scenario file")
    top = Table(data, "", str(path), ScenarioError)
    arm_table = top.sub("arm")
    arm_table.allowed = tuple(k.name for k in ARM_KEYS)
    arm, plane = read_planar_arm(arm_table)
    name = data.get("name", path.stem)
    return arm, plane, name if isinstance(name, str) and name else path.stem, "environment" in data


def load_scenario(path) -> Scenario | PlanarScenario:
    """Read and validate a scenario TOML file without variants.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Scenario or PlanarScenario
        Its name defaults to the file's stem; a PlanarScenario for an arm of 3 to 7 links.

    Raises
    ------
    ScenarioError
        If the file is missing, unreadable, not TOML, has variants (use
        :func:`rrarm.config.scenario.load_scenarios`) or is not a valid scenario.
    """
    path = Path(path)
    data = _read_toml(path)
    if "variants" in data:
        raise ScenarioError(f"{path}: variants: this file has [[variants]]; run it with `rrarm compare {path}`")
    return parse_scenario(data, origin=str(path), default_name=path.stem)


def two_link_only(scenario, what: str) -> Scenario:
    """``scenario`` itself if its arm has two links, else :class:`ScenarioError` naming ``[arm]`` and ``what``.

    Parameters
    ----------
    scenario : Scenario or PlanarScenario
    what : str
        The command or function that runs two-link arms only ("rrarm sweep").

    Returns
    -------
    Scenario
    """
    if isinstance(scenario, PlanarScenario):
        key = "links" if "links" in (scenario.document or {}).get("arm", {}) else "preset"
        raise ScenarioError(
            f"{scenario.source or scenario.name}: [arm].{key}: {what} runs arms of two links; this arm of "
            f"{scenario.arm.n} links runs with `rrarm run` (rrarm.run_scenario)"
        )
    return scenario


def load_two_link_scenario(path, what: str) -> Scenario:
    """:func:`load_scenario` of a file whose arm must have two links (:func:`two_link_only`).

    Parameters
    ----------
    path : str or Path
    what : str
        The command or function that runs two-link arms only.

    Returns
    -------
    Scenario
    """
    return two_link_only(load_scenario(path), what)
