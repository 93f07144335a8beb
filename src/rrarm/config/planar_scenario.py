"""Scenario files of a planar arm of 3 to 7 links: what ``rrarm run`` runs of ``[[arm.links]]`` or a preset.

The file is the two-link arm's format (:mod:`rrarm.config.scenario`) read with the arm's n joints: ``[initial]``
gives n angles, ``[controller]`` a kind whose row has an n-link form
(:attr:`rrarm.kinds.registry.Builder.planar`), with ``[controller.redundancy]`` for the spare joints
(:mod:`rrarm.kinds.redundancy`). The run is :func:`rrarm.simulate_planar`'s (RK4 at 1 ms, the controller at
every stage) and its verdict :func:`rrarm.verify_planar`'s. What that path does not model (sampled-data control,
torque limits, noise, a payload, walls, an integrator other than RK4)
is refused naming the key, before anything runs: never dropped. The controller's model may differ from the plant
by its links' relative errors (``[controller.model.relative_error]``: com, mass, inertia, fv, fc).
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..analysis.verdict import VerificationSettings
from ..kinds.controllers import CONTROLLERS, LOOP_KEYS, ControllerSettings
from ..kinds.keys import FieldError
from ..kinds.redundancy import REDUNDANCY_KEYS, RedundancySettings
from ..control.references import FixedPoint
from ..kinds.references import REFERENCES
from ..model.planar import PlanarArm
from ..model.uncertainty import LINK_ERROR_PARAMETERS, with_link_errors
from ..sim.planar_run import MAX_PLANAR_STEPS, planar_run_seconds
from ..sim.limits import duration_text
from ..sim.simulate import DEFAULT_PLANT_STEP, SimulationSettings
from .scenario_format import (
    ANIMATION_KEYS,
    INITIAL_KEYS,
    LINK_RELATIVE_ERROR_KEYS,
    SIMULATION_KEYS,
    VERIFICATION_KEYS,
    AnimationSettings,
)
from .toml import Table

__all__ = ["PlanarScenario", "parse_planar_scenario", "PLANAR_STEP", "TWO_LINK_SECTIONS"]

#: The RK4 step of an n-link run [s] (the two-link arm's fixed step).
PLANAR_STEP = DEFAULT_PLANT_STEP
#: The tables an n-link run has no model of yet, each with what it would add.
TWO_LINK_SECTIONS = {
    "noise": "measurement noise (it needs sampled-data control)",
    "payload": "a payload at the tip",
    "environment": "walls (contact and the interaction laws)",
}
#: [simulation]'s keys of the adaptive integrator and of the output grid, which an n-link run does not have.
_TWO_LINK_SIMULATION = ("output_rate", "rtol", "atol")
_RUNS_ON_N_LINKS = tuple(k.name for k in CONTROLLERS if k.builder.planar is not None)
_REDUNDANCY_FIELDS = {f.name for f in dataclasses.fields(RedundancySettings)}


@dataclass(frozen=True)
class PlanarScenario:
    """One run of a planar arm of 3 to 7 links, fully specified.

    Attributes
    ----------
    name : str
        Short name; the output folder's name.
    arm : rrarm.PlanarArm
        The plant, which is also the controller's model.
    plane : str
        "horizontal" or "vertical".
    q0, qd0 : tuple of float, shape (n,)
        Initial joint angles [rad] and rates [rad/s].
    reference : callable
        The tip's reference, ``reference(t) -> (p_d, p_d', p_d'')``.
    controller : ControllerSettings
        The kind and its law's settings (no rate or torque limit: refused on n links).
    redundancy : RedundancySettings
        ``[controller.redundancy]``.
    model : rrarm.PlanarArm or None
        The controller's model of the arm, ``[controller.model.relative_error]`` of its links; None: the plant.
    simulation : SimulationSettings
        The run's ``duration`` and ``singularity_threshold`` (sqrt(det J J^T) [m^2]); RK4 at ``PLANAR_STEP`` (1 ms).
    verification : VerificationSettings
    animation : AnimationSettings
    description : str
    source : str or None
        The file it was read from.
    document : dict or None
        The TOML document it was parsed from, kept as the folder's ``scenario.toml``; not compared.
    """

    name: str
    arm: PlanarArm
    plane: str
    q0: tuple
    qd0: tuple
    reference: object
    controller: ControllerSettings
    redundancy: RedundancySettings = RedundancySettings()
    model: PlanarArm | None = None
    simulation: SimulationSettings = SimulationSettings()
    verification: VerificationSettings = VerificationSettings()
    animation: AnimationSettings = AnimationSettings()
    description: str = ""
    source: str | None = None
    document: dict | None = dataclasses.field(default=None, compare=False, repr=False)

    @property
    def step(self) -> float:
        """The RK4 step [s]."""
        return PLANAR_STEP

    @property
    def plant(self) -> PlanarArm:
        """The simulated arm."""
        return self.arm

    @property
    def arm_hat(self) -> PlanarArm:
        """The controller's model: ``model``, else the plant."""
        return self.arm if self.model is None else self.model

    @property
    def singularity_threshold(self) -> float:
        """sqrt(det J J^T) [m^2] at which the run stops."""
        return self.simulation.singularity_threshold

    def build_controller(self):
        """The n-link law the scenario describes (a joint-space law's inverse kinematics computed here).

        Returns
        -------
        callable
            ``controller(t, q, qd) -> tau`` on the arm's n joints [N m].
        """
        form = self.controller.kind.builder.planar
        return form.build(
            self.controller.law,
            self.redundancy,
            arm_hat=self.arm_hat,
            reference=self.reference,
            q0=np.asarray(self.q0),
            duration=self.simulation.duration,
            step=self.step,
        )


