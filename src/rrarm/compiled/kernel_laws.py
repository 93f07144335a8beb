"""Every controller kind's law on scalars, for the compiled loop of every kind (:mod:`rrarm.compiled.row_kernel`).

Each law is ``law(y, tr, ref, c, model, sensed) -> (tau1, tau2, rate)``, a pure function of numbers (each
argument an array or a tuple: the loop over runs, :mod:`rrarm.compiled.lane_loop`, passes tuples of one run's
numbers, which LLVM keeps in registers and vectorizes across runs):

* ``y``: the measured state, shape (4 + nz,): q1, q2 [rad], q1', q2' [rad/s], then the law's own state
  (an adaptive law's estimates);
* ``tr``: :func:`rrarm.compiled.kernel_arm.trig` of the measured q1, q2 (the loop computes it once per stage for
  the law and the plant: the sines and cosines are most of a stage's cost);
* ``ref``: the reference at this instant, :data:`rrarm.compiled.kernel_arm.REFERENCE_WIDTH` numbers: the task
  reference p_ref, p_ref', p_ref'' (x, y each) [m, m/s, m/s^2], then, for a law whose row names its elbow
  (:attr:`rrarm.kinds.registry.KernelForm.elbow`), the joint reference q_ref, q_ref', q_ref'' the loop computed
  from it by inverse kinematics once per instant;
* ``c``: the law's parameters, the row its kind packs (:attr:`rrarm.kinds.registry.KernelForm.parameters`);
* ``model``: the controller's model of the arm, a row of :data:`rrarm.compiled.kernel_arm.ARM_ROW`;
* ``sensed``: what the loop reads for the law beside the state, :data:`SENSED_SIZE` numbers: the force
  sensor's h_e [N] (x, y; 0 without walls) and the phase of a law that switches at known instants (1 where
  hybrid control runs force control along the wall's normal, 0 motion control). The laws of the exercise's
  chapter 8 read none of it;
* ``rate``, returned: the derivative of the law's state, a tuple of nz numbers (empty for a stateless law).

They are the NumPy laws of :mod:`rrarm.control` written out, formula for
formula; a kind's row names its function here, and the loop is assembled
from the rows. Each is inlined into the loop, and has no branch and no
library call (choices are selects, ``tanh`` and ``atan2`` those of
:mod:`rrarm.sim.branchless`), so the loop's stages vectorize across runs.
Not imported by ``import rrarm``.

The laws, and the arm, references, walls and branchless functions they call,
are ``forceinline``: each is compiled once and LLVM inlines it at every call
site before it vectorizes. Numba's own inlining (``inline="always"``) copies
a function's IR into each call site and types it there anew, which took half
of a loop's compile in one process (25.8 s against 13.8 s for the loop of
every kind, 63 s against 33 s with walls) for the same machine code. The loops' own helpers, which take the block's
array, stay inlined by Numba: a call with an array argument would count its
references.
"""

from __future__ import annotations

import math

from ..sim.jit import njit
from ..sim.branchless import tanh
from .kernel_arm import (
    VC,
    gravity,
    inverse_dynamics,
    jacobian,
    jacobian_dot_times,
    reciprocal_determinant,
    solve,
    solve_scaled,
    tip,
    wrap,
)

__all__ = [
    "operational_space",
    "operational_space_damped",
    "joint_computed_torque",
    "operational_pd",
    "joint_pd",
    "adaptive_operational",
    "adaptive_joint",
    "sliding_mode",
    "joint_robust",
    "PROJECTION_MARGIN",
    "SENSED_SIZE",
]

#: :data:`rrarm.control.adaptive.PROJECTION_MARGIN`, repeated as a literal so the compiled code needs no import of
#: the control package (a test holds the two equal).
PROJECTION_MARGIN = 1e-3
#: The length of a law's ``sensed`` argument: h_e (x, y) [N], then the switching law's phase.
SENSED_SIZE = 3


@njit(forceinline=True, error_model="numpy")
def _task_errors(y, ref, model, tr):
    """(e, e') in the task space [m], [m/s] at the measured state, with the model's kinematics."""
    j11, j12, j21, j22 = jacobian(model, tr)
    px, py = tip(model, tr)
    return (
        ref[0] - px,
        ref[1] - py,
        ref[2] - (j11 * y[2] + j12 * y[3]),
        ref[3] - (j21 * y[2] + j22 * y[3]),
        j11,
        j12,
        j21,
        j22,
    )


