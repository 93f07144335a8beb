"""The loop of the compiled batch for every kind: fixed-step RK4, one run at a time, threads over the runs.

This file is the loop's source, not a module to import: :mod:`rrarm.compiled.row_kernel`
appends to it the two dispatchers assembled from the kinds' rows
(``law_at`` calls the controller kind's law of :mod:`rrarm.compiled.kernel_laws`,
``reference_at`` the reference kind's function of :mod:`rrarm.compiled.kernel_references`)
and compiles the whole as one module, cached on disk. The placeholders below
keep this file valid Python for the linters; the assembled module replaces them.

The loop is the single-run fixed-step loop of :mod:`rrarm.sim.fixed_step`, rule
for rule, as the exercise's vectorized kernel (:mod:`rrarm.compiled.kernel`) is: the
controller at every RK4 stage (its state, if it has one, integrated with the
arm), or at the ticks on the measured state (true state plus the run's standard
normals times its noise deviations) with its saturated demand held; after every
step the stop rules of :mod:`rrarm.sim.loop`; at every output sample |e|, the
demand in force, sin and cos of q2 (and q, q', the law's state if asked); one
more sample at the end of a step where a run came within the singularity
threshold.

A run's working arrays (its state, the RK4 stages, its rows of parameters) are
used through views with no reference count (:mod:`rrarm.compiled.borrowed`):
counted, the atomic counts the inlined functions take and drop at every
stage were more than half the loop's time.
"""

import math

import numpy as np

from rrarm.sim.jit import njit
from rrarm.compiled.kernel_arm import L1, L2, REFERENCE_SIZE, REFERENCE_TIME, forward_dynamics, tip, trig
from rrarm.compiled.kernel_laws import SENSED_SIZE
from rrarm.sim.loop import ANGLE_LIMIT
from rrarm.sim.noise import NORMALS_PER_TICK
from rrarm.compiled.borrowed import borrowed

__all__ = ["run_range"]


def law_at(index, y, tr, rate, ref, c, model, sensed):  # pragma: no cover - replaced by the assembled dispatcher
    """The law of controller kind ``index``: (tau1, tau2) demanded at state ``y`` (trig ``tr``), its state's rate into ``rate``."""
    raise NotImplementedError(
        "row_loop.py is compiled by rrarm.compiled.row_kernel, which assembles law_at from the rows"
    )


def reference_at(index, t, r, out):  # pragma: no cover - replaced by the assembled dispatcher
    """The reference of reference kind ``index`` at ``t`` into ``out`` (p, p', p'')."""
    raise NotImplementedError("row_loop.py is compiled by rrarm.compiled.row_kernel, which assembles reference_at")


@njit(inline="always", error_model="numpy")
def _reference(path, t, r, ref):
    """The reference at ``t`` into ``ref`` (p, p', p''), unless ``ref`` holds it already: its slot
    :data:`REFERENCE_TIME` says for which time (an RK4 step's two middle stages share theirs, and its last
    stage's is the next step's first, so each step evaluates it twice, not four times)."""
    if ref[REFERENCE_TIME] != t:  # NaN at the start: never a match
        reference_at(path, t, r, ref)
        ref[REFERENCE_TIME] = t


@njit(inline="always", error_model="numpy")
def _derivative(law, path, t, y, dy, ref, c, r, plant, model, limit1, limit2, held, tau1, tau2, nz, sensed):
    """dy = (q', q'', z') at (t, y): the law's saturated torque (or the held one) on the plant."""
    tr = trig(y[0], y[1])  # once, for the law and the plant
    if held:
        for i in range(nz):  # a law with state runs under continuous control only
            dy[4 + i] = 0.0
    else:
        _reference(path, t, r, ref)
        demand1, demand2 = law_at(law, y, tr, dy[4:], ref, c, model, sensed)
        tau1 = min(max(demand1, -limit1), limit1)
        tau2 = min(max(demand2, -limit2), limit2)
    a1, a2 = forward_dynamics(plant, tr, y[2], y[3], tau1, tau2)
    dy[0], dy[1], dy[2], dy[3] = y[2], y[3], a1, a2


@njit(error_model="numpy")
def _record(
    i,
    t,
    y,
    run,
    path,
    law,
    r,
    c,
    plant,
    model,
    ref,
    scratch,
    sensed,
    held,
    demand1,
    demand2,
    keep,
    nz,
    errors,
    demands,
    trig_q2,
    angles,
    rates,
    states,
):
    """Sample ``i`` of run ``run`` at (t, y): |e|, the demand in force, sin q2, cos q2 (and the state if ``keep``)."""
    _reference(path, t, r, ref)
    tr = trig(y[0], y[1])
    px, py = tip(plant, tr)
    errors[run, i] = math.sqrt((ref[0] - px) ** 2 + (ref[1] - py) ** 2)
    if not held:  # the law at this state, as a single run evaluates it at its samples
        demand1, demand2 = law_at(law, y, tr, scratch, ref, c, model, sensed)
    demands[0, run, i], demands[1, run, i] = demand1, demand2
    trig_q2[0, run, i], trig_q2[1, run, i] = math.sin(y[1]), math.cos(y[1])
    if keep:
        angles[run, i, 0], angles[run, i, 1] = y[0], y[1]
        rates[run, i, 0], rates[run, i, 1] = y[2], y[3]
        for j in range(nz):
            states[run, i, j] = y[4 + j]


