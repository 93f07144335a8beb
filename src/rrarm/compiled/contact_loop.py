"""The loop of the compiled batch against walls: fixed-step RK4 with each contact onset and loss located in its step.

This file is the loop's source, not a module to import: :mod:`rrarm.compiled.row_kernel`
appends to it two dispatchers for the batch's kinds (``law_at`` writes the law's
rate and its joint reference into this loop's arrays), follows the rules of
:mod:`rrarm.compiled.lane_loop` (the loop without walls) rule for rule, one run
at a time, and compiles the whole as one module, cached on disk. The
placeholders below keep this file valid Python for the linters.

What the walls add, as :func:`rrarm.simulate` runs them (:mod:`rrarm.sim.contact`):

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
  walls' force on the true state in that instant's phase, plus its noise).

The run stops as an integrator failure where one wall's phase changes :data:`CHATTER_EVENTS` times at one
instant (a contact the law holds at zero force, as the single run stops) or where its events would
overflow the batch's record of them.
"""

import math

import numpy as np

from rrarm.sim.jit import njit
from rrarm.compiled.kernel_arm import L1, L2, REFERENCE_SIZE, REFERENCE_TIME, forward_dynamics, jacobian, tip, trig
from rrarm.compiled.kernel_laws import SENSED_SIZE
from rrarm.compiled.kernel_walls import WALL_WIDTH, event_value, force_on_tip
from rrarm.sim.loop import ANGLE_LIMIT
from rrarm.sim.noise import NORMALS_PER_TICK
from rrarm.compiled.borrowed import borrowed

__all__ = ["run_range", "SCAN_POINTS", "SCAN_ZOOMS", "CHATTER_EVENTS", "FAILURE_CHATTER", "FAILURE_EVENTS"]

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


def law_at(index, y, tr, rate, ref, c, model, sensed):  # pragma: no cover - replaced by the assembled dispatcher
    """The law of controller kind ``index``: (tau1, tau2) at state ``y``, its state's rate into ``rate``."""
    raise NotImplementedError(
        "contact_loop.py is compiled by rrarm.compiled.row_kernel, which assembles law_at from the rows"
    )


def reference_at(index, t, r, out):  # pragma: no cover - replaced by the assembled dispatcher
    """The reference of reference kind ``index`` at ``t`` into ``out`` (p, p', p'')."""
    raise NotImplementedError("contact_loop.py is compiled by rrarm.compiled.row_kernel, which assembles reference_at")


@njit(inline="always", error_model="numpy")
def _reference(path, t, r, ref):
    """The task reference at ``t`` into ``ref``, unless it holds it already (the slot REFERENCE_TIME says for which
    time: an RK4 step's two middle stages share theirs, and its last stage's is the next step's first)."""
    if ref[REFERENCE_TIME] != t:
        reference_at(path, t, r, ref)
        ref[REFERENCE_TIME] = t


@njit(inline="always", error_model="numpy")
def _walls_force(plant, tr, y, walls, n_walls, contact):
    """The walls' force on the tip F [N] in the current phase, and the plant's Jacobian at ``y``."""
    px, py = tip(plant, tr)
    j11, j12, j21, j22 = jacobian(plant, tr)
    fx, fy = force_on_tip(walls, n_walls, contact, px, py, j11 * y[2] + j12 * y[3], j21 * y[2] + j22 * y[3])
    return fx, fy, j11, j12, j21, j22


# A run's loop, as the functions below take it: one tuple of what stays the same along the run (the kinds'
# indices and the law's state size, the run's working arrays, its limits, its walls and their phases), so that a
# function's arguments are what changes from call to call.
#   (law, path, nz, ref, c, r, plant, model, limit1, limit2, held, walls, n_walls, contact, sensed)


