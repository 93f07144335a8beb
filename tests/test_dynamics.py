"""Dynamics: the properties of the Lagrangian model, and an independent derivation of B, C, N."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import rrarm


def test_lumped_parameters_of_the_exercise():
    arm = rrarm.RRArm()
    assert (arm.alpha, arm.beta, arm.delta) == (3.5, 0.5, 1.25)


def test_mass_matrix_symmetric_positive_definite(arms, rng):
    for arm in arms:
        b = arm.mass_matrix(rng.uniform(-np.pi, np.pi, (500, 2)))
        np.testing.assert_array_equal(b, np.swapaxes(b, -1, -2))
        assert np.all(np.linalg.eigvalsh(b) > 0)


def test_b_dot_minus_2c_is_skew_symmetric(arms, rng):
    h = 1e-6
    for arm in arms:
        for q, qd in zip(rng.uniform(-np.pi, np.pi, (30, 2)), rng.uniform(-4, 4, (30, 2))):
            b_dot = (arm.mass_matrix(q + qd * h) - arm.mass_matrix(q - qd * h)) / (2 * h)
            n = b_dot - 2 * arm.coriolis_matrix(q, qd)
            np.testing.assert_allclose(n, -n.T, atol=1e-8)
            # x^T (B' - 2C) x = 0 for every x, the passivity property.
            x = rng.normal(size=2)
            assert abs(x @ n @ x) < 1e-8


def com_positions(arm, q):
    """Centres of mass of both links, straight from the geometry (not from alpha, beta, delta)."""
    q1, q12 = q[0], q[0] + q[1]
    c1 = arm.r1 * np.array([np.cos(q1), np.sin(q1)])
    c2 = arm.l1 * np.array([np.cos(q1), np.sin(q1)]) + arm.r2 * np.array([np.cos(q12), np.sin(q12)])
    return c1, c2


def mass_matrix_from_link_jacobians(arm, q, h=1e-6):
    """B = sum_i m_i Jv_i^T Jv_i + Iz_i Jw_i^T Jw_i with Jv_i by finite differences (Siciliano eq. 7.32)."""
    jv = [np.zeros((2, 2)), np.zeros((2, 2))]
    for k in range(2):
        dq = np.zeros(2)
        dq[k] = h
        plus, minus = com_positions(arm, q + dq), com_positions(arm, q - dq)
        for i in range(2):
            jv[i][:, k] = (plus[i] - minus[i]) / (2 * h)
    jw = [np.array([[1.0, 0.0]]), np.array([[1.0, 1.0]])]
    return (
        arm.m1 * jv[0].T @ jv[0] + arm.iz1 * jw[0].T @ jw[0] + arm.m2 * jv[1].T @ jv[1] + arm.iz2 * jw[1].T @ jw[1]
    )


def test_mass_matrix_equals_independent_derivation_from_link_geometry(arms, rng):
    for arm in arms:
        for q in rng.uniform(-np.pi, np.pi, (20, 2)):
            np.testing.assert_allclose(arm.mass_matrix(q), mass_matrix_from_link_jacobians(arm, q), atol=1e-8)


def test_coriolis_equals_christoffel_symbols_of_the_mass_matrix(arms, rng):
    h = 1e-6
    for arm in arms:
        for q, qd in zip(rng.uniform(-np.pi, np.pi, (20, 2)), rng.uniform(-3, 3, (20, 2))):
            # dB[k] = dB/dq_k by central differences.
            db = []
            for k in range(2):
                dq = np.zeros(2)
                dq[k] = h
                db.append((arm.mass_matrix(q + dq) - arm.mass_matrix(q - dq)) / (2 * h))
            c = np.zeros((2, 2))
            for i in range(2):
                for j in range(2):
                    for k in range(2):
                        c[i, j] += 0.5 * (db[k][i, j] + db[j][i, k] - db[i][j, k]) * qd[k]
            np.testing.assert_allclose(arm.coriolis_matrix(q, qd), c, atol=1e-8)


def test_gravity_torque_is_gradient_of_potential_energy(arms, rng):
    h = 1e-6
    for arm in arms:
        for q in rng.uniform(-np.pi, np.pi, (20, 2)):
            grad = [
                (arm.potential_energy(q + dq) - arm.potential_energy(q - dq)) / (2 * h) for dq in np.eye(2) * h
            ]
            np.testing.assert_allclose(arm.gravity_torque(q), grad, atol=1e-8)


def test_potential_energy_from_centre_of_mass_heights(arms, rng):
    for arm in arms:
        q = rng.uniform(-np.pi, np.pi, 2)
        c1, c2 = com_positions(arm, q)
        assert arm.potential_energy(q) == pytest.approx(arm.g * (arm.m1 * c1[1] + arm.m2 * c2[1]), abs=1e-12)


def test_horizontal_plane_has_no_gravity_torque(rng):
    assert np.all(rrarm.RRArm().gravity_torque(rng.uniform(-3, 3, (10, 2))) == 0.0)


def test_inverse_and_forward_dynamics_round_trip(arms, rng):
    for arm in arms:
        q, qd, qdd = (rng.uniform(-3, 3, (200, 2)) for _ in range(3))
        tau = arm.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(arm.forward_dynamics(q, qd, tau), qdd, rtol=1e-10, atol=1e-10)


def _integrate(arm, tau_of_t, y0, duration):
    """Integrate the free dynamics plus the work done by tau, as an extra state."""

    def rhs(t, y):
        q, qd = y[:2], y[2:4]
        tau = tau_of_t(t)
        return np.concatenate([qd, arm.forward_dynamics(q, qd, tau), [tau @ qd]])

    return solve_ivp(rhs, (0, duration), np.append(y0, 0.0), method="DOP853", rtol=1e-12, atol=1e-12,
                     dense_output=True)  # fmt: skip


def total_energy(arm, y):
    return arm.kinetic_energy(y[:2], y[2:4]) + arm.potential_energy(y[:2])


def test_energy_is_conserved_without_torque_or_gravity(rng):
    arm = rrarm.RRArm()
    y0 = np.array([0.3, 1.1, 2.0, -3.0])
    sol = _integrate(arm, lambda t: np.zeros(2), y0, 10.0)
    energies = [total_energy(arm, y) for y in sol.y.T]
    e0 = total_energy(arm, y0)
    assert e0 > 1.0
    assert max(abs(e - e0) for e in energies) < 1e-9 * e0


def test_work_energy_balance_with_gravity_and_torque(arms):
    # E(T) - E(0) = integral of tau . q' dt, for the vertical-plane arms.
    for arm in [a for a in arms if a.g > 0]:
        y0 = np.array([-0.4, 0.9, 0.5, -1.0])
        tau = lambda t: np.array([3.0 * np.sin(2.0 * t), -1.5 * np.cos(3.0 * t)])  # noqa: E731
        sol = _integrate(arm, tau, y0, 5.0)
        y_end = sol.y[:, -1]
        work = y_end[4]
        assert total_energy(arm, y_end) - total_energy(arm, y0) == pytest.approx(work, abs=1e-8)
        # Gravity does something here: the energy without the potential term does not balance.
        assert abs(arm.kinetic_energy(y_end[:2], y_end[2:4]) - arm.kinetic_energy(y0[:2], y0[2:4]) - work) > 1e-3


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"l1": 0.0}, "l1"),
        ({"l2": -1.0}, "l2"),
        ({"m1": 0.0}, "m1"),
        ({"m2": -2.0}, "m2"),
        ({"iz1": -0.1}, "iz1"),
        ({"iz2": -1e-9}, "iz2"),
        ({"r1": 1.5}, "r1"),
        ({"r2": -0.1}, "r2"),
        ({"g": -9.81}, "g"),
        ({"m1": float("nan")}, "m1"),
        ({"l1": "1"}, "l1"),
        ({"iz1": True}, "iz1"),
    ],
)
def test_non_physical_parameters_are_rejected_by_name(kwargs, name):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        rrarm.RRArm(**kwargs)


def test_arm_is_frozen():
    arm = rrarm.RRArm()
    with pytest.raises(AttributeError):
        arm.m1 = 2.0


def test_written_out_terms_equal_the_matrix_products(arms, rng):
    for arm in arms:
        q, qd, qdd = (rng.uniform(-3, 3, (100, 2)) for _ in range(3))
        c_qd = np.einsum("...ij,...j->...i", arm.coriolis_matrix(q, qd), qd)
        np.testing.assert_allclose(arm.bias_torque(q, qd), c_qd + arm.gravity_torque(q), atol=1e-12)
        b_qdd = np.einsum("...ij,...j->...i", arm.mass_matrix(q), qdd)
        np.testing.assert_allclose(arm.inverse_dynamics(q, qd, qdd), b_qdd + c_qd + arm.gravity_torque(q), atol=1e-12)