def _refuse_two_link_only(top: Table, arm: PlanarArm) -> None:
    for name, what in TWO_LINK_SECTIONS.items():
        if top.has(name):
            raise top.error(
                f"{top.origin}: [{name}]: {what} is simulated on two-link arms only; remove [{name}] to run this arm "
                f"of {arm.n} links"
            )


def _read_initial(table: Table, arm: PlanarArm):
    """(q0, qd0) of n joints: the angles as given ([initial].tip and on_reference are the two-link arm's)."""
    table.joints = arm.n
    for key in ("tip", "on_reference", "elbow"):
        if table.has(key):
            table.fail(
                key,
                f"an arm of {arm.n} links reaches a point in a continuum of postures (it is redundant): give its "
                f"{arm.n} angles as q_deg or q_rad",
            )
    table.one_of(("q_deg", "q_rad"), required=True)
    params = table.read_keys(INITIAL_KEYS)
    table.finish()
    q0 = tuple(float(v) for v in params["q"])
    qd0 = tuple(float(v) for v in params.get("qd", (0.0,) * arm.n))
    return q0, qd0, "q_deg" if table.has("q_deg") else "q_rad"


def _fail_on(table: Table, redundancy: Table, kind, exc: Exception) -> None:
    """Raise the error of ``kind``'s check on the key that set its field, in [controller] or [controller.redundancy]."""
    if isinstance(exc, FieldError):
        field, message = exc.field, exc.message
    else:
        first, _, rest = str(exc).partition(" ")
        field, message = first.rstrip(":"), rest
    keys = REDUNDANCY_KEYS if field in _REDUNDANCY_FIELDS else kind.keys
    where = redundancy if field in _REDUNDANCY_FIELDS else table
    candidates = [k.name for k in keys if k.target == field]
    present = [name for name in candidates if where.has(name)]
    key = (present or candidates or [None])[0]
    where.fail(key, message if key is not None else str(exc))


