"""The loop of the compiled batch for every kind: fixed-step RK4 over blocks of runs, SIMD across runs.

This file is the loop's source, not a module to import: :mod:`rrarm.compiled.row_kernel`
replaces its block of kinds (between the two ``# ---- the kinds`` lines) with
the batch's own controller and reference kind (their functions of
:mod:`rrarm.compiled.kernel_laws` and :mod:`rrarm.compiled.kernel_references`, the
law's state size, its rows' widths, and the functions that load one run's
numbers from the block) and compiles the whole as one module, cached on
disk. The placeholders below keep this file valid Python for the linters.

The loop is the exercise's vectorized kernel (:mod:`rrarm.compiled.kernel`)
with any kind's law and reference in it: runs go in blocks of
:data:`rrarm.compiled.kernel.LANES`, side by side in one array whose rows lie
at distances fixed when compiling (the state, the RK4 sums, the reference at
the step's three instants, bookkeeping, then the parameters); every RK4 stage
is one loop over the block's runs whose body loads one run's numbers into
tuples, calls the law (a pure function of numbers, inlined), and writes the
derivative back. With no library call and no branch in that body (angles by
:func:`rrarm.sim.trig.sincos`, tanh and atan2 by :mod:`rrarm.sim.branchless`,
choices as selects) LLVM compiles it to packed AVX instructions, four runs per
instruction. The reference and, for a joint-space law, its inverse kinematics
are evaluated for the whole block at the step's middle and end together (its
start is the last step's end), and each stage loads the three instants' and
selects its own.

Rule for rule it is the single-run fixed-step loop of :mod:`rrarm.sim.fixed_step`:
the controller at every RK4 stage (its state, if it has one, integrated with the
arm), or at the ticks on the measured state (true state plus the run's standard
normals times its noise deviations) with its saturated demand held; after every
step the stop rules of :mod:`rrarm.sim.loop`; at every output sample |e|, the
demand in force, sin and cos of q2 (and q, q', the law's state if asked); one
more sample at the end of a step where a run came within the singularity
threshold. A run that stops keeps its state while the rest of its block goes on.
"""

import math

import numpy as np

from rrarm.compiled.kernel import LANES
from rrarm.compiled.kernel_arm import L1, L2, REFERENCE_WIDTH, forward_dynamics, tip, trig
from rrarm.sim.jit import njit
from rrarm.sim.loop import ANGLE_LIMIT
from rrarm.sim.noise import NORMALS_PER_TICK
from rrarm.sim.trig import sincos

__all__ = ["run_blocks"]

# ---- the kinds: replaced by rrarm.compiled.row_kernel when it assembles the loop
#: The law's state size (an adaptive law's nine estimates; 0: stateless).
STATES = 0
#: The widths of the law's and the reference's rows of parameters.
LAW_ROW_WIDTH = 1
REFERENCE_ROW_WIDTH = 1
#: The law's row entry holding its elbow (+1 up, -1 down) for the joint reference; -1: it reads none.
ELBOW = -1