@njit(error_model="numpy")  # a call: inlined at its five sites the loop compiled for 21 s, not 12, and ran 5 % faster
def _derivative(
    t, y, dy, tau1, tau2, law, path, nz, ref, c, r, plant, model, limit1, limit2, held, walls, n_walls, contact, sensed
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
        _reference(path, t, r, ref)
        demand1, demand2 = law_at(law, y, tr, dy[4:], ref, c, model, sensed)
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
        g[i] = event_value(walls, i, px, py, vx, vy)
        b = i * WALL_WIDTH
        rates[i] = -(vx * walls[b + 2] + vy * walls[b + 3])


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
    return event_value(walls, wall, px, py, vx, vy)


@njit(error_model="numpy")
def _interpolated_rate(plant, walls, wall, y0, f0, y1, f1, h, theta):
    """Wall ``wall``'s penetration rate delta' = -n . p' at fraction ``theta`` of the step, on its interpolant."""
    _, _, vx, vy = _interpolated_tip(plant, y0, f0, y1, f1, h, theta)
    b = wall * WALL_WIDTH
    return -(vx * walls[b + 2] + vy * walls[b + 3])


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
    law, path, nz, ref, c, r, plant, model, _, _, held, walls, n_walls, contact, sensed = loop
    errors, demands, trig_q2, angles, rates, states = outputs
    _reference(path, t, r, ref)
    tr = trig(y[0], y[1])
    px, py = tip(plant, tr)
    errors[run, i] = math.sqrt((ref[0] - px) ** 2 + (ref[1] - py) ** 2)
    if not held:  # the law at this state, reading the sensor in this instant's phase, as a single run does
        fx, fy, _, _, _, _ = _walls_force(plant, tr, y, walls, n_walls, contact)
        sensed[0], sensed[1] = -fx, -fy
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
    """One run, writing its rows of the outputs (NaN after its last sample) and its contact events.

    An event's code is +(wall + 1) for an onset, -(wall + 1) for a loss.
    """
    n = 4 + nz
    n_walls = CONTACT0.shape[1]
    capacity = event_times.shape[1]
    owned = (
        Y0[run].copy(),
        np.empty(n),  # k1
        np.empty(n),  # k2
        np.empty(n),  # k3
        np.empty(n),  # k4
        np.empty(n),  # an RK4 stage
        np.empty(n),  # the measured state at a tick
        np.empty(max(nz, 1)),  # the rate a law writes where it is not integrated
        np.full(REFERENCE_SIZE, math.nan),
        C[run].copy(),
        R[run].copy(),
        P[run].copy(),
        M[run].copy(),
        np.empty(n),  # a trial step's end
        np.empty(n),  # y' at its end, for the interpolant
        W[run].copy(),
        CONTACT0[run].copy(),  # each wall's phase: 1 in contact
        np.empty(max(n_walls, 1)),  # event values at the current state
        np.empty(max(n_walls, 1)),  # at the trial step's end
        np.zeros(SENSED_SIZE),
        np.empty(max(n_walls, 1)),  # penetration rates at the current state
        np.empty(max(n_walls, 1)),  # at the trial step's end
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
    trial, end_rate, walls, contact, g, g_trial, sensed = (
        borrowed(owned[13]),
        borrowed(owned[14]),
        borrowed(owned[15]),
        borrowed(owned[16]),
        borrowed(owned[17]),
        borrowed(owned[18]),
        borrowed(owned[19]),
    )
    d_now, d_trial = borrowed(owned[20]), borrowed(owned[21])
    limit1, limit2 = LIM[run, 0], LIM[run, 1]
    loop = (law, path, nz, ref, c, r, plant, model, limit1, limit2, held, walls, n_walls, contact, sensed)
    stages = (k1, k2, k3, k4, stage)
    outputs = (errors, demands, trig_q2, angles, rates, states)
    noisy = noise.shape[1] > 0
    force_noisy = FORCE_NOISE.shape[1] > 0
    n_switches = SWITCHES.shape[1]
    next_switch = 0
    sensed[2] = PHASES[run, 0]
    status, n_out, t_stop, n_events, failure = 0.0, 0, math.nan, 0, 0.0
    demand1 = demand2 = held1 = held2 = math.nan
    _event_values(plant, walls, n_walls, y, g, d_now)
    stopped = False
    for k in range(n_steps + 1):
        t = k * h
        while next_switch < n_switches and SWITCHES[run, next_switch] <= t:
            next_switch += 1
            sensed[2] = PHASES[run, next_switch]
        if held and k % hold_every == 0:
            tick = k // hold_every
            base = NORMALS_PER_TICK * tick
            for j in range(n):
                measured[j] = y[j]
            if noisy:
                for j in range(4):
                    measured[j] += noise[run, base + j] * LIM[run, 2 + j]
            tr = trig(y[0], y[1])
            fx, fy, _, _, _, _ = _walls_force(plant, tr, y, walls, n_walls, contact)  # on the true state
            sensed[0], sensed[1] = -fx, -fy
            if force_noisy:
                sensed[0] += FORCE_NOISE[run, 2 * tick] * LIM[run, 6]
                sensed[1] += FORCE_NOISE[run, 2 * tick + 1] * LIM[run, 7]
            _reference(path, t, r, ref)
            demand1, demand2 = law_at(law, measured, trig(measured[0], measured[1]), scratch, ref, c, model, sensed)
            held1, held2 = min(max(demand1, -limit1), limit1), min(max(demand2, -limit2), limit2)
        if k % stride == 0:
            _record(loop, outputs, n_out, run, t, y, scratch, demand1, demand2, keep)
            n_out += 1
        if k == n_steps:
            break
        t_a, t_end = t, (k + 1) * h
        while t_a < t_end:
            while next_switch < n_switches and SWITCHES[run, next_switch] <= t_a:
                next_switch += 1
                sensed[2] = PHASES[run, next_switch]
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
                status, t_stop, stopped = 2.0, t_b, True
                break
            _event_values(plant, walls, n_walls, trial, g_trial, d_trial)
            first_wall, first, end_known = -1, 2.0, False
            for i in range(n_walls):
                inside = contact[i] > 0.5
                if (not inside and g[i] <= 0.0 < g_trial[i]) or (inside and g[i] > 0.0 >= g_trial[i]):
                    if not end_known:  # y' at the step's end, in this phase: the interpolant's last piece
                        _derivative(t_b, trial, end_rate, held1, held2, *loop)
                        end_known = True
                    theta = _crossing(plant, walls, i, inside, y, k1, trial, end_rate, step)
                    if theta < first:
                        first_wall, first = i, theta
            if first_wall < 0:
                # Both ends on their phases' sides: the tip may still have touched a wall and left it (or left
                # and come back) within the step, where its penetration's rate turned.
                for i in range(n_walls):
                    inside = contact[i] > 0.5
                    if (d_now[i] > 0.0 > d_trial[i]) if not inside else (d_now[i] < 0.0 < d_trial[i]):
                        if not end_known:
                            _derivative(t_b, trial, end_rate, held1, held2, *loop)
                            end_known = True
                        theta = _graze(plant, walls, i, inside, y, k1, trial, end_rate, step)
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
                    status, t_stop, failure, stopped = 3.0, t_a, FAILURE_EVENTS, True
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
                        status, t_stop, failure, stopped = 3.0, t_a, FAILURE_CHATTER, True
                        break
                _event_values(plant, walls, n_walls, y, g, d_now)
                # The switched wall starts on its new phase's side, whichever side of 0 the split landed.
                g[first_wall] = math.inf if onset else -math.inf
            if abs(plant[L1] * plant[L2] * math.sin(y[1])) <= threshold:  # the state where it stopped is a sample
                status, t_stop, stopped = 1.0, t_a, True
                _record(loop, outputs, n_out, run, t_stop, y, scratch, demand1, demand2, keep)
                n_out += 1
                break
        if stopped:
            break
    for j in range(4):
        final_state[run, j] = y[j]
    stats[run, 0], stats[run, 1], stats[run, 2], stats[run, 3], stats[run, 4] = status, n_out, t_stop, n_events, failure
    errors[run, n_out:] = math.nan
    demands[:, run, n_out:] = math.nan
    trig_q2[:, run, n_out:] = math.nan
    event_times[run, n_events:] = math.nan
    event_codes[run, n_events:] = 0.0
    if keep:
        angles[run, n_out:, :] = math.nan
        rates[run, n_out:, :] = math.nan
        states[run, n_out:, :] = math.nan
    return len(owned[0]) + len(owned[-1])  # the last use of the owners: the borrowed views die before them


@njit(cache=True, nogil=True, error_model="numpy")
def run_range(first, last, *arguments):
    """Runs ``first .. last - 1``; ``arguments`` are :func:`_run`'s after the run, as
    :func:`rrarm.compiled.row_kernel.run_contact_rows` passes them."""
    for run in range(first, last):
        _run(run, *arguments)
