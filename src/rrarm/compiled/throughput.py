"""How fast the compiled batch ran on this machine: measured by its calls, read back for the time estimates.

A sweep quotes its time before it starts ("10,000 runs of 10 s, about 16 s").
A constant rate measured on one machine is off by a factor of three or more on
another (an AVX-512 core against a Zen 1 core that splits each 256-bit
instruction in two), so every batch call long enough to time well records the
rate it reached, RK4 steps of all its runs per second, beside the compiled
kernels (:func:`rrarm.compiled.kernel_folder.kernel_directory`); the next estimate
uses the median of the last few. Compiling the kernel, or loading it from the
cache, is timed apart (a call over no runs first), so the rate is the loop's.

A missing, unreadable or unwritable file changes nothing but the estimate,
which then falls back to the constants of :mod:`rrarm.sim.limits`.
"""

from __future__ import annotations

import json
import math
import statistics

from .kernel_folder import kernel_directory, replace_file
from ..sim.limits import duration_text

__all__ = [
    "measured_steps_per_second",
    "record_steps_per_second",
    "THROUGHPUT_FILE",
    "MIN_TIMED_SECONDS",
    "batch_seconds",
    "batch_steps_per_second",
    "BATCH_STEPS_PER_SECOND",
    "ROWS_STEPS_PER_SECOND",
    "FALLBACK_STEPS_PER_SECOND",
    "COMPILE_SECONDS",
    "compiled_on_disk",
]

#: The file, in the kernels' folder, that holds the measured rates.
THROUGHPUT_FILE = "throughput.json"
#: Calls shorter than this [s] are not recorded: timer resolution and start-up would dominate.
MIN_TIMED_SECONDS = 0.2
#: Measurements kept per kernel and thread count; the estimate uses their median.
_KEPT = 5


def _key(kernel: str, threads: int) -> str:
    return f"{kernel}/{threads}"


def _path():
    return kernel_directory() / THROUGHPUT_FILE


def _read() -> dict:
    try:
        with open(_path()) as f:
            table = json.load(f)
    except (OSError, ValueError):
        return {}
    return table if isinstance(table, dict) else {}


def measured_steps_per_second(kernel: str, threads: int) -> float | None:
    """The median rate the last calls of ``kernel`` on ``threads`` threads reached here, or None if none recorded.

    Parameters
    ----------
    kernel : {"vectorized", "rows"}
    threads : int

    Returns
    -------
    float or None
        RK4 steps per second, summed over a call's runs.
    """
    rates = _read().get(_key(kernel, threads))
    if not isinstance(rates, list):
        return None
    rates = [r for r in rates if isinstance(r, (int, float)) and math.isfinite(r) and r > 0]
    return statistics.median(rates) if rates else None


def record_steps_per_second(kernel: str, threads: int, steps: float, seconds: float) -> None:
    """Add one call's rate, ``steps`` RK4 steps (over all its runs) in ``seconds``, if it was long enough to time.

    The file is replaced whole (written beside it, then renamed), so a concurrent process reads the old
    table or the new one, never half of one; a failure to write is ignored: it only costs an estimate.
    """
    if not (seconds >= MIN_TIMED_SECONDS and steps > 0):
        return
    try:
        path = _path()
        table = _read()
        rates = table.get(_key(kernel, threads))
        rates = rates if isinstance(rates, list) else []
        table[_key(kernel, threads)] = (rates + [steps / seconds])[-_KEPT:]
        replace_file(path, json.dumps(table, indent=1) + "\n")
    except OSError:
        pass


# ---------------------------------------------------------------- what a batch will take

#: RK4 steps per second the compiled batch makes over all runs on the project's two Zen 1 cores, for the
#: estimates of a machine that has recorded none of its own (rrarm.compiled.throughput). Measured: 6.4e6 in
#: benchmarks/bench_sim.py (10,000 runs of 1 s), 5.3e6 in benchmarks/bench_kinds.py (400 runs of 10 s); the
#: previous machine's AVX-512 cores made 2.0e7.
BATCH_STEPS_PER_SECOND = 6.0e6

#: The same loop in plain Python, where Numba cannot load (measured: 8,400-10,100 run-steps/s, 8-32 runs of 1 s).
FALLBACK_STEPS_PER_SECOND = 1.0e4

#: RK4 steps per second of the loop of every kind (rrarm.compiled.row_kernel), one run per thread, on two cores
#: (benchmarks/bench_kinds.py: 0.64-1.09e6 over the kinds, 400 runs of 10 s, on the Zen 1 cores; 0.74-1.12e6
#: on the previous machine's).
ROWS_STEPS_PER_SECOND = 8.0e5

#: Seconds the first use of each compiled kernel takes on a new machine (then cached on disk;
#: benchmarks/bench_compile.py).
COMPILE_SECONDS = {"vectorized": 14.0, "rows": 26.0}


def batch_seconds(n_runs: float, n_steps: float, *, compiled: bool = True, kernel: str = "vectorized") -> str:
    """Rough wall time of ``n_runs`` runs of ``n_steps`` RK4 steps each in the batch, as text.

    ``compiled`` False: the plain-Python fallback; ``kernel``: "vectorized" (the exercise's law) or "rows"
    (every other kind). Compiled, the rate is the one this machine's last calls of that kernel reached
    (this module), where any were recorded; else the project machine's
    (:data:`BATCH_STEPS_PER_SECOND`, :data:`ROWS_STEPS_PER_SECOND`).
    """
    if kernel not in COMPILE_SECONDS:
        raise ValueError(f"kernel must be one of {', '.join(COMPILE_SECONDS)}, got {kernel!r}")
    return duration_text(float(n_runs) * n_steps / batch_steps_per_second(kernel, compiled=compiled))


def batch_steps_per_second(kernel: str, *, compiled: bool = True) -> float:
    """RK4 steps per second, over all runs, that :func:`batch_seconds` assumes for ``kernel``."""
    if not compiled:
        return FALLBACK_STEPS_PER_SECOND
    from ..sim.jit import num_threads  # here, not above: importing rrarm loads no Numba

    measured = measured_steps_per_second(kernel, num_threads())
    if measured is not None:
        return measured
    return BATCH_STEPS_PER_SECOND if kernel == "vectorized" else ROWS_STEPS_PER_SECOND


def compiled_on_disk(dispatcher) -> bool | None:
    """Whether Numba's cache on disk holds ``dispatcher`` compiled for this machine's processor.

    Read from the cache's index as Numba itself reads it (its source stamp checked, so an edited source counts
    as not compiled), and matched against this machine's target, so that a command says "plus about 26 s to
    compile" only when it will compile. None when it cannot tell (no cache, a Numba whose cache is laid out
    otherwise): the caller then says the compile may happen.

    Parameters
    ----------
    dispatcher : numba dispatcher
        A function compiled with ``cache=True``.

    Returns
    -------
    bool or None
    """
    import pickle

    try:
        index = dispatcher._cache._cache_file._load_index()
        here = dispatcher.targetctx.codegen().magic_tuple()
    except (AttributeError, OSError, EOFError, pickle.UnpicklingError, TypeError, ValueError):
        return None
    return any(isinstance(key, tuple) and len(key) > 1 and key[1] == here for key in index)
