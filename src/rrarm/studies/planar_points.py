"""How the points of an n-link sweep run, and what the sweep keeps of each.

Two ways, one answer: a point of a kind whose n-link law runs in the compiled n-link batch (its row's
``PlanarForm.batch``: the redundant task law and sliding mode) runs there, many points at once on Numba's threads
(:func:`rrarm.compiled.planar_batch.simulate_planar_task_batch`); every other point runs as ``rrarm run`` runs it
(:func:`rrarm.studies.planar_experiment.run_planar_scenario`), one per worker process. Either way the run is
judged by :func:`rrarm.verify_planar` with the point's own verification settings, the function ``rrarm run``
calls, and reduced to the same record (:func:`point_record`); ``tests/test_planar_batch.py`` holds the batch's
runs, sample by sample, and their verdicts, check by check, to ``rrarm run``'s.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..analysis.planar_reference import tip_reference_of
from ..analysis.planar_verdicts import verify_planar
from ..analysis.verdict_table import check_outcomes, verdict_row
from ..config.planar_scenario import PlanarScenario
from ..kinds.references import reference_kind
from ..sim.measured_rates import rate_or, record_rate
from .parallel import run_each
from .planar_experiment import run_planar_scenario

__all__ = [
    "ERROR_NORM_RATE",
    "point_record",
    "reference_row",
    "run_points",
    "runs_in_batch",
    "batch_seconds",
    "batch_runs_seconds",
    "BATCH_STEPS_PER_SECOND",
    "BATCH_JUDGED_SAMPLES_PER_SECOND",
    "BATCH_COMPILE_SECONDS",
    "BATCH_START_SECONDS",
]

#: Samples per second of each run's |e| that the sweep keeps for its figure [Hz].
ERROR_NORM_RATE = 100.0
#: The compiled n-link loop's RK4 steps per second on the project machine's 2 cores, until this machine has
#: recorded its own per link count (16 runs of 2 s with the manipulability's gradient: 1.7e5 on 3 links, 9.3e4 on
#: 7; 3e5 on the 3R arm's joint range).
BATCH_STEPS_PER_SECOND = 1.5e5
#: Samples a second :func:`rrarm.verify_planar` judges of the task law's runs on 2 threads (the closed form, the
#: null space, the energy balance at every sample): 4.2e4 on 3 links, 2.7e4 on 7 on one, 2.2x that on two; the
#: verdicts, not the loop, are most of a batch sweep's time.
BATCH_JUDGED_SAMPLES_PER_SECOND = 8e4
#: Seconds the compiled n-link loop takes to compile on its first use (then cached on disk): 17.3 s here.
BATCH_COMPILE_SECONDS = 18.0
#: Seconds the batch spends before its first chunk: Numba imported, the loop loaded from its cache and its first
#: call (the 12-point redundancy_joint_range grid: 1.0 s of its 3.4 s from the quote to the end).
BATCH_START_SECONDS = 1.0
#: How many points the batch runs at a time: their samples, every RK4 step's, are held until they are judged.
_CHUNK_BYTES = 256 * 2**20


def runs_in_batch(base: PlanarScenario) -> bool:
    """Whether the points of a sweep over ``base`` run in the compiled n-link batch (its kind's row says so)."""
    return base.controller.kind.builder.planar.batch


def _rate_key(what: str, base: PlanarScenario) -> str:
    # A wrong model's verdict skips the exact model's rows (the closed form, the null space): judged about twice
    # as fast, so its rate is its own.
    if what == "judged":
        return f"planar-batch/{what}/{base.arm.n} links/{'exact' if base.model is None else 'wrong'} model"
    return f"planar-batch/{what}/{base.arm.n} links"


def batch_runs_seconds(base: PlanarScenario, n_runs: int) -> float:
    """About how long ``n_runs`` points like ``base`` (a sweep's first point) take in the compiled batch [s]: the
    loop and the verdicts, at this machine's recorded rates, without the batch's start."""
    steps = n_runs * (round(base.simulation.duration / base.step) + 1)
    return steps / rate_or(_rate_key("steps", base), BATCH_STEPS_PER_SECOND) + steps / rate_or(
        _rate_key("judged", base), BATCH_JUDGED_SAMPLES_PER_SECOND
    )


def batch_seconds(base: PlanarScenario, n_runs: int) -> float:
    """About how long the batch takes for ``n_runs`` points like ``base`` (a sweep's first point) once compiled
    [s]: its start, then the loop and the verdicts, at this machine's recorded rates."""
    return BATCH_START_SECONDS + batch_runs_seconds(base, n_runs)


def point_record(scenario: PlanarScenario, result, verdict) -> dict:
    """One point's record: what the table, the summary and the figure keep of its run (not the run itself).

    Parameters
    ----------
    scenario : PlanarScenario
        The point.
    result : rrarm.PlanarRun
        Its run.
    verdict : Verdict
        Its :func:`rrarm.verify_planar`.
    """
    m = verdict.loop
    every = max(1, round(1.0 / (ERROR_NORM_RATE * scenario.step)))
    p_d = np.asarray(tip_reference_of(result)(result.t)[0], dtype=float)
    error = np.linalg.norm(p_d - result.tip, axis=-1)
    return {
        "verdict": verdict_row(verdict),
        "outcomes": check_outcomes(verdict),
        "metrics": {
            "success": bool(result.completed),
            "status": result.status,
            "final_error_m": m.final_error_m,
            "max_error_m": m.max_error_m,
            "settling_time_s": m.settling_time_s,
            "steady_state_rms_error_m": m.steady_state_rms_error_m,
            "peak_torque_any_n_m": float(max(m.peak_torque_n_m)),
            "min_abs_det_j_m2": m.min_abs_det_j_m2,
        },
        "t": result.t[::every],
        "error_norm": error[::every],
    }


def _run_point(scenario: PlanarScenario) -> dict:
    """A point run as ``rrarm run`` runs it (in a worker process)."""
    run = run_planar_scenario(scenario)
    return point_record(scenario, run.result, run.verdict)


def _judged(point: PlanarScenario, run) -> dict:
    """A batch run's record, judged by the point's own verification settings as ``rrarm run`` judges it."""
    return point_record(point, run, verify_planar(run, point.verification))


def reference_row(reference) -> tuple[str, tuple]:
    """The batch loop's reference: its scalar function's name and its parameter row (the kind's KernelForm)."""
    form = reference_kind(reference).backends.rows
    return form.function.rpartition(":")[2], tuple(form.parameters(reference))


def _run_in_batch(points, progress) -> list[dict]:
    """Points of a batch kind (the task law, sliding mode) in the compiled n-link batch, chunk by chunk, each judged
    as ``rrarm run`` does."""
    from ..compiled.planar_batch import simulate_planar_task_batch  # loads Numba: only when a batch runs

    base = points[0]
    n, samples = base.arm.n, round(base.simulation.duration / base.step) + 1
    chunk = max(1, min(len(points), _CHUNK_BYTES // (samples * (4 * n + 3) * 8)))

    def simulate(part, laws, duration):
        return simulate_planar_task_batch(
            [point.plant for point in part],
            laws,
            [reference_row(law.reference) for law in laws],
            [point.q0 for point in part],
            [point.qd0 for point in part],
            duration,
            step=base.step,
            singularity_threshold=base.singularity_threshold,
        )

    simulate(points[:1], [base.build_controller()], base.step)  # one step: the compile or the cache's load
    records = []
    for start in range(0, len(points), chunk):
        part = points[start : start + chunk]
        laws = [point.build_controller() for point in part]
        clock = time.perf_counter()
        runs = simulate(part, laws, base.simulation.duration)
        simulated = time.perf_counter() - clock
        steps = sum(run.t.size for run in runs)
        clock = time.perf_counter()
        # The verdicts are most of the time and NumPy's loops release the GIL: one thread per core (2.2x on 2).
        with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
            records += pool.map(_judged, part, runs)
        record_rate(_rate_key("judged", base), steps, time.perf_counter() - clock)
        record_rate(_rate_key("steps", base), steps, simulated)
        if progress is not None:
            progress(len(records), len(points))
    return records


def run_points(points, *, workers: int, progress=None) -> list[dict]:
    """Every point's record, in the points' order: in the compiled batch where the kind runs there, else each in
    a worker process as ``rrarm run`` runs it.

    Parameters
    ----------
    points : sequence of PlanarScenario
        The sweep's points (one base's: one kind, one arm, one duration).
    workers : int
        Worker processes for points run one at a time (the batch uses Numba's threads instead).
    progress : callable, optional
        ``progress(done, total)`` as points finish.

    Returns
    -------
    list of dict
        :func:`point_record` of each.
    """
    points = list(points)
    if runs_in_batch(points[0]):
        return _run_in_batch(points, progress)
    return run_each(_run_point, points, workers=workers, progress=progress)