def _read_controller(table: Table, arm: PlanarArm, reference, kind_of, refuse_foreign_keys, build):
    kind = kind_of(table, CONTROLLERS, LOOP_KEYS[0])
    form = kind.builder.planar
    if form is None:
        table.fail(
            "type",
            f"{kind.noun or kind.name} runs on two-link arms only; on an arm of {arm.n} links the kinds are "
            f"{', '.join(_RUNS_ON_N_LINKS)}",
        )
    for key, what in (("rate", "sampled-data control"), ("torque_limit", "torque saturation")):
        if table.has(key):
            table.fail(key, f"{what} is simulated on two-link arms only; remove {key} to run this arm of {arm.n} links")
    table.allowed = ("type", *kind.key_names, "redundancy", "model")
    refuse_foreign_keys(table, CONTROLLERS, kind, LOOP_KEYS)
    law = build(table, kind.file.settings, table.read_keys(kind.keys), kind.keys)
    redundancy = table.sub("redundancy")
    redundancy.allowed = tuple(k.name for k in REDUNDANCY_KEYS)
    redundancy.joints = arm.n
    params = redundancy.read_keys(REDUNDANCY_KEYS)
    redundancy.finish()
    model = _read_model(table.sub("model"), arm) if "model" in table.data else None
    table.finish()
    settings = build(redundancy, RedundancySettings, params, REDUNDANCY_KEYS)
    if form.fixed_target and not isinstance(reference, FixedPoint):
        raise table.error(
            f"{table.origin}: [reference].type: {kind.noun or kind.name} regulates an arm of {arm.n} links to a fixed "
            "posture (the one the inverse kinematics reaches the point in): give a point reference"
        )
    try:
        form.check(law, settings, arm_hat=arm if model is None else model, reference=reference)
    except (FieldError, ValueError) as exc:
        _fail_on(table, redundancy, kind, exc)
    return ControllerSettings(type=kind.name, law=law), settings, model


def _read_model(table: Table, arm: PlanarArm) -> PlanarArm:
    """[controller.model] of an n-link arm: its links' relative errors ([controller.model.relative_error])."""
    table.allowed = ("relative_error",)
    for key in table.data:
        if key != "relative_error":
            table.fail(
                key,
                f"an arm of {arm.n} links takes its model as [controller.model.relative_error] of its links' "
                f"{', '.join(LINK_ERROR_PARAMETERS)} (explicit values are the two-link arm's keys)",
            )
    errors_table = table.sub("relative_error")
    errors_table.allowed = LINK_ERROR_PARAMETERS
    errors_table.joints = arm.n
    errors = errors_table.read_keys(LINK_RELATIVE_ERROR_KEYS)
    errors_table.finish()
    table.finish()
    for name, values in errors.items():
        for j, (link, error) in enumerate(zip(arm.links, values)):
            if getattr(link, name) == 0.0 and error != 0.0:  # a silent no-op would read as a robustness result
                errors_table.fail(
                    name,
                    f"link {j + 1}'s {name} is 0, so a relative error of it is 0 too; give the link a {name} in "
                    "[[arm.links]], or an error of 0 for that link",
                )
    try:
        return with_link_errors(arm, errors)
    except ValueError as exc:  # names the parameter first: "com must lie on the link, ..."
        first, _, rest = str(exc).partition(" ")
        name = first.rstrip(":")
        errors_table.fail(name if name in errors else None, rest if name in errors else str(exc))


def _read_simulation(table: Table, read_settings, links: int) -> SimulationSettings:
    for key in _TWO_LINK_SIMULATION:
        if table.has(key):
            table.fail(
                key,
                "is the two-link arm's adaptive integrator or output grid; an arm of 3 or more links is integrated "
                f"by RK4 at {PLANAR_STEP * 1e3:g} ms and sampled at every step: remove {key}",
            )
    if table.has("method") and table.data["method"] != "RK4":
        table.fail(
            "method",
            f"an arm of 3 or more links is integrated by RK4 at {PLANAR_STEP * 1e3:g} ms: give 'RK4' or remove method",
        )
    settings = read_settings(table, SimulationSettings, SIMULATION_KEYS)
    steps = round(settings.duration / PLANAR_STEP)
    if steps > MAX_PLANAR_STEPS:
        table.fail(
            "duration",
            f"{settings.duration:g} s is {steps:,} RK4 steps of {PLANAR_STEP:g} s, more than {MAX_PLANAR_STEPS:,} "
            f"(about {duration_text(planar_run_seconds(settings.duration, PLANAR_STEP, links))} here): shorten duration",
        )
    return settings


def _workspace_problem(arm: PlanarArm, reference, duration: float) -> str | None:
    """Why the tip cannot follow ``reference`` over [0, duration], by its distance from the base, or None."""
    t = np.linspace(0.0, duration, 4001)
    p = np.asarray(reference(t)[0], dtype=float).reshape(-1, 2)
    if not np.all(np.isfinite(p)):
        return "reference gives a non-finite position"
    lengths = [link.length for link in arm.links]
    outer, inner = sum(lengths), max(0.0, 2.0 * max(lengths) - sum(lengths))
    d = np.hypot(p[:, 0], p[:, 1])
    outside = (d <= inner) | (d >= outer)
    if np.any(outside):
        k = int(np.flatnonzero(outside)[0])
        return (
            f"reference leaves the reachable workspace at t = {t[k]:.2f} s, p = ({p[k, 0]:.2f}, {p[k, 1]:.2f}) m, "
            f"{d[k]:.2f} m from the base; the arm of {arm.n} links reaches ({inner:.2f}, {outer:.2f}) m"
        )
    return None


