"""Every controller kind's law on scalars, for the compiled loop of every kind (:mod:`rrarm.compiled.row_kernel`).

Each law is ``law(y, tr, rate, ref, c, model, sensed) -> (tau1, tau2)``:

* ``y``: the measured state, shape (4 + nz,): q1, q2 [rad], q1', q2' [rad/s], then the law's own state
  (an adaptive law's estimates);
* ``tr``: :func:`rrarm.compiled.kernel_arm.trig` of the measured q1, q2 (the loop computes it once per stage for
  the law and the plant: the sines and cosines are most of a stage's cost);
* ``rate``: where a law with state writes that state's derivative, shape (nz,);
* ``ref``: the task reference at this instant, p_ref, p_ref', p_ref'' (x, y each) [m, m/s, m/s^2];
* ``c``: the law's parameters, the row its kind packs (:attr:`rrarm.kinds.registry.KernelForm.parameters`);
* ``model``: the controller's model of the arm, a row of :data:`rrarm.compiled.kernel_arm.ARM_ROW`;
* ``sensed``: what the loop reads for the law beside the state, :data:`SENSED_SIZE` numbers: the force
  sensor's h_e [N] (x, y; 0 without walls) and the phase of a law that switches at known instants (1 where
  hybrid control runs force control along the wall's normal, 0 motion control). The laws of the exercise's
  chapter 8 read none of it.

They are the NumPy laws of :mod:`rrarm.control` written out, formula for
formula; a kind's row names its function here, and the loop is assembled
from the rows. Each is inlined into the assembled dispatcher (measured: 30 %
faster runs than calls, for 6 s more of the one-time compile). Not imported
by ``import rrarm``.
"""

from __future__ import annotations

import math

from ..sim.jit import njit
from .kernel_arm import VC, gravity, inverse_dynamics, jacobian, jacobian_dot_times, joint_reference, solve, tip, wrap

