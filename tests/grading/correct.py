import numpy as np

def _lumped(p):
    alpha = p["iz1"] + p["iz2"] + p["m1"] * p["r1"]**2 + p["m2"] * (p["l1"]**2 + p["r2"]**2)
    beta = p["m2"] * p["l1"] * p["r2"]
    delta = p["iz2"] + p["m2"] * p["r2"]**2
    return alpha, beta, delta

def mass_matrix(q, params):
    a, b, d = _lumped(params)
    c2 = np.cos(q[1])
    return np.array([[a + 2 * b * c2, d + b * c2], [d + b * c2, d]])

def coriolis_matrix(q, qd, params):
    _, b, _ = _lumped(params)
    h = -b * np.sin(q[1])
    return np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])

def gravity_torque(q, params):
    p = params
    n2 = p["m2"] * p["r2"] * p["g"] * np.cos(q[0] + q[1])
    return np.array([(p["m1"] * p["r1"] + p["m2"] * p["l1"]) * p["g"] * np.cos(q[0]) + n2, n2])

def tip_position(q, params):
    l1, l2 = params["l1"], params["l2"]
    return np.array([l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]), l1 * np.sin(q[0]) + l2 * np.sin(q[0] + q[1])])

def jacobian(q, params):
    l1, l2 = params["l1"], params["l2"]
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])

def jacobian_dot(q, qd, params):
    l1, l2 = params["l1"], params["l2"]
    w1, w12 = qd[0], qd[0] + qd[1]
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array([[-l1 * c1 * w1 - l2 * c12 * w12, -l2 * c12 * w12], [-l1 * s1 * w1 - l2 * s12 * w12, -l2 * s12 * w12]])

def control_torque(t, q, qd, params, reference, kp, kd):
    p_d, pd_d, pdd_d = reference(t)
    J = jacobian(q, params)
    e = p_d - tip_position(q, params)
    ed = pd_d - J @ qd
    y = pdd_d + kd * ed + kp * e - jacobian_dot(q, qd, params) @ qd
    return mass_matrix(q, params) @ np.linalg.solve(J, y) + coriolis_matrix(q, qd, params) @ qd + gravity_torque(q, params)
