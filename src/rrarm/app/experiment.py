"""Run a scenario: build the controller its row describes, simulate, and judge the run by its kinds' theory."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .controller_kinds import ENERGY_BALANCE_TOLERANCE, Theory, adaptive_checks
from .reference_kinds import reference_kind
from .scenario import Scenario
from ..sim.result import SimulationResult
from ..sim.simulate import simulate
from ..analysis.adaptive import EnergyBalance
from ..analysis.verdict import Verdict, verify

__all__ = ["ScenarioRun", "run_scenario", "build_controller", "judge_run", "ENERGY_BALANCE_TOLERANCE",
           "adaptive_checks"]  # fmt: skip

#: Why tracking is not judged under interaction control: the reference may lie inside a wall by design.
INTERACTION_REASON = ("interaction control: the law's contact checks judge the run; the reference may lie inside a "
                      "wall by design, so tracking it is not the specification")  # fmt: skip
#: Why tracking is not judged on an identification data run.
DATA_RUN_REASON = "an identification data run: its specification is its data (for `rrarm identify`), not tracking"


@dataclass(frozen=True, eq=False)
class ScenarioRun:
    """A scenario with the controller built for it, the run it produced and the verdict on it.

    Attributes
    ----------
    scenario : Scenario
        What was run.
    controller : object
        The controller :func:`run_scenario` built from the scenario, with the scenario's model of the arm.
    result : SimulationResult
        The run.
    verdict : Verdict
        The checks the controller's and the reference's theory support, each measured on the run.
    energy : EnergyBalance or None
        The adaptive law's Lyapunov function V(t) and its dissipation along the run, for an adaptive controller
        whose plant lies in its regressor's span; None otherwise.
    """

    scenario: Scenario
    controller: object
    result: SimulationResult
    verdict: Verdict
    energy: EnergyBalance | None = None

    def _repr_html_(self) -> str:
        # Display hook for notebooks; the display layer is imported only when shown.
        from ..viz.notebook import run_html

        return run_html(self)


def build_controller(scenario: Scenario):
    """The controller a scenario describes, with the scenario's model of the arm.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    callable
        ``controller(t, q, qd) -> tau`` (or, for a law with state, an object the simulation integrates).
    """
    c = scenario.controller
    return c.kind.build(c, arm_hat=scenario.arm_hat, reference=scenario.reference)


def judge_run(scenario: Scenario, controller, result: SimulationResult) -> tuple[Verdict, EnergyBalance | None]:
    """The verdict on a run: the checks its controller's and its reference's theory support, each where it applies.

    Parameters
    ----------
    scenario : Scenario
    controller : object
        As :func:`build_controller` made it.
    result : SimulationResult

    Returns
    -------
    verdict : Verdict
    energy : EnergyBalance or None
        The adaptive law's balance.
    """
    kind = scenario.controller.kind
    theory = kind.checks(scenario, controller, result)
    reference = reference_kind(scenario.reference)
    reference_checks = tuple(reference.checks(scenario, result)) if reference.checks is not None else ()
    tracking_reason = "" if reference.tracking else DATA_RUN_REASON
    touched = _first_contact(result)
    if touched is not None and kind.tracking:
        # A free-motion law's theory (its closed form, its forced equation, its balance) has no contact force in it.
        why = f"the tip touched wall {touched[1] + 1} at t = {touched[0]:.4g} s: the law's theory is free motion's"
        theory = Theory(checks=tuple(c if c.passed is None else c.not_evaluated(why) for c in theory.checks),
                        design_reason=why, energy=theory.energy)  # fmt: skip
    elif not kind.tracking and not tracking_reason:
        tracking_reason = INTERACTION_REASON
    verdict = verify(result, theory.kp, theory.kd, scenario.verification, joint_error=theory.joint_error,
                     extra_checks=(*theory.checks, *reference_checks), design_reason=theory.design_reason,
                     tracking_reason=tracking_reason)  # fmt: skip
    return verdict, theory.energy


def _first_contact(result: SimulationResult) -> tuple[float, int] | None:
    """(t, wall) of the run's first contact (at t = 0 if it starts in contact), or None for free motion."""
    log = result.contact
    if log is None or not log.contact.any():
        return None
    if log.contact[0].any():
        return 0.0, int(np.argmax(log.contact[0]))
    first = next(e for e in log.events if e.kind == "onset")
    return first.t, first.wall


def run_scenario(scenario: Scenario) -> ScenarioRun:
    """Simulate a scenario and judge the run by what its kinds' theory supports.

    The plant is the scenario's arm with its payload; the controller uses the
    scenario's model of the arm (the plant itself unless the scenario says
    otherwise). Feedback-linearizing controllers with the exact model are held
    to their closed-form error dynamics (task space, or joint space for
    computed torque), with a wrong model to the forced error equation
    integrated beside the run; the PD laws to tracking alone; the adaptive
    laws to their energy balance; sliding mode to its reaching condition and
    boundary layer; an excitation run to the quality of its data.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    ScenarioRun
    """
    controller = build_controller(scenario)
    settings = scenario.simulation
    options = settings.options()
    options["singularity_threshold"] = scenario.singularity_threshold
    integrand = scenario.controller.kind.integrand
    companion = integrand(scenario, controller) if integrand is not None else None
    if companion is not None:  # what the kind's theory integrates beside the motion
        options["integrand"] = companion
    result = simulate(
        scenario.plant, controller, scenario.q0, scenario.qd0, settings.duration,
        torque_limit=scenario.controller.torque_limit, control_rate=scenario.controller.rate,
        noise=scenario.noise, environment=scenario.environment, **options,
    )  # fmt: skip
    verdict, energy = judge_run(scenario, controller, result)
    return ScenarioRun(scenario=scenario, controller=controller, result=result, verdict=verdict, energy=energy)
