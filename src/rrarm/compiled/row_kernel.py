"""The compiled batch for every kind: a loop with the batch's own kinds assembled in, compiled once, cached on disk.

Every controller and reference kind's row names its compiled function
(:attr:`rrarm.kinds.registry.Kind.kernel`, a :class:`rrarm.kinds.registry.KernelForm`). A batch
assembles the module of its own combination (:class:`LoopKinds`: one law, one
reference, the law's state size and rows' widths, whether the arms have Coulomb
friction): :func:`assemble` writes the loop's source with that combination in it
into a module on disk, and Numba compiles it once and caches it beside that file.

* Without walls, the loop is :mod:`rrarm.compiled.lane_loop`: its block of kinds is
  replaced by the law and reference imported under the loop's names, the widths
  as constants, and generated functions that load one run's numbers from the
  block as tuples of known length (so that the stages vectorize across runs).
* Against walls, :mod:`rrarm.compiled.contact_loop` gets the same block of kinds, plus
  the number of walls (each written out, so that its loops over runs vectorize) and the law
  on one run's arrays for a run's steps alone, and the lane loop's references spliced in.

The module's name is a hash of everything it compiles from (the loop, the laws,
the references, the arm's functions, the generated code and Numba's version),
so a changed law is never served from a stale cache: a second process, or a
second ``rrarm sweep``, loads the compiled code from disk in about a second.

The exercise's own law on a circle or a fixed point, without friction, still
runs on its hand-written vectorized kernel (:mod:`rrarm.compiled.kernel`) through
:func:`rrarm.simulate_batch`'s own arguments; every other kind runs here.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..sim.jit import COMPILING, NUMBA_AVAILABLE, num_threads
from .kernel_arm import ARM_ROW
from .kernel_folder import KERNEL_DIRECTORY_VARIABLE, kernel_directory, replace_file
from .throughput import record_steps_per_second

__all__ = [
    "LoopKinds",
    "assemble",
    "run_rows",
    "run_contact_rows",
    "LOOPS",
    "kernel_directory",
    "KERNEL_DIRECTORY_VARIABLE",
]

_HERE = Path(__file__).resolve().parent
_SIM = _HERE.parent / "sim"
#: The loops a module is assembled from: without walls (:mod:`rrarm.compiled.lane_loop`) and with them
#: (:mod:`rrarm.compiled.contact_loop`), both running runs side by side in blocks.
LOOPS = {"rows": _HERE / "lane_loop.py", "contact": _HERE / "contact_loop.py"}
# The sources the assembled module compiles from beside its loop: a change to any of them is a new module.
_SOURCES = (
    _HERE / "kernel.py",
    _HERE / "kernel_arm.py",
    _HERE / "kernel_laws.py",
    _HERE / "kernel_interaction.py",
    _HERE / "kernel_references.py",
    _HERE / "kernel_walls.py",
    _HERE / "borrowed.py",
    _SIM / "branchless.py",
    _SIM / "jit.py",
    _SIM / "loop.py",
    _SIM / "noise.py",
    _SIM / "trig.py",
)
#: The lines of the lane loop between which its kinds go.
_KINDS_START = "# ---- the kinds: replaced by rrarm.compiled.row_kernel when it assembles the loop"
_KINDS_END = "# ---- the kinds end"
#: The lines between which the lane loop's references go, in both loops.
_LANES_START = "# ---- the lanes' references"
_LANES_END = "# ---- the lanes' references end"
_loaded: dict = {}


@dataclass(frozen=True)
class LoopKinds:
    """What an assembled loop is compiled for: its controller and reference kind.

    Attributes
    ----------
    law, reference : str
        ``"module:function"`` of the law and the reference (:attr:`rrarm.kinds.registry.KernelForm.function`).
    states : int
        The law's state size (0: stateless).
    elbow : int or None
        The law's row entry holding its elbow, for a law that reads the joint reference
        (:attr:`rrarm.kinds.registry.KernelForm.elbow`).
    law_width, reference_width : int
        The widths of the two rows of parameters (the lane loop loads them as tuples of that many numbers).
    plant_coulomb, model_coulomb : bool
        Whether the plant (the model) of some run has Coulomb friction, or the law reads the model's v_c
        (:attr:`rrarm.kinds.registry.KernelForm.reads_coulomb_velocity`): without, the lane loop hands on arm rows
        that stop before v_c, and the compiled code leaves the friction's tanh out
        (:func:`rrarm.compiled.kernel_arm.forward_dynamics`).
    walls : int
        The number of walls, for the loop with walls (0: the loop without).
    """

    law: str
    reference: str
    states: int = 0
    elbow: int | None = None
    law_width: int = 0
    reference_width: int = 0
    plant_coulomb: bool = True
    model_coulomb: bool = True
    walls: int = 0


def _imports(kinds: LoopKinds, law_name: str, reference_name: str) -> list[str]:
    lines = []
    for target, name in ((kinds.law, law_name), (kinds.reference, reference_name)):
        module, function = target.split(":")
        lines.append(f"from {module} import {function} as {name}  # noqa: E402")
    return lines


def _numbers(expression: str, count: int) -> str:
    """A tuple display of ``expression.format(i)`` for i < count (a 1-tuple keeps its comma)."""
    items = [expression.format(i) for i in range(count)]
    return "(" + ", ".join(items) + ("," if count == 1 else "") + ")"


def _function(signature: str, doc: str, body: list[str]) -> list[str]:
    return ["", "", '@njit(inline="always", error_model="numpy")', f"def {signature}:", f'    """{doc}"""', *body]


def _lane_kinds(kinds: LoopKinds) -> list[str]:
    """The lane loop's block of kinds: the law and reference, the widths, and the loaders of one run's numbers."""
    n = 4 + kinds.states
    lines = [
        "# ---- the kinds: the batch's own, assembled by rrarm.compiled.row_kernel",
        *_imports(kinds, "law_at", "reference_at"),
        f"STATES = {kinds.states}",
        f"LAW_ROW_WIDTH = {kinds.law_width}",
        f"REFERENCE_ROW_WIDTH = {kinds.reference_width}",
        f"ELBOW = {-1 if kinds.elbow is None else kinds.elbow}",
    ]
    lines += _function(
        "lane_stage_state(X, j, scale)",
        "Run ``j``'s state at an RK4 stage.",
        [f"    return {_numbers('X[(_Y + {0}) * LANES + j] + scale * X[(_K + {0}) * LANES + j]', n)}"],
    )
    if kinds.elbow is None:  # no inverse kinematics compiled for a law that reads no joint reference
        joint = ["    return math.nan, math.nan, math.nan, math.nan, math.nan, math.nan"]
    else:
        lines.insert(1, "from rrarm.compiled.kernel_arm import joint_reference  # noqa: E402")
        joint = ["    return joint_reference(arm, task, elbow)"]
    lines += _function("joint_reference_at(arm, task, elbow)", "The joint reference of ``task``.", joint)
    for name, rows, coulomb in (("plant", "_PLANT", kinds.plant_coulomb), ("model", "_MODEL", kinds.model_coulomb)):
        width = len(ARM_ROW) if coulomb else ARM_ROW.index("coulomb_velocity")
        loads = _numbers(f"X[({rows} + {{0}}) * LANES + j]", width)
        lines += _function(f"lane_{name}(X, j)", f"Run ``j``'s {name}.", [f"    return {loads}"])
    lines += _function(
        "lane_law_row(X, j)",
        "Run ``j``'s law row.",
        [f"    return {_numbers('X[(_C + {0}) * LANES + j]', kinds.law_width)}"],
    )
    lines += _function(
        "lane_reference_row(X, j)",
        "Run ``j``'s reference row.",
        [f"    return {_numbers('X[(_R + {0}) * LANES + j]', kinds.reference_width)}"],
    )
    body = [f"    s{i} = X[(_SUM + {4 + i}) * LANES + j]" for i in range(kinds.states)]  # every load first
    for i in range(kinds.states):
        body += [
            f"    r{i} = 0.0 if held else rate[{i}]",
            f"    X[(_K + {4 + i}) * LANES + j] = r{i}",
            f"    X[(_SUM + {4 + i}) * LANES + j] = (0.0 if first else s{i}) + weight * r{i}",
        ]
    lines += _function(
        "store_law_rate(X, j, rate, first, weight, held)",
        "The law state's rate into the K and SUM rows.",
        body or ["    return None"],
    )
    body = [
        f"    y{i}, s{i} = X[(_Y + {4 + i}) * LANES + j], X[(_SUM + {4 + i}) * LANES + j]" for i in range(kinds.states)
    ]
    body += [
        f"    X[(_Y + {4 + i}) * LANES + j] = y{i} + h / 6.0 * s{i} if move else y{i}" for i in range(kinds.states)
    ]
    lines += _function(
        "step_law_state(X, j, h, move)",
        "The law's state to the RK4 step's end where the run ``move``s.",
        body or ["    return None"],
    )
    return lines + ["", "", ""]


def _contact_kinds(kinds: LoopKinds) -> list[str]:
    """The loop with walls' block of kinds: the lane loop's, the number of walls, and the law and reference on one
    run's arrays (for its steps alone)."""
    lines = _lane_kinds(kinds)[:-3] + [f"WALLS = {kinds.walls}"]
    lines.insert(1, "from rrarm.compiled.kernel_walls import wall_force  # noqa: E402")
    if kinds.elbow is not None:
        lines.insert(1, "from rrarm.compiled.kernel_arm import cached_joint_reference  # noqa: E402")
    body = [] if kinds.elbow is None else [f"    cached_joint_reference(model, ref, c[{kinds.elbow}])"]
    body.append("    tau1, tau2, z = law_at(y, tr, ref, c, model, sensed)")
    body += [f"    rate[{i}] = z[{i}]" for i in range(kinds.states)]
    body.append("    return tau1, tau2")
    # A call, not inlined: the law compiled once for the four places a run's steps alone evaluate it.
    lines += [
        "",
        "",
        '@njit(error_model="numpy")',
        "def law_on_arrays(y, tr, rate, ref, c, model, sensed):",
        '    """The law at ``y``: (tau1, tau2), its state\'s rate into ``rate``, the joint reference into ``ref``."""',
        *body,
    ]
    lines += _function(
        "reference_on_arrays(t, r, out)",
        "The task reference at ``t`` into ``out[0:6]``.",
        ["    out[0], out[1], out[2], out[3], out[4], out[5] = reference_at(t, r)"],
    )
    # The walls written out one by one: a loop over them would be the innermost loop, which LLVM's vectorizer
    # tries (and declines) instead of the loop over runs around it.
    force = []
    for i in range(kinds.walls):
        force += [
            f"    x{i}, y{i} = wall_force(_lane_wall(X, j, {i}), px, py, vx, vy)",
            f"    in{i} = X[(_CONTACT + {i}) * LANES + j] > 0.5",
        ]
    sums = [" + ".join(f"({axis}{i} if in{i} else 0.0)" for i in range(kinds.walls)) or "0.0" for axis in "xy"]
    lines += _function(
        "lane_walls_force(X, j, px, py, vx, vy)",
        "The force on run ``j``'s tip of its walls in contact [N]: each wall's, left out by a select out of contact.",
        force + [f"    return {sums[0]}, {sums[1]}"],
    )
    at_end = []
    for i in range(kinds.walls):
        at_end += [
            f"    wall{i} = _lane_wall(X, j, {i})",
            f"    g{i}, d{i} = event_value(wall{i}, px, py, vx, vy), penetration_rate(wall{i}, vx, vy)",
            f"    in{i} = X[(_CONTACT + {i}) * LANES + j] > 0.5",
            f"    g_start{i}, d_start{i} = X[(_G_START + {i}) * LANES + j], X[(_D_START + {i}) * LANES + j]",
            f"    X[(_G_END + {i}) * LANES + j], X[(_D_END + {i}) * LANES + j] = g{i}, d{i}",
        ]
    quiet = " and ".join(
        f"not _crossed(in{i}, g_start{i}, g{i}) and not _turned(in{i}, d_start{i}, d{i})" for i in range(kinds.walls)
    )
    lines += _function(
        "lane_walls_at_end(X, j, px, py, vx, vy)",
        "Each of run ``j``'s walls' event value and penetration rate at the step's end into their rows, and whether"
        " none crossed or turned.",
        at_end + [f"    return {quiet or 'True'}"],
    )
    return lines + ["", "", ""]


