"""The compiled batch for every kind: the loop of :mod:`rrarm.compiled.row_loop` with the kinds' functions assembled in.

Every controller and reference kind's row names its compiled function
(:attr:`rrarm.kinds.registry.Kind.kernel`, a :class:`rrarm.kinds.registry.KernelForm`);
:func:`assemble` writes the loop's source followed by two dispatchers that
call them by index, one branch per function given, into a module on disk, and
Numba compiles it once and caches it beside that file. A batch assembles the
module of its own combination of kinds (one law, one reference), so the
dispatchers are one call each, inlined into the loop with the law and the
reference (measured, 400 runs of 10 s: 27 to 36 % more RK4 steps per second
than one module branching over every kind, and a first compile of 7 to 9 s
against 10 s). The module's name is a hash of everything it compiles from
(the loop, the laws, the references, the arm's functions, the dispatchers and
Numba's version), so a changed law is never served from a stale cache: a
second process, or a second ``rrarm sweep``, loads the compiled code from disk
in well under a second.

The exercise's own law on a circle or a fixed point, without friction, runs
on the vectorized kernel (:mod:`rrarm.compiled.kernel`, four runs per instruction);
every other kind runs here, one run at a time per thread.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from ..sim.jit import COMPILING, NUMBA_AVAILABLE, num_threads
from .kernel_folder import KERNEL_DIRECTORY_VARIABLE, kernel_directory, replace_file
from .throughput import record_steps_per_second

__all__ = ["assemble", "run_rows", "run_contact_rows", "LOOPS", "kernel_directory", "KERNEL_DIRECTORY_VARIABLE"]

_HERE = Path(__file__).resolve().parent
_SIM = _HERE.parent / "sim"
#: The loops a module is assembled from: without walls, and with them (:mod:`rrarm.compiled.contact_loop`).
LOOPS = {"rows": _HERE / "row_loop.py", "contact": _HERE / "contact_loop.py"}
# The sources the assembled module compiles from beside its loop: a change to any of them is a new module.
_SOURCES = (
    _HERE / "kernel_arm.py",
    _HERE / "kernel_laws.py",
    _HERE / "kernel_interaction.py",
    _HERE / "kernel_references.py",
    _HERE / "kernel_walls.py",
    _HERE / "borrowed.py",
    _SIM / "jit.py",
    _SIM / "loop.py",
    _SIM / "noise.py",
)
_loaded: dict = {}


def _dispatcher(name: str, signature: str, forms: list, what: str) -> list[str]:
    """Source lines of ``name(index, ...)``: one branch per row, calling each row's function."""
    arguments = signature.split(", ", 1)[1]
    lines = [
        "",
        "",
        '@njit(inline="always", error_model="numpy")',
        f"def {name}({signature}):",
        f'    """{what}, assembled from the rows: index i calls row i\'s function."""',
    ]
    for i, _ in enumerate(forms):
        lines += [f"    if index == {i}:", f"        return _{name}_{i}({arguments})"]
    lines.append("    return " + ("math.nan, math.nan" if name == "law_at" else "None"))
    return lines


def _source(laws: list[str], references: list[str], loop: str = "rows") -> str:
    """The assembled module's source: the loop, then imports of the rows' functions and the two dispatchers."""
    lines = [
        LOOPS[loop].read_text(),
        "",
        "# ---- assembled from the kinds' rows by rrarm.compiled.row_kernel",
    ]
    for name, functions in (("law_at", laws), ("reference_at", references)):
        for i, target in enumerate(functions):
            module, function = target.split(":")
            lines.append(f"from {module} import {function} as _{name}_{i}  # noqa: E402")
    lines += _dispatcher(
        "law_at", "index, y, tr, rate, ref, c, model, sensed", laws, "The law of controller kind ``index``"
    )
    lines += _dispatcher("reference_at", "index, t, r, out", references, "The reference of reference kind ``index``")
    return "\n".join(lines) + "\n"