def law_at(y, tr, ref, c, model, sensed):  # pragma: no cover - replaced when assembled
    """The law: (tau1, tau2, rate) at state ``y`` (:mod:`rrarm.compiled.kernel_laws`)."""
    raise NotImplementedError("lane_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


def reference_at(t, r):  # pragma: no cover - replaced when assembled
    """The task reference (p, p', p'') at ``t`` (:mod:`rrarm.compiled.kernel_references`)."""
    raise NotImplementedError("lane_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


def lane_stage_state(X, j, scale):  # pragma: no cover - replaced when assembled
    """Run ``j``'s state at an RK4 stage, the step's start plus ``scale`` times the K rows, as a tuple."""
    raise NotImplementedError("lane_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


def lane_law_row(X, j):  # pragma: no cover - replaced when assembled
    """Run ``j``'s law parameters, as a tuple."""
    raise NotImplementedError("lane_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


def lane_reference_row(X, j):  # pragma: no cover - replaced when assembled
    """Run ``j``'s reference parameters, as a tuple."""
    raise NotImplementedError("lane_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


def store_law_rate(X, j, rate, first, weight, held):  # pragma: no cover - replaced when assembled
    """The law state's rate into run ``j``'s K rows and, weighted, its RK4 sums (0 under held torques)."""
    raise NotImplementedError("lane_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


def step_law_state(X, j, h, move):  # pragma: no cover - replaced when assembled
    """Run ``j``'s law state to the RK4 step's end (the start plus h/6 times the sums) where ``move``."""
    raise NotImplementedError("lane_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


def joint_reference_at(arm, task, elbow):  # pragma: no cover - replaced when assembled
    """The joint reference of ``task`` (:func:`rrarm.compiled.kernel_arm.joint_reference`), or NaN for a law
    that reads none."""
    raise NotImplementedError("lane_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


def lane_plant(X, j):  # pragma: no cover - replaced when assembled
    """Run ``j``'s plant, a row of :data:`rrarm.compiled.kernel_arm.ARM_ROW` (without v_c: no Coulomb friction)."""
    raise NotImplementedError("lane_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


def lane_model(X, j):  # pragma: no cover - replaced when assembled
    """Run ``j``'s model of the arm, as :func:`lane_plant`."""
    raise NotImplementedError("lane_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


# ---- the kinds end
#: The state's size: q1, q2, q1', q2', then the law's own.
N_STATE = 4 + STATES
# A block is one flat array, row r of run j at X[r * LANES + j]: its rows lie at distances known when compiling,
# even in the functions the block is passed to (a 2-D argument's row length is known only at run time, and LLVM
# then needs overlap checks between the rows and leaves the loops over runs scalar). Working rows: the state at
# the step's start, the last stage's derivative, the RK4 sums, the state the law is evaluated at off the stages
# (a tick's measurement, a sample), the reference (the law's REFERENCE_WIDTH numbers) at the step's start, middle
# and end, the rows kept aside while the law runs off the stages, bookkeeping; then the parameter rows.
_Y = 0
_K = _Y + N_STATE
_SUM = _K + N_STATE
_MEASURED = _SUM + N_STATE
_REF = _MEASURED + N_STATE
_SAVED = _REF + 3 * REFERENCE_WIDTH
_BOOK = _SAVED + 3 * N_STATE
(
    _ALIVE,
    _STATUS,
    _N_OUT,
    _T_STOP,
    _JUST_STOPPED,
    _RECORD_NOW,
    _HELD1,
    _HELD2,
    _DEMAND1,
    _DEMAND2,
    _REC1,
    _REC2,
    _ERROR,
    _SIN_Q2,
    _COS_Q2,
) = range(_BOOK, _BOOK + 15)
_C = _BOOK + 15
_R = _C + LAW_ROW_WIDTH
_PLANT = _R + REFERENCE_ROW_WIDTH
_MODEL = _PLANT + 12
_LIMIT1, _LIMIT2, _Q_STD1, _Q_STD2, _QD_STD1, _QD_STD2 = range(_MODEL + 12, _MODEL + 18)
_BLOCK_ROWS = _MODEL + 18
#: What the laws of chapter 8 read beside the state: no force sensor, no switching phase.
_NOTHING_SENSED = (0.0, 0.0, 0.0)


# ---- the lanes' references: the loop with walls (rrarm.compiled.contact_loop) is assembled with these too
@njit(inline="always", error_model="numpy")
def _lane_reference(X, j, slot):
    """Run ``j``'s reference (REFERENCE_WIDTH numbers) in reference slot ``slot`` (0: the step's start, 1: its
    middle, 2: its end). All three slots are loaded and one chosen by selects: a load at a row known only at run
    time would leave LLVM unable to tell it from the rows the stage stores, and the loop over runs scalar."""
    w = REFERENCE_WIDTH
    return (
        _select(slot, X[(_REF) * LANES + j], X[(_REF + w) * LANES + j], X[(_REF + 2 * w) * LANES + j]),
        _select(slot, X[(_REF + 1) * LANES + j], X[(_REF + w + 1) * LANES + j], X[(_REF + 2 * w + 1) * LANES + j]),
        _select(slot, X[(_REF + 2) * LANES + j], X[(_REF + w + 2) * LANES + j], X[(_REF + 2 * w + 2) * LANES + j]),
        _select(slot, X[(_REF + 3) * LANES + j], X[(_REF + w + 3) * LANES + j], X[(_REF + 2 * w + 3) * LANES + j]),
        _select(slot, X[(_REF + 4) * LANES + j], X[(_REF + w + 4) * LANES + j], X[(_REF + 2 * w + 4) * LANES + j]),
        _select(slot, X[(_REF + 5) * LANES + j], X[(_REF + w + 5) * LANES + j], X[(_REF + 2 * w + 5) * LANES + j]),
        _select(slot, X[(_REF + 6) * LANES + j], X[(_REF + w + 6) * LANES + j], X[(_REF + 2 * w + 6) * LANES + j]),
        _select(slot, X[(_REF + 7) * LANES + j], X[(_REF + w + 7) * LANES + j], X[(_REF + 2 * w + 7) * LANES + j]),
        _select(slot, X[(_REF + 8) * LANES + j], X[(_REF + w + 8) * LANES + j], X[(_REF + 2 * w + 8) * LANES + j]),
        _select(slot, X[(_REF + 9) * LANES + j], X[(_REF + w + 9) * LANES + j], X[(_REF + 2 * w + 9) * LANES + j]),
        _select(slot, X[(_REF + 10) * LANES + j], X[(_REF + w + 10) * LANES + j], X[(_REF + 2 * w + 10) * LANES + j]),
        _select(slot, X[(_REF + 11) * LANES + j], X[(_REF + w + 11) * LANES + j], X[(_REF + 2 * w + 11) * LANES + j]),
    )


@njit(inline="always", error_model="numpy")
def _select(slot, start, middle, end):
    return start if slot == 0 else (middle if slot == 1 else end)


@njit(inline="always", error_model="numpy")
def _trig(q1, q2):
    """(s1, c1, s2, c2, s12, c12), as :func:`rrarm.compiled.kernel_arm.trig`, with no library call."""
    s1, c1 = sincos(q1)
    s2, c2 = sincos(q2)
    s12, c12 = sincos(q1 + q2)  # not by angle addition: see rrarm.compiled.kernel._trig
    return s1, c1, s2, c2, s12, c12


@njit(inline="always", error_model="numpy")
def _end_to_start(X):
    """The step's end (reference slot 2) into slot 0: the next step's start."""
    for i in range(REFERENCE_WIDTH):
        for j in range(LANES):
            X[(_REF + i) * LANES + j] = X[(_REF + 2 * REFERENCE_WIDTH + i) * LANES + j]


@njit(inline="always", error_model="numpy")
def _store_reference(X, j, base, task, joint):
    """A task reference (6 numbers) and its joint reference (6) into run ``j``'s rows ``base`` onwards.

    ``base`` must be a constant where this is inlined: rows at distances known when compiling. (A helper that
    returned the twelve numbers as one tuple left the loops over runs below scalar, 1.5 times slower.)
    """
    X[base * LANES + j], X[(base + 1) * LANES + j] = task[0], task[1]
    X[(base + 2) * LANES + j], X[(base + 3) * LANES + j] = task[2], task[3]
    X[(base + 4) * LANES + j], X[(base + 5) * LANES + j] = task[4], task[5]
    X[(base + 6) * LANES + j], X[(base + 7) * LANES + j] = joint[0], joint[1]
    X[(base + 8) * LANES + j], X[(base + 9) * LANES + j] = joint[2], joint[3]
    X[(base + 10) * LANES + j], X[(base + 11) * LANES + j] = joint[4], joint[5]


@njit(error_model="numpy")
def _references_ahead(X, t_middle, t_end):
    """Every run's reference at the step's middle and end into slots 1 and 2: the task reference, then the joint
    reference by inverse kinematics for a law that reads one (NaN for one that does not).

    Both instants in one loop body: each is a chain of dependent divisions and square roots (a joint-space law's
    inverse kinematics; the circle's sincos), and two independent chains overlap in the pipeline. Measured in
    pairs against the vectorized kernel: joint_pd 0.68 -> 0.78 of it, operational_space 0.86 -> 0.93.
    """
    for j in range(LANES):
        elbow = X[(_C + max(ELBOW, 0)) * LANES + j]
        middle = reference_at(t_middle, lane_reference_row(X, j))
        end = reference_at(t_end, lane_reference_row(X, j))
        joint_middle = joint_reference_at(lane_model(X, j), middle, elbow)
        joint_end = joint_reference_at(lane_model(X, j), end, elbow)
        _store_reference(X, j, _REF + REFERENCE_WIDTH, middle, joint_middle)
        _store_reference(X, j, _REF + 2 * REFERENCE_WIDTH, end, joint_end)


@njit(inline="always", error_model="numpy")
def _reference_at_start(X, t):
    """Every run's reference at ``t`` into slot 0, the step's start (at the first step, and after a stop; every
    other step starts where the last one ended): :func:`_references_ahead` at ``t`` twice, its end copied. One
    evaluation wasted, where a function of its own compiled a third copy of the reference (the inverse
    kinematics: 10 s more of a joint-space law's first compile)."""
    _references_ahead(X, t, t)
    _end_to_start(X)


# ---- the lanes' references end
# A call, not inlined: the law, the plant and the friction's tanh are compiled once, here, for the four RK4
# stages and the law off the stages (each inlined copy of the law cost about 10 s of first compile).
@njit(error_model="numpy")
def _evaluate(X, stage, h, held):
    """Stage ``stage`` (0..3) of classical RK4 for every run of a block.

    The stage's state is the step's start plus (0, h/2, h/2, h) times the previous stage's derivative; its
    derivative goes into the K rows and, weighted (1, 2, 2, 1), into the sums. ``held``: the torques held since
    the last tick apply; else the law's, saturated, at this stage. The first stage's demand goes into the REC rows.
    The stage's reference is slot 0, 1 or 2 (the step's start, middle, end) by the stage.
    """
    scale = 0.0 if stage == 0 else (0.5 * h if stage < 3 else h)
    weight = 2.0 if stage == 1 or stage == 2 else 1.0
    first = stage == 0
    slot = 0 if stage == 0 else (1 if stage < 3 else 2)
    for j in range(LANES):
        # Every load first, then selects: a load under a condition would stop the vectorizer.
        ref = _lane_reference(X, j, slot)
        sum1, sum2 = X[_SUM * LANES + j], X[(_SUM + 1) * LANES + j]
        sum3, sum4 = X[(_SUM + 2) * LANES + j], X[(_SUM + 3) * LANES + j]
        held1, held2 = X[_HELD1 * LANES + j], X[_HELD2 * LANES + j]
        limit1, limit2 = X[_LIMIT1 * LANES + j], X[_LIMIT2 * LANES + j]
        rec1, rec2 = X[_REC1 * LANES + j], X[_REC2 * LANES + j]
        y = lane_stage_state(X, j, scale)
        tr = _trig(y[0], y[1])
        demand1, demand2, rate = law_at(y, tr, ref, lane_law_row(X, j), lane_model(X, j), _NOTHING_SENSED)
        tau1 = held1 if held else min(max(demand1, -limit1), limit1)
        tau2 = held2 if held else min(max(demand2, -limit2), limit2)
        a1, a2 = forward_dynamics(lane_plant(X, j), tr, y[2], y[3], tau1, tau2)
        # The first stage's demand is the law at the step's start: a sample's demand, for free.
        X[_REC1 * LANES + j] = demand1 if first else rec1
        X[_REC2 * LANES + j] = demand2 if first else rec2
        X[_K * LANES + j], X[(_K + 1) * LANES + j] = y[2], y[3]
        X[(_K + 2) * LANES + j], X[(_K + 3) * LANES + j] = a1, a2
        X[_SUM * LANES + j] = (0.0 if first else sum1) + weight * y[2]
        X[(_SUM + 1) * LANES + j] = (0.0 if first else sum2) + weight * y[3]
        X[(_SUM + 2) * LANES + j] = (0.0 if first else sum3) + weight * a1
        X[(_SUM + 3) * LANES + j] = (0.0 if first else sum4) + weight * a2
        store_law_rate(X, j, rate, first, weight, held)


@njit(inline="always", error_model="numpy")
def _law_on_measured(X, held):
    """The law's demand, into the REC rows, at the state in the MEASURED rows and the step start's reference.

    The first RK4 stage from the MEASURED state with K = 0 gives it: the state, K and the sums are kept aside
    meanwhile and put back. (Every integer a compiled call is given is made an int64 here and below: a literal
    would compile the callee once more for each value it is given.)
    """
    for i in range(N_STATE):
        for j in range(LANES):
            X[(_SAVED + i) * LANES + j] = X[(_Y + i) * LANES + j]
            X[(_SAVED + N_STATE + i) * LANES + j] = X[(_K + i) * LANES + j]
            X[(_SAVED + 2 * N_STATE + i) * LANES + j] = X[(_SUM + i) * LANES + j]
            X[(_Y + i) * LANES + j] = X[(_MEASURED + i) * LANES + j]
            X[(_K + i) * LANES + j] = 0.0
    _evaluate(X, np.int64(0), 0.0, held)
    for i in range(N_STATE):
        for j in range(LANES):
            X[(_Y + i) * LANES + j] = X[(_SAVED + i) * LANES + j]
            X[(_K + i) * LANES + j] = X[(_SAVED + N_STATE + i) * LANES + j]
            X[(_SUM + i) * LANES + j] = X[(_SAVED + 2 * N_STATE + i) * LANES + j]


@njit(inline="always", error_model="numpy")
def _law_at_state(X, held):
    """The law's demand at every run's true state, into the REC rows (where no stage gives it)."""
    for i in range(N_STATE):
        for j in range(LANES):
            X[(_MEASURED + i) * LANES + j] = X[(_Y + i) * LANES + j]
    _law_on_measured(X, held)


@njit(inline="always", error_model="numpy")
def _tick(X, noise, start, tick, held):
    """The controller at a tick: its demand on the measured state, held (saturated) until the next tick.

    ``noise`` holds each run's standard normals, NORMALS_PER_TICK per tick (no columns: noise-free).
    """
    noisy = noise.shape[1] > 0
    base = NORMALS_PER_TICK * tick
    for i in range(N_STATE):
        for j in range(LANES):
            X[(_MEASURED + i) * LANES + j] = X[(_Y + i) * LANES + j]
    if noisy:
        for j in range(LANES):
            X[_MEASURED * LANES + j] += noise[start + j, base] * X[_Q_STD1 * LANES + j]
            X[(_MEASURED + 1) * LANES + j] += noise[start + j, base + 1] * X[_Q_STD2 * LANES + j]
            X[(_MEASURED + 2) * LANES + j] += noise[start + j, base + 2] * X[_QD_STD1 * LANES + j]
            X[(_MEASURED + 3) * LANES + j] += noise[start + j, base + 3] * X[_QD_STD2 * LANES + j]
    _law_on_measured(X, held)
    for j in range(LANES):
        demand1, demand2, limit1, limit2 = (
            X[_REC1 * LANES + j],
            X[_REC2 * LANES + j],
            X[_LIMIT1 * LANES + j],
            X[_LIMIT2 * LANES + j],
        )
        X[_DEMAND1 * LANES + j], X[_DEMAND2 * LANES + j] = demand1, demand2
        X[_HELD1 * LANES + j] = min(max(demand1, -limit1), limit1)
        X[_HELD2 * LANES + j] = min(max(demand2, -limit2), limit2)


@njit(inline="always", error_model="numpy")
def _finish_step(X, h, t_next, threshold):
    """Every live run takes its RK4 step to ``t_next``; a run stops where it diverges or |det J| <= threshold.

    Returns the number of runs still going and the number that stopped at a singularity in this step (counted here,
    in the loop over runs: summed afterwards from their rows, each load waited for the masked store before it).
    """
    going, stopped = 0, 0
    for j in range(LANES):
        n1, n2 = (
            X[_Y * LANES + j] + h / 6.0 * X[_SUM * LANES + j],
            X[(_Y + 1) * LANES + j] + h / 6.0 * X[(_SUM + 1) * LANES + j],
        )
        n3, n4 = (
            X[(_Y + 2) * LANES + j] + h / 6.0 * X[(_SUM + 2) * LANES + j],
            X[(_Y + 3) * LANES + j] + h / 6.0 * X[(_SUM + 3) * LANES + j],
        )
        y1, y2, y3, y4 = X[_Y * LANES + j], X[(_Y + 1) * LANES + j], X[(_Y + 2) * LANES + j], X[(_Y + 3) * LANES + j]
        alive, status, t_stop = (
            X[_ALIVE * LANES + j] > 0.5,
            X[_STATUS * LANES + j],
            X[_T_STOP * LANES + j],
        )  # every load before the selects
        bounded = abs(n1) < ANGLE_LIMIT and abs(n2) < ANGLE_LIMIT and abs(n3) < math.inf and abs(n4) < math.inf
        sin_q2, _ = sincos(n2)
        regular = abs(X[(_PLANT + L1) * LANES + j] * X[(_PLANT + L2) * LANES + j] * sin_q2) > threshold
        stop = alive and not (bounded and regular)
        # A run stopped at a singularity keeps the state where it stopped; a diverged one its last good state.
        move = alive and bounded
        X[_Y * LANES + j], X[(_Y + 1) * LANES + j] = (n1 if move else y1), (n2 if move else y2)
        X[(_Y + 2) * LANES + j], X[(_Y + 3) * LANES + j] = (n3 if move else y3), (n4 if move else y4)
        X[_JUST_STOPPED * LANES + j] = 1.0 if stop and bounded else 0.0
        X[_RECORD_NOW * LANES + j] = 1.0 if move else 0.0  # here: whether the run moves
        X[_STATUS * LANES + j] = (1.0 if bounded else 2.0) if stop else status
        X[_T_STOP * LANES + j] = t_next if stop else t_stop
        X[_ALIVE * LANES + j] = 0.0 if stop or not alive else 1.0
        going += 0 if stop or not alive else 1
        stopped += 1 if stop and bounded else 0
        # The whole state moved here, its flag in a register: a second loop over the state's rows reading the flag
        # back from its row ran scalar, each load stalled on the masked store just before it (the exercise's law
        # 0.83 -> 0.93 of the vectorized kernel's speed).
        step_law_state(X, j, h, move)
    return going, stopped


@njit(error_model="numpy")
def _record(X, start, keep, errors, trig_q2, angles, rates, states):
    """|e|, sin q2 and cos q2 (q, q' and the law's state if ``keep``) of the runs marked in RECORD_NOW, at their
    next sample. The sample's reference is the one in the step start's slot. Called once per sample, not inlined."""
    for j in range(LANES):  # every run, into the block: vectorized
        q1, q2 = X[_Y * LANES + j], X[(_Y + 1) * LANES + j]
        tr = trig(q1, q2)  # the C library's: once per sample, where compiling sincos inline costs more than it saves
        px, py = tip(lane_plant(X, j), tr)
        ex, ey = X[_REF * LANES + j] - px, X[(_REF + 1) * LANES + j] - py
        X[_ERROR * LANES + j] = math.sqrt(ex * ex + ey * ey)
        X[_SIN_Q2 * LANES + j], X[_COS_Q2 * LANES + j] = tr[2], tr[3]
    for j in range(LANES):  # the marked ones out
        if X[_RECORD_NOW * LANES + j] > 0.5:
            i = int(X[_N_OUT * LANES + j])
            errors[start + j, i] = X[_ERROR * LANES + j]
            trig_q2[0, start + j, i], trig_q2[1, start + j, i] = X[_SIN_Q2 * LANES + j], X[_COS_Q2 * LANES + j]
            if keep:
                angles[start + j, i, 0], angles[start + j, i, 1] = X[_Y * LANES + j], X[(_Y + 1) * LANES + j]
                rates[start + j, i, 0], rates[start + j, i, 1] = X[(_Y + 2) * LANES + j], X[(_Y + 3) * LANES + j]
                for s in range(STATES):
                    states[start + j, i, s] = X[(_Y + 4 + s) * LANES + j]
            X[_N_OUT * LANES + j] += 1.0


@njit(inline="always", error_model="numpy")
def _record_demand(X, held, start, demands):
    """The demand in force at the sample just recorded: the held one, or the law's from the REC rows."""
    for j in range(LANES):
        if X[_RECORD_NOW * LANES + j] > 0.5:
            i = int(X[_N_OUT * LANES + j]) - 1
            demands[0, start + j, i] = X[_DEMAND1 * LANES + j] if held else X[_REC1 * LANES + j]
            demands[1, start + j, i] = X[_DEMAND2 * LANES + j] if held else X[_REC2 * LANES + j]


@njit(error_model="numpy")
def _block(
    C,
    R,
    P,
    M,
    LIM,
    Y0,
    noise,
    start,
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
    """Runs ``start .. start + LANES - 1``, side by side, writing their rows of the outputs."""
    lanes = LANES
    X = np.zeros(_BLOCK_ROWS * lanes)
    for j in range(lanes):
        run = start + j
        for r in range(N_STATE):
            X[(_Y + r) * LANES + j] = Y0[run, r]
        X[_ALIVE * LANES + j] = 1.0
        X[_T_STOP * LANES + j] = np.nan
        for r in range(LAW_ROW_WIDTH):
            X[(_C + r) * LANES + j] = C[run, r]
        for r in range(REFERENCE_ROW_WIDTH):
            X[(_R + r) * LANES + j] = R[run, r]
        for r in range(12):
            X[(_PLANT + r) * LANES + j], X[(_MODEL + r) * LANES + j] = P[run, r], M[run, r]
        for r in range(6):
            X[(_LIMIT1 + r) * LANES + j] = LIM[run, r]
    start_time = math.nan  # the time the step start's reference slot holds
    going = lanes  # the runs still going (counted at each step's end)
    for k in range(n_steps + 1):
        t = k * h
        if start_time != t:
            _reference_at_start(X, t)
            start_time = t
        if held and k % hold_every == 0:
            _tick(X, noise, start, k // hold_every, held)
        sample = k % stride == 0
        if sample:
            for j in range(lanes):
                X[_RECORD_NOW * LANES + j] = X[_ALIVE * LANES + j]
            _record(X, start, keep, errors, trig_q2, angles, rates, states)
        if k == n_steps:
            if sample:  # the last sample: no step follows whose first stage would give its demand
                if not held:
                    _law_at_state(X, held)
                _record_demand(X, held, start, demands)
            break
        if going == 0:
            break
        _references_ahead(X, t + 0.5 * h, t + h)
        for stage in range(4):
            _evaluate(X, stage, h, held)
        if sample:
            _record_demand(X, held, start, demands)
        t_next = (k + 1) * h
        going, stopped = _finish_step(X, h, t_next, threshold)
        if t_next == t + h:  # the next step's start is this one's end
            _end_to_start(X)
            start_time = t_next
        if stopped > 0:  # the state where a run stopped at a singularity is a sample of its own
            for j in range(lanes):
                X[_RECORD_NOW * LANES + j] = X[_JUST_STOPPED * LANES + j]
                X[_JUST_STOPPED * LANES + j] = 0.0
            if start_time != t_next:
                _reference_at_start(X, t_next)
                start_time = t_next
            _record(X, start, keep, errors, trig_q2, angles, rates, states)
            if not held:
                _law_at_state(X, held)
            _record_demand(X, held, start, demands)
    for j in range(lanes):
        run = start + j
        for r in range(4):
            final_state[run, r] = X[(_Y + r) * LANES + j]
        stats[run, 0], stats[run, 1], stats[run, 2] = (
            X[_STATUS * LANES + j],
            X[_N_OUT * LANES + j],
            X[_T_STOP * LANES + j],
        )
        # The outputs are allocated empty: what follows a run's last sample is NaN, written here.
        n_out = int(X[_N_OUT * LANES + j])
        errors[run, n_out:] = np.nan
        demands[:, run, n_out:] = np.nan
        trig_q2[:, run, n_out:] = np.nan
        if keep:
            angles[run, n_out:, :] = np.nan
            rates[run, n_out:, :] = np.nan
            states[run, n_out:, :] = np.nan


@njit(cache=True, nogil=True, error_model="numpy")
def run_blocks(
    first,
    last,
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
    """Blocks ``first .. last - 1`` (runs ``LANES * first`` onwards); the arguments are
    :func:`rrarm.compiled.row_kernel.run_rows`'s, every input padded to whole blocks."""
    for b in range(first, last):
        _block(
            C,
            R,
            P,
            M,
            LIM,
            Y0,
            noise,
            b * LANES,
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
