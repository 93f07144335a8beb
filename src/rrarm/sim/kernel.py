"""The compiled loop behind :func:`rrarm.simulate_batch`: fixed-step RK4 over blocks of runs, SIMD across runs.

Runs are advanced in blocks of :data:`LANES` side by side: every RK4 stage
is one loop over the block's runs whose body has no library call and no
branch (angles through :func:`rrarm.sim.trig.sincos`, choices as selects), so
LLVM compiles it to packed AVX instructions, four runs per instruction on
this machine. Blocks run in parallel over the cores (Numba ``prange``).
``tests/test_batch.py`` checks that the stage loop still compiles to packed
instructions, since one library call or branch there costs a factor of 4.

A run that stops (singular or diverged) keeps its last state while the rest
of its block goes on; its outputs after the stop are NaN.

The formulas are the closed forms of :class:`rrarm.RRArm` and
:class:`rrarm.OperationalSpaceController` on scalars; ``tests/test_batch.py``
checks the runs against :func:`rrarm.simulate` one by one.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import njit, prange
from .trig import SINCOS_MAX_ARGUMENT, sincos

__all__ = ["KERNEL_ROWS", "run_kernel", "STATUS_NAMES", "LANES"]

#: Runs per block: one AVX2 register of doubles. A constant, so that LLVM
#: knows the distance between the block's rows at compile time (measured:
#: blocks of 16 run 4 % faster, but a single run then costs 16 runs).
LANES = 4

#: Rows of the kernel's parameter matrix, one column per run. Plant: lengths
#: and lumped dynamics (alpha, beta, delta, (m1 r1 + m2 l1) g, m2 r2 g);
#: the same for the controller's model; gains; circle (centre, radius,
#: signed omega, phase); torque limits; then cos and sin of omega h / 2.
KERNEL_ROWS = ("l1", "l2", "alpha", "beta", "delta", "g1", "g2",
               "model_l1", "model_l2", "model_alpha", "model_beta", "model_delta", "model_g1", "model_g2",
               "kp1", "kp2", "kd1", "kd2", "cx", "cy", "radius", "omega", "phase", "limit1", "limit2",
               "cos_half_step", "sin_half_step")  # fmt: skip

#: Stop reasons, indexed by the status code the kernel writes.
STATUS_NAMES = ("completed", "singularity", "diverged")

#: A joint angle beyond this [rad] (16,000 turns) counts as diverged; it also
#: keeps every angle inside sincos's accurate range.
_ANGLE_LIMIT = SINCOS_MAX_ARGUMENT

# A block is one matrix, one column per run: first its working rows (the state at the step's start,
# bookkeeping, held torques, the last stage's derivative, the RK4 sums, cos / sin of the circle's
# angle at the step's start, middle and end), then its parameter rows (KERNEL_ROWS). One array whose
# rows lie at distances fixed at compile time lets LLVM prove that the loops over runs carry no
# dependence, so they vectorize with no run-time overlap checks, even for a block of 4.
(_Q1, _Q2, _W1, _W2, _ALIVE, _STATUS, _N_OUT, _PEAK1, _PEAK2, _HELD1, _HELD2, _K1, _K2, _K3, _K4,
 _SUM1, _SUM2, _SUM3, _SUM4, _CA0, _SA0, _CA1, _SA1, _CA2, _SA2, _ERROR) = range(26)  # fmt: skip
_PARAMETERS = 26  # first parameter row
_L1, _L2, _CX, _CY, _RADIUS, _OMEGA, _PHASE, _COS_HALF, _SIN_HALF = (
    _PARAMETERS + KERNEL_ROWS.index(name)
    for name in ("l1", "l2", "cx", "cy", "radius", "omega", "phase", "cos_half_step", "sin_half_step")
)
_BLOCK_ROWS = _PARAMETERS + len(KERNEL_ROWS)


@njit(inline="always")
def _lane_parameters(X, j):
    """The right-hand side's parameters of run ``j`` of block ``X`` (KERNEL_ROWS up to the limits)."""
    P = _PARAMETERS
    return (X[P, j], X[P + 1, j], X[P + 2, j], X[P + 3, j], X[P + 4, j], X[P + 5, j], X[P + 6, j], X[P + 7, j],
            X[P + 8, j], X[P + 9, j], X[P + 10, j], X[P + 11, j], X[P + 12, j], X[P + 13, j], X[P + 14, j],
            X[P + 15, j], X[P + 16, j], X[P + 17, j], X[P + 18, j], X[P + 19, j], X[P + 20, j], X[P + 21, j],
            X[P + 22, j], X[P + 23, j], X[P + 24, j])  # fmt: skip