def _between(text: str, start: str, end: str) -> tuple[str, str, str]:
    """``text`` split at the lines ``start`` (its first line) and ``end``: what is before, between and after."""
    head, rest = text.split(start, 1)
    middle, tail = rest.split(end, 1)
    return head, middle, tail


def _source(kinds: LoopKinds, loop: str = "rows") -> str:
    """The assembled module's source: the loop with the batch's kinds in it (and, with walls, the lane loop's
    references)."""
    text = LOOPS[loop].read_text()
    if loop == "contact":
        _, lanes, _ = _between(LOOPS["rows"].read_text(), _LANES_START, _LANES_END)
        head, _, tail = _between(text, _LANES_START, _LANES_END)
        text = head + _LANES_START + lanes + _LANES_END + tail
        blocks = _contact_kinds(kinds)
    else:
        blocks = _lane_kinds(kinds)
    head, _, tail = _between(text, _KINDS_START, _KINDS_END)
    return head + "\n".join(blocks) + tail.lstrip("\n")


def assemble(kinds: LoopKinds, loop: str = "rows"):
    """The compiled module running ``kinds``' law and reference, written and imported once.

    Parameters
    ----------
    kinds : LoopKinds
    loop : {"rows", "contact"}
        The loop without walls (:mod:`rrarm.compiled.lane_loop`) or with them (:mod:`rrarm.compiled.contact_loop`).

    Returns
    -------
    module
        With ``run_blocks(first, last, ...)`` over blocks of runs.
    """
    source = _source(kinds, loop)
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


