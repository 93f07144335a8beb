"""The compiled loop of n-link runs under the redundant task law or sliding mode on n links:
:func:`rrarm.simulate_planar`'s RK4, many runs at once, one run per thread (:mod:`rrarm.compiled.planar_batch`
packs and reads it).

The arm is written in its base parameters (:mod:`rrarm.model.planar_regressor`): in the links' absolute angles
theta = D^T q, B_theta[a, a] = J_a, B_theta[a, b] = l_min(a, b) h_max(a, b) cos(theta_a - theta_b), the bias
C q' + N in theta is sum_b K_ab sin(theta_a - theta_b) theta_b'^2 + g h_a cos theta_a, and B = D B_theta D^T,
C q' + N = D (...): the O(n^2) sums :class:`rrarm.PlanarArm` evaluates with NumPy, here on scalars (the two
agree to round-off: ``tests/test_planar_batch.py``). The law is :class:`rrarm.RedundantTaskController`'s, each of its
three resolutions and three secondary objectives written out on scalars (or
:class:`rrarm.RedundantSlidingModeController`'s, its demand resolved the same way), with Cholesky solves where it calls
``numpy.linalg``; the reference is one of :mod:`rrarm.compiled.kernel_references`. A run stops, as
``simulate_planar``'s does, where the tip Jacobian loses rank or the state stops being finite, at a sample or at an
RK4 stage. Not imported by ``import rrarm`` (it loads Numba).
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.jit import njit
from ..sim.loop import ANGLE_LIMIT
from . import kernel_references as refs

try:  # prange runs the runs on Numba's threads; plain range where Numba is missing
    from numba import prange
except ImportError:  # pragma: no cover - exercised only without numba
    prange = range

__all__ = [
    "planar_task_loop",
    "REFERENCE_CODES",
    "COMPENSATION_CODES",
    "OBJECTIVE_CODES",
    "FORM_CODES",
    "ARM_COLUMNS",
    "LAW_COLUMNS",
    "COMPLETED",
    "SINGULAR",
    "DIVERGED",
]

#: The reference kinds the loop runs, by the name of their scalar function in kernel_references.
REFERENCE_CODES = {"circle": 0, "point": 1, "segment": 2, "ellipse": 3, "lemniscate": 4}
#: The task law's resolutions and secondary objectives, as the loop's codes.
COMPENSATION_CODES = {"joint_space": 0, "khatib": 1, "pseudo_inverse": 2}
OBJECTIVE_CODES = {None: 0, "manipulability": 1, "joint_range": 2, "posture": 3}
#: An arm's row: for each link (n columns each) its length, J, h, fv, fc; then g and v_c.
ARM_COLUMNS = ("length", "J", "h", "fv", "fc")
#: A law's row: kp (2), kd (2), compensation, objective, k0, k_N, then n posture angles, n mid-ranges, n spans,
#: then the tip law's form (:data:`FORM_CODES`) and sliding mode's Lambda (2), K = rho + eta (2) and phi (2).
LAW_COLUMNS = ("kp_x", "kp_y", "kd_x", "kd_y", "compensation", "objective", "k0", "null_damping")
#: How the tip's demanded acceleration is made: the task law's PD (K_P, K_D), or sliding mode's
#: p_d'' + Lambda e' + K sat(s / phi), s = e' + Lambda e (RedundantSlidingModeController).
FORM_CODES = {"task": 0, "sliding_mode": 1}
#: How a run ended (the status codes of its record).
COMPLETED, SINGULAR, DIVERGED = 0, 1, 2
# Central differences of the manipulability's gradient: objectives.py's step.
_GRADIENT_STEP = 1e-6


@njit(inline="always", error_model="numpy")
def _task_reference(code, t, row):
    if code == 0:
        return refs.circle(t, row)
    if code == 1:
        return refs.point(t, row)
    if code == 2:
        return refs.segment(t, row)
    if code == 3:
        return refs.ellipse(t, row)
    return refs.lemniscate(t, row)


@njit(inline="always", error_model="numpy")
def _reference(code, t, row, out):
    """The task reference (p, p', p'') of reference kind ``code`` at ``t`` into ``out``."""
    out[0], out[1], out[2], out[3], out[4], out[5] = _task_reference(code, t, row)


@njit(error_model="numpy")
def _kinematics(q, qd, arm, n, theta, rate, jac, tip, jdqd):
    """theta, theta', J (2, n), p and J'q' of joint angles q and rates qd."""
    angle = 0.0
    speed = 0.0
    for a in range(n):
        angle += q[a]
        speed += qd[a]
        theta[a] = angle
        rate[a] = speed
    tip[0] = tip[1] = jdqd[0] = jdqd[1] = 0.0
    sx = sy = 0.0
    for a in range(n - 1, -1, -1):  # J[:, j] = sum_(a >= j) l_a u_a^perp
        length = arm[a]
        c, s = math.cos(theta[a]), math.sin(theta[a])
        tip[0] += length * c
        tip[1] += length * s
        jdqd[0] -= length * rate[a] * rate[a] * c
        jdqd[1] -= length * rate[a] * rate[a] * s
        sx += length * s
        sy += length * c
        jac[0, a] = -sx
        jac[1, a] = sy


@njit(error_model="numpy")
def _manipulability(q, arm, n):
    """sqrt(det J J^T) [m^2] at q."""
    angle = 0.0
    sx = sy = 0.0
    xx = xy = yy = 0.0
    columns_x = np.empty(n)
    columns_y = np.empty(n)
    for a in range(n):
        angle += q[a]
        columns_x[a] = -arm[a] * math.sin(angle)
        columns_y[a] = arm[a] * math.cos(angle)
    for a in range(n - 1, -1, -1):
        sx += columns_x[a]
        sy += columns_y[a]
        xx += sx * sx
        xy += sx * sy
        yy += sy * sy
    return math.sqrt(max(xx * yy - xy * xy, 0.0))


@njit(error_model="numpy")
def _dynamics(theta, rate, qd, arm, n, mass, bias):
    """B (n, n) and C q' + N + F(q') of the arm whose row is ``arm``, at theta, theta' (and the joint rates qd)."""
    g, vc = arm[5 * n], arm[5 * n + 1]
    absolute = np.empty((n, n))
    force = np.empty(n)
    for a in range(n):
        force[a] = g * arm[2 * n + a] * math.cos(theta[a])
        for b in range(n):
            if a == b:
                absolute[a, a] = arm[n + a]
            else:
                lever = arm[min(a, b)] * arm[2 * n + max(a, b)]  # K_ab = l_min h_max
                gap = theta[a] - theta[b]
                absolute[a, b] = lever * math.cos(gap)
                force[a] += lever * math.sin(gap) * rate[b] * rate[b]
    # B = D B_theta D^T: suffix sums over both indices; the bias D (...): suffix sums.
    for a in range(n - 2, -1, -1):
        for b in range(n):
            absolute[a, b] += absolute[a + 1, b]
    for a in range(n):
        for b in range(n - 2, -1, -1):
            absolute[a, b] += absolute[a, b + 1]
    for a in range(n):
        for b in range(n):
            mass[a, b] = absolute[a, b]
    total = 0.0
    for j in range(n - 1, -1, -1):
        total += force[j]
        bias[j] = total + arm[3 * n + j] * qd[j] + arm[4 * n + j] * math.tanh(qd[j] / vc)


@njit(error_model="numpy")
def _cholesky(matrix, n, lower):
    for i in range(n):
        for j in range(i + 1):
            total = matrix[i, j]
            for k in range(j):
                total -= lower[i, k] * lower[j, k]
            lower[i, j] = math.sqrt(total) if i == j else total / lower[j, j]


@njit(error_model="numpy")
def _solve(lower, n, vector, out):
    """out = (L L^T)^-1 vector."""
    for i in range(n):
        total = vector[i]
        for k in range(i):
            total -= lower[i, k] * out[k]
        out[i] = total / lower[i, i]
    for i in range(n - 1, -1, -1):
        total = out[i]
        for k in range(i + 1, n):
            total -= lower[k, i] * out[k]
        out[i] = total / lower[i, i]


@njit(error_model="numpy")
def _objective_gradient(q, model, law, n, code, grad):
    """grad w(q) of the law's secondary objective (objectives.objective_gradient)."""
    if code == 2:  # joint range
        for j in range(n):
            middle, span = law[8 + n + j], law[8 + 2 * n + j]
            grad[j] = -(q[j] - middle) / (span * span * n)
    elif code == 3:  # posture
        for j in range(n):
            grad[j] = -(q[j] - law[8 + j])
    elif code == 1:  # the manipulability, by central differences
        shifted = q.copy()
        for j in range(n):
            shifted[j] = q[j] + _GRADIENT_STEP
            ahead = _manipulability(shifted, model, n)
            shifted[j] = q[j] - _GRADIENT_STEP
            behind = _manipulability(shifted, model, n)
            shifted[j] = q[j]
            grad[j] = (ahead - behind) / (2.0 * _GRADIENT_STEP)
    else:
        for j in range(n):
            grad[j] = 0.0


@njit(error_model="numpy")
def _task_torque(t, q, qd, model, law, reference_code, reference, n, tau):
    """The redundant task law's torque (RedundantTaskController.torques) at one state, into tau."""
    theta, rate, jac = np.empty(n), np.empty(n), np.empty((2, n))
    tip, jdqd, target = np.empty(2), np.empty(2), np.empty(6)
    _kinematics(q, qd, model, n, theta, rate, jac, tip, jdqd)
    _reference(reference_code, t, reference, target)
    velocity = np.zeros(2)
    for j in range(n):
        velocity[0] += jac[0, j] * qd[j]
        velocity[1] += jac[1, j] * qd[j]
    demand = np.empty(2)
    form = 8 + 3 * n  # where the tip law's form and sliding mode's gains start
    for d in range(2):
        if law[form] == 0.0:
            demand[d] = (
                target[4 + d] + law[2 + d] * (target[2 + d] - velocity[d]) + law[d] * (target[d] - tip[d]) - jdqd[d]
            )
        else:  # sliding mode: s = e' + Lambda e, the switching term K sat(s / phi)
            lam, gain, layer = law[form + 1 + d], law[form + 3 + d], law[form + 5 + d]
            rate_error = target[2 + d] - velocity[d]
            surface = rate_error + lam * (target[d] - tip[d])
            switching = gain * min(max(surface / layer, -1.0), 1.0)
            demand[d] = target[4 + d] + lam * rate_error + switching - jdqd[d]
    mass, bias = np.empty((n, n)), np.empty(n)
    _dynamics(theta, rate, qd, model, n, mass, bias)
    compensation, objective = int(law[4]), int(law[5])
    command = np.empty(n)
    _objective_gradient(q, model, law, n, objective, command)
    for j in range(n):
        command[j] = law[6] * command[j] - law[7] * qd[j] if objective != 0 else -law[7] * qd[j]
    if compensation == 2:  # resolved accelerations: tau = B (J^+ demand + (I - J^+ J) u) + h
        a11 = a12 = a22 = 0.0
        for j in range(n):
            a11 += jac[0, j] * jac[0, j]
            a12 += jac[0, j] * jac[1, j]
            a22 += jac[1, j] * jac[1, j]
        det = a11 * a22 - a12 * a12
        i11, i12, i22 = a22 / det, -a12 / det, a11 / det
        ju0 = ju1 = 0.0
        for j in range(n):
            ju0 += jac[0, j] * command[j]
            ju1 += jac[1, j] * command[j]
        r0 = demand[0] - ju0
        r1 = demand[1] - ju1
        w0, w1 = i11 * r0 + i12 * r1, i12 * r0 + i22 * r1  # (J J^T)^-1 (demand - J u)
        acceleration = np.empty(n)
        for j in range(n):
            acceleration[j] = jac[0, j] * w0 + jac[1, j] * w1 + command[j]
        for i in range(n):
            total = bias[i]
            for j in range(n):
                total += mass[i, j] * acceleration[j]
            tau[i] = total
        return
    lower = np.zeros((n, n))
    _cholesky(mass, n, lower)
    x0, x1 = np.empty(n), np.empty(n)  # B^-1 J^T, column by column
    _solve(lower, n, jac[0], x0)
    _solve(lower, n, jac[1], x1)
    m11 = m12 = m22 = 0.0
    for j in range(n):
        m11 += jac[0, j] * x0[j]
        m12 += jac[0, j] * x1[j]
        m22 += jac[1, j] * x1[j]
    det = m11 * m22 - m12 * m12
    l11, l12, l22 = m22 / det, -m12 / det, m11 / det  # Lambda
    f0, f1 = l11 * demand[0] + l12 * demand[1], l12 * demand[0] + l22 * demand[1]
    # J_bar^T u = Lambda (J B^-1) u = Lambda (X^T u), X = B^-1 J^T.
    xu0 = xu1 = xh0 = xh1 = 0.0
    for j in range(n):
        xu0 += x0[j] * command[j]
        xu1 += x1[j] * command[j]
        xh0 += x0[j] * bias[j]
        xh1 += x1[j] * bias[j]
    u0, u1 = l11 * xu0 + l12 * xu1, l12 * xu0 + l22 * xu1
    h0, h1 = l11 * xh0 + l12 * xh1, l12 * xh0 + l22 * xh1
    for j in range(n):
        null = command[j] - (jac[0, j] * u0 + jac[1, j] * u1)
        task = jac[0, j] * f0 + jac[1, j] * f1
        if compensation == 0:
            tau[j] = task + bias[j] + null
        else:  # Khatib's: h - (I - J^T J_bar^T) h = J^T J_bar^T h
            tau[j] = task + (jac[0, j] * h0 + jac[1, j] * h1) + null


@njit(error_model="numpy")
def _derivative(t, y, plant, model, law, reference_code, reference, n, rate_out, tau):
    """y' of y = (q, q', W, W_friction, W_abs) under the law, and its torque into tau."""
    q, qd = y[:n], y[n : 2 * n]
    _task_torque(t, q, qd, model, law, reference_code, reference, n, tau)
    theta, rate = np.empty(n), np.empty(n)
    angle = speed = 0.0
    for a in range(n):
        angle += q[a]
        speed += qd[a]
        theta[a] = angle
        rate[a] = speed
    mass, bias = np.empty((n, n)), np.empty(n)
    _dynamics(theta, rate, qd, plant, n, mass, bias)
    lower = np.zeros((n, n))
    _cholesky(mass, n, lower)
    force = np.empty(n)
    for j in range(n):
        force[j] = tau[j] - bias[j]
    acceleration = np.empty(n)
    _solve(lower, n, force, acceleration)
    power = friction_power = 0.0
    vc = plant[5 * n + 1]
    for j in range(n):
        rate_out[j] = qd[j]
        rate_out[n + j] = acceleration[j]
        power += qd[j] * tau[j]
        friction_power += qd[j] * (plant[3 * n + j] * qd[j] + plant[4 * n + j] * math.tanh(qd[j] / vc))
    rate_out[2 * n] = power
    rate_out[2 * n + 1] = friction_power
    rate_out[2 * n + 2] = abs(power)


@njit(error_model="numpy")
def _stop(y, plant, n, threshold):
    """(status, manipulability) at state y: SINGULAR or DIVERGED where the run must stop there, else COMPLETED."""
    for value in y:
        if not math.isfinite(value):
            return DIVERGED, math.nan
    for j in range(n):
        if not abs(y[j]) < ANGLE_LIMIT:
            return DIVERGED, math.nan
    manipulability = _manipulability(y[:n], plant, n)
    if manipulability < threshold:
        return SINGULAR, manipulability
    return COMPLETED, manipulability


@njit(cache=True, parallel=True, error_model="numpy")
def planar_task_loop(
    y0, plants, models, laws, reference_codes, references, n, step, n_steps, threshold, states, torques, records
):
    """Integrate every run by RK4 at ``step`` for ``n_steps`` steps, the law at every stage.

    Parameters
    ----------
    y0 : ndarray, shape (N, 2n + 3)
        Each run's start (q, q', and the three works at 0).
    plants, models : ndarray, shape (N, 5n + 2)
        The plant's and the law's model's rows (:data:`ARM_COLUMNS`, then g and v_c).
    laws : ndarray, shape (N, 15 + 3n)
        The laws' rows (:data:`LAW_COLUMNS`, then the posture, the joints' mid-ranges and spans, then the form and
        sliding mode's gains).
    reference_codes : ndarray of int64, shape (N,)
        :data:`REFERENCE_CODES`.
    references : ndarray, shape (N, R)
        The references' rows (kernel_references' parameters).
    n, step, n_steps, threshold
        Links; the RK4 step [s]; steps; sqrt(det J J^T) [m^2] below which a run stops.
    states : ndarray, shape (N, n_steps + 1, 2n + 3)
        Out: the state at every sample.
    torques : ndarray, shape (N, n_steps + 1, n)
        Out: the torque at every sample.
    records : ndarray, shape (N, 4)
        Out: status (:data:`COMPLETED`, ...), samples kept, where it stopped (k + 0.5 at an RK4 stage of step k,
        k after step k, -1 for a completed run) and the manipulability there [m^2] (NaN where it diverged).
    """
    width = 2 * n + 3
    for r in prange(y0.shape[0]):
        y = y0[r].copy()
        stage = np.empty(width)
        k1, k2, k3, k4 = np.empty(width), np.empty(width), np.empty(width), np.empty(width)
        tau, scratch = np.empty(n), np.empty(n)
        status, kept, where, value = COMPLETED, 0, -1.0, math.nan
        for k in range(n_steps + 1):
            t = k * step
            _derivative(t, y, plants[r], models[r], laws[r], reference_codes[r], references[r], n, k1, tau)
            states[r, k] = y
            torques[r, k] = tau
            kept = k + 1
            if k == n_steps:
                break
            found = COMPLETED
            for fraction_index in range(3):
                fraction = 1.0 if fraction_index == 2 else 0.5
                previous = k1 if fraction_index == 0 else (k2 if fraction_index == 1 else k3)
                for i in range(width):
                    stage[i] = y[i] + fraction * step * previous[i]
                found, value = _stop(stage, plants[r], n, threshold)
                if found != COMPLETED:
                    break
                target = k2 if fraction_index == 0 else (k3 if fraction_index == 1 else k4)
                law, reference = laws[r], references[r]
                _derivative(
                    t + fraction * step,
                    stage,
                    plants[r],
                    models[r],
                    law,
                    reference_codes[r],
                    reference,
                    n,
                    target,
                    scratch,
                )
            if found != COMPLETED:
                status, where = found, float(k) + 0.5  # at a stage of step k
                break
            for i in range(width):
                y[i] = y[i] + (step / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            found, value = _stop(y, plants[r], n, threshold)
            if found != COMPLETED:
                status, where = found, float(k)  # after step k
                break
        records[r, 0] = status
        records[r, 1] = kept
        records[r, 2] = where
        records[r, 3] = value
