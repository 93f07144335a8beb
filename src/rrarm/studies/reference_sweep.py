"""Sweeps of scenarios with walls: every run on the reference path, the simulation of ``rrarm run``.

The compiled batch has no contact (its fixed-step RK4 cannot stop at an onset), so a sweep whose base has
``[[environment.walls]]`` runs each of its points as ``rrarm run`` would run that scenario: the same scenario
object, the same adaptive integrator with its contact events, the same verdict. One answer per scenario by
construction, at the reference path's speed (about a second per simulated second and core, stated before it
starts); the runs go to worker processes, or to a Dask cluster.

Per run the table holds the verdict, each of its checks' measured values (``check_<name>``), the contact's peak
and final normal force, and what the law's gains make of the wall (``design_<name>``: a force loop's Routh-Hurwitz
ratio, say), so a map of the force loop's gains against the wall's stiffness can be drawn beside its closed-form
boundary.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from ..analysis.interaction import force_error_growth_rate, late_contact_losses
from ..analysis.verdict_table import check_outcomes, verdict_row
from .points import scenario_at
from ..kinds.keys import FieldError
from .parallel import run_each
from ..config.scenario import Scenario, ScenarioError
from ..config.sweep_format import WALL_VARIATION_KEYS

__all__ = [
    "runs_on_reference_path",
    "scenario_at",
    "run_point",
    "PointOutcome",
    "run_points",
    "MAX_REFERENCE_RUNS",
    "wall_problem",
]

#: Most runs a sweep on the reference path may have (about 2 hours at a second a run on two cores).
MAX_REFERENCE_RUNS = 10_000


def runs_on_reference_path(base: Scenario) -> bool:
    """Whether a sweep of ``base`` runs on the reference path: a base with walls."""
    return base.environment is not None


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


class PointOutcome(NamedTuple):
    """One run of a reference-path sweep: its table row, its |e| samples, and each check's outcome.

    ``checks`` is :func:`rrarm.analysis.verdict_table.check_outcomes` of its verdict: name -> (status, unit,
    reason), what the sweep's summary counts.
    """

    metrics: dict
    error_norm: np.ndarray
    checks: dict

    @property
    def check_units(self) -> dict:
        """Each check's unit, by name."""
        return {name: unit for name, (_, unit, _) in self.checks.items()}


def run_point(base: Scenario, values: dict) -> PointOutcome:
    """One run of a reference-path sweep: ``rrarm run``'s run of the varied scenario, and its |e| samples.

    Parameters
    ----------
    base : Scenario
    values : dict of str to float

    Returns
    -------
    PointOutcome
        Its ``metrics`` (a dict), ``error_norm`` and ``check_units`` (each check's name to its unit).

    The metrics: ``success``, ``status``, then :func:`rrarm.analysis.verdict_table.verdict_row` (``verdict``,
        ``failed_checks``, ``check_<name>``, NaN where not evaluated, for every check);
        ``peak_normal_force_n``, ``final_normal_force_n``, ``peak_torque_n_m``, ``late_contact_losses`` (losses in
        the run's second half: a limit cycle); a force law's ``force_error_growth_rate_1_s``
    (:func:`rrarm.analysis.interaction.force_error_growth_rate`); ``design_<name>`` of the law on the wall. The
    error norm: |e| at the base's samples, shape (N,), NaN after an early stop.
    """
    from .experiment import run_scenario

    scenario = scenario_at(base, values)
    run = run_scenario(scenario)
    result, log = run.result, run.result.contact
    metrics = {"success": bool(result.success), "status": result.status, **verdict_row(run.verdict)}
    metrics["peak_normal_force_n"] = float(np.max(np.sum(log.normal_force, axis=1)))
    metrics["final_normal_force_n"] = float(np.sum(log.normal_force[-1]))
    metrics["peak_torque_n_m"] = float(np.max(np.abs(result.tau)))
    if run.controller.controls_force and result.t.size > 10:  # a force law: the error's envelope
        metrics["force_error_growth_rate_1_s"] = force_error_growth_rate(result, run.controller)
    # Losses of contact in the run's second half: a tip still bouncing off the wall there is in a limit cycle.
    metrics["late_contact_losses"] = late_contact_losses(result)
    design = scenario.controller.kind.theory.contact_design
    if design is not None:
        metrics.update(_scalars("design_", design(run.controller, scenario.environment.walls[0])))
    n = round(base.simulation.duration * base.simulation.output_rate) + 1
    error = np.full(n, math.nan)
    error[: min(n, result.t.size)] = result.error_norm[:n]
    return PointOutcome(metrics, error, check_outcomes(run.verdict))


def run_points(base: Scenario, points: list[dict], *, progress=None, client=None, workers: int = 1):
    """Every point of a reference-path sweep, in this process, in worker processes or on a Dask cluster.

    Parameters
    ----------
    base : Scenario
    points : list of dict
        One run's values each.
    progress : callable, optional
        ``progress(runs_done, runs_total)`` after each run.
    client : dask.distributed.Client, optional
    workers : int
        Worker processes when there is no client (1: here, one after another).

    Returns
    -------
    list of PointOutcome
        :func:`run_point`'s outcomes, in the order of ``points``.
    """
    return run_each(_run_values, points, workers=workers, client=client, progress=progress, base=base)


def _run_values(values: dict, *, base: Scenario):
    """:func:`run_point` with the point first, as :func:`rrarm.studies.parallel.run_each` calls it."""
    return run_point(base, values)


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