def _whole_blocks(a, padded: int) -> np.ndarray:
    """Rows per run ``a``, shape (N, width), as a loop takes them: float64, C-contiguous and writable, the last row
    repeated up to ``padded`` rows (whole blocks).

    Writable although the loop only reads them: Numba types a read-only array apart, so a read-only input (a row
    broadcast to every run) compiled the whole loop a second time, 7 to 20 s on the project machine.
    """
    a = np.require(a, dtype=float, requirements=["C", "W"])
    return a if a.shape[0] == padded else np.concatenate([a, np.repeat(a[-1:], padded - a.shape[0], axis=0)])


def run_rows(module, states: int, C, R, P, M, LIM, Y0, noise, n_steps, h, hold_every, stride, threshold, keep):
    """Every run through the assembled lane loop; returns (final_state, stats, errors, demands, trig_q2, angles, rates, states).

    Parameters
    ----------
    module
        From :func:`assemble` with ``loop="rows"``.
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
    from .kernel import LANES

    n = C.shape[0]
    padded = -(-n // LANES) * LANES  # whole blocks, filled up with copies of the last run

    noise = np.zeros((padded, 0)) if noise is None else _whole_blocks(noise, padded)
    outputs = _outputs(padded, n_steps // stride + 2, keep, states, 3)
    arguments = (
        *(_whole_blocks(a, padded) for a in (C, R, P, M, LIM, Y0)),
        noise,
        *_schedule(n_steps, h, hold_every, stride, threshold, keep),
    )
    _run_threaded(module.run_blocks, module.__name__, padded // LANES, n * n_steps, arguments, outputs)
    final_state, stats, errors, demands, trig_q2, angles, rates, z = outputs
    kept = slice(None, n) if keep else slice(None)
    return (
        final_state[:n],
        stats[:n],
        errors[:n],
        demands[:, :n],
        trig_q2[:, :n],
        angles[kept],
        rates[kept],
        z[kept][..., :states],
    )


def _schedule(n_steps, h, hold_every, stride, threshold, keep) -> tuple:
    """The arguments both loops take after their inputs: steps, step [s], steps per tick (at least 1), steps per
    sample, the singularity threshold [m^2], whether to keep the states, and whether torques are held."""
    return n_steps, float(h), max(hold_every, 1), stride, float(threshold), bool(keep), hold_every > 0


def _outputs(n: int, n_out: int, keep: bool, states: int, stats: int) -> tuple:
    """The arrays a loop fills, allocated empty for ``n`` runs of ``n_out`` samples: (final state, stats with
    ``stats`` columns, |e|, demands, sin/cos q2, q, q', the law's state; the last three (1, 1, .) unless ``keep``)."""
    shape = (n, n_out) if keep else (1, 1)
    return (
        np.empty((n, 4)),
        np.empty((n, stats)),
        np.empty((n, n_out)),
        np.empty((2, n, n_out)),
        np.empty((2, n, n_out)),
        np.empty((*shape, 2)),
        np.empty((*shape, 2)),
        np.empty((*shape, max(states, 1))),
    )


def _run_threaded(run, name: str, n: int, steps: int, arguments: tuple, outputs: tuple) -> None:
    """``run(first, last, ...)`` over items 0 .. n - 1 (runs or blocks of them) on the threads, and the loop's rate
    (``steps`` RK4 steps in all) recorded for the next quote."""
    # Nothing to run: compiles the loop, or loads it from the cache, so that the timing below is the loop's alone.
    run(0, 0, *arguments, *outputs)
    start = time.perf_counter()
    threads = min(num_threads(), n)
    if threads <= 1:
        run(0, n, *arguments, *outputs)
    else:
        # Chunks of a few per thread, so a thread whose runs stop early takes more.
        size = max(1, -(-n // (4 * threads)))
        with ThreadPoolExecutor(max_workers=threads) as pool:
            futures = [pool.submit(run, a, min(a + size, n), *arguments, *outputs) for a in range(0, n, size)]
            for future in futures:
                future.result()
    if COMPILING:  # the plain-Python stand-ins' rate is not the compiled batch's
        elapsed = time.perf_counter() - start
        # Under the loop's own name too (its combination of kinds, its version), which the next estimate prefers.
        kernel = "contact" if name.startswith("rrarm_contact_") else "rows"
        for key in (kernel, name):
            record_steps_per_second(key, threads, float(steps), elapsed)


def run_contact_rows(
    module,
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
    states, C, R, P, M, Y0, noise, n_steps, h, hold_every, stride, threshold, keep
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
    from .kernel import LANES

    n = C.shape[0]
    padded = -(-n // LANES) * LANES  # whole blocks, filled up with copies of the last run

    noise = np.zeros((padded, 0)) if noise is None else _whole_blocks(noise, padded)
    force_noise = np.zeros((padded, 0)) if force_noise is None else _whole_blocks(force_noise, padded)
    outputs = _outputs(padded, n_steps // stride + 2, keep, states, 5) + (
        np.empty((padded, capacity)),
        np.empty((padded, capacity)),
    )
    arguments = (
        states,
        *(_whole_blocks(a, padded) for a in (C, R, P, M, LIM, Y0)),
        noise,
        *_schedule(n_steps, h, hold_every, stride, threshold, keep),
        *(_whole_blocks(a, padded) for a in (walls, initial_contact)),
        force_noise,
        *(_whole_blocks(a, padded) for a in (switches, phases)),
    )
    _run_threaded(module.run_blocks, module.__name__, padded // LANES, n * n_steps, arguments, outputs)
    final_state, stats, errors, demands, trig_q2, angles, rates, z, event_times, event_codes = outputs
    kept = slice(None, n) if keep else slice(None)
    return (
        final_state[:n],
        stats[:n],
        errors[:n],
        demands[:, :n],
        trig_q2[:, :n],
        angles[kept],
        rates[kept],
        z[kept][..., :states],
        event_times[:n],
        event_codes[:n],
    )
