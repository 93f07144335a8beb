"""The arm on scalars, for the compiled loop of every kind (:mod:`rrarm.compiled.row_kernel`).

An arm is one row of :data:`ARM_ROW` values: its link lengths, its base
parameters (:data:`rrarm.model.regressor.BASE_PARAMETERS`, the only
combinations of mass and inertia that act on the motion) and its Coulomb
smoothing speed. The functions are :class:`rrarm.RRArm`'s closed forms
written out on scalars, in the same order of operations where it matters;
where a division would be repeated (a vector unit's slowest instruction) it is
one reciprocal and products, and the joint reference is computed from the
elbow's triangle (:func:`joint_reference`), which differ from the NumPy law by
rounding only. The conformance matrix (``validation/conformance.py``) holds
the two to each other.

Not imported by ``import rrarm``: only the batch loads it (it loads Numba).
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.branchless import atan2, tanh
from ..sim.jit import njit

__all__ = [
    "REFERENCE_WIDTH",
    "REFERENCE_SIZE",
    "REFERENCE_TIME",
    "ARM_ROW",
    "arm_rows",
    "trig",
    "tip",
    "jacobian",
    "jacobian_dot_times",
    "inverse_dynamics",
    "forward_dynamics",
    "gravity",
    "joint_reference",
    "cached_joint_reference",
    "wrap",
    "solve",
    "solve_scaled",
    "reciprocal_determinant",
]

#: One arm, as the compiled laws read it: lengths [m], base parameters, v_c [rad/s].
ARM_ROW = ("l1", "l2", "alpha", "beta", "delta", "gamma1", "gamma2", "fv1", "fv2", "fc1", "fc2", "coulomb_velocity")
L1, L2, ALPHA, BETA, DELTA, GAMMA1, GAMMA2, FV1, FV2, FC1, FC2, VC = range(len(ARM_ROW))
#: Where the base parameters start in a row (an adaptive law's initial estimates are these nine).
BASE = ALPHA


def arm_rows(parameters: np.ndarray) -> np.ndarray:
    """Rows of :data:`ARM_ROW` from arms' parameters.

    Parameters
    ----------
    parameters : ndarray, shape (N, 14)
        l1, l2, r1, r2, m1, m2, iz1, iz2, g, fv1, fv2, fc1, fc2, coulomb_velocity per run
        (:data:`rrarm.model.arm.RIGID_BODY_PARAMETERS` then :data:`rrarm.model.arm.FRICTION_PARAMETERS`).

    Returns
    -------
    ndarray, shape (N, 12)
    """
    l1, l2, r1, r2, m1, m2, iz1, iz2, g, fv1, fv2, fc1, fc2, vc = parameters.T
    # As RRArm.alpha, .beta, .delta and the gravity torque group them.
    return np.column_stack(
        [
            l1,
            l2,
            iz1 + iz2 + m1 * r1 * r1 + m2 * (l1 * l1 + r2 * r2),
            m2 * l1 * r2,
            iz2 + m2 * r2 * r2,
            (m1 * r1 + m2 * l1) * g,
            m2 * r2 * g,
            fv1,
            fv2,
            fc1,
            fc2,
            vc,
        ]
    )


#: The reference a law reads: the task reference (p, p', p'') [m, m/s, m/s^2], then the joint reference
#: (q_ref, q_ref', q_ref'') [rad, rad/s, rad/s^2] for a law whose row names its elbow
#: (:attr:`rrarm.kinds.registry.KernelForm.elbow`; NaN for the others).
REFERENCE_WIDTH = 12
#: Slots of the reference array of the loop with walls (:mod:`rrarm.compiled.contact_loop`): the
#: :data:`REFERENCE_WIDTH` a law reads, then the task reference the joint reference was computed for
#: (:func:`cached_joint_reference`), then the time the task reference is for (evaluated once per time).
REFERENCE_SIZE = 19
REFERENCE_TIME = 18


@njit(forceinline=True, error_model="numpy")
def trig(q1, q2):
    """(s1, c1, s2, c2, s12, c12) of joint angles q1, q2 [rad]."""
    return math.sin(q1), math.cos(q1), math.sin(q2), math.cos(q2), math.sin(q1 + q2), math.cos(q1 + q2)


@njit(forceinline=True, error_model="numpy")
def tip(arm, tr):
    """The tip (x, y) [m] at trig values ``tr``."""
    s1, c1, _, _, s12, c12 = tr
    return arm[L1] * c1 + arm[L2] * c12, arm[L1] * s1 + arm[L2] * s12


@njit(forceinline=True, error_model="numpy")
def jacobian(arm, tr):
    """J = ((j11, j12), (j21, j22)) [m/rad]."""
    s1, c1, _, _, s12, c12 = tr
    l1, l2 = arm[L1], arm[L2]
    return -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12


@njit(forceinline=True, error_model="numpy")
def jacobian_dot_times(arm, tr, w1, w2, x1, x2):
    """J'(q, q') x for rates (w1, w2) [rad/s] and a joint vector x."""
    s1, c1, _, _, s12, c12 = tr
    l1, l2 = arm[L1], arm[L2]
    w12 = w1 + w2
    d11, d12 = -l1 * c1 * w1 - l2 * c12 * w12, -l2 * c12 * w12
    d21, d22 = -l1 * s1 * w1 - l2 * s12 * w12, -l2 * s12 * w12
    return d11 * x1 + d12 * x2, d21 * x1 + d22 * x2


@njit(forceinline=True, error_model="numpy")
def solve(a11, a12, a21, a22, b1, b2):
    """x with A x = b by Cramer's rule (:func:`rrarm.model.linalg2.solve_2x2`)."""
    det = a11 * a22 - a12 * a21
    return (a22 * b1 - a12 * b2) / det, (a11 * b2 - a21 * b1) / det


