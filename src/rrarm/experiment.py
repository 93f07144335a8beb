"""Run a scenario: build the controller, simulate, verify."""

from __future__ import annotations

from dataclasses import dataclass

from .controllers import OperationalSpaceController
from .scenario import Scenario
from .simulation import SimulationResult, simulate
from .verification import Verdict, verify

__all__ = ["ScenarioRun", "run_scenario"]


@dataclass(frozen=True, eq=False)
class ScenarioRun:
    """A scenario with the run it produced and the verdict on it."""

    scenario: Scenario
    controller: OperationalSpaceController
    result: SimulationResult
    verdict: Verdict


def run_scenario(scenario: Scenario) -> ScenarioRun:
    """Simulate a scenario with the operational-space controller and verify it.

    The controller's model is the scenario's arm itself (a perfect model), as
    the exercise assumes.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    ScenarioRun
    """
    controller = OperationalSpaceController(scenario.arm, scenario.reference, kp=scenario.kp, kd=scenario.kd)
    settings = scenario.simulation
    result = simulate(
        scenario.arm, controller, scenario.q0, scenario.qd0, settings.duration, **settings.options()
    )
    verdict = verify(result, controller.kp, controller.kd, scenario.verification)
    return ScenarioRun(scenario=scenario, controller=controller, result=result, verdict=verdict)
