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

from ..sim.limits import duration_text
from ..sim.measured_rates import KEPT, MIN_TIMED_SECONDS, RATES_FILE, measured_rate, record_rate

__all__ = [
    "measured_steps_per_second",
    "record_steps_per_second",
    "THROUGHPUT_FILE",
    "MIN_TIMED_SECONDS",
    "KEPT",
    "batch_seconds",
    "batch_steps_per_second",
    "BATCH_STEPS_PER_SECOND",
    "ROWS_STEPS_PER_SECOND",
    "FALLBACK_STEPS_PER_SECOND",
    "COMPILE_SECONDS",
    "CONTACT_STEPS_PER_SECOND",
    "compiled_on_disk",
]

#: The file, in the kernels' folder, that holds the measured rates (those of every other long command too).
THROUGHPUT_FILE = RATES_FILE


def _key(kernel: str, threads: int) -> str:
    return f"{kernel}/{threads}"


def measured_steps_per_second(kernel: str, threads: int) -> float | None:
    """The median rate the last calls of ``kernel`` on ``threads`` threads reached here, or None if none recorded.

    Parameters
    ----------
    kernel : {"vectorized", "rows", "contact"}
    threads : int

    Returns
    -------
    float or None
        RK4 steps per second, summed over a call's runs.
    """
    return measured_rate(_key(kernel, threads))


def record_steps_per_second(kernel: str, threads: int, steps: float, seconds: float) -> None:
    """Add one call's rate, ``steps`` RK4 steps (over all its runs) in ``seconds``, if it was long enough to time
    (:func:`rrarm.sim.measured_rates.record_rate`)."""
    record_rate(_key(kernel, threads), steps, seconds)


# ---------------------------------------------------------------- what a batch will take

#: RK4 steps per second the compiled batch makes over all runs on the project's machine, for the estimates of a
#: machine that has recorded none of its own (rrarm.compiled.throughput). Measured on the two AVX-512 cores of
#: 2026-12: 2.6e7 in benchmarks/bench_sim.py (10,000 runs of 1 s), 3.3e7 in benchmarks/bench_kinds.py (400 runs
#: of 10 s, as a sweep's chunks run); the earlier Zen 1 cores made 6.4e6.
BATCH_STEPS_PER_SECOND = 3.0e7

#: The same loop in plain Python, where Numba cannot load (measured: 8,400-10,100 run-steps/s, 8-32 runs of 1 s).
FALLBACK_STEPS_PER_SECOND = 1.0e4

#: RK4 steps per second of the loop of every kind (rrarm.compiled.lane_loop, four runs per instruction), on two
#: cores, before this machine has recorded its own (benchmarks/bench_kinds.py --repeat 5, 400 runs of 10 s,
#: 2026-12-25: 1.6-1.8e7 for the task-space laws and sliding mode, 1.5-1.6e7 the joint-space laws, 1.0-1.1e7 the
#: adaptive ones; the kernel 1.95e7): within a factor 1.5 of every law.
ROWS_STEPS_PER_SECOND = 1.4e7

#: Seconds the first use of each compiled kernel takes on a new machine (then cached on disk): 7.2 s
#: (benchmarks/bench_compile.py), 15-21 s for a combination of kinds on the loop of every kind (a joint-space law)
#: and 47-56 s on the loop with walls (force control; a fresh interpreter with empty caches, two rounds alternated
#: with the tree before the laws were inlined by LLVM, 2026-12-25: 24-27 s and 54-62 s there). The loop with walls
#: compiles the law into its block's stages, its tick and a run's steps alone.
COMPILE_SECONDS = {"vectorized": 7.5, "rows": 17.0, "contact": 48.0}

#: RK4 steps per second of the loop with walls (rrarm.compiled.contact_loop), on two cores
#: (benchmarks/bench_kinds.py --repeat 5, 2026-12-25, 400 runs of 10 s of each interaction law's first shipped
#: scenario): 6.0e6 for direct force control sampled at every step, 1.0-1.2e7 for the others (impedance ticking
#: at 1 kHz too): within a factor 1.5 of each.
CONTACT_STEPS_PER_SECOND = 8.5e6


def batch_seconds(n_runs: float, n_steps: float, *, compiled: bool = True, kernel: str = "vectorized") -> str:
    """Rough wall time of ``n_runs`` runs of ``n_steps`` RK4 steps each in the batch, as text.

    ``compiled`` False: the plain-Python fallback; ``kernel``: "vectorized" (the exercise's law), "rows"
    (every other kind) or "contact" (against walls). Compiled, the rate is the one this machine's last calls of that kernel reached
    (this module), where any were recorded; else the project machine's
    (:data:`BATCH_STEPS_PER_SECOND`, :data:`ROWS_STEPS_PER_SECOND`).
    """
    if kernel not in COMPILE_SECONDS:
        raise ValueError(f"kernel must be one of {', '.join(COMPILE_SECONDS)}, got {kernel!r}")
    return duration_text(float(n_runs) * n_steps / batch_steps_per_second(kernel, compiled=compiled))


def batch_steps_per_second(kernel: str, *, compiled: bool = True, module: str | None = None) -> float:
    """RK4 steps per second, over all runs, that :func:`batch_seconds` assumes for ``kernel``.

    ``module``: the name of the loop of every kind assembled for a batch's combination of kinds
    (:func:`rrarm.compiled.row_kernel.assemble`), whose own rate is taken where this machine measured it: the
    kinds' laws differ (a joint-space law's inverse kinematics at every stage halves the rate), and a changed
    loop is a new name, so a rate measured before it is not taken for it.
    """
    if not compiled:
        return FALLBACK_STEPS_PER_SECOND
    from ..sim.jit import num_threads  # here, not above: importing rrarm loads no Numba

    for key in ([module] if module else []) + [kernel]:
        measured = measured_steps_per_second(key, num_threads())
        if measured is not None:
            return measured
    return {"vectorized": BATCH_STEPS_PER_SECOND, "contact": CONTACT_STEPS_PER_SECOND}.get(
        kernel, ROWS_STEPS_PER_SECOND
    )


def compiled_on_disk(dispatcher) -> bool | None:
    """Whether Numba's cache on disk holds ``dispatcher`` compiled for this machine's processor.

    Read from the cache's index as Numba itself reads it (its source stamp checked, so an edited source counts
    as not compiled), and matched against this machine's target, so that a command says "plus about 8 s to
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
