"""The exercise's model in the submission's own calling convention, for the grader's child process.

When a student's model part fails its test, the grader grades the controller again with these
functions in place of the student's (:mod:`rrarm.grading.child` runs this file's source in
the submission's process and rebinds the failed names), so that a slip in B(q) is charged once,
in B(q), and not again in the controller and its three closed loops. Written from the
exercise's equations (Siciliano et al., eqs. 7.82, 3.10-3.12 for the planar RR arm) with
NumPy alone: the child imports neither rrarm nor anything of the grader's.
``tests/test_grade.py`` checks every function against :class:`rrarm.RRArm`.

Each function takes the arguments the student's does (``params`` a mapping with l1, l2, r1, r2,
m1, m2, iz1, iz2, g in SI units) and returns a NumPy array.
"""

import numpy as np

__all__ = ["mass_matrix", "coriolis_matrix", "gravity_torque", "tip_position", "jacobian", "jacobian_dot"]


def _lumped(p):
    """The inertia constants (alpha, beta, delta) [kg m^2] of B(q)."""
    alpha = p["iz1"] + p["iz2"] + p["m1"] * p["r1"] ** 2 + p["m2"] * (p["l1"] ** 2 + p["r2"] ** 2)
    beta = p["m2"] * p["l1"] * p["r2"]
    delta = p["iz2"] + p["m2"] * p["r2"] ** 2
    return alpha, beta, delta


def mass_matrix(q, params):
    """B(q), shape (2, 2) [kg m^2]."""
    alpha, beta, delta = _lumped(params)
    c2 = np.cos(q[1])
    return np.array([[alpha + 2.0 * beta * c2, delta + beta * c2], [delta + beta * c2, delta]])


def coriolis_matrix(q, qd, params):
    """C(q, q') of the Christoffel symbols, shape (2, 2) [kg m^2 / s]."""
    h = -_lumped(params)[1] * np.sin(q[1])
    return np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])


def gravity_torque(q, params):
    """N(q) = dU/dq with gravity along -y, shape (2,) [N m]."""
    p = params
    n2 = p["m2"] * p["r2"] * p["g"] * np.cos(q[0] + q[1])
    return np.array([(p["m1"] * p["r1"] + p["m2"] * p["l1"]) * p["g"] * np.cos(q[0]) + n2, n2])


def tip_position(q, params):
    """p(q), shape (2,) [m]."""
    l1, l2 = params["l1"], params["l2"]
    return np.array([l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]), l1 * np.sin(q[0]) + l2 * np.sin(q[0] + q[1])])


def jacobian(q, params):
    """J(q) = dp/dq, shape (2, 2) [m]."""
    l1, l2 = params["l1"], params["l2"]
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])


def jacobian_dot(q, qd, params):
    """J'(q, q') = dJ/dt, shape (2, 2) [m/s]."""
    l1, l2 = params["l1"], params["l2"]
    w1, w12 = qd[0], qd[0] + qd[1]
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array(
        [[-l1 * c1 * w1 - l2 * c12 * w12, -l2 * c12 * w12], [-l1 * s1 * w1 - l2 * s12 * w12, -l2 * s12 * w12]]
    )