@njit(inline="always", error_model="numpy")
def _derivatives(p, ca, sa, q1, q2, w1, w2, control, held1, held2):
    """(q1'', q2'', tau1, tau2) at one state: the controller (if ``control``, else the held torques), then the plant.

    ``p`` is :func:`_lane_parameters`; (ca, sa) are cos and sin of the
    circle's angle at this instant. The state's trigonometric terms are shared
    by the controller's model and the plant, which differ in parameters only.
    """
    (_, _, alpha, beta, delta, g1, g2, ml1, ml2, m_alpha, m_beta, m_delta, m_g1, m_g2,
     kp1, kp2, kd1, kd2, cx, cy, radius, omega, _, limit1, limit2) = p  # fmt: skip
    s1, c1 = sincos(q1)
    s2, c2 = sincos(q2)
    # Not by angle addition, though that saves a third of the trigonometry (9 % of a run): its extra
    # rounding, amplified ~1e4 times in a test run that brushes a singularity (15 kN m peaks), put
    # q' 1.9e-11 from rrarm.simulate's, against 3.8e-12 this way (the test allows 1e-11).
    s12, c12 = sincos(q1 + q2)
    # Operational-space law: J v = p_d'' + K_D e' + K_P e - J' q', tau = B_hat v + C_hat q' + N_hat.
    rw = radius * omega
    w12 = w1 + w2
    j11, j12 = -ml1 * s1 - ml2 * s12, -ml2 * s12
    j21, j22 = ml1 * c1 + ml2 * c12, ml2 * c12
    jdx = (-ml1 * c1 * w1 - ml2 * c12 * w12) * w1 + (-ml2 * c12 * w12) * w2
    jdy = (-ml1 * s1 * w1 - ml2 * s12 * w12) * w1 + (-ml2 * s12 * w12) * w2
    a1 = (-rw * omega * ca + kd1 * (-rw * sa - (j11 * w1 + j12 * w2))
          + kp1 * (cx + radius * ca - (ml1 * c1 + ml2 * c12)) - jdx)  # fmt: skip
    a2 = (-rw * omega * sa + kd2 * (rw * ca - (j21 * w1 + j22 * w2))
          + kp2 * (cy + radius * sa - (ml1 * s1 + ml2 * s12)) - jdy)  # fmt: skip
    det = j11 * j22 - j12 * j21
    v1 = (j22 * a1 - j12 * a2) / det
    v2 = (j11 * a2 - j21 * a1) / det
    h = -m_beta * s2
    b11, b12 = m_alpha + 2.0 * m_beta * c2, m_delta + m_beta * c2
    n2 = m_g2 * c12
    tau1 = b11 * v1 + b12 * v2 + h * (2.0 * w1 * w2 + w2 * w2) + m_g1 * c1 + n2
    tau2 = b12 * v1 + m_delta * v2 - h * w1 * w1 + n2
    # A select, not a branch: the loop over runs stays vectorizable (held torques cost a wasted control law).
    tau1 = min(max(tau1, -limit1), limit1) if control else held1
    tau2 = min(max(tau2, -limit2), limit2) if control else held2
    # Plant: B q'' = tau - C q' - N, solved by Cramer's rule.
    h = -beta * s2
    b11, b12 = alpha + 2.0 * beta * c2, delta + beta * c2
    n2 = g2 * c12
    rhs1 = tau1 - (h * (2.0 * w1 * w2 + w2 * w2) + g1 * c1 + n2)
    rhs2 = tau2 - (-h * w1 * w1 + n2)
    det = b11 * delta - b12 * b12
    return (delta * rhs1 - b12 * rhs2) / det, (b11 * rhs2 - b12 * rhs1) / det, tau1, tau2


@njit(inline="always", error_model="numpy")
def _circle_angles(X, t):
    """cos and sin of every run's circle angle at t, t + h/2 and t + h (rotated, not evaluated again)."""
    for j in range(X.shape[1]):
        sa0, ca0 = sincos(X[_OMEGA, j] * t + X[_PHASE, j])
        ch, sh = X[_COS_HALF, j], X[_SIN_HALF, j]
        ca1, sa1 = ca0 * ch - sa0 * sh, sa0 * ch + ca0 * sh
        X[_CA0, j], X[_SA0, j], X[_CA1, j], X[_SA1, j] = ca0, sa0, ca1, sa1
        X[_CA2, j], X[_SA2, j] = ca1 * ch - sa1 * sh, sa1 * ch + ca1 * sh


