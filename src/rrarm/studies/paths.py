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

from ..model.arm import FRICTION_PARAMETERS
from ..kinds.controllers import CONTROLLERS
from ..kinds.walls import WALLS
from ..kinds.registry import BATCH_COMMAND, EXPLORER_COMMAND, RUN_COMMAND
from ..kinds.references import REFERENCES, reference_kind
from ..config.scenario import Scenario, ScenarioError

__all__ = [
    "Feature",
    "ExecutionPath",
    "FEATURES",
    "LOOP_FEATURES",
    "RUN",
    "BATCH",
    "EXPLORER",
    "PATHS",
    "scenario_features",
    "require_path",
    "path_table_markdown",
]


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


def _kind_features(registry, key: str | None = None) -> tuple:
    return tuple(
        Feature(
            f"{registry.section}:{kind.name}",
            key or f"[{registry.section}].type",
            kind.noun or f"the {kind.title} {registry.section}",
        )
        for kind in registry
    )


#: What a scenario's loop can ask for beside its kinds.
LOOP_FEATURES = (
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
)

#: Every feature, by name: one per controller and reference kind (from their rows), then the loop's.
FEATURES = {
    f.name: f
    for f in (
        *_kind_features(CONTROLLERS),
        *_kind_features(REFERENCES),
        *_kind_features(WALLS, "[[environment.walls]]"),
        *LOOP_FEATURES,
    )
}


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
    used = {f"controller:{c.type}", f"reference:{reference_kind(scenario.reference).name}"}
    used |= c.kind.implied_features(c.law)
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
    if scenario.environment is not None:
        used |= {f"environment.walls:{wall.law}" for wall in scenario.environment.walls}
    unknown = used - set(FEATURES)
    if unknown:  # a kind's row names a feature no path declares: a programming error, never a silent drop
        raise ValueError(f"unknown feature {sorted(unknown)[0]!r}: declare it in rrarm.studies.paths.LOOP_FEATURES")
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


def _runs(command: str, loop: set) -> frozenset:
    """The features a path runs: the kinds whose rows name its command, and the loop features it declares."""
    kinds = {
        f"{r.section}:{kind.name}"
        for r in (CONTROLLERS, REFERENCES, WALLS)
        for kind in r
        if command in kind.backends.paths
    }
    return frozenset(kinds | loop)


_LOOP = {f.name for f in LOOP_FEATURES}
_CORE_LOOP = {
    "per_axis_gains",
    "initial_rates",
    "sampled_control",
    "torque_limit",
    "model_mismatch",
    "payload",
    "singularity:damped",
    "singularity:damped_constant",
}

#: The reference path: every feature, continuous control by an adaptive solver, sampled control by fixed-step RK4.
RUN = ExecutionPath(
    "a single run",
    RUN_COMMAND,
    _runs(RUN_COMMAND, _LOOP),
    "solve_ivp (DOP853 by default) or, with a controller rate, RK4 restarted at every tick",
)
#: The compiled batch behind sweeps: the kinds whose rows name it, fixed-step RK4.
BATCH = ExecutionPath(
    "the compiled batch",
    BATCH_COMMAND,
    _runs(BATCH_COMMAND, _CORE_LOOP | {"noise", "friction"}),
    "fixed-step RK4 at the sweep's step, the controller at every stage or held at the ticks, each contact onset and "
    "loss located inside its step",
)
#: The explorer page: the same loop in the browser's JavaScript, fixed-step RK4 at 1 ms; no noise, one gain per axis.
EXPLORER = ExecutionPath(
    "the explorer page",
    EXPLORER_COMMAND,
    _runs(EXPLORER_COMMAND, _CORE_LOOP - {"per_axis_gains"}),
    "fixed-step RK4 at 1 ms restarted at every sample and tick, in JavaScript",
)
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


def path_table_markdown() -> str:
    """The manual's table of which path runs which feature, generated from the kinds' rows and :data:`PATHS`."""
    paths = list(PATHS.values())
    lines = [
        "| feature (scenario key) | " + " | ".join(f"`{p.command}`" for p in paths) + " |",
        "|---|" + "---|" * len(paths),
    ]
    for feature in FEATURES.values():
        cells = ["runs" if feature.name in p.runs else "refused" for p in paths]
        lines.append(f"| {feature.description} (`{feature.key}`) | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