@njit(forceinline=True, error_model="numpy")
def _operational_space(y, tr, ref, c, model, sensed, damped):
    """Feedback linearization in the task space (:class:`rrarm.OperationalSpaceController`).

    ``c``: kp1, kp2 [1/s^2], kd1, kd2 [1/s], lambda_max [m] (0: the exact J^-1), band eps [m] (inf: everywhere).
    ``damped``, a constant where this is inlined: whether the damped solve is compiled in at all (it costs the
    exact law's loop a third of its speed).
    """
    ex, ey, edx, edy, j11, j12, j21, j22 = _task_errors(y, ref, model, tr)
    d1, d2 = jacobian_dot_times(model, tr, y[2], y[3], y[2], y[3])
    a1 = ref[4] + c[2] * edx + c[0] * ex - d1
    a2 = ref[5] + c[3] * edy + c[1] * ey - d2
    v1, v2 = solve(j11, j12, j21, j22, a1, a2)
    if not damped:
        tau1, tau2 = inverse_dynamics(model, tr, y[2], y[3], v1, v2)
        return tau1, tau2, ()
    damping, band = c[4], c[5]
    # rrarm.control.singularity: lambda^2 from sigma_min, the damped solve where it is > 0 (0 where damping is 0),
    # computed either way and chosen by a select.
    s = j11 * j11 + j12 * j12 + j21 * j21 + j22 * j22
    det = j11 * j22 - j12 * j21
    root = math.sqrt(max(s * s - 4.0 * det * det, 0.0))
    denominator = s + root
    sigma = math.sqrt(2.0 * det * det / denominator if denominator > 0.0 else 0.0)
    ratio = sigma / band
    lambda2 = damping * damping * max(0.0, 1.0 - ratio * ratio)
    g11 = j11 * j11 + j12 * j12 + lambda2
    g12 = j11 * j21 + j12 * j22
    g22 = j21 * j21 + j22 * j22 + lambda2
    det_g = g11 * g22 - g12 * g12
    u1 = (g22 * a1 - g12 * a2) / det_g
    u2 = (g11 * a2 - g12 * a1) / det_g
    damped = lambda2 > 0.0
    v1, v2 = (j11 * u1 + j21 * u2 if damped else v1), (j12 * u1 + j22 * u2 if damped else v2)
    tau1, tau2 = inverse_dynamics(model, tr, y[2], y[3], v1, v2)
    return tau1, tau2, ()


@njit(forceinline=True, error_model="numpy")
def operational_space(y, tr, ref, c, model, sensed):
    """:func:`_operational_space` with the exact J^-1: for a batch in which no run has damping."""
    return _operational_space(y, tr, ref, c, model, sensed, False)


@njit(forceinline=True, error_model="numpy")
def operational_space_damped(y, tr, ref, c, model, sensed):
    """:func:`_operational_space` with the singularity policies of :mod:`rrarm.control.singularity`."""
    return _operational_space(y, tr, ref, c, model, sensed, True)


@njit(forceinline=True, error_model="numpy")
def joint_computed_torque(y, tr, ref, c, model, sensed):
    """Computed torque in joint space (:class:`rrarm.JointComputedTorqueController`).

    ``c``: kp1, kp2 [1/s^2], kd1, kd2 [1/s], elbow (+1 up, -1 down).
    """
    q1r, q2r, v1r, v2r, a1r, a2r = ref[6], ref[7], ref[8], ref[9], ref[10], ref[11]
    v1 = a1r + c[2] * (v1r - y[2]) + c[0] * wrap(q1r - y[0])
    v2 = a2r + c[3] * (v2r - y[3]) + c[1] * wrap(q2r - y[1])
    tau1, tau2 = inverse_dynamics(model, tr, y[2], y[3], v1, v2)
    return tau1, tau2, ()


@njit(forceinline=True, error_model="numpy")
def operational_pd(y, tr, ref, c, model, sensed):
    """Jacobian-transpose PD with gravity compensation (:class:`rrarm.OperationalSpacePDController`).

    ``c``: kp1, kp2 [N/m], kd1, kd2 [N s/m].
    """
    ex, ey, edx, edy, j11, j12, j21, j22 = _task_errors(y, ref, model, tr)
    fx, fy = c[0] * ex + c[2] * edx, c[1] * ey + c[3] * edy
    n1, n2 = gravity(model, tr)
    return n1 + (j11 * fx + j21 * fy), n2 + (j12 * fx + j22 * fy), ()


