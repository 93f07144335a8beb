"""The loop of the compiled batch against walls: fixed-step RK4 with each contact onset and loss located in its step.

This file is the loop's source, not a module to import for its loop: :mod:`rrarm.compiled.row_kernel`
replaces its block of kinds with the batch's own (as for :mod:`rrarm.compiled.lane_loop`, the loop
without walls, plus the number of walls and the law on arrays for a run's steps alone) and its block
of the lanes' references with the lane loop's, and compiles the whole as one module, cached on disk.
The placeholders below keep this file valid Python for the linters.

Runs go in blocks of :data:`rrarm.compiled.kernel.LANES`, side by side, as in the loop without walls.
Every step is first taken by the whole block together, each run in its own contact phase: the four
RK4 stages and, at the step's end, each wall's event value and penetration rate, vectorized across
runs (walls, phases and the law's choices as selects). A run whose step crosses no event keeps it.
A run whose step may have one (an event value across 0, a penetration rate that turned, a switch of
its law inside the step, a step that diverged) takes that step again alone, as :func:`rrarm.simulate`
runs walls (:mod:`rrarm.sim.contact`):

* each wall is in contact or not, and that phase is part of the run's state: within a phase the
  right-hand side is smooth, the plant is B q'' + C q' + N = tau - J^T h_e with h_e the force the tip
  exerts on the walls in contact (:mod:`rrarm.compiled.kernel_walls`), and a law with a force sensor
  reads h_e (``sensed``);
* a step whose end finds a wall's event value min(delta, f_n / k) across 0 from its phase's side is
  split there: the crossing is located on the step's cubic Hermite interpolant (the states and their
  derivatives at both ends), scanned on :data:`SCAN_POINTS` points for the first change and refined by
  bisection to the last bit of the step's fraction; the step is taken again from its start to that
  instant, the phase switched, and the rest of the step taken in the new phase. The switched wall's value
  starts on its new phase's side (an immediate crossing back is one out of the new phase), as the
  adaptive integrator's restart does;
* a law that switches at known instants (hybrid control, :meth:`rrarm.control.hybrid.HybridController.segments`)
  has its switch times per run: a step is split at each, and the law reads its segment's phase;
* under sampled-data control the held torque's tick reads the measured joints and the force sensor (the
  walls' force on the true state in that instant's phase, plus its noise); the block ticks every run at
  once (the ticks of all runs fall on the same steps).

The block's step and the step alone compute the same numbers but for rounding (the block's sines and
tanh are :mod:`rrarm.sim.trig`'s and :mod:`rrarm.sim.branchless`'s, the run's alone the C library's
sines), so which of the two takes a step does not change a run beyond its last digits.

The run stops as an integrator failure where one wall's phase changes :data:`CHATTER_EVENTS` times at one
instant (a contact the law holds at zero force, as the single run stops) or where its events would
overflow the batch's record of them.
"""

import math

import numpy as np

from rrarm.compiled.borrowed import borrowed_row
from rrarm.compiled.kernel import LANES
from rrarm.compiled.kernel_arm import (
    L1,
    L2,
    REFERENCE_SIZE,
    REFERENCE_TIME,
    REFERENCE_WIDTH,
    forward_dynamics,
    jacobian,
    tip,
    trig,
)
from rrarm.compiled.kernel_laws import SENSED_SIZE
from rrarm.compiled.kernel_walls import (
    WALL_WIDTH,
    event_value,
    force_on_tip,
    penetration_rate,
    wall_of,
)
from rrarm.sim.jit import njit
from rrarm.sim.loop import ANGLE_LIMIT
from rrarm.sim.noise import NORMALS_PER_TICK
from rrarm.sim.trig import sincos  # noqa: F401 - the lanes' references (assembled in) use it

__all__ = ["run_blocks", "SCAN_POINTS", "SCAN_ZOOMS", "CHATTER_EVENTS", "FAILURE_CHATTER", "FAILURE_EVENTS"]

#: Points of a step's interpolant scanned for a contact's phase change (:data:`rrarm.sim.continuous._SCAN_POINTS`).
SCAN_POINTS = 33
#: Times the scan's first interval is scanned again where no point lay on the phase's side
#: (:data:`rrarm.sim.continuous._SCAN_ZOOMS`).
SCAN_ZOOMS = 8
#: Events of one wall at one instant after which a run stops (:data:`rrarm.sim.continuous.CHATTER_EVENTS`).
CHATTER_EVENTS = 8
#: Why a run stopped as an integrator failure (``stats[:, 4]``): its contact chattered, or it had more events
#: than the batch records.
FAILURE_CHATTER = 1.0
FAILURE_EVENTS = 2.0
_EPS = 2.220446049250313e-16

# ---- the kinds: replaced by rrarm.compiled.row_kernel when it assembles the loop
#: The law's state size, the widths of its and the reference's rows, its elbow's entry (as the lane loop's).
STATES = 0
LAW_ROW_WIDTH = 1
REFERENCE_ROW_WIDTH = 1
ELBOW = -1
#: The batch's number of walls.
WALLS = 1
# The lane loop's placeholders: the same kinds, assembled the same way.
from rrarm.compiled.lane_loop import (  # noqa: E402, F401 - joint_reference_at: the lanes' references read it
    joint_reference_at,
    lane_law_row,
    lane_model,
    lane_plant,
    lane_reference_row,
    lane_stage_state,
    law_at,
    reference_at,
    store_law_rate,
)