@njit(error_model="numpy")
def _run(
    run,
    law,
    path,
    nz,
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
    held,
    final_state,
    stats,
    errors,
    demands,
    trig_q2,
    angles,
    rates,
    states,
):
    """One run, writing its rows of the outputs (NaN after its last sample)."""
    n = 4 + nz
    # The run's working arrays, each used below through a view with no reference count (borrowed): the loop
    # would otherwise take and drop about twenty counts at every stage. ``owned`` keeps them alive to the end.
    owned = (
        Y0[run].copy(),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(max(nz, 1)),
        np.full(REFERENCE_SIZE, math.nan),  # the task reference, then the joint reference's cache
        C[run].copy(),
        R[run].copy(),
        P[run].copy(),
        M[run].copy(),
        np.zeros(SENSED_SIZE),  # no walls: the sensor reads 0, and no law switches
    )
    y, k1, k2, k3, k4, stage, measured = (
        borrowed(owned[0]),
        borrowed(owned[1]),
        borrowed(owned[2]),
        borrowed(owned[3]),
        borrowed(owned[4]),
        borrowed(owned[5]),
        borrowed(owned[6]),
    )
    scratch, ref, c, r, plant, model = (
        borrowed(owned[7]),
        borrowed(owned[8]),
        borrowed(owned[9]),
        borrowed(owned[10]),
        borrowed(owned[11]),
        borrowed(owned[12]),
    )
    sensed = borrowed(owned[13])
    limit1, limit2 = LIM[run, 0], LIM[run, 1]
    noisy = noise.shape[1] > 0
    status, n_out, t_stop = 0.0, 0, math.nan
    demand1 = demand2 = held1 = held2 = math.nan
    for k in range(n_steps + 1):
        t = k * h
        if held and k % hold_every == 0:
            base = NORMALS_PER_TICK * (k // hold_every)
            for j in range(n):
                measured[j] = y[j]
            if noisy:
                for j in range(4):
                    measured[j] += noise[run, base + j] * LIM[run, 2 + j]
            _reference(path, t, r, ref)
            demand1, demand2 = law_at(law, measured, trig(measured[0], measured[1]), scratch, ref, c, model, sensed)
            held1, held2 = min(max(demand1, -limit1), limit1), min(max(demand2, -limit2), limit2)
        if k % stride == 0:
            _record(
                n_out,
                t,
                y,
                run,
                path,
                law,
                r,
                c,
                plant,
                model,
                ref,
                scratch,
                sensed,
                held,
                demand1,
                demand2,
                keep,
                nz,
                errors,
                demands,
                trig_q2,
                angles,
                rates,
                states,
            )
            n_out += 1
        if k == n_steps:
            break
        _derivative(law, path, t, y, k1, ref, c, r, plant, model, limit1, limit2, held, held1, held2, nz, sensed)
        for j in range(n):
            stage[j] = y[j] + 0.5 * h * k1[j]
        _derivative(
            law, path, t + 0.5 * h, stage, k2, ref, c, r, plant, model, limit1, limit2, held, held1, held2, nz, sensed
        )
        for j in range(n):
            stage[j] = y[j] + 0.5 * h * k2[j]
        _derivative(
            law, path, t + 0.5 * h, stage, k3, ref, c, r, plant, model, limit1, limit2, held, held1, held2, nz, sensed
        )
        for j in range(n):
            stage[j] = y[j] + h * k3[j]
        _derivative(
            law, path, t + h, stage, k4, ref, c, r, plant, model, limit1, limit2, held, held1, held2, nz, sensed
        )
        for j in range(n):
            stage[j] = y[j] + (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        bounded = (
            abs(stage[0]) < ANGLE_LIMIT
            and abs(stage[1]) < ANGLE_LIMIT
            and abs(stage[2]) < math.inf
            and abs(stage[3]) < math.inf
        )
        if not bounded:  # a diverged run keeps its last good state, and no sample of the bad one
            status, t_stop = 2.0, (k + 1) * h
            break
        for j in range(n):
            y[j] = stage[j]
        if abs(plant[L1] * plant[L2] * math.sin(y[1])) <= threshold:  # the state where it stopped is a sample
            status, t_stop = 1.0, (k + 1) * h
            _record(
                n_out,
                t_stop,
                y,
                run,
                path,
                law,
                r,
                c,
                plant,
                model,
                ref,
                scratch,
                sensed,
                held,
                demand1,
                demand2,
                keep,
                nz,
                errors,
                demands,
                trig_q2,
                angles,
                rates,
                states,
            )
            n_out += 1
            break
    for j in range(4):
        final_state[run, j] = y[j]
    stats[run, 0], stats[run, 1], stats[run, 2] = status, n_out, t_stop
    errors[run, n_out:] = math.nan
    demands[:, run, n_out:] = math.nan
    trig_q2[:, run, n_out:] = math.nan
    if keep:
        angles[run, n_out:, :] = math.nan
        rates[run, n_out:, :] = math.nan
        states[run, n_out:, :] = math.nan
    return len(owned[0]) + len(owned[-1])  # the last use of the owners: the borrowed views die before them


@njit(cache=True, nogil=True, error_model="numpy")
def run_range(
    first,
    last,
    law,
    path,
    nz,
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
    held,
    final_state,
    stats,
    errors,
    demands,
    trig_q2,
    angles,
    rates,
    states,
):
    """Runs ``first .. last - 1``; the arguments are :func:`rrarm.compiled.row_kernel.run_rows`'s."""
    for run in range(first, last):
        _run(
            run,
            law,
            path,
            nz,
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
            held,
            final_state,
            stats,
            errors,
            demands,
            trig_q2,
            angles,
            rates,
            states,
        )