@njit(forceinline=True, error_model="numpy")
def reciprocal_determinant(a11, a12, a21, a22):
    """1 / det A: one division for every solve with A (:func:`solve_scaled`)."""
    return 1.0 / (a11 * a22 - a12 * a21)


@njit(forceinline=True, error_model="numpy")
def solve_scaled(a11, a12, a21, a22, inverse_det, b1, b2):
    """x with A x = b by Cramer's rule, given :func:`reciprocal_determinant` of A: products only.

    Where one A is solved for twice it saves two of :func:`solve`'s four divisions (a vector unit's slowest
    instruction); x differs from :func:`solve`'s by rounding only.
    """
    return (a22 * b1 - a12 * b2) * inverse_det, (a11 * b2 - a21 * b1) * inverse_det


@njit(forceinline=True, error_model="numpy")
def gravity(arm, tr):
    """N(q) [N m]."""
    _, c1, _, _, _, c12 = tr
    n2 = arm[GAMMA2] * c12
    return arm[GAMMA1] * c1 + n2, n2


@njit(forceinline=True, error_model="numpy")
def _passive(arm, tr, w1, w2):
    """C(q, q') q' + F(q') + N(q) [N m]."""
    _, _, s2, _, _, _ = tr
    h = -arm[BETA] * s2
    n1, n2 = gravity(arm, tr)
    p1 = h * (2.0 * w1 * w2 + w2 * w2) + n1
    p2 = -h * w1 * w1 + n2
    # Viscous friction, and Coulomb's smoothed by tanh (:mod:`rrarm.sim.branchless`: no library call, so a loop
    # over runs stays vectorizable). Where the arm has none they add exact zeros, as RRArm adds nothing. A row that
    # stops before v_c (a tuple: its length is known when compiling) has no Coulomb friction, and the tanh is
    # then compiled out; a row with it takes the tanh only where fc is not 0 (a branch one run at a time, a select
    # across runs).
    coulomb = len(arm) == len(ARM_ROW) and (arm[FC1] != 0.0 or arm[FC2] != 0.0)
    to_smoothed = 1.0 / arm[-1]  # 1 / v_c: one division for both joints
    c1 = arm[FC1] * tanh(w1 * to_smoothed) if coulomb else 0.0
    c2 = arm[FC2] * tanh(w2 * to_smoothed) if coulomb else 0.0
    return p1 + (arm[FV1] * w1 + c1), p2 + (arm[FV2] * w2 + c2)


@njit(forceinline=True, error_model="numpy")
def inverse_dynamics(arm, tr, w1, w2, a1, a2):
    """tau = B(q) a + C(q, q') q' + F(q') + N(q) [N m] for joint accelerations a [rad/s^2]."""
    c2 = tr[3]
    b11, b12 = arm[ALPHA] + 2.0 * arm[BETA] * c2, arm[DELTA] + arm[BETA] * c2
    p1, p2 = _passive(arm, tr, w1, w2)
    return b11 * a1 + b12 * a2 + p1, b12 * a1 + arm[DELTA] * a2 + p2


@njit(forceinline=True, error_model="numpy")
def forward_dynamics(arm, tr, w1, w2, tau1, tau2):
    """q'' = B(q)^-1 (tau - C(q, q') q' - F(q') - N(q)) [rad/s^2]."""
    c2 = tr[3]
    b11, b12 = arm[ALPHA] + 2.0 * arm[BETA] * c2, arm[DELTA] + arm[BETA] * c2
    p1, p2 = _passive(arm, tr, w1, w2)
    return solve(b11, b12, b12, arm[DELTA], tau1 - p1, tau2 - p2)


_INVERSE_TWO_PI = 1.0 / (2.0 * math.pi)