def assemble(laws: list[str], references: list[str], loop: str = "rows"):
    """The compiled module running ``laws[i]`` and ``references[j]`` by index, written and imported once.

    Parameters
    ----------
    laws, references : list of str
        ``"module:function"`` of each controller and reference kind, in registry order.
    loop : {"rows", "contact"}
        The loop without walls (:mod:`rrarm.compiled.row_loop`) or with them (:mod:`rrarm.compiled.contact_loop`).

    Returns
    -------
    module
        With ``run_range``.
    """
    source = _source(laws, references, loop)
    digest = hashlib.sha256(source.encode())
    for source_file in _SOURCES:
        digest.update(source_file.read_bytes())
    if NUMBA_AVAILABLE:
        import numba

        digest.update(numba.__version__.encode())
    name = f"rrarm_{loop}_{digest.hexdigest()[:16]}"
    if name in _loaded:
        return _loaded[name]
    path = kernel_directory() / f"{name}.py"
    if not path.exists() or path.read_text() != source:
        # Written whole, then renamed: a concurrent process never imports half a file; an unchanged file keeps
        # its time stamp, which Numba's cache checks.
        replace_file(path, source)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _loaded[name] = module
    return module


def run_rows(
    module,
    law: int,
    path: int,
    states: int,
    C,
    R,
    P,
    M,
    LIM,
    Y0,
    noise,
    n_steps,
    h,
    hold_every,
    stride,
    threshold,
    keep,
):
    """Every run through the assembled loop; returns (final_state, stats, errors, demands, trig_q2, angles, rates, states).

    Parameters
    ----------
    module
        From :func:`assemble`.
    law, path : int
        The controller and reference kinds' indices.
    states : int
        nz, the law's state size (0 for a stateless law).
    C, R : ndarray, shape (N, wc), (N, wr)
        The law's and the reference's parameter rows.
    P, M : ndarray, shape (N, 12)
        Plant and model (:data:`rrarm.compiled.kernel_arm.ARM_ROW`).
    LIM : ndarray, shape (N, 6)
        Torque limits [N m] (inf for none), then the noise deviations of q1, q2 [rad], q1', q2' [rad/s].
    Y0 : ndarray, shape (N, 4 + states)
        Initial state, with the law's.
    noise : ndarray, shape (N, NORMALS_PER_TICK * ticks), or None
    n_steps, h, hold_every, stride, threshold, keep
        As :func:`rrarm.compiled.kernel.run_kernel`.

    Returns
    -------
    tuple
        As :func:`rrarm.compiled.kernel.run_kernel`, then the law's state at the samples, shape (N, K_out + 1, states)
        (or (1, 1, states) unless ``keep``).
    """
    arguments, outputs = _loop_call(
        law, path, states, C, R, P, M, LIM, Y0, noise, n_steps, h, hold_every, stride, threshold, keep, 3
    )
    _run_threaded(module, C.shape[0], n_steps, arguments, outputs)
    final_state, stats, errors, demands, trig_q2, angles, rates, z = outputs
    return final_state, stats, errors, demands, trig_q2, angles, rates, z[..., :states]


def _loop_call(law, path, states, C, R, P, M, LIM, Y0, noise, n_steps, h, hold_every, stride, threshold, keep, stats):
    """The arguments both loops' ``run_range`` take after the run range, and the outputs they fill:
    (final state, stats with ``stats`` columns, |e|, demands, sin/cos q2, q, q', the law's state)."""
    n = C.shape[0]
    n_out = n_steps // stride + 2
    noise = np.zeros((n, 0)) if noise is None else np.ascontiguousarray(noise, dtype=float)
    shape = (n, n_out) if keep else (1, 1)
    outputs = (
        np.empty((n, 4)),
        np.empty((n, stats)),
        np.empty((n, n_out)),
        np.empty((2, n, n_out)),
        np.empty((2, n, n_out)),
        np.empty((*shape, 2)),
        np.empty((*shape, 2)),
        np.empty((*shape, max(states, 1))),
    )
    arguments = (
        law,
        path,
        states,
        *(np.ascontiguousarray(a, dtype=float) for a in (C, R, P, M, LIM, Y0)),
        noise,
        n_steps,
        float(h),
        max(hold_every, 1),
        stride,
        float(threshold),
        bool(keep),
        hold_every > 0,
    )
    return arguments, outputs