@njit(forceinline=True, error_model="numpy")
def joint_pd(y, tr, ref, c, model, sensed):
    """Joint PD with gravity compensation (:class:`rrarm.JointPDController`).

    ``c``: kp1, kp2 [N m/rad], kd1, kd2 [N m s/rad], elbow (+1 up, -1 down).
    """
    q1r, q2r, v1r, v2r = ref[6], ref[7], ref[8], ref[9]
    n1, n2 = gravity(model, tr)
    return (
        n1 + c[0] * wrap(q1r - y[0]) + c[2] * (v1r - y[2]),
        n2 + c[1] * wrap(q2r - y[1]) + c[3] * (v2r - y[3]),
        (),
    )


@njit(forceinline=True, error_model="numpy")
def _adaptive_torque(y, c, model, tr, r1, r2, a1, a2):
    """The Slotine-Li torque Y pi_hat + K_D sigma, and the estimates' rate Gamma Y^T sigma (projected if asked).

    ``c``: lambda1, lambda2 [1/s], kd1, kd2 [N m s/rad], Gamma's nine entries, projection (1 or 0), elbow.
    (r1, r2) = q_r', (a1, a2) = q_r'' (:func:`rrarm.model.regressor.slotine_li_regressor`,
    :func:`rrarm.control.adaptive.project_rate`).
    """
    _, c1, s2, c2, _, c12 = tr
    w1, w2 = y[2], y[3]
    to_smoothed = 1.0 / model[VC]  # 1 / v_c: one division for both columns
    # The regressor's nonzero entries, row 1 then row 2.
    y11, y12, y13, y14, y15, y16, y18 = (
        a1,
        c2 * (2.0 * a1 + a2) - s2 * (w2 * r1 + (w1 + w2) * r2),
        a2,
        c1,
        c12,
        r1,
        tanh(r1 * to_smoothed),
    )
    y22, y23, y25, y27, y29 = c2 * a1 + s2 * w1 * r1, a1 + a2, c12, r2, tanh(r2 * to_smoothed)
    p = y[4:13]
    sigma1, sigma2 = r1 - w1, r2 - w2
    tau1 = y11 * p[0] + y12 * p[1] + y13 * p[2] + y14 * p[3] + y15 * p[4] + y16 * p[5] + y18 * p[7] + c[2] * sigma1
    tau2 = y22 * p[1] + y23 * p[2] + y25 * p[4] + y27 * p[6] + y29 * p[8] + c[3] * sigma2
    g = c[4:13]
    # Gamma Y^T sigma; an entry of Y that is 0 contributes nothing.
    rate = (
        g[0] * (y11 * sigma1),
        g[1] * (y12 * sigma1 + y22 * sigma2),
        g[2] * (y13 * sigma1 + y23 * sigma2),
        g[3] * (y14 * sigma1),
        g[4] * (y15 * sigma1 + y25 * sigma2),
        g[5] * (y16 * sigma1),
        g[6] * (y27 * sigma2),
        g[7] * (y18 * sigma1),
        g[8] * (y29 * sigma2),
    )
    return tau1, tau2, _projected(p, rate, g, c[13] > 0.5)


@njit(forceinline=True, error_model="numpy")
def _projected(p, rate, g, project):
    """The adaptation's rate with its outward part removed on the physical set's boundary, where ``project``.

    Every case computed and chosen by selects, so the loop over runs keeps no branch.
    """
    # friction >= 0
    f5 = 0.0 if project and p[5] <= 0.0 and rate[5] < 0.0 else rate[5]
    f6 = 0.0 if project and p[6] <= 0.0 and rate[6] < 0.0 else rate[6]
    f7 = 0.0 if project and p[7] <= 0.0 and rate[7] < 0.0 else rate[7]
    f8 = 0.0 if project and p[8] <= 0.0 and rate[8] < 0.0 else rate[8]
    alpha, beta, delta = p[0], p[1], p[2]
    r2 = 0.0 if project and delta <= PROJECTION_MARGIN and rate[2] < 0.0 else rate[2]
    n0, n1, n2 = delta, -2.0 * beta, alpha - 2.0 * delta
    outward = n0 * rate[0] + n1 * rate[1] + n2 * r2
    weight = n0 * (g[0] * n0) + n1 * (g[1] * n1) + n2 * (g[2] * n2)
    on_boundary = delta * (alpha - delta) - beta * beta <= PROJECTION_MARGIN * PROJECTION_MARGIN
    cut = project and on_boundary and outward < 0.0 and weight > 0.0
    scale = outward / weight if cut else 0.0
    return (
        rate[0] - g[0] * n0 * scale,
        rate[1] - g[1] * n1 * scale,
        r2 - g[2] * n2 * scale,
        rate[3],
        rate[4],
        f5,
        f6,
        f7,
        f8,
    )