@njit(forceinline=True, error_model="numpy")
def wrap(angle):
    """An angle wrapped to [-pi, pi) [rad] (:func:`rrarm.control.angles.wrap_angle`).

    By floor, not ``%`` (a library call to ``fmod``, which stops the loop over runs vectorizing): the same double
    as ``%`` for |angle| < 3 pi (x + pi - 2 pi k is then rounded once, as ``%`` rounds it), except within an ulp
    of the seam, where (angle + pi) / 2 pi (here times its reciprocal: a division costs a vector unit 8 cycles)
    may round onto the next whole number.
    """
    shifted = angle + math.pi
    return shifted - (2.0 * math.pi) * np.floor(shifted * _INVERSE_TWO_PI) - math.pi


@njit(forceinline=True, error_model="numpy")
def _elbow_triangle(arm, x, y, elbow):
    """cos q2, sin q2 placing the tip at (x, y) [m], ``elbow`` +1 up, -1 down, and whether (x, y) is reachable
    (:meth:`rrarm.RRArm.inverse_kinematics`'s law of cosines, as it rounds it)."""
    l1, l2 = arm[L1], arm[L2]
    c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    reachable = abs(c2) <= 1.0 + 1e-12
    c2 = min(max(c2, -1.0), 1.0)
    return c2, math.sqrt(1.0 - c2 * c2) * elbow, reachable


@njit(forceinline=True, error_model="numpy")
def joint_reference(arm, task, elbow):
    """(q_ref1, q_ref2, qd_ref1, qd_ref2, qdd_ref1, qdd_ref2) from a task reference (p, p', p'') by inverse kinematics.

    q_ref = IK(p_ref), q_ref' = J^-1 p_ref', q_ref'' = J^-1 (p_ref'' - J' q_ref')
    (:func:`rrarm.control.controllers.joint_reference`). ``task``: its first six entries are p, p', p''.

    Two atan2, no sincos and seven divisions, where the textbook's order of operations takes three atan2,
    three sincos and fourteen divisions (a vector unit's slowest instructions: this runs twice per step, and it
    was most of a joint-space law's cost). The sines and cosines come from the triangle itself: q1 is the tip's
    direction turned back by the elbow's angle atan2(k2, k1), k = (l1 + l2 c2, l2 s2), so
    (c1, s1) = (x k1 + y k2, y k1 - x k2) / |p|^2 and q1 = atan2 of that pair, which is the textbook's
    atan2(y, x) - atan2(k2, k1) wrapped into [-pi, pi] (the laws read q_ref only through a wrapped error).
    J^-1 is applied twice by one reciprocal of det J. Each number so differs from the NumPy law's by rounding
    only, which the conformance matrix bounds. A point outside the annulus gives NaN (the run then stops as
    diverged), where :meth:`rrarm.RRArm.inverse_kinematics` raises; the scenario checks keep references inside it.
    """
    x, y = task[0], task[1]
    l1, l2 = arm[L1], arm[L2]
    c2, s2, reachable = _elbow_triangle(arm, x, y, elbow)
    k1, k2 = l1 + l2 * c2, l2 * s2
    cos_numerator, sin_numerator = x * k1 + y * k2, y * k1 - x * k2
    q1 = atan2(sin_numerator, cos_numerator)
    q2 = atan2(s2, c2)
    to_unit = 1.0 / (x * x + y * y)
    c1, s1 = cos_numerator * to_unit, sin_numerator * to_unit
    tr = (s1, c1, s2, c2, s1 * c2 + c1 * s2, c1 * c2 - s1 * s2)
    j11, j12, j21, j22 = jacobian(arm, tr)
    inverse_det = reciprocal_determinant(j11, j12, j21, j22)
    v1, v2 = solve_scaled(j11, j12, j21, j22, inverse_det, task[2], task[3])
    d1, d2 = jacobian_dot_times(arm, tr, v1, v2, v1, v2)
    a1, a2 = solve_scaled(j11, j12, j21, j22, inverse_det, task[4] - d1, task[5] - d2)
    # A point outside the annulus gives NaN (the run then stops as diverged): selects, not a branch.
    nan = math.nan
    return (
        q1 if reachable else nan,
        q2 if reachable else nan,
        v1 if reachable else nan,
        v2 if reachable else nan,
        a1 if reachable else nan,
        a2 if reachable else nan,
    )


@njit(error_model="numpy")  # a call: inlined at each of its sites in the loop with walls, compiled for seconds more
def cached_joint_reference(arm, ref, elbow):
    """The joint reference of the task reference in ``ref[0:6]`` into ``ref[6:12]``, unless it is there already.

    ``ref`` has :data:`REFERENCE_SIZE` slots: ``ref[12:18]`` holds the task reference the joint reference was
    computed for. A call given the same task reference again (an RK4 step's two middle stages share their time,
    and its last stage's is the next step's first) leaves it, for the same run's arm and elbow: the inverse
    kinematics was most of a joint-space law's stage.
    """
    same = True
    for i in range(6):
        same = same and ref[i] == ref[12 + i]  # NaN never matches: a fresh cache is computed
    if not same:
        ref[6], ref[7], ref[8], ref[9], ref[10], ref[11] = joint_reference(arm, ref, elbow)
        for i in range(6):
            ref[12 + i] = ref[i]
