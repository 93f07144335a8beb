"""How long a sweep will take, quoted before it starts: its parts, each at this machine's own last rate.

A batch sweep simulates its runs in the compiled kernel (RK4 steps per second), judges each run as ``rrarm run``
would (and identifies it, in an ``[identify]`` sweep) in Python while the next chunk is simulated, then writes its
folder (a base with walls alike, on the loop with walls). Each part's rate is the one this machine reached the last few times it did the same work (:mod:`rrarm.sim.measured_rates`:
the kernels record theirs, :func:`judged` and :func:`identified` wrap a chunk's judging and identification, a
run records its own), else the project machine's constants.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass

from ..sim.limits import duration_text, sample_count, usable_cores
from ..sim.measured_rates import MIN_TIMED_SECONDS, rate_or, record_rate, timed

__all__ = [
    "SweepTime",
    "batch_sweep_time",
    "judged",
    "identified",
    "fixed_key",
    "record_fixed",
    "record_fixed_part",
    "fixed_part_seconds",
    "figures",
    "JUDGE_SECONDS_PER_RUN",
    "JUDGE_SECONDS_PER_SAMPLE",
    "IDENTIFY_SECONDS_PER_SAMPLE",
    "KERNEL_START_SECONDS",
    "WRITE_SECONDS_PER_FIGURE",
    "WRITE_SECONDS_PER_RUN",
    "MIN_TIMED_RUNS",
    "FIXED_SHARE",
]

#: Seconds of judging one run, fixed and per output sample judged, on the project machine (the exercise's Monte
#: Carlo: 0.43 to 0.67 ms per run of 1,001 samples; the kinds' own checks add to it).
JUDGE_SECONDS_PER_RUN = 3.5e-4
JUDGE_SECONDS_PER_SAMPLE = 2.5e-7
#: Seconds of identifying one run per sample of its controller log (the identification Monte Carlo: 100 runs of
#: 30,001 ticks identified in about 2.6 s).
IDENTIFY_SECONDS_PER_SAMPLE = 8.7e-7
#: Seconds a batch sweep spends before its first chunk runs: the compiled kernel loaded from its cache, its first
#: call, the verdicts' first imports (the 64 runs of sweeps/gains.toml: 1.6 to 2.0 s from its quote to its end,
#: 0.04 s of it the runs and their verdicts).
KERNEL_START_SECONDS = 0.9
#: Seconds a sweep's folder takes to write: per figure (with its summary and data dictionary: the Monte Carlo's
#: envelope, a grid's three heat maps, 1.1 to 1.6 s for those of sweeps/gains.toml) and per run (the rows of
#: runs.csv and runs.parquet; the 10,000 runs of sweeps/mass_monte_carlo.toml: 0.93 s).
WRITE_SECONDS_PER_FIGURE = 0.5
WRITE_SECONDS_PER_RUN = 5e-5
#: The least share of the runs' quoted time that what a sweep took beyond its runs must come to, to be recorded as
#: its fixed part (:func:`record_fixed`).
FIXED_SHARE = 0.5
#: Fewest runs whose judging is timed for the next quote: a smaller chunk's time is mostly the first call's
#: imports, once a process.
MIN_TIMED_RUNS = 200


@dataclass(frozen=True)
class SweepTime:
    """What a batch sweep's time is made of [s], on this machine.

    Attributes
    ----------
    simulating : float
        The compiled kernel's runs.
    judging : float
        The verdicts (and identifications) beyond what the simulation of the next chunk hides.
    overhead : float
        Loading the kernel and writing the folder.
    """

    simulating: float
    judging: float
    overhead: float

    @property
    def total(self) -> float:
        """All of it [s]."""
        return self.simulating + self.judging + self.overhead

    def text(self) -> str:
        """``"about 12 s (7 s simulating, 4 s judging each run, 1 s loading and writing)"``."""
        return (
            f"about {duration_text(self.total)} ({duration_text(self.simulating)} simulating, "
            f"{duration_text(self.judging)} judging each run, {duration_text(self.overhead)} loading and writing)"
        )


def _judge_key(base) -> str:
    samples = sample_count(base.simulation.duration, base.simulation.output_rate)
    return f"judge/{base.controller.kind.name}/{samples} samples"


def _identify_key(base) -> str:
    return f"identify/{sample_count(base.simulation.duration, base.controller.rate)} ticks"


@contextmanager
def judged(base, n_runs: int):
    """Time the ``with`` block as the judging of ``n_runs`` runs of ``base``'s sweep, for the next quote."""
    if n_runs < MIN_TIMED_RUNS:
        yield
        return
    with timed(_judge_key(base), float(n_runs)):
        yield