@njit(inline="always", error_model="numpy")
def _rk4_stage(X, stage, h, control, hold):
    """Stage ``stage`` (0..3) of classical RK4 for every run of a block.

    The stage's state is the step's start plus (0, h/2, h/2, h) times the
    previous stage's derivative; its derivative goes into the K rows and,
    weighted (1, 2, 2, 1), into the sums. ``control`` evaluates the control
    law (else the held torques apply); ``hold`` stores its torques as held.
    """
    scale = 0.0 if stage == 0 else (0.5 * h if stage < 3 else h)
    weight = 2.0 if stage == 1 or stage == 2 else 1.0
    first = stage == 0
    for j in range(X.shape[1]):
        # Every load first, then selects: a load under a condition would stop the vectorizer.
        ca0, sa0, ca1, sa1, ca2, sa2 = X[_CA0, j], X[_SA0, j], X[_CA1, j], X[_SA1, j], X[_CA2, j], X[_SA2, j]
        sum1, sum2, sum3, sum4 = X[_SUM1, j], X[_SUM2, j], X[_SUM3, j], X[_SUM4, j]
        held1, held2, peak1, peak2 = X[_HELD1, j], X[_HELD2, j], X[_PEAK1, j], X[_PEAK2, j]
        y1, y2 = X[_Q1, j] + scale * X[_K1, j], X[_Q2, j] + scale * X[_K2, j]
        y3, y4 = X[_W1, j] + scale * X[_K3, j], X[_W2, j] + scale * X[_K4, j]
        ca = ca0 if stage == 0 else (ca1 if stage < 3 else ca2)
        sa = sa0 if stage == 0 else (sa1 if stage < 3 else sa2)
        a1, a2, tau1, tau2 = _derivatives(_lane_parameters(X, j), ca, sa, y1, y2, y3, y4, control, held1, held2)
        X[_K1, j], X[_K2, j], X[_K3, j], X[_K4, j] = y3, y4, a1, a2
        X[_SUM1, j] = (0.0 if first else sum1) + weight * y3
        X[_SUM2, j] = (0.0 if first else sum2) + weight * y4
        X[_SUM3, j] = (0.0 if first else sum3) + weight * a1
        X[_SUM4, j] = (0.0 if first else sum4) + weight * a2
        X[_HELD1, j] = tau1 if hold else held1
        X[_HELD2, j] = tau2 if hold else held2
        # Peak torques: the torques applied over the step are those of its first stage.
        update = first and X[_ALIVE, j] > 0.5
        X[_PEAK1, j] = max(peak1, abs(tau1)) if update else peak1
        X[_PEAK2, j] = max(peak2, abs(tau2)) if update else peak2


@njit(inline="always", error_model="numpy")
def _finish_step(X, h, n_out_if_stopped, threshold):
    """Every live run takes its RK4 step; a run stops where it diverges or |det J| <= threshold."""
    for j in range(X.shape[1]):
        q1, q2, w1, w2 = X[_Q1, j], X[_Q2, j], X[_W1, j], X[_W2, j]
        n1, n2 = q1 + h / 6.0 * X[_SUM1, j], q2 + h / 6.0 * X[_SUM2, j]
        n3, n4 = w1 + h / 6.0 * X[_SUM3, j], w2 + h / 6.0 * X[_SUM4, j]
        alive, status, n_out = X[_ALIVE, j] > 0.5, X[_STATUS, j], X[_N_OUT, j]
        bounded = abs(n1) < _ANGLE_LIMIT and abs(n2) < _ANGLE_LIMIT and abs(n3) < math.inf and abs(n4) < math.inf
        sin_q2, _ = sincos(n2)
        regular = abs(X[_L1, j] * X[_L2, j] * sin_q2) > threshold
        stop = alive and not (bounded and regular)
        # A stopped run keeps the state at which it stopped.
        X[_Q1, j] = n1 if alive else q1
        X[_Q2, j] = n2 if alive else q2
        X[_W1, j] = n3 if alive else w1
        X[_W2, j] = n4 if alive else w2
        X[_STATUS, j] = (1.0 if bounded else 2.0) if stop else status
        X[_N_OUT, j] = n_out_if_stopped if stop else n_out
        X[_ALIVE, j] = 0.0 if stop or not alive else 1.0


@njit(inline="always", error_model="numpy")
def _record(X, t, i, start, keep, samples, errors):
    """|e| (and the state, if ``keep``) of every live run at output sample ``i``."""
    for j in range(X.shape[1]):  # every run, into the block: vectorized
        q1, q2 = X[_Q1, j], X[_Q2, j]
        sa, ca = sincos(X[_OMEGA, j] * t + X[_PHASE, j])
        s1, c1 = sincos(q1)
        s12, c12 = sincos(q1 + q2)
        ex = X[_CX, j] + X[_RADIUS, j] * ca - (X[_L1, j] * c1 + X[_L2, j] * c12)
        ey = X[_CY, j] + X[_RADIUS, j] * sa - (X[_L1, j] * s1 + X[_L2, j] * s12)
        X[_ERROR, j] = math.sqrt(ex * ex + ey * ey)
    for j in range(X.shape[1]):  # the live ones out
        if X[_ALIVE, j] > 0.5:
            errors[start + j, i] = X[_ERROR, j]
            if keep:
                for r in range(4):
                    samples[start + j, i, r] = X[r, j]


