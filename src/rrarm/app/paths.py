"""Which execution path runs which scenario feature: each path runs a feature exactly, or refuses it.

A scenario runs along three paths: a single run (``rrarm run``, ``compare``,
``demo``: :func:`rrarm.run_scenario`, the reference), the compiled batch
(``rrarm sweep``: :func:`rrarm.simulate_batch`), and the browser
(``rrarm explore``: the page's JavaScript). Each declares here the features
it runs; a scenario that names a feature its path does not run is refused
before anything runs, with one line naming the key and the command that
runs it, never run without it. ``tests/test_conformance.py`` runs every
feature a path claims and compares it with the reference path.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..control.excitation import FourierExcitation
from ..control.references import Circle, Ellipse, FixedPoint, Lemniscate, Segment
from ..model.arm import FRICTION_PARAMETERS
from .scenario import Scenario, ScenarioError

__all__ = ["Feature", "ExecutionPath", "FEATURES", "RUN", "BATCH", "EXPLORER", "PATHS", "scenario_features",
           "require_path"]  # fmt: skip


@dataclass(frozen=True)
class Feature:
    """One thing a scenario can ask for.

    Attributes
    ----------
    name : str
        Short id, e.g. "noise".
    key : str
        The scenario key that asks for it, as messages name it.
    description : str
        What it is, in a few words.
    """

    name: str
    key: str
    description: str


#: Every feature, by name.
FEATURES = {f.name: f for f in (
    Feature("controller:operational_space", "[controller].type", "the operational-space controller"),
    Feature("controller:joint_computed_torque", "[controller].type", "the joint computed-torque controller"),
    Feature("controller:operational_pd", "[controller].type", "the Jacobian-transpose PD controller"),
    Feature("controller:joint_pd", "[controller].type", "the joint PD controller"),
    Feature("controller:adaptive_operational", "[controller].type", "the operational-space adaptive controller"),
    Feature("controller:adaptive_joint", "[controller].type", "the joint-space adaptive controller"),
    Feature("reference:circle", "[reference].type", "a circle reference"),
    Feature("reference:point", "[reference].type", "a fixed-point reference"),
    Feature("reference:segment", "[reference].type", "a segment reference"),
    Feature("reference:ellipse", "[reference].type", "an ellipse reference"),
    Feature("reference:lemniscate", "[reference].type", "a lemniscate reference"),
    Feature("reference:excitation", "[reference].type", "an excitation trajectory"),
    Feature("per_axis_gains", "[controller] wn/zeta or kp/kd", "different gains per axis"),
    Feature("initial_rates", "[initial].qd_deg_s", "a moving initial state"),
    Feature("sampled_control", "[controller].rate", "sampled-data control"),
    Feature("torque_limit", "[controller].torque_limit", "torque limits"),
    Feature("model_mismatch", "[controller.model]", "a controller model other than the plant"),
    Feature("payload", "[payload]", "a payload"),
    Feature("noise", "[noise]", "measurement noise"),
    Feature("singularity:damped", "[controller].singularity_policy", "the damped singularity policy"),
    Feature("singularity:damped_constant", "[controller].singularity_policy", "constant damping"),
    Feature("friction", "[arm].fv1", "joint friction"),
)}  # fmt: skip

_REFERENCE_TYPES = {Circle: "circle", FixedPoint: "point", Segment: "segment", Ellipse: "ellipse",
                    Lemniscate: "lemniscate", FourierExcitation: "excitation"}  # fmt: skip


@dataclass(frozen=True)
class ExecutionPath:
    """A way of running a scenario and the features it runs exactly.

    Attributes
    ----------
    name : str
        What the path is, e.g. "the compiled batch".
    command : str
        The command that takes it.
    runs : frozenset of str
        Names of the features in :data:`FEATURES` it runs.
    integration : str
        How it integrates the loop, as the conformance tolerances assume.
    """

    name: str
    command: str
    runs: frozenset
    integration: str


def scenario_features(scenario: Scenario) -> list[Feature]:
    """The features a scenario uses, in the order of :data:`FEATURES`.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    list of Feature
    """
    c = scenario.controller
    used = {f"controller:{c.type}", f"reference:{_REFERENCE_TYPES[type(scenario.reference)]}"}
    if c.kp is not None and (c.kp[0] != c.kp[1] or c.kd[0] != c.kd[1]):
        used.add("per_axis_gains")
    if any(v != 0.0 for v in scenario.qd0):
        used.add("initial_rates")
    if c.rate is not None:
        used.add("sampled_control")
    if c.torque_limit is not None:
        used.add("torque_limit")
    if c.model is not None:
        used.add("model_mismatch")
    if scenario.payload_mass > 0.0:
        used.add("payload")
    if scenario.noise is not None:
        used.add("noise")
    if not c.policy.stops:
        used.add(f"singularity:{c.singularity_policy}")
    found = [f for name, f in FEATURES.items() if name in used]
    friction_key = _friction_key(scenario)
    if friction_key is not None:
        found.append(dataclasses.replace(FEATURES["friction"], key=friction_key))
    return found


def _friction_key(scenario: Scenario) -> str | None:
    """The first friction key the scenario sets, "[arm].fc1" or "[controller.model].fv2"; None without friction."""
    for table, arm in (("[arm]", scenario.plant), ("[controller.model]", scenario.arm_hat)):
        if arm.has_friction:
            return f"{table}.{next(k for k in FRICTION_PARAMETERS if getattr(arm, k) != 0.0)}"
    return None


_EVERYTHING = frozenset(FEATURES)
_CORE = frozenset({"controller:operational_space", "reference:circle", "reference:point", "per_axis_gains",
                   "initial_rates", "sampled_control", "torque_limit", "model_mismatch", "payload",
                   "singularity:damped", "singularity:damped_constant"})  # fmt: skip

#: The reference path: every feature, continuous control by an adaptive solver, sampled control by fixed-step RK4.
RUN = ExecutionPath("a single run", "rrarm run", _EVERYTHING,
                    "solve_ivp (DOP853 by default) or, with a controller rate, RK4 restarted at every tick")
#: The compiled batch behind sweeps: the operational-space loop, fixed-step RK4.
BATCH = ExecutionPath("the compiled batch", "rrarm sweep", _CORE | {"noise"},
                      "fixed-step RK4 at the sweep's step, the controller at every stage or held at the ticks")
#: The explorer page: the same loop in the browser's JavaScript, fixed-step RK4 at 1 ms; no noise, one gain per axis.
EXPLORER = ExecutionPath("the explorer page", "rrarm explore", _CORE - {"per_axis_gains"},
                         "fixed-step RK4 at 1 ms restarted at every sample and tick, in JavaScript")
#: Every path, by command.
PATHS = {p.command: p for p in (RUN, BATCH, EXPLORER)}


def require_path(scenario: Scenario, path: ExecutionPath) -> None:
    """Refuse, in one line naming the key, a scenario that uses a feature ``path`` does not run.

    Parameters
    ----------
    scenario : Scenario
    path : ExecutionPath

    Raises
    ------
    ScenarioError
        "<file>: <key>: <feature> is not run by <command> (<path>); run it with `rrarm run <file>`".
    """
    for feature in scenario_features(scenario):
        if feature.name not in path.runs:
            origin = scenario.source or scenario.name
            raise ScenarioError(
                f"{origin}: {feature.key}: {feature.description} is not run by `{path.command}` ({path.name}); "
                f"run this scenario with `rrarm run {origin}`"
            )