@contextmanager
def identified(base, n_runs: int):
    """Time the ``with`` block as the identification of ``n_runs`` runs of ``base``'s sweep (each run's least
    squares takes milliseconds: a chunk of a few is timed well)."""
    with timed(_identify_key(base), float(n_runs)):
        yield


def fixed_key(sweep) -> str:
    """The key (:mod:`rrarm.sim.measured_rates`) under which this machine records a sweep's fixed part: alike for
    sweeps of the same controller kind (its checks' imports), the same sort (a Monte Carlo draws an envelope, a
    grid of one or two keys its lines or heat maps), with or without walls (their figures) and identification
    (its imports and figure)."""
    parts = [
        sweep.base.controller.kind.name,
        "monte carlo" if sweep.kind == "monte_carlo" else f"grid of {len(sweep.grid)}",
    ]
    if sweep.base.environment is not None:
        parts.append("walls")
    if sweep.identify is not None:
        parts.append("identify")
    return "sweep fixed/" + "/".join(parts)


def figures(sweep) -> int:
    """How many figures ``sweep``'s folder draws (:func:`rrarm.io.folders.write_sweep`): a grid of two keys without
    walls its three heat maps, any other sweep one."""
    return 3 if len(sweep.grid) == 2 and sweep.base.environment is None and sweep.kind != "monte_carlo" else 1


def record_fixed(sweep, quoted: SweepTime, seconds: float) -> None:
    """Record that ``sweep``, quoted ``quoted``, took ``seconds`` from its quote to its folder written, for the
    next quote of a sweep of its sort (:func:`fixed_key`): its fixed part is what is left beyond the runs'
    simulation and judging as quoted and the rows written, where that stands out of the runs' own spread.

    Only for a whole ``rrarm sweep`` in one process, its kernel already compiled (a compile is quoted apart).
    """
    runs = quoted.simulating + quoted.judging
    record_fixed_part(fixed_key(sweep), seconds - runs - WRITE_SECONDS_PER_RUN * sweep.n_runs, runs)


def record_fixed_part(key: str, rest: float, runs: float) -> None:
    """Record ``rest`` [s], what a sweep took beyond its runs' quoted ``runs`` [s], as its sort's fixed part under
    ``key``, where it stands out of the runs' own spread (at least :data:`FIXED_SHARE` of them)."""
    # A large sweep's runs vary by more than its fixed part from one sweep to the next (the mass Monte Carlo's
    # 10,000 left 4.4 s and then nothing): what is left is its fixed part only where it is large beside them.
    if rest >= FIXED_SHARE * runs:
        record_rate(key, 1.0, max(rest, MIN_TIMED_SECONDS))


def fixed_part_seconds(key: str, fallback: float) -> float:
    """A sweep's fixed part [s]: the median this machine recorded under ``key`` (:func:`record_fixed_part`), else
    ``fallback``."""
    return 1.0 / rate_or(key, 1.0 / fallback)


def _per_run_judging(base, identify: bool) -> float:
    """Seconds of Python per run after its simulation: its verdict, and its identification in an identify sweep."""
    samples = sample_count(base.simulation.duration, base.simulation.output_rate)
    seconds = 1.0 / rate_or(_judge_key(base), 1.0 / (JUDGE_SECONDS_PER_RUN + JUDGE_SECONDS_PER_SAMPLE * samples))
    if identify:
        ticks = sample_count(base.simulation.duration, base.controller.rate)
        seconds += 1.0 / rate_or(_identify_key(base), 1.0 / (IDENTIFY_SECONDS_PER_SAMPLE * ticks))
    return seconds


def batch_sweep_time(sweep, steps_per_second: float, cores: int | None = None) -> SweepTime:
    """About how long ``rrarm sweep`` of a batch ``sweep`` takes once started, without a compile [s].

    While one chunk is judged the next is simulated (:func:`rrarm.studies.sweep.run_sweep`): both then share the
    cores, so beyond the last chunk's runs (judged alone) the judging adds its share of the cores' time.

    Parameters
    ----------
    sweep : Sweep
    steps_per_second : float
        The compiled kernel's rate over all runs (:func:`rrarm.compiled.throughput.batch_steps_per_second`).
    cores : int, optional
        Default: the cores this process may use.

    Returns
    -------
    SweepTime
    """
    cores = usable_cores() if cores is None else cores
    n = sweep.n_runs
    simulating = n * (sweep.base.simulation.duration / sweep.step) / steps_per_second
    chunks = math.ceil(n / sweep.chunk_size)
    alone = n / max(1, chunks)
    judging = _per_run_judging(sweep.base, sweep.identify is not None) * (alone + (n - alone) / max(1, cores))
    fixed = fixed_part_seconds(fixed_key(sweep), KERNEL_START_SECONDS + WRITE_SECONDS_PER_FIGURE * figures(sweep))
    return SweepTime(simulating, judging, fixed + WRITE_SECONDS_PER_RUN * n)