__all__ = [
    "operational_space",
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


@njit(inline="always", error_model="numpy")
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


@njit(inline="always", error_model="numpy")
def operational_space(y, tr, rate, ref, c, model, sensed):
    """Feedback linearization in the task space (:class:`rrarm.OperationalSpaceController`).

    ``c``: kp1, kp2 [1/s^2], kd1, kd2 [1/s], lambda_max [m] (0: the exact J^-1), band eps [m] (inf: everywhere).
    """
    ex, ey, edx, edy, j11, j12, j21, j22 = _task_errors(y, ref, model, tr)
    d1, d2 = jacobian_dot_times(model, tr, y[2], y[3], y[2], y[3])
    a1 = ref[4] + c[2] * edx + c[0] * ex - d1
    a2 = ref[5] + c[3] * edy + c[1] * ey - d2
    v1, v2 = solve(j11, j12, j21, j22, a1, a2)
    damping, band = c[4], c[5]
    if damping > 0.0:  # rrarm.control.singularity: lambda^2 from sigma_min, the damped solve where it is > 0
        s = j11 * j11 + j12 * j12 + j21 * j21 + j22 * j22
        det = j11 * j22 - j12 * j21
        root = math.sqrt(max(s * s - 4.0 * det * det, 0.0))
        denominator = s + root
        sigma = math.sqrt(2.0 * det * det / denominator if denominator > 0.0 else 0.0)
        ratio = sigma / band
        lambda2 = damping * damping * max(0.0, 1.0 - ratio * ratio)
        if lambda2 > 0.0:
            g11 = j11 * j11 + j12 * j12 + lambda2
            g12 = j11 * j21 + j12 * j22
            g22 = j21 * j21 + j22 * j22 + lambda2
            det_g = g11 * g22 - g12 * g12
            u1 = (g22 * a1 - g12 * a2) / det_g
            u2 = (g11 * a2 - g12 * a1) / det_g
            v1, v2 = j11 * u1 + j21 * u2, j12 * u1 + j22 * u2
    return inverse_dynamics(model, tr, y[2], y[3], v1, v2)


@njit(inline="always", error_model="numpy")
def joint_computed_torque(y, tr, rate, ref, c, model, sensed):
    """Computed torque in joint space (:class:`rrarm.JointComputedTorqueController`).

    ``c``: kp1, kp2 [1/s^2], kd1, kd2 [1/s], elbow (+1 up, -1 down).
    """
    q1r, q2r, v1r, v2r, a1r, a2r = joint_reference(model, ref, c[4])
    v1 = a1r + c[2] * (v1r - y[2]) + c[0] * wrap(q1r - y[0])
    v2 = a2r + c[3] * (v2r - y[3]) + c[1] * wrap(q2r - y[1])
    return inverse_dynamics(model, tr, y[2], y[3], v1, v2)


@njit(inline="always", error_model="numpy")
def operational_pd(y, tr, rate, ref, c, model, sensed):
    """Jacobian-transpose PD with gravity compensation (:class:`rrarm.OperationalSpacePDController`).

    ``c``: kp1, kp2 [N/m], kd1, kd2 [N s/m].
    """
    ex, ey, edx, edy, j11, j12, j21, j22 = _task_errors(y, ref, model, tr)
    fx, fy = c[0] * ex + c[2] * edx, c[1] * ey + c[3] * edy
    n1, n2 = gravity(model, tr)
    return n1 + (j11 * fx + j21 * fy), n2 + (j12 * fx + j22 * fy)


@njit(inline="always", error_model="numpy")
def joint_pd(y, tr, rate, ref, c, model, sensed):
    """Joint PD with gravity compensation (:class:`rrarm.JointPDController`).

    ``c``: kp1, kp2 [N m/rad], kd1, kd2 [N m s/rad], elbow (+1 up, -1 down).
    """
    q1r, q2r, v1r, v2r, _, _ = joint_reference(model, ref, c[4])
    n1, n2 = gravity(model, tr)
    return (n1 + c[0] * wrap(q1r - y[0]) + c[2] * (v1r - y[2]), n2 + c[1] * wrap(q2r - y[1]) + c[3] * (v2r - y[3]))


@njit(inline="always", error_model="numpy")
def _adaptive_torque(y, rate, c, model, tr, r1, r2, a1, a2):
    """The Slotine-Li torque Y pi_hat + K_D sigma and, into ``rate``, the estimates' rate Gamma Y^T sigma.

    ``c``: lambda1, lambda2 [1/s], kd1, kd2 [N m s/rad], Gamma's nine entries, projection (1 or 0), elbow.
    (r1, r2) = q_r', (a1, a2) = q_r'' (:func:`rrarm.model.regressor.slotine_li_regressor`,
    :func:`rrarm.control.adaptive.project_rate`).
    """
    _, c1, s2, c2, _, c12 = tr
    w1, w2 = y[2], y[3]
    vc = model[VC]
    # The regressor's nonzero entries, row 1 then row 2.
    y11, y12, y13, y14, y15, y16, y18 = (
        a1,
        c2 * (2.0 * a1 + a2) - s2 * (w2 * r1 + (w1 + w2) * r2),
        a2,
        c1,
        c12,
        r1,
        math.tanh(r1 / vc),
    )
    y22, y23, y25, y27, y29 = c2 * a1 + s2 * w1 * r1, a1 + a2, c12, r2, math.tanh(r2 / vc)
    p = y[4:13]
    sigma1, sigma2 = r1 - w1, r2 - w2
    tau1 = y11 * p[0] + y12 * p[1] + y13 * p[2] + y14 * p[3] + y15 * p[4] + y16 * p[5] + y18 * p[7] + c[2] * sigma1
    tau2 = y22 * p[1] + y23 * p[2] + y25 * p[4] + y27 * p[6] + y29 * p[8] + c[3] * sigma2
    g = c[4:13]
    # Gamma Y^T sigma; an entry of Y that is 0 contributes nothing.
    rate[0] = g[0] * (y11 * sigma1)
    rate[1] = g[1] * (y12 * sigma1 + y22 * sigma2)
    rate[2] = g[2] * (y13 * sigma1 + y23 * sigma2)
    rate[3] = g[3] * (y14 * sigma1)
    rate[4] = g[4] * (y15 * sigma1 + y25 * sigma2)
    rate[5] = g[5] * (y16 * sigma1)
    rate[6] = g[6] * (y27 * sigma2)
    rate[7] = g[7] * (y18 * sigma1)
    rate[8] = g[8] * (y29 * sigma2)
    if c[13] > 0.5:
        _project(p, rate, g)
    return tau1, tau2


@njit(inline="always", error_model="numpy")
def _project(p, rate, g):
    """The adaptation's rate with its outward part removed on the physical set's boundary (in place)."""
    for i in range(5, 9):  # friction >= 0
        if p[i] <= 0.0 and rate[i] < 0.0:
            rate[i] = 0.0
    alpha, beta, delta = p[0], p[1], p[2]
    if delta <= PROJECTION_MARGIN and rate[2] < 0.0:
        rate[2] = 0.0
    if delta * (alpha - delta) - beta * beta <= PROJECTION_MARGIN * PROJECTION_MARGIN:
        n0, n1, n2 = delta, -2.0 * beta, alpha - 2.0 * delta
        outward = n0 * rate[0] + n1 * rate[1] + n2 * rate[2]
        weight = n0 * (g[0] * n0) + n1 * (g[1] * n1) + n2 * (g[2] * n2)
        if outward < 0.0 and weight > 0.0:
            scale = outward / weight
            rate[0] = rate[0] - g[0] * n0 * scale
            rate[1] = rate[1] - g[1] * n1 * scale
            rate[2] = rate[2] - g[2] * n2 * scale


@njit(inline="always", error_model="numpy")
def adaptive_operational(y, tr, rate, ref, c, model, sensed):
    """Slotine-Li adaptive control, q_r' = J^-1 (p_ref' + Lambda e) (:class:`rrarm.AdaptiveController`, task)."""
    ex, ey, edx, edy, j11, j12, j21, j22 = _task_errors(y, ref, model, tr)
    r1, r2 = solve(j11, j12, j21, j22, ref[2] + c[0] * ex, ref[3] + c[1] * ey)
    d1, d2 = jacobian_dot_times(model, tr, y[2], y[3], r1, r2)
    a1, a2 = solve(j11, j12, j21, j22, ref[4] + c[0] * edx - d1, ref[5] + c[1] * edy - d2)
    return _adaptive_torque(y, rate, c, model, tr, r1, r2, a1, a2)


@njit(inline="always", error_model="numpy")
def adaptive_joint(y, tr, rate, ref, c, model, sensed):
    """Slotine-Li adaptive control on the joint reference (:class:`rrarm.AdaptiveController`, joint)."""
    q1r, q2r, v1r, v2r, a1r, a2r = joint_reference(model, ref, c[14])
    r1 = v1r + c[0] * wrap(q1r - y[0])
    r2 = v2r + c[1] * wrap(q2r - y[1])
    a1 = a1r + c[0] * (v1r - y[2])
    a2 = a2r + c[1] * (v2r - y[3])
    return _adaptive_torque(y, rate, c, model, tr, r1, r2, a1, a2)


@njit(inline="always", error_model="numpy")
def sliding_mode(y, tr, rate, ref, c, model, sensed):
    """Sliding-mode control with a boundary layer (:class:`rrarm.SlidingModeController`).

    ``c``: lambda1, lambda2 [1/s], K = rho + eta per axis [m/s^2], phi1, phi2 [m/s].
    """
    ex, ey, edx, edy, j11, j12, j21, j22 = _task_errors(y, ref, model, tr)
    s1, s2 = edx + c[0] * ex, edy + c[1] * ey
    k1 = c[2] * min(max(s1 / c[4], -1.0), 1.0)
    k2 = c[3] * min(max(s2 / c[5], -1.0), 1.0)
    d1, d2 = jacobian_dot_times(model, tr, y[2], y[3], y[2], y[3])
    v1, v2 = solve(j11, j12, j21, j22, ref[4] + c[0] * edx + k1 - d1, ref[5] + c[1] * edy + k2 - d2)
    return inverse_dynamics(model, tr, y[2], y[3], v1, v2)


@njit(inline="always", error_model="numpy")
def joint_robust(y, tr, rate, ref, c, model, sensed):
    """Joint-space robust control by Lyapunov redesign (:class:`rrarm.control.robust.JointRobustController`).

    ``c``: kp1, kp2 [1/s^2], kd1, kd2 [1/s], rho [rad/s^2], epsilon [rad], elbow (+1 up, -1 down).
    """
    q1r, q2r, v1r, v2r, a1r, a2r = joint_reference(model, ref, c[6])
    e1, e2 = wrap(q1r - y[0]), wrap(q2r - y[1])
    ed1, ed2 = v1r - y[2], v2r - y[3]
    z1, z2 = 0.5 * e1 + ed1 / c[2], 0.5 * e2 + ed2 / c[3]
    scale = c[4] / max(math.sqrt(z1 * z1 + z2 * z2), c[5])
    v1 = a1r + c[2] * ed1 + c[0] * e1 + scale * z1
    v2 = a2r + c[3] * ed2 + c[1] * e2 + scale * z2
    return inverse_dynamics(model, tr, y[2], y[3], v1, v2)