def _run_threaded(module, n: int, n_steps: int, arguments: tuple, outputs: tuple) -> None:
    """``module.run_range`` over runs 0 .. n - 1 on the threads, and the loop's rate recorded for the next quote."""
    # No runs: compiles the loop, or loads it from the cache, so that the timing below is the loop's alone.
    module.run_range(0, 0, *arguments, *outputs)
    start = time.perf_counter()
    threads = min(num_threads(), n)
    if threads <= 1:
        module.run_range(0, n, *arguments, *outputs)
    else:
        # Chunks of a few runs per thread, so a thread whose runs stop early takes more.
        size = max(1, -(-n // (4 * threads)))
        with ThreadPoolExecutor(max_workers=threads) as pool:
            futures = [
                pool.submit(module.run_range, a, min(a + size, n), *arguments, *outputs) for a in range(0, n, size)
            ]
            for future in futures:
                future.result()
    if COMPILING:  # the plain-Python stand-ins' rate is not the compiled batch's
        elapsed = time.perf_counter() - start
        # Under the loop's own name too (its combination of kinds, its version), which the next estimate prefers.
        kernel = "contact" if module.__name__.startswith("rrarm_contact_") else "rows"
        for key in (kernel, module.__name__):
            record_steps_per_second(key, threads, float(n) * n_steps, elapsed)


def run_contact_rows(
    module,
    law: int,
    path: int,
    states: int,
    C,
    R,
    P,
    M,
    LIM,
    Y0,
    noise,
    n_steps,
    h,
    hold_every,
    stride,
    threshold,
    keep,
    walls,
    initial_contact,
    force_noise,
    switches,
    phases,
    capacity: int,
):
    """Every run through the assembled loop with walls (:mod:`rrarm.compiled.contact_loop`).

    Parameters
    ----------
    module
        From :func:`assemble` with ``loop="contact"``.
    law, path, states, C, R, P, M, Y0, noise, n_steps, h, hold_every, stride, threshold, keep
        As :func:`run_rows`.
    LIM : ndarray, shape (N, 8)
        As :func:`run_rows`'s, then the force sensor's noise deviations [N] (x, y).
    walls : ndarray, shape (N, n_walls * WALL_WIDTH)
        Each run's walls (:func:`rrarm.compiled.kernel_walls.wall_rows`).
    initial_contact : ndarray, shape (N, n_walls)
        1 where a wall holds the tip at t = 0.
    force_noise : ndarray, shape (N, 2 * ticks), or None
        The force sensor's standard normals per tick (x, y).
    switches : ndarray, shape (N, m)
        The instants a law switches at [s], increasing, +inf past a run's last (m >= 1).
    phases : ndarray, shape (N, m + 1)
        The law's phase before the first switch and after each.
    capacity : int
        Contact events recorded per run; a run with more stops as an integrator failure.

    Returns
    -------
    tuple
        As :func:`run_rows` (``stats`` then has the number of events and the failure's reason,
        :data:`rrarm.compiled.contact_loop.FAILURE_CHATTER`, as columns 3 and 4), then the events' times [s]
        and codes (+(wall + 1) onset, -(wall + 1) loss), each shape (N, capacity), NaN and 0 after a run's last.
    """
    n = C.shape[0]
    arguments, outputs = _loop_call(
        law, path, states, C, R, P, M, LIM, Y0, noise, n_steps, h, hold_every, stride, threshold, keep, 5
    )
    force_noise = np.zeros((n, 0)) if force_noise is None else np.ascontiguousarray(force_noise, dtype=float)
    arguments += (
        *(np.ascontiguousarray(a, dtype=float) for a in (walls, initial_contact)),
        force_noise,
        *(np.ascontiguousarray(a, dtype=float) for a in (switches, phases)),
    )
    outputs += (np.empty((n, capacity)), np.empty((n, capacity)))
    _run_threaded(module, n, n_steps, arguments, outputs)
    final_state, stats, errors, demands, trig_q2, angles, rates, z, event_times, event_codes = outputs
    return final_state, stats, errors, demands, trig_q2, angles, rates, z[..., :states], event_times, event_codes
