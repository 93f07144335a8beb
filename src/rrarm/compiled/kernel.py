"""The compiled loop behind :func:`rrarm.simulate_batch`: fixed-step RK4 over blocks of runs, SIMD across runs.

Runs are advanced in blocks of :data:`LANES` side by side: every RK4 stage
is one loop over the block's runs whose body has no library call and no
branch (angles through :func:`rrarm.sim.trig.sincos`, choices as selects), so
LLVM compiles it to packed AVX instructions, four runs per instruction on
this machine. Blocks run in parallel over the cores (threads, the GIL released).
``tests/test_batch.py`` checks that the stage loop still compiles to packed
instructions, since one library call or branch there costs a factor of 4.

The loop is the single-run fixed-step loop of :mod:`rrarm.sim.fixed_step`,
rule for rule: the controller at every RK4 stage, or at the ticks on the
measured state (the true one plus :mod:`rrarm.sim.noise`'s deviations) with
its saturated demand held until the next tick; after every step the stop
rules of :mod:`rrarm.sim.loop`; at every output sample |e|, the demand in
force and q recorded (and q' if asked), plus one sample at the end of the
step where a run came within the singularity threshold. A run that stops
keeps its state while the rest of its block goes on.

Two variants are compiled, each on first use only: the exact inverse J^-1,
and the damped policies of :mod:`rrarm.control.singularity` (lambda^2 =
lambda_max^2 (1 - (sigma_min / eps)^2) inside the band eps, an infinite band
for constant damping). The variant is a constant inside the compiled code,
so the exercise's loop carries no trace of the damped solve.

Each call times its loop, the compile or the load from the cache apart,
and records the rate for the time estimates (:mod:`rrarm.compiled.throughput`).

The formulas are the closed forms of :class:`rrarm.RRArm` and
:class:`rrarm.OperationalSpaceController` on scalars; the conformance tests
check the runs against :func:`rrarm.simulate` one by one.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..sim.jit import COMPILING, njit, num_threads
from ..sim.loop import ANGLE_LIMIT, STATUSES
from ..sim.noise import NORMALS_PER_TICK
from .throughput import record_steps_per_second
from ..sim.trig import SINCOS_MAX_ARGUMENT, sincos

__all__ = ["KERNEL_ROWS", "run_kernel", "STATUS_NAMES", "LANES"]

#: Runs per block: one AVX2 register of doubles. A constant, so that LLVM
#: knows the distance between the block's rows at compile time (measured:
#: blocks of 16 run 4 % faster, but a single run then costs 16 runs).
LANES = 4

#: Rows of the kernel's parameter matrix, one column per run. Plant: lengths
#: and lumped dynamics (alpha, beta, delta, (m1 r1 + m2 l1) g, m2 r2 g);
#: the same for the controller's model; gains; the reference circle (centre,
#: radius, signed omega, phase: a fixed point has radius 0); torque limits;
#: the damped policy (lambda_max [m], band eps [m], inf for constant
#: damping); noise standard deviations; then cos and sin of omega h / 2.
KERNEL_ROWS = (
    "l1",
    "l2",
    "alpha",
    "beta",
    "delta",
    "g1",
    "g2",
    "model_l1",
    "model_l2",
    "model_alpha",
    "model_beta",
    "model_delta",
    "model_g1",
    "model_g2",
    "kp1",
    "kp2",
    "kd1",
    "kd2",
    "cx",
    "cy",
    "radius",
    "omega",
    "phase",
    "limit1",
    "limit2",
    "damping",
    "band",
    "q_std1",
    "q_std2",
    "qd_std1",
    "qd_std2",
    "cos_half_step",
    "sin_half_step",
)

#: Stop reasons, indexed by the status code the kernel writes (the first three of the loop's statuses).
STATUS_NAMES = STATUSES[:3]

assert ANGLE_LIMIT <= SINCOS_MAX_ARGUMENT  # every angle the kernel meets is in sincos's accurate range

# A block is one matrix, one column per run: first its working rows (the state at the step's start,
# bookkeeping, held torques, the last stage's derivative, the RK4 sums, cos / sin of the circle's
# angle at the step's start, middle and end, what a sample records), then its parameter rows
# (KERNEL_ROWS). One array whose rows lie at distances fixed at compile time lets LLVM prove that the
# loops over runs carry no dependence, so they vectorize with no run-time overlap checks.
(
    _Q1,
    _Q2,
    _W1,
    _W2,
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
    _K1,
    _K2,
    _K3,
    _K4,
    _SUM1,
    _SUM2,
    _SUM3,
    _SUM4,
    _CA0,
    _SA0,
    _CA1,
    _SA1,
    _CA2,
    _SA2,
    _ERROR,
    _REC1,
    _REC2,
    _NOISE1,
    _NOISE2,
    _NOISE3,
    _NOISE4,
    _SIN_Q2,
    _COS_Q2,
) = range(37)
_PARAMETERS = 37  # first parameter row
(
    _L1,
    _L2,
    _CX,
    _CY,
    _RADIUS,
    _OMEGA,
    _PHASE,
    _LIMIT1,
    _LIMIT2,
    _Q_STD1,
    _Q_STD2,
    _QD_STD1,
    _QD_STD2,
    _COS_HALF,
    _SIN_HALF,
) = (
    _PARAMETERS + KERNEL_ROWS.index(name)
    for name in (
        "l1",
        "l2",
        "cx",
        "cy",
        "radius",
        "omega",
        "phase",
        "limit1",
        "limit2",
        "q_std1",
        "q_std2",
        "qd_std1",
        "qd_std2",
        "cos_half_step",
        "sin_half_step",
    )
)
_BLOCK_ROWS = _PARAMETERS + len(KERNEL_ROWS)


@njit(inline="always")
def _lane_parameters(X, j):
    """The control law's and the plant's parameters of run ``j`` of block ``X`` (KERNEL_ROWS up to the band)."""
    P = _PARAMETERS
    return (
        X[P, j],
        X[P + 1, j],
        X[P + 2, j],
        X[P + 3, j],
        X[P + 4, j],
        X[P + 5, j],
        X[P + 6, j],
        X[P + 7, j],
        X[P + 8, j],
        X[P + 9, j],
        X[P + 10, j],
        X[P + 11, j],
        X[P + 12, j],
        X[P + 13, j],
        X[P + 14, j],
        X[P + 15, j],
        X[P + 16, j],
        X[P + 17, j],
        X[P + 18, j],
        X[P + 19, j],
        X[P + 20, j],
        X[P + 21, j],
        X[P + 22, j],
        X[P + 23, j],
        X[P + 24, j],
        X[P + 25, j],
        X[P + 26, j],
    )


@njit(inline="always", error_model="numpy")
def _trig(q1, q2):
    """sin and cos of q1, q2 and q1 + q2: shared by the control law and the plant at one state."""
    s1, c1 = sincos(q1)
    s2, c2 = sincos(q2)
    # Not by angle addition, though that saves a third of the trigonometry (9 % of a run): its extra
    # rounding, amplified ~1e4 times in a test run that brushes a singularity (15 kN m peaks), put
    # q' 1.9e-11 from rrarm.simulate's, against 3.8e-12 this way (the test allows 1e-11).
    s12, c12 = sincos(q1 + q2)
    return s1, c1, s2, c2, s12, c12


def _law(p, ca, sa, trig, w1, w2, damped):
    """The operational-space law's demand (tau1, tau2) at one measured state; (ca, sa) the circle's angle.

    tau = B_hat v + C_hat q' + N_hat, J v = p_ref'' + K_D e' + K_P e - J' q', v by J^-1 or, where
    ``damped`` and lambda^2 > 0, by J^T (J J^T + lambda^2 I)^-1.
    """
    (
        _,
        _,
        _,
        _,
        _,
        _,
        _,
        ml1,
        ml2,
        m_alpha,
        m_beta,
        m_delta,
        m_g1,
        m_g2,
        kp1,
        kp2,
        kd1,
        kd2,
        cx,
        cy,
        radius,
        omega,
        _,
        _,
        _,
        damping,
        band,
    ) = p
    s1, c1, s2, c2, s12, c12 = trig
    rw = radius * omega
    w12 = w1 + w2
    j11, j12 = -ml1 * s1 - ml2 * s12, -ml2 * s12
    j21, j22 = ml1 * c1 + ml2 * c12, ml2 * c12
    jdx = (-ml1 * c1 * w1 - ml2 * c12 * w12) * w1 + (-ml2 * c12 * w12) * w2
    jdy = (-ml1 * s1 * w1 - ml2 * s12 * w12) * w1 + (-ml2 * s12 * w12) * w2
    a1 = (
        -rw * omega * ca
        + kd1 * (-rw * sa - (j11 * w1 + j12 * w2))
        + kp1 * (cx + radius * ca - (ml1 * c1 + ml2 * c12))
        - jdx
    )
    a2 = (
        -rw * omega * sa
        + kd2 * (rw * ca - (j21 * w1 + j22 * w2))
        + kp2 * (cy + radius * sa - (ml1 * s1 + ml2 * s12))
        - jdy
    )
    det = j11 * j22 - j12 * j21
    v1 = (j22 * a1 - j12 * a2) / det
    v2 = (j11 * a2 - j21 * a1) / det
    if damped:
        # rrarm.control.singularity, written out: sigma_min, lambda^2, then the damped solve where lambda^2 > 0.
        s = j11 * j11 + j12 * j12 + j21 * j21 + j22 * j22
        root = math.sqrt(max(s * s - 4.0 * det * det, 0.0))
        denominator = s + root
        sigma = math.sqrt(2.0 * det * det / denominator if denominator > 0.0 else 0.0)
        ratio = sigma / band
        lambda2 = damping * damping * max(0.0, 1.0 - ratio * ratio)
        g11 = j11 * j11 + j12 * j12 + lambda2
        g12 = j11 * j21 + j12 * j22
        g22 = j21 * j21 + j22 * j22 + lambda2
        det_g = g11 * g22 - g12 * g12
        y1 = (g22 * a1 - g12 * a2) / det_g
        y2 = (g11 * a2 - g12 * a1) / det_g
        v1 = j11 * y1 + j21 * y2 if lambda2 > 0.0 else v1
        v2 = j12 * y1 + j22 * y2 if lambda2 > 0.0 else v2
    h = -m_beta * s2
    b11, b12 = m_alpha + 2.0 * m_beta * c2, m_delta + m_beta * c2
    n2 = m_g2 * c12
    tau1 = b11 * v1 + b12 * v2 + h * (2.0 * w1 * w2 + w2 * w2) + m_g1 * c1 + n2
    tau2 = b12 * v1 + m_delta * v2 - h * w1 * w1 + n2
    return tau1, tau2


# The law compiled twice: inlined into the stage loop, where it runs four times a step and must vectorize,
# and as a call from the samples and the ticks, which are rare: one inlined copy there cost a minute of compiling.
_control_law = njit(inline="always", error_model="numpy")(_law)
_control_law_at_sample = njit(error_model="numpy")(_law)


@njit(inline="always", error_model="numpy")
def _plant(p, trig, w1, w2, tau1, tau2):
    """Plant accelerations (q1'', q2''): B q'' = tau - C q' - N, solved by Cramer's rule."""
    (_, _, alpha, beta, delta, g1, g2, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _) = p
    _, c1, s2, c2, _, c12 = trig
    h = -beta * s2
    b11, b12 = alpha + 2.0 * beta * c2, delta + beta * c2
    n2 = g2 * c12
    rhs1 = tau1 - (h * (2.0 * w1 * w2 + w2 * w2) + g1 * c1 + n2)
    rhs2 = tau2 - (-h * w1 * w1 + n2)
    det = b11 * delta - b12 * b12
    return (delta * rhs1 - b12 * rhs2) / det, (b11 * rhs2 - b12 * rhs1) / det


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
def _rk4_stage(X, stage, h, held, damped):
    """Stage ``stage`` (0..3) of classical RK4 for every run of a block.

    The stage's state is the step's start plus (0, h/2, h/2, h) times the
    previous stage's derivative; its derivative goes into the K rows and,
    weighted (1, 2, 2, 1), into the sums. ``held``: the torques held since
    the last tick apply; else the control law's, saturated, at this stage.
    ``damped`` must be a constant of the caller: it selects code, not values.
    """
    scale = 0.0 if stage == 0 else (0.5 * h if stage < 3 else h)
    weight = 2.0 if stage == 1 or stage == 2 else 1.0
    first = stage == 0
    for j in range(X.shape[1]):
        # Every load first, then selects: a load under a condition would stop the vectorizer.
        ca0, sa0, ca1, sa1, ca2, sa2 = X[_CA0, j], X[_SA0, j], X[_CA1, j], X[_SA1, j], X[_CA2, j], X[_SA2, j]
        sum1, sum2, sum3, sum4 = X[_SUM1, j], X[_SUM2, j], X[_SUM3, j], X[_SUM4, j]
        held1, held2, limit1, limit2 = X[_HELD1, j], X[_HELD2, j], X[_LIMIT1, j], X[_LIMIT2, j]
        rec1, rec2 = X[_REC1, j], X[_REC2, j]
        y1, y2 = X[_Q1, j] + scale * X[_K1, j], X[_Q2, j] + scale * X[_K2, j]
        y3, y4 = X[_W1, j] + scale * X[_K3, j], X[_W2, j] + scale * X[_K4, j]
        ca = ca0 if stage == 0 else (ca1 if stage < 3 else ca2)
        sa = sa0 if stage == 0 else (sa1 if stage < 3 else sa2)
        p = _lane_parameters(X, j)
        s1, c1 = sincos(y1)
        s2, c2 = sincos(y2)
        s12, c12 = sincos(y1 + y2)  # not by angle addition: see _trig
        trig = (s1, c1, s2, c2, s12, c12)
        demand1, demand2 = _control_law(p, ca, sa, trig, y3, y4, damped)
        # A select, not a branch: the loop over runs stays vectorizable (held torques cost a wasted control law;
        # a variant compiled without it bought 6 % at 100 Hz for a second first compile).
        tau1 = held1 if held else min(max(demand1, -limit1), limit1)
        tau2 = held2 if held else min(max(demand2, -limit2), limit2)
        a1, a2 = _plant(p, trig, y3, y4, tau1, tau2)
        # The first stage's demand is the law at the step's start: a sample's demand, for free.
        X[_REC1, j] = demand1 if first else rec1
        X[_REC2, j] = demand2 if first else rec2
        X[_K1, j], X[_K2, j], X[_K3, j], X[_K4, j] = y3, y4, a1, a2
        X[_SUM1, j] = (0.0 if first else sum1) + weight * y3
        X[_SUM2, j] = (0.0 if first else sum2) + weight * y4
        X[_SUM3, j] = (0.0 if first else sum3) + weight * a1
        X[_SUM4, j] = (0.0 if first else sum4) + weight * a2


# The law off the stage loop (at the ticks, and at a sample no stage starts from) runs once per tick or
# sample: one plain call, compiled once, for both (an inlined copy per call site cost seconds of compiling).
@njit(error_model="numpy")
def _law_on(X, damped):
    """The law's demand, into the REC rows, at the state in the NOISE rows and the circle angle of CA0/SA0.

    One state's rows for every caller: Numba compiles a function anew for each constant it is passed.
    """
    for j in range(X.shape[1]):
        trig = _trig(X[_NOISE1, j], X[_NOISE2, j])
        X[_REC1, j], X[_REC2, j] = _control_law_at_sample(
            _lane_parameters(X, j), X[_CA0, j], X[_SA0, j], trig, X[_NOISE3, j], X[_NOISE4, j], damped
        )


@njit(inline="always", error_model="numpy")
def _law_at_state(X, damped):
    """The law's demand at every run's true state, into the REC rows (where no stage gives it)."""
    for j in range(X.shape[1]):
        X[_NOISE1, j], X[_NOISE2, j], X[_NOISE3, j], X[_NOISE4, j] = X[_Q1, j], X[_Q2, j], X[_W1, j], X[_W2, j]
    _law_on(X, damped)


@njit(inline="always", error_model="numpy")
def _tick(X, noise, start, tick, damped):
    """The controller at a tick: its demand on the measured state, held (saturated) until the next tick.

    ``noise`` holds each run's standard normals, NORMALS_PER_TICK per tick (no columns: noise-free); the
    measured state goes into the NOISE rows.
    """
    noisy = noise.shape[1] > 0
    base = NORMALS_PER_TICK * tick
    for j in range(X.shape[1]):
        n1 = noise[start + j, base] if noisy else 0.0
        n2 = noise[start + j, base + 1] if noisy else 0.0
        n3 = noise[start + j, base + 2] if noisy else 0.0
        n4 = noise[start + j, base + 3] if noisy else 0.0
        X[_NOISE1, j] = X[_Q1, j] + n1 * X[_Q_STD1, j]
        X[_NOISE2, j] = X[_Q2, j] + n2 * X[_Q_STD2, j]
        X[_NOISE3, j] = X[_W1, j] + n3 * X[_QD_STD1, j]
        X[_NOISE4, j] = X[_W2, j] + n4 * X[_QD_STD2, j]
    _law_on(X, damped)
    for j in range(X.shape[1]):
        demand1, demand2, limit1, limit2 = X[_REC1, j], X[_REC2, j], X[_LIMIT1, j], X[_LIMIT2, j]
        X[_DEMAND1, j], X[_DEMAND2, j] = demand1, demand2
        X[_HELD1, j] = min(max(demand1, -limit1), limit1)
        X[_HELD2, j] = min(max(demand2, -limit2), limit2)


@njit(inline="always", error_model="numpy")
def _finish_step(X, h, t_next, threshold):
    """Every live run takes its RK4 step to ``t_next``; a run stops where it diverges or |det J| <= threshold."""
    for j in range(X.shape[1]):
        q1, q2, w1, w2 = X[_Q1, j], X[_Q2, j], X[_W1, j], X[_W2, j]
        n1, n2 = q1 + h / 6.0 * X[_SUM1, j], q2 + h / 6.0 * X[_SUM2, j]
        n3, n4 = w1 + h / 6.0 * X[_SUM3, j], w2 + h / 6.0 * X[_SUM4, j]
        alive, status, t_stop = X[_ALIVE, j] > 0.5, X[_STATUS, j], X[_T_STOP, j]  # every load before the selects
        bounded = abs(n1) < ANGLE_LIMIT and abs(n2) < ANGLE_LIMIT and abs(n3) < math.inf and abs(n4) < math.inf
        sin_q2, _ = sincos(n2)
        regular = abs(X[_L1, j] * X[_L2, j] * sin_q2) > threshold
        stop = alive and not (bounded and regular)
        # A run stopped at a singularity keeps the state where it stopped; a diverged one its last good state.
        move = alive and bounded
        X[_Q1, j] = n1 if move else q1
        X[_Q2, j] = n2 if move else q2
        X[_W1, j] = n3 if move else w1
        X[_W2, j] = n4 if move else w2
        X[_STATUS, j] = (1.0 if bounded else 2.0) if stop else status
        X[_JUST_STOPPED, j] = 1.0 if stop and bounded else 0.0
        X[_T_STOP, j] = t_next if stop else t_stop
        X[_ALIVE, j] = 0.0 if stop or not alive else 1.0


@njit(error_model="numpy")
def _record(X, start, keep, errors, trig_q2, angles, rates):
    """|e|, sin q2 and cos q2 (q and q' if ``keep``) of the runs marked in RECORD_NOW, at their next sample.

    The sample's time is that of the circle angle in the CA0/SA0 rows. Called once per sample, not inlined:
    an inlined copy per call site cost seconds of compiling for nothing at run time.
    """
    for j in range(X.shape[1]):  # every run, into the block: vectorized
        q1, q2 = X[_Q1, j], X[_Q2, j]
        sa, ca = X[_SA0, j], X[_CA0, j]
        s1, c1 = sincos(q1)
        s12, c12 = sincos(q1 + q2)
        X[_SIN_Q2, j], X[_COS_Q2, j] = sincos(q2)
        ex = X[_CX, j] + X[_RADIUS, j] * ca - (X[_L1, j] * c1 + X[_L2, j] * c12)
        ey = X[_CY, j] + X[_RADIUS, j] * sa - (X[_L1, j] * s1 + X[_L2, j] * s12)
        X[_ERROR, j] = math.sqrt(ex * ex + ey * ey)
    for j in range(X.shape[1]):  # the marked ones out
        if X[_RECORD_NOW, j] > 0.5:
            i = int(X[_N_OUT, j])
            errors[start + j, i] = X[_ERROR, j]
            trig_q2[0, start + j, i], trig_q2[1, start + j, i] = X[_SIN_Q2, j], X[_COS_Q2, j]
            if keep:
                angles[start + j, i, 0], angles[start + j, i, 1] = X[_Q1, j], X[_Q2, j]
                rates[start + j, i, 0], rates[start + j, i, 1] = X[_W1, j], X[_W2, j]
            X[_N_OUT, j] += 1.0


@njit(inline="always", error_model="numpy")
def _record_demand(X, held, start, demands):
    """The demand in force at the sample just recorded: the held one, or the law's from the REC rows."""
    for j in range(X.shape[1]):
        if X[_RECORD_NOW, j] > 0.5:
            i = int(X[_N_OUT, j]) - 1
            demands[0, start + j, i] = X[_DEMAND1, j] if held else X[_REC1, j]
            demands[1, start + j, i] = X[_DEMAND2, j] if held else X[_REC2, j]


@njit(error_model="numpy")
def _block(
    K,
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
    damped,
    final_state,
    stats,
    errors,
    demands,
    trig_q2,
    angles,
    rates,
):
    """Runs ``start .. start + LANES - 1``, side by side, writing their rows of the outputs."""
    lanes = LANES
    X = np.zeros((_BLOCK_ROWS, lanes))
    for j in range(lanes):
        for r in range(4):
            X[r, j] = Y0[r, start + j]
        X[_ALIVE, j] = 1.0
        X[_T_STOP, j] = np.nan
        for r in range(K.shape[0]):
            X[_PARAMETERS + r, j] = K[r, start + j]
    for k in range(n_steps + 1):
        t = k * h
        _circle_angles(X, t)
        if held and k % hold_every == 0:
            _tick(X, noise, start, k // hold_every, damped)
        sample = k % stride == 0
        if sample:
            for j in range(lanes):
                X[_RECORD_NOW, j] = X[_ALIVE, j]
            _record(X, start, keep, errors, trig_q2, angles, rates)
        if k == n_steps:
            if sample:  # the last sample: no step follows whose first stage would give its demand
                if not held:
                    _law_at_state(X, damped)
                _record_demand(X, held, start, demands)
            break
        alive = 0.0
        for j in range(lanes):
            alive += X[_ALIVE, j]
        if alive == 0.0:
            break
        for stage in range(4):
            _rk4_stage(X, stage, h, held, damped)
        if sample:
            _record_demand(X, held, start, demands)
        _finish_step(X, h, (k + 1) * h, threshold)
        stopped = 0.0
        for j in range(lanes):
            stopped += X[_JUST_STOPPED, j]
        if stopped > 0.0:  # the state where a run stopped at a singularity is a sample of its own
            for j in range(lanes):
                X[_RECORD_NOW, j] = X[_JUST_STOPPED, j]
                X[_JUST_STOPPED, j] = 0.0
            _circle_angles(X, (k + 1) * h)  # the stop sample's circle angle, into CA0/SA0
            _record(X, start, keep, errors, trig_q2, angles, rates)
            if not held:
                _law_at_state(X, damped)
            _record_demand(X, held, start, demands)
    for j in range(lanes):
        for r in range(4):
            final_state[start + j, r] = X[r, j]
        stats[start + j, 0], stats[start + j, 1], stats[start + j, 2] = X[_STATUS, j], X[_N_OUT, j], X[_T_STOP, j]
        # The outputs are allocated empty: what follows a run's last sample is NaN, written here.
        n_out = int(X[_N_OUT, j])
        errors[start + j, n_out:] = np.nan
        demands[:, start + j, n_out:] = np.nan
        trig_q2[:, start + j, n_out:] = np.nan
        if keep:
            angles[start + j, n_out:, :] = np.nan
            rates[start + j, n_out:, :] = np.nan


# Two variants, the exact inverse and the damped policies. ``damped`` reaches _block as a literal, so each
# variant is its own compiled _block with the other's code pruned away, and a variant compiles only when
# first used. (One _block with ``damped`` a runtime flag saves the second compile but ran the exercise's
# exact loop 27 % slower, 4,000 runs of 1 s.) Each runs a range of blocks without the GIL; run_kernel
# spreads the blocks over threads. (Numba's prange did the same, but its parallel driver cost 4 s more
# of first compile per variant.)
@njit(cache=True, nogil=True)
def _blocks_exact(
    K,
    Y0,
    noise,
    first,
    last,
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
):
    for b in range(first, last):
        _block(
            K,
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
            False,
            final_state,
            stats,
            errors,
            demands,
            trig_q2,
            angles,
            rates,
        )


@njit(cache=True, nogil=True)
def _blocks_damped(
    K,
    Y0,
    noise,
    first,
    last,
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
):
    for b in range(first, last):
        _block(
            K,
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
            True,
            final_state,
            stats,
            errors,
            demands,
            trig_q2,
            angles,
            rates,
        )


def _spread_over_threads(run, n_blocks, arguments, outputs):
    """``run(first, last, ...)`` over every block, on as many threads as Numba is set to use.

    The blocks go in chunks, several per thread, so a thread whose runs stop early takes more.
    """
    threads = min(num_threads(), n_blocks)
    if threads <= 1:
        run(*arguments[:3], 0, n_blocks, *arguments[3:], *outputs)
        return
    from concurrent.futures import ThreadPoolExecutor

    size = max(1, -(-n_blocks // (4 * threads)))
    chunks = [(a, min(a + size, n_blocks)) for a in range(0, n_blocks, size)]
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for future in [pool.submit(run, *arguments[:3], a, b, *arguments[3:], *outputs) for a, b in chunks]:
            future.result()


def run_kernel(K, Y0, noise, n_steps, h, hold_every, stride, threshold, keep, *, damped):
    """Run every column of ``K``; returns (final_state, stats, errors, demands, trig_q2, angles, rates).

    Parameters
    ----------
    K : ndarray, shape (len(KERNEL_ROWS), N)
        Parameters, one column per run.
    Y0 : ndarray, shape (4, N)
        Initial q1, q2 [rad], q1', q2' [rad/s].
    noise : ndarray, shape (N, NORMALS_PER_TICK * ticks), or None
        Each run's standard normals for its ticks (:meth:`rrarm.sim.noise.MeasurementNoise.deviations`
        before scaling), scaled in the kernel by the noise rows of ``K``; None: noise-free.
    n_steps : int
        RK4 steps of ``h`` [s] per run.
    hold_every : int
        Steps per control tick; 0 for the controller at every stage.
    stride : int
        Steps per output sample.
    threshold : float
        |det J| [m^2] at which a run stops as singular.
    keep : bool
        Also record q' at the samples.
    damped : bool
        Use the variant with the damped policies (``K``'s damping rows; 0 is the exact inverse).

    Returns
    -------
    final_state : ndarray, shape (N, 4)
        Where each run ended (a diverged run: its last good state).
    stats : ndarray, shape (N, 3)
        Status code (index into :data:`STATUS_NAMES`), number of samples, stop time [s] (NaN if none).
    errors : ndarray, shape (N, K_out + 1)
        |e| [m] at the samples, NaN after a run's last; K_out uniform samples, and room for a stop sample.
    demands, trig_q2 : ndarray, shape (2, N, K_out + 1)
        The demand in force per joint [N m]; sin q2 and cos q2 (what the singularity metrics need).
    angles, rates : ndarray, shape (N, K_out + 1, 2), or (1, 1, 2) unless ``keep``
        q [rad] and q' [rad/s].
    """
    n = K.shape[1]
    padded = -(-n // LANES) * LANES  # filled up with copies of the last run

    def pad(a):  # the last column repeated (np.pad's generic path costs a tenth of a short run)
        if padded == n:  # writable: Numba would compile a read-only array's signature apart
            return np.require(a, dtype=float, requirements=["C", "W"])
        return np.ascontiguousarray(np.concatenate([a, np.repeat(a[:, -1:], padded - n, axis=1)], axis=1))

    K, Y0 = pad(K), pad(Y0)
    noise = np.zeros((padded, 0)) if noise is None else pad(np.asarray(noise, dtype=float).T).T.copy()
    n_out = n_steps // stride + 2  # the uniform samples, and one for a stop between them
    final_state, stats = np.empty((padded, 4)), np.empty((padded, 3))
    # Empty, not NaN-filled: the kernel writes every sample and NaN after each run's last (40 MB saved per
    # 10,000 runs of 1 s).
    errors = np.empty((padded, n_out))
    demands, trig_q2 = np.empty((2, padded, n_out)), np.empty((2, padded, n_out))
    angles, rates = (np.empty((padded, n_out, 2) if keep else (1, 1, 2)) for _ in range(2))
    run = _blocks_damped if damped else _blocks_exact
    arguments = (K, Y0, noise, n_steps, h, max(hold_every, 1), stride, threshold, keep, hold_every > 0)
    outputs = (final_state, stats, errors, demands, trig_q2, angles, rates)
    # No blocks: compiles the variant, or loads it from the cache, so that the timing below is the loop's alone.
    run(*arguments[:3], 0, 0, *arguments[3:], *outputs)
    start = time.perf_counter()
    _spread_over_threads(run, padded // LANES, arguments, outputs)
    if COMPILING:  # the plain-Python stand-ins' rate is not the compiled batch's
        record_steps_per_second(
            "vectorized", min(num_threads(), padded // LANES), float(n) * n_steps, time.perf_counter() - start
        )
    kept = slice(None, n) if keep else slice(None)
    return final_state[:n], stats[:n], errors[:n], demands[:, :n], trig_q2[:, :n], angles[kept], rates[kept]
