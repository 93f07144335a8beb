"""Run a scenario of a planar arm of 3 to 7 links: build its n-link law, simulate, judge by the law's theory."""

from __future__ import annotations

import time
from dataclasses import dataclass
from datetime import datetime, timezone
from functools import cached_property

from ..analysis.planar_verdicts import verify_planar
from ..analysis.redundant import RedundancyProfile, redundancy_profile
from ..analysis.verdict import Verdict
from ..config.planar_scenario import PlanarScenario
from ..config.run_time import record_run
from ..sim.planar_run import PlanarRun, simulate_planar

__all__ = ["PlanarScenarioRun", "run_planar_scenario"]


@dataclass(frozen=True, eq=False)
class PlanarScenarioRun:
    """An n-link scenario with the law built for it, its run and the verdict on it.

    Attributes
    ----------
    scenario : PlanarScenario
        What was run.
    controller : object
        The n-link law (:meth:`PlanarScenario.build_controller`).
    result : rrarm.PlanarRun
        The run, sampled at every RK4 step.
    verdict : Verdict
        :func:`rrarm.verify_planar`'s: the law's theory, each check measured on the run.
    started, finished : datetime or None
        When the run started and was judged (UTC).
    """

    scenario: PlanarScenario
    controller: object
    result: PlanarRun
    verdict: Verdict
    started: datetime | None = None
    finished: datetime | None = None

    @cached_property
    def profile(self) -> RedundancyProfile:
        """What the spare joints did along the run (:func:`rrarm.redundancy_profile`), computed once: the folder's
        figure and a comparison's table and figure all read it."""
        return redundancy_profile(self.result)

    def _repr_html_(self) -> str:
        return self.result._repr_html_()


def run_planar_scenario(scenario: PlanarScenario, *, progress=None) -> PlanarScenarioRun:
    """Simulate an n-link scenario and judge the run by what its law's theory supports.

    Parameters
    ----------
    scenario : PlanarScenario
    progress : callable, optional
        ``progress(t, duration)`` [s] while it simulates.

    Returns
    -------
    PlanarScenarioRun
    """
    started = datetime.now(timezone.utc)
    clock = time.perf_counter()
    controller = scenario.build_controller()
    result = simulate_planar(
        scenario.plant,
        controller,
        scenario.q0,
        scenario.qd0,
        scenario.simulation.duration,
        step=scenario.step,
        singularity_threshold=scenario.singularity_threshold,
        progress=progress,
    )
    verdict = verify_planar(result, scenario.verification)
    record_run(scenario, float(result.t[-1]), time.perf_counter() - clock)  # for the next quoted time
    return PlanarScenarioRun(
        scenario=scenario,
        controller=controller,
        result=result,
        verdict=verdict,
        started=started,
        finished=datetime.now(timezone.utc),
    )
