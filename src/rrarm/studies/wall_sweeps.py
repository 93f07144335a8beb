"""What a sweep of a base with walls checks before it runs and records of each run.

A base with ``[[environment.walls]]`` sweeps on the compiled batch's loop with walls
(:mod:`rrarm.compiled.contact_loop`, each contact onset and loss located inside its step), each run judged as
``rrarm run`` judges its point. Before any run, every point's scenario is checked as its kind reads it
(:func:`check_points`: a force loop beyond its Routh-Hurwitz limit is refused unless the file allows it), and
a wall key applies to a base with one wall (:func:`wall_problem`). Per run the table holds, beside the verdict
and each check's measured value (``check_<name>``), what :func:`contact_metrics` records: the contact's peak and
final normal force, the losses of contact late in the run, a force law's measured decay, and what the law's
gains make of the wall (``design_<name>``: a force loop's Routh-Hurwitz ratio, say), so a map of the force
loop's gains against the wall's stiffness can be drawn beside its closed-form boundary.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..analysis.interaction import force_error_growth_rate, late_contact_losses
from .points import scenario_at
from ..kinds.keys import FieldError
from ..config.scenario import Scenario, ScenarioError
from ..config.sweep_format import WALL_VARIATION_KEYS

__all__ = ["wall_problem", "premise_problem", "check_points", "contact_metrics"]


def wall_problem(base: Scenario, key: str, value: float) -> str | None:
    """Why ``key`` = ``value`` cannot vary ``base``'s wall (no wall, several, or a value the wall refuses)."""
    if base.environment is None:
        return "the base has no [[environment.walls]]: wall_* keys vary a base's wall"
    if len(base.environment.walls) != 1:
        return f"the base has {len(base.environment.walls)} walls: wall_* keys vary a base with one wall"
    field = WALL_VARIATION_KEYS[key][2]
    try:
        dataclasses.replace(base.environment.walls[0], **{field: float(value)})
    except ValueError as exc:
        return f"{value!r}: {exc}"
    return None


def premise_problem(scenario: Scenario) -> tuple[str, str] | None:
    """The kind's premise on the varied scenario (a force loop beyond its Routh-Hurwitz limit), as (key, message)."""
    premise = scenario.controller.kind.theory.premise
    return premise(scenario.controller.law, scenario.environment) if premise is not None else None


def _scalars(prefix: str, mapping: dict) -> dict:
    """The numeric entries of a JSON-ready dict, flat, prefixed (nested dicts and lists left out)."""
    return {
        f"{prefix}{k}": float(v) for k, v in mapping.items() if isinstance(v, (int, float)) and not isinstance(v, bool)
    }


def contact_metrics(scenario: Scenario, result, controller) -> dict:
    """What a sweep of a base with walls records of a run beside its verdict, the same on both sweep paths.

    Parameters
    ----------
    scenario : Scenario
        The run's (a point of the sweep).
    result : SimulationResult
        Its record, with the contact log (``rrarm run``'s, or a batch run read back).
    controller : object
        Its control law.

    Returns
    -------
    dict
        ``peak_normal_force_n``, ``final_normal_force_n`` [N], ``peak_torque_n_m``, ``late_contact_losses``
        (losses in the run's second half: a limit cycle), a force law's ``force_error_growth_rate_1_s``
        (:func:`rrarm.analysis.interaction.force_error_growth_rate`), ``design_<name>`` of the law on the wall.
    """
    log = result.contact
    metrics = {
        "peak_normal_force_n": float(np.max(np.sum(log.normal_force, axis=1))),
        "final_normal_force_n": float(np.sum(log.normal_force[-1])),
        "peak_torque_n_m": float(np.max(np.abs(result.tau))),
    }
    if getattr(controller, "controls_force", False) and result.t.size > 10:  # a force law: the error's envelope
        metrics["force_error_growth_rate_1_s"] = force_error_growth_rate(result, controller)
    # Losses of contact in the run's second half: a tip still bouncing off the wall there is in a limit cycle.
    metrics["late_contact_losses"] = late_contact_losses(result)
    design = scenario.controller.kind.theory.contact_design
    if design is not None:
        metrics.update(_scalars("design_", design(controller, scenario.environment.walls[0])))
    return metrics


def check_points(origin: str, base: Scenario, points: list[dict], where: str) -> None:
    """Refuse, naming the key, a point whose varied scenario its kind refuses or cannot run (before any run)."""
    for point in points:
        try:
            scenario = scenario_at(base, point)
        except FieldError as exc:
            raise ScenarioError(f"{origin}: {where}.{exc.field or next(iter(point))}: {exc.message}") from None
        problem = premise_problem(scenario)
        if problem is not None:
            key, message = problem
            varied = ", ".join(f"{k} = {v:g}" for k, v in point.items())
            raise ScenarioError(f"{origin}: {where}: at {varied}: [controller].{key}: {message}")
