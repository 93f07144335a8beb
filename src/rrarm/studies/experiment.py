"""Run a scenario: build the controller its row describes, simulate, and judge the run by its kinds' theory."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, timezone
import time

from ..kinds.controllers import ENERGY_BALANCE_TOLERANCE, adaptive_checks
from ..config.run_time import record_run
from ..config.planar_scenario import PlanarScenario
from ..config.scenario import Scenario
from ..kinds.verdicts import judge
from ..sim.result import SimulationResult
from ..sim.simulate import simulate
from ..analysis.adaptive import EnergyBalance
from ..analysis.verdict import RecordedVerdict, Verdict
from .planar_experiment import PlanarScenarioRun, run_planar_scenario

__all__ = [
    "ScenarioRun",
    "run_scenario",
    "build_controller",
    "judge_run",
    "ENERGY_BALANCE_TOLERANCE",
    "adaptive_checks",
]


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
    started, finished : datetime or None
        When the run started and was judged (UTC), for its folder's provenance; None where unknown.
    recorded : RecordedVerdict or None
        A run read back from its folder (:func:`rrarm.load_run`): the verdict its ``metrics.json`` recorded,
        beside ``verdict``, the run judged again by the code that read it.
    provenance : dict or None
        A run read back: its folder's ``provenance.json``.
    """

    scenario: Scenario
    controller: object
    result: SimulationResult
    verdict: Verdict
    energy: EnergyBalance | None = None
    started: datetime | None = None
    finished: datetime | None = None
    recorded: RecordedVerdict | None = None
    provenance: dict | None = None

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
    return c.kind.builder.build(c, arm_hat=scenario.arm_hat, reference=scenario.reference)


def judge_run(scenario: Scenario, controller, result: SimulationResult) -> tuple[Verdict, EnergyBalance | None]:
    """The verdict on a scenario's run: :func:`rrarm.verify`'s, from the run's own record.

    Parameters
    ----------
    scenario : Scenario
        Gives the thresholds (``[verification]``); everything else the checks read is the run's record.
    controller : object
        As :func:`build_controller` made it (the run records it too).
    result : SimulationResult

    Returns
    -------
    verdict : Verdict
    energy : EnergyBalance or None
        The adaptive law's balance.
    """
    if result.controller is not controller:
        raise ValueError("the result is not a run of this controller")
    return judge(result, scenario.verification)


def run_scenario(scenario: Scenario | PlanarScenario, *, progress=None) -> ScenarioRun | PlanarScenarioRun:
    """Simulate a scenario and judge the run by what its kinds' theory supports.

    The plant is the scenario's arm with its payload; the controller uses the
    scenario's model of the arm (the plant itself unless the scenario says
    otherwise). Feedback-linearizing controllers with the exact model are held
    to their closed-form error dynamics (task space, or joint space for
    computed torque), with a wrong model to the forced error equation
    integrated beside the run; the PD laws to tracking alone; the adaptive
    laws to their energy balance; sliding mode to its reaching condition and
    boundary layer; an excitation run to the quality of its data. An arm of 3 to 7 links runs its n-link law
    (:func:`rrarm.studies.planar_experiment.run_planar_scenario`), judged by :func:`rrarm.verify_planar`.

    Parameters
    ----------
    scenario : Scenario or PlanarScenario
    progress : callable, optional
        ``progress(t, duration)`` while it simulates (:func:`rrarm.simulate`'s): for a progress bar.

    Returns
    -------
    ScenarioRun or PlanarScenarioRun
    """
    if isinstance(scenario, PlanarScenario):
        return run_planar_scenario(scenario, progress=progress)
    started = datetime.now(timezone.utc)
    import scipy.integrate  # noqa: F401  (the integrator's first import, once a process: not the run's rate)

    clock = time.perf_counter()
    controller = build_controller(scenario)
    settings = scenario.simulation
    options = settings.options()
    options["singularity_threshold"] = scenario.singularity_threshold
    result = simulate(
        scenario.plant,
        controller,
        scenario.q0,
        scenario.qd0,
        settings.duration,
        torque_limit=scenario.controller.torque_limit,
        control_rate=scenario.controller.rate,
        noise=scenario.noise,
        environment=scenario.environment,
        progress=progress,
        **options,
    )
    verdict, energy = judge_run(scenario, controller, result)
    record_run(scenario, float(result.t[-1]), time.perf_counter() - clock)  # for the next quoted time
    return ScenarioRun(
        scenario=scenario,
        controller=controller,
        result=result,
        verdict=verdict,
        energy=energy,
        started=started,
        finished=datetime.now(timezone.utc),
    )
