"""Kinematics: J and J' against finite differences, IK against FK, broadcasting."""

import numpy as np
import pytest

import rrarm


def central_difference(f, x, h=1e-6):
    """Jacobian of f at x by central differences; f maps (2,) -> (m,)."""
    cols = []
    for k in range(x.size):
        dx = np.zeros_like(x)
        dx[k] = h
        cols.append((f(x + dx) - f(x - dx)) / (2 * h))
    return np.stack(cols, axis=-1)


def test_jacobian_matches_finite_differences(arms, rng):
    for arm in arms:
        for q in rng.uniform(-np.pi, np.pi, size=(20, 2)):
            numeric = central_difference(arm.tip_position, q)
            np.testing.assert_allclose(arm.jacobian(q), numeric, atol=1e-8)


def test_jacobian_dot_matches_time_derivative_along_a_motion(arms, rng):
    h = 1e-6
    for arm in arms:
        for q, qd in zip(rng.uniform(-np.pi, np.pi, (20, 2)), rng.uniform(-3, 3, (20, 2))):
            # J' = dJ/dt along q(t) = q + qd t.
            numeric = (arm.jacobian(q + qd * h) - arm.jacobian(q - qd * h)) / (2 * h)
            np.testing.assert_allclose(arm.jacobian_dot(q, qd), numeric, atol=1e-7)


def test_tip_velocity_is_derivative_of_tip_position(rng):
    arm = rrarm.RRArm()
    q, qd = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2)
    h = 1e-6
    numeric = (arm.tip_position(q + qd * h) - arm.tip_position(q - qd * h)) / (2 * h)
    np.testing.assert_allclose(arm.tip_velocity(q, qd), numeric, atol=1e-8)


def test_exercise_start_configuration_puts_tip_at_1_0():
    arm = rrarm.RRArm()
    q0 = np.array([-np.pi / 3, 2 * np.pi / 3])
    np.testing.assert_allclose(arm.tip_position(q0), [1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(arm.elbow_position(q0), [0.5, -np.sqrt(3) / 2], atol=1e-15)


def test_jacobian_determinant_is_l1_l2_sin_q2(arms, rng):
    for arm in arms:
        q = rng.uniform(-np.pi, np.pi, (50, 2))
        np.testing.assert_allclose(arm.jacobian_det(q), np.linalg.det(arm.jacobian(q)), atol=1e-12)


@pytest.mark.parametrize("elbow", ["up", "down"])
def test_inverse_then_forward_kinematics_is_identity(arms, rng, elbow):
    for arm in arms:
        inner, outer = arm.reach
        d = rng.uniform(inner + 1e-3, outer - 1e-3, 200)
        phi = rng.uniform(-np.pi, np.pi, 200)
        p = np.stack([d * np.cos(phi), d * np.sin(phi)], axis=-1)
        q = arm.inverse_kinematics(p, elbow=elbow)
        np.testing.assert_allclose(arm.tip_position(q), p, atol=1e-12)
        assert np.all(np.sign(arm.jacobian_det(q)) == (1 if elbow == "up" else -1))


def test_inverse_kinematics_rejects_unreachable_points():
    with pytest.raises(ValueError, match="outside the reachable annulus"):
        rrarm.RRArm().inverse_kinematics([2.5, 0.0])
    with pytest.raises(ValueError, match="elbow"):
        rrarm.RRArm().inverse_kinematics([1.0, 0.0], elbow="sideways")


def test_everything_broadcasts_over_leading_dimensions(rng):
    arm = rrarm.RRArm(g=9.81)
    q = rng.uniform(-3, 3, (4, 3, 2))
    qd = rng.uniform(-3, 3, (4, 3, 2))
    assert arm.tip_position(q).shape == (4, 3, 2)
    assert arm.elbow_position(q).shape == (4, 3, 2)
    assert arm.jacobian(q).shape == (4, 3, 2, 2)
    assert arm.jacobian_dot(q, qd).shape == (4, 3, 2, 2)
    assert arm.mass_matrix(q).shape == (4, 3, 2, 2)
    assert arm.coriolis_matrix(q, qd).shape == (4, 3, 2, 2)
    assert arm.gravity_torque(q).shape == (4, 3, 2)
    assert arm.forward_dynamics(q, qd, qd).shape == (4, 3, 2)
    assert arm.inverse_dynamics(q, qd, qd).shape == (4, 3, 2)
    # A batch call equals the per-sample calls.
    k = (2, 1)
    np.testing.assert_array_equal(arm.jacobian(q)[k], arm.jacobian(q[k]))
    np.testing.assert_array_equal(arm.forward_dynamics(q, qd, qd)[k], arm.forward_dynamics(q[k], qd[k], qd[k]))
    # A single configuration broadcasts against many rates.
    assert arm.coriolis_matrix(q[0, 0], qd).shape == (4, 3, 2, 2)


def test_bad_shapes_are_named():
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 2\)"):
        rrarm.RRArm().jacobian([1.0, 2.0, 3.0])