@njit(cache=True, error_model="numpy")
def _run_block(K, Y0, start, n_steps, h, hold_every, stride, threshold, keep, samples, final_state, stats, errors):
    """Runs ``start .. start + LANES - 1``, side by side, writing their rows of the outputs."""
    lanes = LANES
    X = np.zeros((_BLOCK_ROWS, lanes))
    for j in range(lanes):
        for r in range(4):
            X[r, j] = Y0[r, start + j]
        X[_ALIVE, j] = 1.0
        X[_N_OUT, j] = float(n_steps // stride + 1)
        for r in range(K.shape[0]):
            X[_PARAMETERS + r, j] = K[r, start + j]
    held = hold_every > 0
    for k in range(n_steps + 1):
        t = k * h
        if k % stride == 0:
            _record(X, t, k // stride, start, keep, samples, errors)
        if k == n_steps:
            break
        alive = 0.0
        for j in range(lanes):
            alive += X[_ALIVE, j]
        if alive == 0.0:
            break
        _circle_angles(X, t)
        # Held control: the law runs at the first stage of a tick's step only, its torques held until the next tick.
        tick = held and k % hold_every == 0
        for stage in range(4):
            _rk4_stage(X, stage, h, not held or (tick and stage == 0), tick and stage == 0)
        # A run that stops in this step keeps the outputs sampled before its end.
        _finish_step(X, h, float((k + 1) // stride), threshold)
    for j in range(lanes):
        for r in range(4):
            final_state[start + j, r] = X[r, j]
        n_out = max(int(X[_N_OUT, j]), 1)
        stats[start + j, 0], stats[start + j, 1], stats[start + j, 2] = X[_STATUS, j], X[_PEAK1, j], X[_PEAK2, j]
        stats[start + j, 3] = n_out
        errors[start + j, n_out:] = np.nan


@njit(parallel=True, cache=True)
def _run_blocks(K, Y0, n_steps, h, hold_every, stride, threshold, keep, samples, final_state, stats, errors):
    for b in prange(K.shape[1] // LANES):
        _run_block(K, Y0, b * LANES, n_steps, h, hold_every, stride, threshold, keep, samples, final_state, stats,
                   errors)  # fmt: skip


def run_kernel(K, Y0, n_steps, h, hold_every, stride, threshold, keep):
    """Run every column of ``K``; returns (samples, final_state, stats, errors).

    Parameters
    ----------
    K : ndarray, shape (len(KERNEL_ROWS), N)
        Parameters, one column per run.
    Y0 : ndarray, shape (4, N)
        Initial q1, q2 [rad], q1', q2' [rad/s].
    n_steps : int
        RK4 steps of ``h`` [s] per run.
    hold_every : int
        Steps per control tick; 0 for the controller at every stage.
    stride : int
        Steps per output sample.
    threshold : float
        |det J| [m^2] at which a run stops as singular.
    keep : bool
        Record q, q' at the output samples.

    Returns
    -------
    samples : ndarray, shape (N, K_out, 4), or (1, 1, 4) unless ``keep``
    final_state : ndarray, shape (N, 4)
    stats : ndarray, shape (N, 4)
        Status code (index into :data:`STATUS_NAMES`), peak |tau1|, peak |tau2| [N m],
        number of valid output samples.
    errors : ndarray, shape (N, K_out)
        |e| [m] at the output samples, NaN after a stop.
    """
    n = K.shape[1]
    padded = -(-n // LANES) * LANES  # filled up with copies of the last run
    K = np.ascontiguousarray(np.pad(K, ((0, 0), (0, padded - n)), mode="edge"))
    Y0 = np.ascontiguousarray(np.pad(Y0, ((0, 0), (0, padded - n)), mode="edge"))
    n_out = n_steps // stride + 1
    samples = np.zeros((padded, n_out, 4) if keep else (1, 1, 4))
    final_state, stats = np.empty((padded, 4)), np.empty((padded, 4))
    errors = np.full((padded, n_out), np.nan)
    _run_blocks(K, Y0, n_steps, h, hold_every, stride, threshold, keep, samples, final_state, stats, errors)
    return (samples[:n] if keep else samples), final_state[:n], stats[:n], errors[:n]