def parse_planar_scenario(top: Table, data: dict, arm: PlanarArm, plane: str, *, name: str, description: str, helpers):
    """The rest of a scenario whose ``[arm]`` has 3 to 7 links, read with its n joints.

    Parameters
    ----------
    top : Table
        The document's top level (its ``[arm]`` already read).
    data : dict
        The TOML document.
    arm : rrarm.PlanarArm
    plane : str
    name, description : str
        The top level's ``name`` and ``description``.
    helpers : mapping
        The two-link reader's table readers, shared: ``kind_of``, ``refuse_foreign_keys``, ``build``,
        ``read_settings``, ``read_reference``.

    Returns
    -------
    PlanarScenario

    Raises
    ------
    ScenarioError
        One line naming the key: a value that is wrong, or a key or table this path does not run.
    """
    _refuse_two_link_only(top, arm)

    def section(key, keys=()):
        table = top.sub(key)
        table.allowed = tuple(k.name for k in keys)
        return table

    reference_table = section("reference")
    kind_name = reference_table.data.get("type", REFERENCES.default)  # a wrong one is read_reference's to refuse
    kind = REFERENCES[kind_name] if kind_name in REFERENCES else None
    if kind is not None and not kind.theory.tracking:
        reference_table.fail(
            "type",
            f"{kind.noun or kind.name} is the two-link arm's identification data; an arm of {arm.n} links follows a "
            f"tip path: {', '.join(k.name for k in REFERENCES if k.theory.tracking)}",
        )
    reference = helpers["read_reference"](reference_table, arm)
    q0, qd0, initial_key = _read_initial(section("initial", INITIAL_KEYS), arm)
    controller, redundancy, model = _read_controller(
        section("controller"), arm, reference, helpers["kind_of"], helpers["refuse_foreign_keys"], helpers["build"]
    )
    simulation = _read_simulation(section("simulation", SIMULATION_KEYS), helpers["read_settings"], arm.n)
    verification = helpers["read_settings"](
        section("verification", VERIFICATION_KEYS), VerificationSettings, VERIFICATION_KEYS
    )
    animation_table = section("animation", ANIMATION_KEYS)
    if animation_table.data.get("ellipses") is True:
        animation_table.fail("ellipses", "the manipulability ellipses are drawn on two-link arms only; remove ellipses")
    animation = helpers["read_settings"](animation_table, AnimationSettings, ANIMATION_KEYS)
    top.finish()
    problem = _workspace_problem(arm, reference, simulation.duration)
    if problem is not None:
        raise top.error(f"{top.origin}: [reference]: {problem}")
    if arm.joint_limits is not None:
        for j, (angle, (low, high)) in enumerate(zip(q0, arm.joint_limits)):
            if not low <= angle <= high:
                section("initial").fail(
                    initial_key,
                    f"joint {j + 1} starts at {math.degrees(angle):.4g} deg, outside its limits "
                    f"[{math.degrees(low):.4g}, {math.degrees(high):.4g}] deg (limits_deg of [[arm.links]] "
                    f"number {j + 1}): start inside them",
                )
    manipulability = float(arm.manipulability(np.asarray(q0)))
    threshold = simulation.singularity_threshold
    if manipulability <= max(threshold, 1e-12):
        section("initial").fail(
            initial_key,
            f"the initial configuration is singular (sqrt(det J J^T) = {manipulability:.3g} m^2 <= {threshold:g}); "
            "bend a joint away from 0 and 180 deg",
        )
    return PlanarScenario(
        name=name,
        arm=arm,
        plane=plane,
        q0=q0,
        qd0=qd0,
        reference=reference,
        controller=controller,
        redundancy=redundancy,
        model=model,
        simulation=simulation,
        verification=verification,
        animation=animation,
        description=description,
        source=top.origin,
        document=copy.deepcopy({**data, "name": name}),
    )