def lane_walls_force(X, j, px, py, vx, vy):  # pragma: no cover - replaced when assembled
    """The force on run ``j``'s tip of its walls in contact [N] (x, y), each wall's computed and those out of
    contact left out by a select (a branch would stop the vectorizer)."""
    raise NotImplementedError("contact_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


def lane_walls_at_end(X, j, px, py, vx, vy):  # pragma: no cover - replaced when assembled
    """Each of run ``j``'s walls' event value (:func:`rrarm.compiled.kernel_walls.event_value`) and penetration rate
    at the step's end, tip at (px, py), (vx, vy), into the G_END and D_END rows; returns whether no wall's value
    crossed 0 from its phase's side nor its rate turned since the step's start (the G_START and D_START rows)."""
    raise NotImplementedError("contact_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


def law_on_arrays(y, tr, rate, ref, c, model, sensed):  # pragma: no cover - replaced when assembled
    """The law at ``y`` on one run's arrays: (tau1, tau2), its state's rate into ``rate``, the joint reference
    into ``ref``."""
    raise NotImplementedError("contact_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


def reference_on_arrays(t, r, out):  # pragma: no cover - replaced when assembled
    """The task reference at ``t`` into ``out[0:6]``."""
    raise NotImplementedError("contact_loop.py is compiled by rrarm.compiled.row_kernel, which assembles its kinds")


# ---- the kinds end
#: The state's size: q1, q2, q1', q2', then the law's own.
N_STATE = 4 + STATES
# The block, as the lane loop's: row r of run j at X[r * LANES + j]. Working rows: the state at the step's start,
# the last stage's derivative, the RK4 sums, the step's end, the reference at the step's start, middle and end,
# bookkeeping (held torques, limits, the law's phase, whether the end is bounded and regular, a sample, a tick's
# force sensor, whether the run goes on, its law's next switch), each wall's phase, its event value and penetration
# rate at the step's end and at its start; then the parameter rows. The rows hold each run's state between steps; a
# run's own arrays (Y, G, D) hold it only while it takes a step alone.
_Y = 0
_K = _Y + N_STATE
_SUM = _K + N_STATE
_TRIAL = _SUM + N_STATE
_REF = _TRIAL + N_STATE
_BOOK = _REF + 3 * REFERENCE_WIDTH
(
    _HELD1,
    _HELD2,
    _LIMIT1,
    _LIMIT2,
    _PHASE,
    _BOUNDED,
    _REGULAR,
    _REC1,
    _REC2,
    _ERROR,
    _SIN_Q2,
    _COS_Q2,
    _SENSED1,
    _SENSED2,
    _LIVE,
    _SWITCH_AT,
) = range(_BOOK, _BOOK + 16)
_CONTACT = _BOOK + 16
_G_END = _CONTACT + WALLS
_D_END = _G_END + WALLS
_G_START = _D_END + WALLS
_D_START = _G_START + WALLS
_C = _D_START + WALLS
_R = _C + LAW_ROW_WIDTH
_PLANT = _R + REFERENCE_ROW_WIDTH
_MODEL = _PLANT + 12
_WALLS = _MODEL + 12
_BLOCK_ROWS = _WALLS + WALLS * WALL_WIDTH
# A run's own numbers for its steps alone, one row per run of the block (``counters``).
(
    _STATUS,
    _N_OUT,
    _T_STOP,
    _N_EVENTS,
    _FAILURE,
    _STOPPED,
    _NEXT_SWITCH,
    _DEMAND1,
    _DEMAND2,
    _HELD_TORQUE1,
    _HELD_TORQUE2,
) = range(11)
_COUNTERS = 11

# ---- the lanes' references: replaced by the lane loop's when assembled
from rrarm.compiled.lane_loop import _end_to_start, _lane_reference, _reference_at_start, _references_ahead, _trig  # noqa: E402,E501

# ---- the lanes' references end


@njit(inline="always", error_model="numpy")
def _lane_wall(X, j, i):
    """Run ``j``'s wall ``i`` (a row of :data:`rrarm.compiled.kernel_walls.WALL_ROW`), as a tuple."""
    b = _WALLS + i * WALL_WIDTH
    return (
        X[b * LANES + j],
        X[(b + 1) * LANES + j],
        X[(b + 2) * LANES + j],
        X[(b + 3) * LANES + j],
        X[(b + 4) * LANES + j],
        X[(b + 5) * LANES + j],
        X[(b + 6) * LANES + j],
        X[(b + 7) * LANES + j],
        X[(b + 8) * LANES + j],
    )


# A call, not inlined, as the lane loop's: the law and the plant compiled once for the block's four stages.
@njit(error_model="numpy")
def _evaluate(X, stage, h, held):
    """Stage ``stage`` (0..3) of classical RK4 for every run of a block, each in its contact phase: as
    :func:`rrarm.compiled.lane_loop._evaluate`, the plant pressed by the walls and the law reading their force
    (h_e = -F, its sensor) and the run's phase."""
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
        phase = X[_PHASE * LANES + j]
        rec1, rec2 = X[_REC1 * LANES + j], X[_REC2 * LANES + j]
        y = lane_stage_state(X, j, scale)
        tr = _trig(y[0], y[1])
        plant = lane_plant(X, j)
        px, py = tip(plant, tr)
        j11, j12, j21, j22 = jacobian(plant, tr)
        fx, fy = lane_walls_force(X, j, px, py, j11 * y[2] + j12 * y[3], j21 * y[2] + j22 * y[3])
        demand1, demand2, rate = law_at(y, tr, ref, lane_law_row(X, j), lane_model(X, j), (-fx, -fy, phase))
        tau1 = held1 if held else min(max(demand1, -limit1), limit1)
        tau2 = held2 if held else min(max(demand2, -limit2), limit2)
        a1, a2 = forward_dynamics(plant, tr, y[2], y[3], tau1 + (j11 * fx + j21 * fy), tau2 + (j12 * fx + j22 * fy))
        # The first stage's demand is the law at the step's start, reading the sensor in its phase: a sample's.
        X[_REC1 * LANES + j] = demand1 if first else rec1
        X[_REC2 * LANES + j] = demand2 if first else rec2
        X[_K * LANES + j], X[(_K + 1) * LANES + j] = y[2], y[3]
        X[(_K + 2) * LANES + j], X[(_K + 3) * LANES + j] = a1, a2
        X[_SUM * LANES + j] = (0.0 if first else sum1) + weight * y[2]
        X[(_SUM + 1) * LANES + j] = (0.0 if first else sum2) + weight * y[3]
        X[(_SUM + 2) * LANES + j] = (0.0 if first else sum3) + weight * a1
        X[(_SUM + 3) * LANES + j] = (0.0 if first else sum4) + weight * a2
        store_law_rate(X, j, rate, first, weight, held)


@njit(error_model="numpy")
def _step_end(X, h, threshold, t_end):
    """Every run's step end into the TRIAL rows, with whether it is bounded and regular (|det J| > threshold) and
    each wall's event value and penetration rate there (:func:`_event_values`), into their rows.

    Returns how many runs going on do not simply take the block's step: its end unbounded or not regular, a wall's
    event across 0 or its penetration's rate turned (:func:`_keeps_block_step`), or its law's switch inside the step
    (0: every one takes it, :func:`_take_step`). Counted here, in registers: read back from the rows, each
    flag waited for the store before it.
    """
    restless = 0
    for i in range(N_STATE):
        for j in range(LANES):
            X[(_TRIAL + i) * LANES + j] = X[(_Y + i) * LANES + j] + h / 6.0 * X[(_SUM + i) * LANES + j]
    for j in range(LANES):
        q1, q2 = X[_TRIAL * LANES + j], X[(_TRIAL + 1) * LANES + j]
        w1, w2 = X[(_TRIAL + 2) * LANES + j], X[(_TRIAL + 3) * LANES + j]
        bounded = abs(q1) < ANGLE_LIMIT and abs(q2) < ANGLE_LIMIT and abs(w1) < math.inf and abs(w2) < math.inf
        tr = _trig(q1, q2)
        plant = lane_plant(X, j)
        px, py = tip(plant, tr)
        j11, j12, j21, j22 = jacobian(plant, tr)
        vx, vy = j11 * w1 + j12 * w2, j21 * w1 + j22 * w2
        regular = abs(plant[L1] * plant[L2] * tr[2]) > threshold
        live, switch_at = X[_LIVE * LANES + j] > 0.5, X[_SWITCH_AT * LANES + j]
        X[_BOUNDED * LANES + j] = 1.0 if bounded else 0.0
        X[_REGULAR * LANES + j] = 1.0 if regular else 0.0
        quiet = lane_walls_at_end(X, j, px, py, vx, vy)
        restless += 1 if live and not (quiet and bounded and regular and switch_at >= t_end) else 0
    return restless


@njit(inline="always", error_model="numpy")
def _take_step(X, j, take):
    """Run ``j`` takes the block's step where ``take``: its state, each wall's event value and penetration rate at
    the step's end become the next step's start (a select: the loop over runs around it stays vectorized)."""
    for i in range(N_STATE):
        y, trial = X[(_Y + i) * LANES + j], X[(_TRIAL + i) * LANES + j]
        X[(_Y + i) * LANES + j] = trial if take else y
    for i in range(WALLS):
        g_start, g_end = X[(_G_START + i) * LANES + j], X[(_G_END + i) * LANES + j]
        d_start, d_end = X[(_D_START + i) * LANES + j], X[(_D_END + i) * LANES + j]
        X[(_G_START + i) * LANES + j] = g_end if take else g_start
        X[(_D_START + i) * LANES + j] = d_end if take else d_start


@njit(inline="always", error_model="numpy")
def _next_switch_at(counters, j, run, SWITCHES):
    """The instant of run ``run``'s next law switch [s] (``counters[j]``'s), inf after its last."""
    next_switch = int(counters[j, _NEXT_SWITCH])
    return SWITCHES[run, next_switch] if next_switch < SWITCHES.shape[1] else math.inf


@njit(error_model="numpy")
def _sample(X, start, counters, held, keep, outputs):
    """Sample ``counters[j, _N_OUT]`` of every run of the block still going, at the step's start: |e| (the
    reference in slot 0), the demand in force (the held one, or the first stage's), sin and cos q2 (and the state
    if ``keep``) into ``outputs`` = (errors, demands, trig_q2, angles, rates, states)."""
    errors, demands, trig_q2, angles, rates, states = outputs
    for j in range(LANES):  # every run, into the block: vectorized
        tr = _trig(X[_Y * LANES + j], X[(_Y + 1) * LANES + j])
        px, py = tip(lane_plant(X, j), tr)
        ex, ey = X[_REF * LANES + j] - px, X[(_REF + 1) * LANES + j] - py
        X[_ERROR * LANES + j] = math.sqrt(ex * ex + ey * ey)
        X[_SIN_Q2 * LANES + j], X[_COS_Q2 * LANES + j] = tr[2], tr[3]
    for j in range(LANES):  # the ones going, out
        if counters[j, _STOPPED] > 0.5:
            continue
        run, i = start + j, int(counters[j, _N_OUT])
        errors[run, i] = X[_ERROR * LANES + j]
        demands[0, run, i] = counters[j, _DEMAND1] if held else X[_REC1 * LANES + j]
        demands[1, run, i] = counters[j, _DEMAND2] if held else X[_REC2 * LANES + j]
        trig_q2[0, run, i], trig_q2[1, run, i] = X[_SIN_Q2 * LANES + j], X[_COS_Q2 * LANES + j]
        if keep:
            angles[run, i, 0], angles[run, i, 1] = X[_Y * LANES + j], X[(_Y + 1) * LANES + j]
            rates[run, i, 0], rates[run, i, 1] = X[(_Y + 2) * LANES + j], X[(_Y + 3) * LANES + j]
            for s in range(STATES):
                states[run, i, s] = X[(_Y + 4 + s) * LANES + j]
        counters[j, _N_OUT] += 1.0


@njit(error_model="numpy")
def _tick(X, start, tick, noise, FORCE_NOISE, LIM):
    """The controller's tick for every run of the block at the step's start, its demand into the REC rows: the law
    on the measured state (the state plus its noise) reading the force sensor (the walls' force at the true state,
    plus its noise), with the reference in slot 0, as a single run ticks (:mod:`rrarm.sim.sampled_contact`).

    The measured state is written into the Y rows while the law runs, the true one kept in the TRIAL rows (free
    until the step's end).
    """
    base = NORMALS_PER_TICK * tick
    for j in range(LANES):  # the sensor, on the true state
        y1, y2, y3, y4 = X[_Y * LANES + j], X[(_Y + 1) * LANES + j], X[(_Y + 2) * LANES + j], X[(_Y + 3) * LANES + j]
        tr = _trig(y1, y2)
        plant = lane_plant(X, j)
        px, py = tip(plant, tr)
        j11, j12, j21, j22 = jacobian(plant, tr)
        fx, fy = lane_walls_force(X, j, px, py, j11 * y3 + j12 * y4, j21 * y3 + j22 * y4)
        X[_SENSED1 * LANES + j], X[_SENSED2 * LANES + j] = -fx, -fy
    if FORCE_NOISE.shape[1] > 0:
        for j in range(LANES):
            X[_SENSED1 * LANES + j] += FORCE_NOISE[start + j, 2 * tick] * LIM[start + j, 6]
            X[_SENSED2 * LANES + j] += FORCE_NOISE[start + j, 2 * tick + 1] * LIM[start + j, 7]
    for i in range(N_STATE):
        for j in range(LANES):
            X[(_TRIAL + i) * LANES + j] = X[(_Y + i) * LANES + j]
    if noise.shape[1] > 0:
        for i in range(4):
            for j in range(LANES):
                X[(_Y + i) * LANES + j] += noise[start + j, base + i] * LIM[start + j, 2 + i]
    for j in range(LANES):
        ref = _lane_reference(X, j, 0)
        sensed = X[_SENSED1 * LANES + j], X[_SENSED2 * LANES + j], X[_PHASE * LANES + j]
        y = lane_stage_state(X, j, 0.0)
        demand1, demand2, _ = law_at(y, _trig(y[0], y[1]), ref, lane_law_row(X, j), lane_model(X, j), sensed)
        X[_REC1 * LANES + j], X[_REC2 * LANES + j] = demand1, demand2
    for i in range(N_STATE):
        for j in range(LANES):
            X[(_Y + i) * LANES + j] = X[(_TRIAL + i) * LANES + j]


@njit(inline="always", error_model="numpy")
def _reference(t, r, ref):
    """The task reference at ``t`` into ``ref``, unless it holds it already (the slot REFERENCE_TIME says for which
    time: an RK4 step's two middle stages share theirs, and its last stage's is the next step's first)."""
    if ref[REFERENCE_TIME] != t:
        reference_on_arrays(t, r, ref)
        ref[REFERENCE_TIME] = t


@njit(inline="always", error_model="numpy")
def _walls_force(plant, tr, y, walls, n_walls, contact):
    """The walls' force on the tip F [N] in the current phase, and the plant's Jacobian at ``y``."""
    px, py = tip(plant, tr)
    j11, j12, j21, j22 = jacobian(plant, tr)
    fx, fy = force_on_tip(walls, n_walls, contact, px, py, j11 * y[2] + j12 * y[3], j21 * y[2] + j22 * y[3])
    return fx, fy, j11, j12, j21, j22


# A run's loop for its steps alone, as the functions below take it: one tuple of what stays the same along the
# step (the law's state size, the run's arrays, its limits, its walls and their phases), so that a function's
# arguments are what changes from call to call.
#   (nz, ref, c, r, plant, model, limit1, limit2, held, walls, n_walls, contact, sensed)


@njit(error_model="numpy")  # a call: inlined at its five sites the loop compiled for 21 s, not 12, and ran 5 % faster
def _derivative(
    t, y, dy, tau1, tau2, nz, ref, c, r, plant, model, limit1, limit2, held, walls, n_walls, contact, sensed
):
    """dy = (q', q'', z') at (t, y) in the current contact phase: the law's torque (or the held one, ``tau1``,
    ``tau2``) on the plant pressed by the walls; the rest is the run's ``loop``, unpacked (a call's arguments:
    passed as one tuple, the runs were 10 to 20 % slower).

    The plant is B q'' + C q' + N = tau - J^T h_e with h_e = -F, F the walls' force on the tip; a law under
    continuous control reads h_e (its sensor, on the true state) in ``sensed``.
    """
    tr = trig(y[0], y[1])
    fx, fy, j11, j12, j21, j22 = _walls_force(plant, tr, y, walls, n_walls, contact)
    if held:
        for i in range(nz):
            dy[4 + i] = 0.0
    else:
        sensed[0], sensed[1] = -fx, -fy
        _reference(t, r, ref)
        demand1, demand2 = law_on_arrays(y, tr, dy[4:], ref, c, model, sensed)
        tau1 = min(max(demand1, -limit1), limit1)
        tau2 = min(max(demand2, -limit2), limit2)
    a1, a2 = forward_dynamics(plant, tr, y[2], y[3], tau1 + (j11 * fx + j21 * fy), tau2 + (j12 * fx + j22 * fy))
    dy[0], dy[1], dy[2], dy[3] = y[2], y[3], a1, a2


@njit(inline="always", error_model="numpy")
def _rk4(loop, stages, t, y, h, out, tau1, tau2):
    """One RK4 step of size ``h`` from (t, y) in the current phase into ``out``; ``stages`` = (k1, k2, k3, k4,
    stage), k1 keeping y' at the step's start."""
    k1, k2, k3, k4, stage = stages
    n = y.shape[0]
    _derivative(t, y, k1, tau1, tau2, *loop)
    for j in range(n):
        stage[j] = y[j] + 0.5 * h * k1[j]
    _derivative(t + 0.5 * h, stage, k2, tau1, tau2, *loop)
    for j in range(n):
        stage[j] = y[j] + 0.5 * h * k2[j]
    _derivative(t + 0.5 * h, stage, k3, tau1, tau2, *loop)
    for j in range(n):
        stage[j] = y[j] + h * k3[j]
    _derivative(t + h, stage, k4, tau1, tau2, *loop)
    for j in range(n):
        out[j] = y[j] + (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@njit(inline="always", error_model="numpy")
def _event_values(plant, walls, n_walls, y, g, rates):
    """Each wall's min(delta, f_n / k) at state ``y`` into ``g`` (:meth:`rrarm.sim.contact.ContactPlant.event_values`),
    and its penetration's rate delta' = -n . p' into ``rates`` (where it turns, the tip may have grazed it)."""
    tr = trig(y[0], y[1])
    px, py = tip(plant, tr)
    j11, j12, j21, j22 = jacobian(plant, tr)
    vx, vy = j11 * y[2] + j12 * y[3], j21 * y[2] + j22 * y[3]
    for i in range(n_walls):
        wall = wall_of(walls, i)
        g[i] = event_value(wall, px, py, vx, vy)
        rates[i] = penetration_rate(wall, vx, vy)


@njit(error_model="numpy")
def _interpolated_tip(plant, y0, f0, y1, f1, h, theta):
    """The tip's position and velocity (px, py, vx, vy) at fraction ``theta`` of a step of size ``h``, on the
    cubic Hermite interpolant of (q, q') through the step's ends and their derivatives."""
    t2 = theta * theta
    t3 = t2 * theta
    h00, h10, h01, h11 = 2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + theta, -2.0 * t3 + 3.0 * t2, t3 - t2
    q1 = h00 * y0[0] + h10 * h * f0[0] + h01 * y1[0] + h11 * h * f1[0]
    q2 = h00 * y0[1] + h10 * h * f0[1] + h01 * y1[1] + h11 * h * f1[1]
    w1 = h00 * y0[2] + h10 * h * f0[2] + h01 * y1[2] + h11 * h * f1[2]
    w2 = h00 * y0[3] + h10 * h * f0[3] + h01 * y1[3] + h11 * h * f1[3]
    tr = trig(q1, q2)
    px, py = tip(plant, tr)
    j11, j12, j21, j22 = jacobian(plant, tr)
    return px, py, j11 * w1 + j12 * w2, j21 * w1 + j22 * w2


@njit(error_model="numpy")
def _interpolated_value(plant, walls, wall, y0, f0, y1, f1, h, theta):
    """Wall ``wall``'s event value at fraction ``theta`` of a step of size ``h`` on its cubic Hermite interpolant."""
    px, py, vx, vy = _interpolated_tip(plant, y0, f0, y1, f1, h, theta)
    return event_value(wall_of(walls, wall), px, py, vx, vy)


@njit(error_model="numpy")
def _interpolated_rate(plant, walls, wall, y0, f0, y1, f1, h, theta):
    """Wall ``wall``'s penetration rate delta' = -n . p' at fraction ``theta`` of the step, on its interpolant."""
    _, _, vx, vy = _interpolated_tip(plant, y0, f0, y1, f1, h, theta)
    return penetration_rate(wall_of(walls, wall), vx, vy)


@njit(error_model="numpy")
def _graze(plant, walls, wall, inside, y0, f0, y1, f1, h):
    """The fraction of a step whose ends are both on wall ``wall``'s phase side at which the phase changed within
    it, or 2.0 for none (:func:`rrarm.sim.continuous._graze`).

    Out of contact, the tip can have entered and left the wall within the step only if its approach turned back
    (delta' from > 0 to < 0); in contact, only if its retreat did (< 0 to > 0). Where it did, the turn is found
    by bisection on the interpolant, and where the event value there is on the other side of 0, the crossing
    before it: a graze of a tenth of a micrometre for a fraction of a step is an onset and a loss, not a step
    over the wall.
    """
    r0 = _interpolated_rate(plant, walls, wall, y0, f0, y1, f1, h, 0.0)
    r1 = _interpolated_rate(plant, walls, wall, y0, f0, y1, f1, h, 1.0)
    if not ((r0 > 0.0 > r1) if not inside else (r0 < 0.0 < r1)):
        return 2.0
    low, high = 0.0, 1.0  # rate(low) has r0's sign, rate(high) r1's
    for _ in range(64):
        middle = 0.5 * (low + high)
        if middle <= low or middle >= high:
            break
        if (_interpolated_rate(plant, walls, wall, y0, f0, y1, f1, h, middle) > 0.0) == (r0 > 0.0):
            low = middle
        else:
            high = middle
    turn = low
    if (_interpolated_value(plant, walls, wall, y0, f0, y1, f1, h, turn) > 0.0) == inside:
        return 2.0  # it turned back on its own side: no change
    low, high = 0.0, turn  # on the phase's side at low, across at high
    for _ in range(64):
        middle = 0.5 * (low + high)
        if middle <= low or middle >= high:
            break
        if (_interpolated_value(plant, walls, wall, y0, f0, y1, f1, h, middle) > 0.0) == inside:
            low = middle
        else:
            high = middle
    return high


@njit(error_model="numpy")
def _side(plant, walls, wall, inside, y0, f0, y1, f1, h, theta):
    """Whether wall ``wall``'s event value at fraction ``theta`` of the step lies on the phase's side."""
    return (_interpolated_value(plant, walls, wall, y0, f0, y1, f1, h, theta) > 0.0) == inside


@njit(error_model="numpy")
def _crossing(plant, walls, wall, inside, y0, f0, y1, f1, h):
    """The fraction of the step at which wall ``wall`` leaves its phase (``inside``: in contact), in [0, 1].

    The interpolant is scanned for its first point on the phase's side (the scan's first interval scanned again,
    finer, up to :data:`SCAN_ZOOMS` times, while none is: a graze of a fraction of the step), then from there for
    the first point on the other side, and that bracket bisected to its last bit; the fraction returned is the
    bracket's end on the new phase's side. Never on the phase's side before the end: 0 (the phase ends where the
    step began, as :func:`rrarm.sim.continuous._first_change` decides).
    """
    low, high, start = 0.0, 1.0, -1.0
    for _ in range(SCAN_ZOOMS):
        for j in range(SCAN_POINTS - 1):
            theta = low + (high - low) * (j / (SCAN_POINTS - 1.0))
            if _side(plant, walls, wall, inside, y0, f0, y1, f1, h, theta):
                start = theta
                break
        if start >= 0.0:
            break
        high = low + (high - low) / (SCAN_POINTS - 1.0)
        if high <= low:
            break
    if start < 0.0:
        return 0.0
    previous = start
    for j in range(1, SCAN_POINTS):
        theta = start + (1.0 - start) * (j / (SCAN_POINTS - 1.0))
        if not _side(plant, walls, wall, inside, y0, f0, y1, f1, h, theta):
            low, high = previous, theta
            for _ in range(64):
                middle = 0.5 * (low + high)
                if middle <= low or middle >= high:
                    break
                if _side(plant, walls, wall, inside, y0, f0, y1, f1, h, middle):
                    low = middle
                else:
                    high = middle
            return high
        previous = theta
    return 1.0


@njit(error_model="numpy")
def _record(loop, outputs, i, run, t, y, scratch, demand1, demand2, keep):
    """Sample ``i`` of run ``run`` at (t, y): |e|, the demand in force, sin q2, cos q2 (and the state if ``keep``)
    into ``outputs`` = (errors, demands, trig_q2, angles, rates, states)."""
    nz, ref, c, r, plant, model, _, _, held, walls, n_walls, contact, sensed = loop
    errors, demands, trig_q2, angles, rates, states = outputs
    _reference(t, r, ref)
    tr = trig(y[0], y[1])
    px, py = tip(plant, tr)
    errors[run, i] = math.sqrt((ref[0] - px) ** 2 + (ref[1] - py) ** 2)
    if not held:  # the law at this state, reading the sensor in this instant's phase, as a single run does
        fx, fy, _, _, _, _ = _walls_force(plant, tr, y, walls, n_walls, contact)
        sensed[0], sensed[1] = -fx, -fy
        demand1, demand2 = law_on_arrays(y, tr, scratch, ref, c, model, sensed)
    demands[0, run, i], demands[1, run, i] = demand1, demand2
    trig_q2[0, run, i], trig_q2[1, run, i] = math.sin(y[1]), math.cos(y[1])
    if keep:
        angles[run, i, 0], angles[run, i, 1] = y[0], y[1]
        rates[run, i, 0], rates[run, i, 1] = y[2], y[3]
        for j in range(nz):
            states[run, i, j] = y[4 + j]


@njit(inline="always", error_model="numpy")
def _switch(s, sensed, run, t, SWITCHES, PHASES):
    """Run ``run``'s law switches up to instant ``t``: its phase into ``sensed[2]``, its next switch into its
    counters ``s`` (``_NEXT_SWITCH``)."""
    n_switches = SWITCHES.shape[1]
    next_switch = int(s[_NEXT_SWITCH])
    while next_switch < n_switches and SWITCHES[run, next_switch] <= t:
        next_switch += 1
        sensed[2] = PHASES[run, next_switch]
    s[_NEXT_SWITCH] = next_switch


@njit(inline="always", error_model="numpy")
def _crossed(inside, g_start, g_end):
    """Whether a wall's event value crossed 0 from its phase's side over a step (``inside``: in contact)."""
    return (g_start > 0.0 >= g_end) if inside else (g_start <= 0.0 < g_end)


@njit(inline="always", error_model="numpy")
def _turned(inside, d_start, d_end):
    """Whether a wall's penetration rate turned over a step, from approach to retreat out of contact (from retreat
    to approach in it): where the tip may have touched the wall and left it (or left and come back) inside."""
    return (d_start < 0.0 < d_end) if inside else (d_start > 0.0 > d_end)


@njit(error_model="numpy")
def _step_alone(loop, stages, work, s, run, t, t_end, y, g, d_now, SWITCHES, PHASES, threshold, keep, outputs, events):
    """One run's step from ``t`` to ``t_end`` alone: split at its law's switches and at each contact event inside
    it (located on the step's interpolant), the events recorded into ``events`` = (times, codes); the run's
    counters ``s`` say where it stopped, if it did. ``work`` = (trial, end_rate, g_trial, d_trial, scratch)."""
    nz, ref, c, r, plant, model, limit1, limit2, held, walls, n_walls, contact, sensed = loop
    trial, end_rate, g_trial, d_trial, scratch = work
    event_times, event_codes = events
    n = 4 + nz
    capacity = event_times.shape[1]
    n_switches = SWITCHES.shape[1]
    held1, held2 = s[_HELD_TORQUE1], s[_HELD_TORQUE2]
    n_events = int(s[_N_EVENTS])
    t_a = t
    while t_a < t_end:
        _switch(s, sensed, run, t_a, SWITCHES, PHASES)
        next_switch = int(s[_NEXT_SWITCH])
        t_b = t_end
        if next_switch < n_switches and SWITCHES[run, next_switch] < t_end:
            t_b = SWITCHES[run, next_switch]  # the law switches here: no step straddles it
        step = t_b - t_a
        _rk4(loop, stages, t_a, y, step, trial, held1, held2)
        bounded = (
            abs(trial[0]) < ANGLE_LIMIT
            and abs(trial[1]) < ANGLE_LIMIT
            and abs(trial[2]) < math.inf
            and abs(trial[3]) < math.inf
        )
        if not bounded:  # a diverged run keeps its last good state, and no sample of the bad one
            s[_STATUS], s[_T_STOP], s[_STOPPED] = 2.0, t_b, 1.0
            break
        _event_values(plant, walls, n_walls, trial, g_trial, d_trial)
        first_wall, first, end_known = -1, 2.0, False
        for i in range(n_walls):
            inside = contact[i] > 0.5
            if _crossed(inside, g[i], g_trial[i]):
                if not end_known:  # y' at the step's end, in this phase: the interpolant's last piece
                    _derivative(t_b, trial, end_rate, held1, held2, *loop)
                    end_known = True
                theta = _crossing(plant, walls, i, inside, y, stages[0], trial, end_rate, step)
                if theta < first:
                    first_wall, first = i, theta
        if first_wall < 0:
            # Both ends on their phases' sides: the tip may still have touched a wall and left it (or left
            # and come back) within the step, where its penetration's rate turned.
            for i in range(n_walls):
                inside = contact[i] > 0.5
                if _turned(inside, d_now[i], d_trial[i]):
                    if not end_known:
                        _derivative(t_b, trial, end_rate, held1, held2, *loop)
                        end_known = True
                    theta = _graze(plant, walls, i, inside, y, stages[0], trial, end_rate, step)
                    if theta < first:
                        first_wall, first = i, theta
        if first_wall < 0:
            for j in range(n):
                y[j] = trial[j]
            for i in range(n_walls):
                g[i], d_now[i] = g_trial[i], d_trial[i]
            t_a = t_b
        else:
            # The step again, from its start to the crossing; the phase switches there.
            split = first * step
            if first >= 1.0:
                for j in range(n):
                    y[j] = trial[j]
                t_a = t_b
            elif split > 0.0:
                _rk4(loop, stages, t_a, y, split, trial, held1, held2)
                for j in range(n):
                    y[j] = trial[j]
                t_a = t_a + split
            onset = contact[first_wall] < 0.5
            contact[first_wall] = 1.0 if onset else 0.0
            if n_events == capacity:
                s[_STATUS], s[_T_STOP], s[_FAILURE], s[_STOPPED] = 3.0, t_a, FAILURE_EVENTS, 1.0
                break
            event_times[run, n_events] = t_a
            event_codes[run, n_events] = (first_wall + 1.0) if onset else -(first_wall + 1.0)
            n_events += 1
            if n_events >= CHATTER_EVENTS:
                same = True
                for e in range(n_events - CHATTER_EVENTS, n_events):
                    same = same and abs(event_codes[run, e]) == first_wall + 1.0
                span = event_times[run, n_events - 1] - event_times[run, n_events - CHATTER_EVENTS]
                if same and span <= 4.0 * _EPS * max(1.0, t_a):
                    s[_STATUS], s[_T_STOP], s[_FAILURE], s[_STOPPED] = 3.0, t_a, FAILURE_CHATTER, 1.0
                    break
            _event_values(plant, walls, n_walls, y, g, d_now)
            # The switched wall starts on its new phase's side, whichever side of 0 the split landed.
            g[first_wall] = math.inf if onset else -math.inf
        if abs(plant[L1] * plant[L2] * math.sin(y[1])) <= threshold:  # the state where it stopped is a sample
            s[_STATUS], s[_T_STOP], s[_STOPPED] = 1.0, t_a, 1.0
            _record(loop, outputs, int(s[_N_OUT]), run, t_a, y, scratch, s[_DEMAND1], s[_DEMAND2], keep)
            s[_N_OUT] += 1
            break
    s[_N_EVENTS] = n_events  # its next switch is in s already (_switch)


@njit(inline="always", error_model="numpy")
def _lane_loop(lanes, lane, nz, limit1, limit2, held, n_walls):
    """Run ``lane``'s loop for its steps alone (the tuple above), its rows of the block's per-run arrays
    ``lanes`` = (ref, c, r, plant, model, walls, contact, sensed) borrowed."""
    ref, c, r, plant, model, walls, contact, sensed = lanes
    return (
        nz,
        borrowed_row(ref, lane),
        borrowed_row(c, lane),
        borrowed_row(r, lane),
        borrowed_row(plant, lane),
        borrowed_row(model, lane),
        limit1,
        limit2,
        held,
        borrowed_row(walls, lane),
        n_walls,
        borrowed_row(contact, lane),
        borrowed_row(sensed, lane),
    )


@njit(inline="always", error_model="numpy")
def _keeps_block_step(X, j, n_walls):
    """Whether run ``j``'s block step is its step: bounded, and no wall's event value across 0 from its phase's
    side nor penetration rate turned (where the step alone would look for a contact event)."""
    quiet = X[_BOUNDED * LANES + j] > 0.5
    for i in range(n_walls):
        inside = X[(_CONTACT + i) * LANES + j] > 0.5
        g_start, g_end = X[(_G_START + i) * LANES + j], X[(_G_END + i) * LANES + j]
        d_start, d_end = X[(_D_START + i) * LANES + j], X[(_D_END + i) * LANES + j]
        quiet = quiet and not _crossed(inside, g_start, g_end) and not _turned(inside, d_start, d_end)
    return quiet


@njit(inline="always", error_model="numpy")
def _to_lane_arrays(X, j, Y, G, D, n_walls):
    """Run ``j``'s state and each wall's event value and penetration rate from the block's rows into its own arrays,
    for a step alone or a sample of its own."""
    for i in range(N_STATE):
        Y[j, i] = X[(_Y + i) * LANES + j]
    for i in range(n_walls):
        G[j, i], D[j, i] = X[(_G_START + i) * LANES + j], X[(_D_START + i) * LANES + j]


@njit(inline="always", error_model="numpy")
def _to_block_rows(X, j, Y, G, D, lanes, counters, n_walls, run, SWITCHES):
    """Run ``j``'s state, walls, law phase, next switch and whether it goes on from its own arrays (after a step
    alone, or its law's switch) into the block's rows."""
    for i in range(N_STATE):
        X[(_Y + i) * LANES + j] = Y[j, i]
    for i in range(n_walls):
        X[(_G_START + i) * LANES + j], X[(_D_START + i) * LANES + j] = G[j, i], D[j, i]
        X[(_CONTACT + i) * LANES + j] = lanes[6][j, i]
    X[_PHASE * LANES + j] = lanes[7][j, 2]
    X[_SWITCH_AT * LANES + j] = _next_switch_at(counters, j, run, SWITCHES)
    X[_LIVE * LANES + j] = 0.0 if counters[j, _STOPPED] > 0.5 else 1.0


@njit(error_model="numpy")
def _block(
    start,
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
    W,
    CONTACT0,
    FORCE_NOISE,
    SWITCHES,
    PHASES,
    final_state,
    stats,
    errors,
    demands,
    trig_q2,
    angles,
    rates,
    states,
    event_times,
    event_codes,
):
    """Runs ``start .. start + LANES - 1``, writing their rows of the outputs (NaN after a run's last sample) and
    their contact events. An event's code is +(wall + 1) for an onset, -(wall + 1) for a loss."""
    n = 4 + nz
    n_walls = CONTACT0.shape[1]
    width = max(n_walls, 1)
    stop = start + LANES
    X = np.zeros(_BLOCK_ROWS * LANES)
    # Each run's own arrays (a row per run), and the working arrays its steps alone share.
    Y = Y0[start:stop].copy()
    lanes = (
        np.full((LANES, REFERENCE_SIZE), math.nan),
        C[start:stop].copy(),
        R[start:stop].copy(),
        P[start:stop].copy(),
        M[start:stop].copy(),
        W[start:stop].copy(),
        CONTACT0[start:stop].copy(),  # each wall's phase: 1 in contact
        np.zeros((LANES, SENSED_SIZE)),
    )
    counters = np.zeros((LANES, _COUNTERS))
    G = np.empty((LANES, width))  # each wall's event value at the run's state
    D = np.empty((LANES, width))  # and its penetration rate
    shared = np.empty((7, n))  # k1, k2, k3, k4, an RK4 stage, a trial step's end, y' there
    walls_shared = np.empty((2, width))  # event values and penetration rates at a trial step's end
    scratch_owner = np.empty((1, max(nz, 1)))  # the rate a law writes where it is not integrated
    stages = (
        borrowed_row(shared, 0),
        borrowed_row(shared, 1),
        borrowed_row(shared, 2),
        borrowed_row(shared, 3),
        borrowed_row(shared, 4),
    )
    trial, end_rate = borrowed_row(shared, 5), borrowed_row(shared, 6)
    scratch = borrowed_row(scratch_owner, 0)
    alone = (trial, end_rate, borrowed_row(walls_shared, 0), borrowed_row(walls_shared, 1), scratch)
    outputs = (errors, demands, trig_q2, angles, rates, states)
    events = (event_times, event_codes)
    for j in range(LANES):
        run = start + j
        counters[j, _T_STOP] = math.nan
        counters[j, _DEMAND1] = counters[j, _DEMAND2] = math.nan
        counters[j, _HELD_TORQUE1] = counters[j, _HELD_TORQUE2] = math.nan
        lanes[7][j, 2] = PHASES[run, 0]
        _event_values(
            borrowed_row(lanes[3], j),
            borrowed_row(lanes[5], j),
            n_walls,
            borrowed_row(Y, j),
            borrowed_row(G, j),
            borrowed_row(D, j),
        )
        for r in range(LAW_ROW_WIDTH):
            X[(_C + r) * LANES + j] = C[run, r]
        for r in range(REFERENCE_ROW_WIDTH):
            X[(_R + r) * LANES + j] = R[run, r]
        for r in range(12):
            X[(_PLANT + r) * LANES + j], X[(_MODEL + r) * LANES + j] = P[run, r], M[run, r]
        for r in range(WALLS * WALL_WIDTH):
            X[(_WALLS + r) * LANES + j] = W[run, r]
        X[_LIMIT1 * LANES + j], X[_LIMIT2 * LANES + j] = LIM[run, 0], LIM[run, 1]
        _to_block_rows(X, j, Y, G, D, lanes, counters, n_walls, run, SWITCHES)
    n_switches = SWITCHES.shape[1]
    start_time = math.nan  # the time the step start's reference slot holds
    for k in range(n_steps + 1):
        t = k * h
        last = k == n_steps  # no step follows whose first stage would give the sample
        sample = k % stride == 0
        live = 0
        ticking = held and k % hold_every == 0
        for j in range(LANES):
            if counters[j, _STOPPED] > 0.5:
                continue
            live += 1
            if n_switches > 0:  # the law's phase at the step's start, its next switch
                _switch(borrowed_row(counters, j), borrowed_row(lanes[7], j), start + j, t, SWITCHES, PHASES)
                X[_PHASE * LANES + j] = lanes[7][j, 2]
                X[_SWITCH_AT * LANES + j] = _next_switch_at(counters, j, start + j, SWITCHES)
        if start_time != t:
            _reference_at_start(X, t)
            start_time = t
        if ticking and live > 0:
            _tick(X, start, k // hold_every, noise, FORCE_NOISE, LIM)
            for j in range(LANES):
                if counters[j, _STOPPED] < 0.5:
                    demand1, demand2 = X[_REC1 * LANES + j], X[_REC2 * LANES + j]
                    limit1, limit2 = LIM[start + j, 0], LIM[start + j, 1]
                    counters[j, _DEMAND1], counters[j, _DEMAND2] = demand1, demand2
                    counters[j, _HELD_TORQUE1] = min(max(demand1, -limit1), limit1)
                    counters[j, _HELD_TORQUE2] = min(max(demand2, -limit2), limit2)
                    lanes[7][j, 0], lanes[7][j, 1] = X[_SENSED1 * LANES + j], X[_SENSED2 * LANES + j]
                X[_HELD1 * LANES + j], X[_HELD2 * LANES + j] = counters[j, _HELD_TORQUE1], counters[j, _HELD_TORQUE2]
        if sample and last:  # the last sample: no step follows whose first stage would give it
            for j in range(LANES):
                if counters[j, _STOPPED] < 0.5:
                    run, i_out = start + j, int(counters[j, _N_OUT])
                    loop = _lane_loop(lanes, j, nz, LIM[run, 0], LIM[run, 1], held, n_walls)
                    _to_lane_arrays(X, j, Y, G, D, n_walls)
                    y = borrowed_row(Y, j)
                    _record(
                        loop, outputs, i_out, run, t, y, scratch, counters[j, _DEMAND1], counters[j, _DEMAND2], keep
                    )
                    counters[j, _N_OUT] += 1
        if last or live == 0:
            break
        t_end = (k + 1) * h
        step = t_end - t  # the step alone's size: t_end - t, as the single run takes it
        _references_ahead(X, t + 0.5 * step, t + step)
        for stage in range(4):
            _evaluate(X, np.int64(stage), step, held)
        restless = _step_end(X, step, threshold, t_end)
        if sample:
            _sample(X, start, counters, held, keep, outputs)
        _end_to_start(X)
        start_time = t + step
        if restless == 0:  # every run going on takes the block's step (most steps): across the runs at once
            for j in range(LANES):
                _take_step(X, j, X[_LIVE * LANES + j] > 0.5)
            continue
        for j in range(LANES):
            if counters[j, _STOPPED] > 0.5:
                continue
            run = start + j
            switch_inside = X[_SWITCH_AT * LANES + j] < t_end
            if not switch_inside and _keeps_block_step(X, j, n_walls):
                _take_step(X, j, True)
                if X[_REGULAR * LANES + j] < 0.5:  # the state where it stopped is a sample
                    loop = _lane_loop(lanes, j, nz, LIM[run, 0], LIM[run, 1], held, n_walls)
                    _to_lane_arrays(X, j, Y, G, D, n_walls)
                    X[_LIVE * LANES + j] = 0.0
                    counters[j, _STATUS], counters[j, _T_STOP], counters[j, _STOPPED] = 1.0, t_end, 1.0
                    i_out = int(counters[j, _N_OUT])
                    _record(
                        loop,
                        outputs,
                        i_out,
                        run,
                        t_end,
                        borrowed_row(Y, j),
                        scratch,
                        counters[j, _DEMAND1],
                        counters[j, _DEMAND2],
                        keep,
                    )
                    counters[j, _N_OUT] += 1
            else:
                loop = _lane_loop(lanes, j, nz, LIM[run, 0], LIM[run, 1], held, n_walls)
                _to_lane_arrays(X, j, Y, G, D, n_walls)
                _step_alone(
                    loop,
                    stages,
                    alone,
                    borrowed_row(counters, j),
                    run,
                    t,
                    t_end,
                    borrowed_row(Y, j),
                    borrowed_row(G, j),
                    borrowed_row(D, j),
                    SWITCHES,
                    PHASES,
                    threshold,
                    keep,
                    outputs,
                    events,
                )
                _to_block_rows(X, j, Y, G, D, lanes, counters, n_walls, run, SWITCHES)
    for j in range(LANES):
        run = start + j
        for r in range(4):
            final_state[run, r] = X[(_Y + r) * LANES + j]
        stats[run, 0], stats[run, 1], stats[run, 2] = counters[j, _STATUS], counters[j, _N_OUT], counters[j, _T_STOP]
        stats[run, 3], stats[run, 4] = counters[j, _N_EVENTS], counters[j, _FAILURE]
        n_out, n_events = int(counters[j, _N_OUT]), int(counters[j, _N_EVENTS])
        errors[run, n_out:] = math.nan
        demands[:, run, n_out:] = math.nan
        trig_q2[:, run, n_out:] = math.nan
        event_times[run, n_events:] = math.nan
        event_codes[run, n_events:] = 0.0
        if keep:
            angles[run, n_out:, :] = math.nan
            rates[run, n_out:, :] = math.nan
            states[run, n_out:, :] = math.nan
    # The last use of the owners: the borrowed views die before them.
    return shared.size + walls_shared.size + scratch_owner.size + Y.size + G.size + D.size + counters.size


@njit(cache=True, nogil=True, error_model="numpy")
def run_blocks(first, last, *arguments):
    """Blocks ``first .. last - 1`` (runs ``LANES * first`` onwards); ``arguments`` are :func:`_block`'s after its
    start, as :func:`rrarm.compiled.row_kernel.run_contact_rows` passes them, every input padded to whole blocks."""
    for b in range(first, last):
        _block(b * LANES, *arguments)
