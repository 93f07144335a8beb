"""How big a run may be: estimates of its samples, memory and work, refused up front when they would not fit.

A run that would not fit in memory or would take hours is refused before it
starts, with the estimate, rather than crashing in the middle (a NumPy
MemoryError) or seeming to hang. The limits are generous for this machine
class (24 GiB, 2 cores): a single run keeps up to a million output samples
(10,000 s at the default 100 Hz), a batch up to 2 GB of samples.

The per-unit costs are measured on the project's 2-core machine and only
turn counts into the time quoted in a message; the limits are on counts.
The compiled batch's rate is this machine's own once one of its calls has
been timed (:mod:`rrarm.compiled.throughput`).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

__all__ = [
    "SECONDS_PER_FIXED_STEP",
    "usable_cores",
    "RunEstimate",
    "estimate_run",
    "run_size_problem",
    "sample_count",
    "batch_size_problem",
    "duration_text",
    "MAX_SAMPLES_PER_RUN",
    "MAX_FIXED_STEPS",
    "MAX_EXPECTED_EVALUATIONS",
    "MAX_BATCH_BYTES",
    "BATCH_BYTES_PER_SAMPLE",
]

#: Output samples one run may keep (about 1 KB each with the integrator's and the verdict's copies).
MAX_SAMPLES_PER_RUN = 1_000_000
#: Fixed RK4 steps one single run may take (about 1.4 ms each in Python on the project machine: some 80 minutes).
MAX_FIXED_STEPS = 3_600_000
#: Right-hand side evaluations an adaptive run is expected to need, at most (about 0.35 ms each: some 70 minutes).
MAX_EXPECTED_EVALUATIONS = 12_000_000
#: Memory one simulate_batch call may use for its samples [bytes].
MAX_BATCH_BYTES = 2_000_000_000
#: What one output sample of one run costs a batch: |e|, the demand and q recorded, and the metrics' work arrays.
BATCH_BYTES_PER_SAMPLE = 200

_BYTES_PER_SAMPLE = 1000
#: Wall seconds of one RK4 step of a single run at the plant step, controller at every stage, with its share of
#: the verdict (the vertical exercise with method = "RK4": 10,000 steps in 1.95 s on the AVX-512 machine of
#: 2026-12, 14.3 s on the Zen 1 machine before); rrarm.config.run_time quotes fixed-step runs with it.
SECONDS_PER_FIXED_STEP = 2.0e-4
# Measured on the project machine (2 Zen 1 cores), the vertical exercise: DOP853's 4,385 evaluations in 1.3-2.0 s.
_SECONDS_PER_EVALUATION = 350e-6


def _size(n_bytes: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.3g} {unit}"
    return f"{n_bytes / 1e3:.3g} kB"


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system tells it, else every core)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not on Linux
        return os.cpu_count() or 1


def duration_text(seconds: float) -> str:
    """A rough duration for people: "2.78 h", "45 s".

    Examples
    --------
    >>> duration_text(10000.0), duration_text(4.2)
    ('2.78 h', '4.2 s')
    """
    return _duration(seconds)


def _duration(seconds: float) -> str:
    for unit, scale in (("years", 3.15e7), ("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds:.2g} s"


@dataclass(frozen=True)
class RunEstimate:
    """What one run will cost, before it runs.

    Attributes
    ----------
    samples : float
        Output samples.
    memory_bytes : float
    fixed_steps : float
        RK4 steps (fixed-step paths), else 0.
    expected_evaluations : float
        Right-hand side evaluations the adaptive integrator is expected to need, else 0.
    seconds : float
        Rough wall time on the project's machine.
    """

    samples: float
    memory_bytes: float
    fixed_steps: float
    expected_evaluations: float
    seconds: float


def estimate_run(
    duration: float, output_rate: float, *, adaptive: bool, step: float, evaluations_per_second: float
) -> RunEstimate:
    """Estimate a single run of ``duration`` [s] sampled at ``output_rate`` [Hz].

    Parameters
    ----------
    duration, output_rate : float
    adaptive : bool
        True for a ``solve_ivp`` method, False for the fixed-step loops.
    step : float
        The fixed RK4 step [s] (ignored when adaptive).
    evaluations_per_second : float
        The adaptive integrator's expected evaluations per simulated second.

    Returns
    -------
    RunEstimate
    """
    samples = float(sample_count(duration, output_rate))
    fixed = 0.0 if adaptive else math.ceil(duration / step)
    evaluations = evaluations_per_second * duration if adaptive else 0.0
    seconds = fixed * SECONDS_PER_FIXED_STEP + evaluations * _SECONDS_PER_EVALUATION
    return RunEstimate(samples, samples * _BYTES_PER_SAMPLE, fixed, evaluations, seconds)


def sample_count(duration: float, rate: float) -> int:
    """How many instants t = k / rate lie in [0, duration]: a run's output samples, or its control ticks.

    The one rule every path uses (the explorer's JavaScript mirrors it); the 1e-9 guards a duration that is a
    whole number of periods but rounds just below it in binary (0.3 s at 10 Hz).

    Examples
    --------
    >>> sample_count(10.0, 100.0), sample_count(0.3, 10.0)
    (1001, 4)
    """
    return int(math.floor(duration * rate + 1e-9)) + 1


def run_size_problem(estimate: RunEstimate) -> tuple[str, str] | None:
    """Why a run is too big, as (the option to change, a one-line reason with the estimate), or None.

    Examples
    --------
    >>> e = estimate_run(1e9, 100.0, adaptive=True, step=1e-3, evaluations_per_second=450.0)
    >>> print(run_size_problem(e)[1])
    the run would keep 1e+11 output samples (about 100 TB); at most 1,000,000 (about 1 GB) fit: shorten duration or lower output_rate
    """
    if estimate.samples > MAX_SAMPLES_PER_RUN:
        return "output_rate", (
            f"the run would keep {estimate.samples:.3g} output samples (about {_size(estimate.memory_bytes)}); at most "
            f"{MAX_SAMPLES_PER_RUN:,} (about {_size(MAX_SAMPLES_PER_RUN * _BYTES_PER_SAMPLE)}) fit: shorten duration "
            "or lower output_rate"
        )
    if estimate.fixed_steps > MAX_FIXED_STEPS:
        return "duration", (
            f"the run would take {estimate.fixed_steps:.3g} fixed RK4 steps (about {_duration(estimate.seconds)}); "
            f"a single run takes at most {MAX_FIXED_STEPS:,}: shorten duration, or run many short runs with "
            "`rrarm sweep`"
        )
    if estimate.expected_evaluations > MAX_EXPECTED_EVALUATIONS:
        return "duration", (
            f"the run would need about {estimate.expected_evaluations:.3g} integrator evaluations (about "
            f"{_duration(estimate.seconds)}); at most {MAX_EXPECTED_EVALUATIONS:,} are allowed: shorten duration"
        )
    return None


def batch_size_problem(n_runs: int, n_samples: int, *, noise_per_run: int = 0) -> str | None:
    """Why a batch of ``n_runs`` runs of ``n_samples`` output samples each is too big for memory, or None.

    ``noise_per_run``: the standard normals each run's measurement noise holds (8 bytes each).

    Examples
    --------
    >>> print(batch_size_problem(10**11, 1001))
    1e+11 runs x 1001 samples would need about 2e+04 TB of memory; a batch may use 2 GB: run fewer at once (a sweep's chunk_size), fewer samples (output_rate) or a shorter duration
    """
    n_bytes = float(n_runs) * (n_samples * BATCH_BYTES_PER_SAMPLE + 8.0 * noise_per_run)
    if n_bytes > MAX_BATCH_BYTES:
        return (
            f"{n_runs:.3g} runs x {n_samples} samples would need about {_size(n_bytes)} of memory; a batch may use "
            f"{_size(MAX_BATCH_BYTES)}: run fewer at once (a sweep's chunk_size), fewer samples (output_rate) or a "
            "shorter duration"
        )
    return None
