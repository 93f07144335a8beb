"""The rates this machine's own long commands reached, recorded as they run and read back for the next estimate.

A command quotes its time before it starts ("about 25 s"). A rate measured on one machine is off by a factor of
two or more on another (the same grading took 4.5 s per submission on one 2-core machine and 1.2 s on the next),
and within one kind of work a constant cannot see what this machine does, so every long piece of work records
the rate it reached, in units of its own (simulated seconds of a controller kind, RK4 steps of a batch, random
starts of an excitation design, graded submissions, sweep runs written), under a key that says what was
measured; the next estimate of that key uses the median of the last few. A key this machine has not measured
falls back to the constant the caller holds (the project machine's, from ``benchmarks/bench_estimates.py``).

The table is one JSON file in rrarm's cache folder (:func:`rrarm.sim.cache_folder.kernel_directory`), or the
file ``$RRARM_RATES_FILE`` names. A missing, unreadable or unwritable file changes nothing but the estimate.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import time
from contextlib import contextmanager
from pathlib import Path

from .cache_folder import kernel_directory, replace_file

__all__ = [
    "RATES_FILE",
    "RATES_FILE_VARIABLE",
    "MIN_TIMED_SECONDS",
    "KEPT",
    "measured_rate",
    "record_rate",
    "rate_or",
    "timed",
]

#: The file, in rrarm's cache folder, that holds the measured rates.
RATES_FILE = "throughput.json"
#: Where the table goes when set instead (a test suite's runs of odd variants keep out of the machine's table).
RATES_FILE_VARIABLE = "RRARM_RATES_FILE"
#: Work shorter than this [s] is not recorded: timer resolution and start-up would dominate.
MIN_TIMED_SECONDS = 0.2
#: Measurements kept per key; the estimate uses their median.
KEPT = 5


def _path() -> Path:
    chosen = os.environ.get(RATES_FILE_VARIABLE)
    return Path(chosen) if chosen else kernel_directory() / RATES_FILE


def _read() -> dict:
    try:
        with open(_path()) as f:
            table = json.load(f)
    except (OSError, ValueError):
        return {}
    return table if isinstance(table, dict) else {}


def measured_rate(key: str) -> float | None:
    """The median rate the last recorded pieces of work of ``key`` reached on this machine, or None.

    Parameters
    ----------
    key : str
        What was measured, e.g. ``"run/sliding_mode/continuous"`` or ``"batch/vectorized/2"``.

    Returns
    -------
    float or None
        Units of the key's work per wall second.
    """
    rates = _read().get(key)
    if not isinstance(rates, list):
        return None
    rates = [r for r in rates if isinstance(r, (int, float)) and math.isfinite(r) and r > 0]
    return statistics.median(rates) if rates else None


def rate_or(key: str, fallback: float) -> float:
    """:func:`measured_rate` of ``key``, or ``fallback`` (units per second) where this machine has none."""
    measured = measured_rate(key)
    return fallback if measured is None else measured


def record_rate(key: str, units: float, seconds: float) -> None:
    """Add one piece of work's rate, ``units`` done in ``seconds`` of wall time, if it was long enough to time.

    The file is replaced whole (written beside it, then renamed), so a concurrent process reads the old table or
    the new one, never half of one (two that record at once may lose one of the two records, which costs only an
    estimate's sample); a failure to write is ignored.

    Parameters
    ----------
    key : str
    units : float
        The work done, in the key's units.
    seconds : float
        Its wall time [s].
    """
    if not (seconds >= MIN_TIMED_SECONDS and units > 0 and math.isfinite(units)):
        return
    try:
        table = _read()
        rates = table.get(key)
        rates = rates if isinstance(rates, list) else []
        table[key] = (rates + [units / seconds])[-KEPT:]
        replace_file(_path(), json.dumps(table, indent=1) + "\n")
    except OSError:
        pass


@contextmanager
def timed(key: str, units: float):
    """Record the wall time of the ``with`` block as ``units`` of ``key``'s work (nothing when it raises).

    Examples
    --------
    >>> with timed("example/sleep", 1.0):
    ...     pass  # too short to record: nothing is written
    """
    start = time.perf_counter()
    yield
    record_rate(key, units, time.perf_counter() - start)
