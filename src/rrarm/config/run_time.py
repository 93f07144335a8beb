"""How long one scenario's run takes as ``rrarm run`` runs it: its simulation with the verdict.

The estimate a command quotes before it starts (``rrarm run``, ``compare``)
counts its runs so, and their folders by :mod:`rrarm.io.case_time`. The rate of a run is the one this machine's
own last runs of the same kind reached (:mod:`rrarm.sim.measured_rates`; :func:`record_run` records each), else
the project machine's, measured by ``benchmarks/bench_estimates.py --rates``: a controller kind's simulated
seconds per second in its row (``Backends.run_seconds_per_second``), times its reference kind's cost against the
circle's (``Backends.run_cost_factor``: the adaptive integrator steps as the reference moves, an excitation 1.8
times as finely), the constants below for the rest.
A run's cost is not its kind's alone (a stiff wall, a thin boundary layer or a wrong model make the adaptive
integrator step finer), so the rates are keyed by what changes them most: the controller and reference kinds, the
integrator or control rate, and whether there are walls.
"""

from __future__ import annotations

import math

from ..kinds.references import reference_kind
from ..sim.limits import SECONDS_PER_FIXED_STEP
from ..sim.planar_run import planar_run_seconds
from .planar_scenario import PlanarScenario
from ..sim.measured_rates import rate_or, record_rate

__all__ = [
    "run_key",
    "run_seconds",
    "record_run",
    "SAMPLED_SECONDS_PER_SECOND",
    "SECONDS_PER_TICK",
    "WALL_FACTOR",
    "START_SECONDS",
    "MIN_RECORDED_SIMULATED",
]

#: Sampled-data control, wall s per simulated s: the plant between the ticks (DOP853 restarted at each) and the
#: law at every tick (studies/control_rate.toml: 0.056 s/s at 100 Hz, 0.09 s/s at 1 kHz; the identification
#: plant 0.11 s/s at 1 kHz).
SAMPLED_SECONDS_PER_SECOND = 0.052
SECONDS_PER_TICK = 3.8e-5
#: How much a kind's run costs with walls against without, for a kind whose row measured it without (the
#: contact forces' evaluations and the onset and loss events).
WALL_FACTOR = 2.0
#: Wall seconds a fresh ``rrarm`` process spends before its first run: the imports of the integrator and of
#: Matplotlib, the first figure's fonts (``rrarm run scenarios/vertical.toml --no-animation``: 2.7 s in all,
#: of which 1.05 s the run and its folder).
START_SECONDS = 1.5
#: The shortest run whose rate is recorded for the next quote [simulated s].
MIN_RECORDED_SIMULATED = 1.0


def _mode(scenario) -> str:
    """The integrator and control rate of ``scenario``'s run, with or without walls: what its cost depends on."""
    rate = scenario.controller.rate
    if scenario.simulation.method == "RK4":
        mode = "RK4"
    elif rate is not None:
        mode = f"sampled at {rate:g} Hz"
    else:
        mode = "continuous"
    return mode + (" with walls" if scenario.environment is not None else "")


def run_key(scenario) -> str:
    """The key under which this machine records the runs like ``scenario``'s (:mod:`rrarm.sim.measured_rates`).

    Examples
    --------
    >>> from rrarm.config.scenario import load_scenario
    >>> from rrarm.config.shipped import exercise_scenario_path
    >>> run_key(load_scenario(exercise_scenario_path("vertical")))
    'run/operational_space/circle/continuous'
    """
    if isinstance(scenario, PlanarScenario):  # RK4 at every step, its cost growing with the links
        return f"run/{scenario.controller.kind.name}/{scenario.arm.n} links"
    return f"run/{scenario.controller.kind.name}/{reference_kind(scenario.reference).name}/{_mode(scenario)}"


def _project_seconds_per_second(scenario) -> float:
    """Wall s per simulated s of ``scenario``'s run on the project machine."""
    if isinstance(scenario, PlanarScenario):
        return planar_run_seconds(1.0, scenario.step, scenario.arm.n)
    rate = scenario.controller.rate
    walls_measured = scenario.controller.kind.theory.contact_force is not None  # an interaction law's row
    if scenario.simulation.method == "RK4":
        from ..sim.simulate import DEFAULT_PLANT_STEP  # here: the cost model needs no simulator at import

        per_second = SECONDS_PER_FIXED_STEP / DEFAULT_PLANT_STEP
    elif rate is not None:
        per_second = SAMPLED_SECONDS_PER_SECOND + rate * SECONDS_PER_TICK
    else:
        # An interaction law's row was measured on its own scenarios, whose walls cost more than their references;
        # any other law's on the circle, mostly: another reference moves the adaptive integrator's steps.
        factor = 1.0 if walls_measured else reference_kind(scenario.reference).backends.run_cost_factor
        per_second = scenario.controller.kind.backends.run_seconds_per_second * factor
    if scenario.environment is not None and not walls_measured:
        per_second *= WALL_FACTOR
    return per_second


def run_seconds(scenario) -> float:
    """About how long :func:`rrarm.run_scenario` takes for ``scenario`` on this machine [s]: simulation and verdict.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    float
    """
    simulated_per_second = rate_or(run_key(scenario), 1.0 / _project_seconds_per_second(scenario))
    return scenario.simulation.duration / simulated_per_second


def record_run(scenario, simulated: float, seconds: float) -> None:
    """Record that a run of ``scenario`` simulated ``simulated`` s (with its verdict) in ``seconds`` of wall time.

    A run shorter than ``MIN_RECORDED_SIMULATED`` is not recorded: its time is mostly the process's first calls
    (an n-link joint law's first spline loads SciPy's interpolation: 0.2 s runs took 1.5 s and pulled the quote of
    the next 10 s run to twice what it took).
    """
    if math.isfinite(simulated) and simulated >= MIN_RECORDED_SIMULATED:
        record_rate(run_key(scenario), simulated, seconds)