@njit(forceinline=True, error_model="numpy")
def adaptive_operational(y, tr, ref, c, model, sensed):
    """Slotine-Li adaptive control, q_r' = J^-1 (p_ref' + Lambda e) (:class:`rrarm.AdaptiveController`, task)."""
    ex, ey, edx, edy, j11, j12, j21, j22 = _task_errors(y, ref, model, tr)
    inverse_det = reciprocal_determinant(j11, j12, j21, j22)  # one division for the two solves
    r1, r2 = solve_scaled(j11, j12, j21, j22, inverse_det, ref[2] + c[0] * ex, ref[3] + c[1] * ey)
    d1, d2 = jacobian_dot_times(model, tr, y[2], y[3], r1, r2)
    a1, a2 = solve_scaled(j11, j12, j21, j22, inverse_det, ref[4] + c[0] * edx - d1, ref[5] + c[1] * edy - d2)
    return _adaptive_torque(y, c, model, tr, r1, r2, a1, a2)


@njit(forceinline=True, error_model="numpy")
def adaptive_joint(y, tr, ref, c, model, sensed):
    """Slotine-Li adaptive control on the joint reference (:class:`rrarm.AdaptiveController`, joint)."""
    q1r, q2r, v1r, v2r, a1r, a2r = ref[6], ref[7], ref[8], ref[9], ref[10], ref[11]
    r1 = v1r + c[0] * wrap(q1r - y[0])
    r2 = v2r + c[1] * wrap(q2r - y[1])
    a1 = a1r + c[0] * (v1r - y[2])
    a2 = a2r + c[1] * (v2r - y[3])
    return _adaptive_torque(y, c, model, tr, r1, r2, a1, a2)


@njit(forceinline=True, error_model="numpy")
def sliding_mode(y, tr, ref, c, model, sensed):
    """Sliding-mode control with a boundary layer (:class:`rrarm.SlidingModeController`).

    ``c``: lambda1, lambda2 [1/s], K = rho + eta per axis [m/s^2], 1 / phi1, 1 / phi2 [s/m] (s / phi as a
    product: it differs from the quotient by rounding only).
    """
    ex, ey, edx, edy, j11, j12, j21, j22 = _task_errors(y, ref, model, tr)
    s1, s2 = edx + c[0] * ex, edy + c[1] * ey
    k1 = c[2] * min(max(s1 * c[4], -1.0), 1.0)
    k2 = c[3] * min(max(s2 * c[5], -1.0), 1.0)
    d1, d2 = jacobian_dot_times(model, tr, y[2], y[3], y[2], y[3])
    v1, v2 = solve(j11, j12, j21, j22, ref[4] + c[0] * edx + k1 - d1, ref[5] + c[1] * edy + k2 - d2)
    tau1, tau2 = inverse_dynamics(model, tr, y[2], y[3], v1, v2)
    return tau1, tau2, ()


@njit(forceinline=True, error_model="numpy")
def joint_robust(y, tr, ref, c, model, sensed):
    """Joint-space robust control by Lyapunov redesign (:class:`rrarm.control.robust.JointRobustController`).

    ``c``: kp1, kp2 [1/s^2], kd1, kd2 [1/s], rho [rad/s^2], epsilon [rad], elbow (+1 up, -1 down), 1 / kd1,
    1 / kd2 [s].
    """
    q1r, q2r, v1r, v2r, a1r, a2r = ref[6], ref[7], ref[8], ref[9], ref[10], ref[11]
    e1, e2 = wrap(q1r - y[0]), wrap(q2r - y[1])
    ed1, ed2 = v1r - y[2], v2r - y[3]
    z1, z2 = 0.5 * e1 + ed1 * c[7], 0.5 * e2 + ed2 * c[8]
    scale = c[4] / max(math.sqrt(z1 * z1 + z2 * z2), c[5])
    v1 = a1r + c[2] * ed1 + c[0] * e1 + scale * z1
    v2 = a2r + c[3] * ed2 + c[1] * e2 + scale * z2
    tau1, tau2 = inverse_dynamics(model, tr, y[2], y[3], v1, v2)
    return tau1, tau2, ()
