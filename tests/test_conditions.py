"""Non-ideal loops: each condition does what it must, and vanishes when switched off."""

import numpy as np
import pytest
from helpers import EXERCISE_Q0

import rrarm
from rrarm.control.controllers import (
    JointComputedTorqueController,
    JointPDController,
    OperationalSpacePDController,
    joint_reference,
    wrap_angle,
)
from rrarm.control.references import FixedPoint
from rrarm.sim.noise import MeasurementNoise
from rrarm.model.uncertainty import perturbed_arm, with_payload, with_relative_errors

ARM_V = rrarm.RRArm(g=9.81)


def exercise(arm=ARM_V, arm_hat=None, duration=4.0, **options):
    ctrl = rrarm.OperationalSpaceController(arm_hat or arm, rrarm.Circle())
    return ctrl, rrarm.simulate(arm, ctrl, EXERCISE_Q0, [0.0, 0.0], duration, **options)


def test_switched_off_conditions_equal_the_ideal_run():
    _, ideal = exercise()
    _, off = exercise(arm_hat=with_relative_errors(ARM_V, {}), torque_limit=np.inf)
    np.testing.assert_array_equal(off.q, ideal.q)
    assert with_payload(ARM_V, 0.0) == ARM_V
    # Sampled control with zero noise equals sampled control without noise.
    _, sampled = exercise(control_rate=200.0, duration=1.0)
    _, quiet = exercise(control_rate=200.0, duration=1.0, noise=MeasurementNoise())
    np.testing.assert_array_equal(sampled.q, quiet.q)


def test_zero_order_hold_converges_to_continuous_control():
    _, continuous = exercise(duration=2.0)
    deviations = []
    for rate in (100.0, 400.0, 1600.0):
        _, sampled = exercise(duration=2.0, control_rate=rate)
        assert sampled.success
        deviations.append(np.max(np.abs(sampled.e - continuous.e)))
    # The hold's error is first order in the sampling period.
    assert deviations[0] > 3 * deviations[1] > 9 * deviations[2]
    assert deviations[2] < 1e-3


def test_sampled_loop_logs_the_controller_grid_and_holds_torque():
    ctrl, res = exercise(duration=1.0, control_rate=50.0, output_rate=200.0)
    log = res.control
    assert log.t.shape == (51,)
    np.testing.assert_allclose(np.diff(log.t), 0.02)
    np.testing.assert_allclose(log.tau_demand[3], ctrl(log.t[3], log.q_measured[3], log.qd_measured[3]))
    # Between ticks the applied torque is constant: output samples 4 per tick.
    np.testing.assert_array_equal(res.tau[8:12], np.repeat(log.tau[2:3], 4, axis=0))
    assert res.t.shape == (201,)


def test_rk4_between_ticks_is_converged():
    _, coarse = exercise(duration=2.0, control_rate=100.0)
    _, fine = exercise(duration=2.0, control_rate=100.0, plant_step=2.5e-4)
    assert np.max(np.abs(coarse.q - fine.q)) < 1e-10


def test_saturation_never_exceeds_the_limit_and_is_reported():
    _, res = exercise(duration=6.0, torque_limit=(50.0, 15.0))
    assert np.all(np.abs(res.tau) <= [50.0, 15.0])
    assert np.max(np.abs(res.tau_demand[:, 0])) > 50.0
    metrics = rrarm.loop_metrics(res)
    assert 0.0 < metrics.saturation_fraction[0] < 0.2
    assert metrics.max_torque_excess_n_m[0] == pytest.approx(np.max(np.abs(res.tau_demand[:, 0])) - 50.0)
    _, sampled = exercise(duration=2.0, torque_limit=50.0, control_rate=200.0)
    assert np.all(np.abs(sampled.control.tau) <= 50.0) and np.all(np.abs(sampled.tau) <= 50.0)


def test_noise_is_seeded_and_reproducible():
    noise = MeasurementNoise(q_std=(1e-3, 1e-3), qd_std=(1e-2, 1e-2), seed=42)
    _, a = exercise(duration=1.0, control_rate=200.0, noise=noise)
    _, b = exercise(duration=1.0, control_rate=200.0, noise=noise)
    _, c = exercise(duration=1.0, control_rate=200.0, noise=MeasurementNoise((1e-3, 1e-3), (1e-2, 1e-2), seed=43))
    np.testing.assert_array_equal(a.q, b.q)
    assert np.max(np.abs(a.q - c.q)) > 1e-6
    # The controller saw the truth plus noise of about the set size.
    assert 0.8e-3 < np.std(a.control.q_measured - a.control.q) < 1.2e-3
    assert 0.8e-2 < np.std(a.control.qd_measured - a.control.qd) < 1.2e-2
    assert a.control.q_measured.shape == (201, 2)
    with pytest.raises(ValueError, match="needs sampled-data control"):
        exercise(noise=noise)


def test_gravity_mismatch_steady_state_error_matches_the_error_equation():
    # Regulation to a fixed point in the vertical plane with a controller whose
    # model has the wrong masses only in N: e'' + K_D e' + K_P e = J B^-1 (N_hat - N)
    # at rest, so e_ss = K_P^-1 J B^-1 (N_hat - N) (the sign: e = p_ref - p).
    point = (1.2, 0.7)
    arm_hat = rrarm.RRArm(g=9.81 * 1.2)  # N_hat = 1.2 N, B_hat = B
    ctrl = rrarm.OperationalSpaceController(arm_hat, FixedPoint(point))
    res = rrarm.simulate(ARM_V, ctrl, EXERCISE_Q0, [0.0, 0.0], 12.0)
    q = res.q[-1]
    residual = arm_hat.gravity_torque(q) - ARM_V.gravity_torque(q)
    predicted = -np.linalg.solve(np.diag(ctrl.kp), ARM_V.jacobian(q) @ np.linalg.solve(ARM_V.mass_matrix(q), residual))
    # Sign: p'' = J q'' + J'q' and q'' = v + B^-1 (N_hat - N), so e'' + K_D e' + K_P e = -J B^-1 (N_hat - N).
    np.testing.assert_allclose(res.e[-1], predicted, rtol=1e-6, atol=1e-12)
    assert np.linalg.norm(res.e[-1]) > 1e-3


def test_joint_computed_torque_gives_exact_joint_error_dynamics():
    ctrl = JointComputedTorqueController(ARM_V, rrarm.Circle(), kp=(16.0, 36.0), kd=(8.0, 6.0))
    res = rrarm.simulate(ARM_V, ctrl, EXERCISE_Q0, [0.0, 0.0], 5.0)
    q_ref, qd_ref, _ = ctrl.joint_reference(res.t)
    e_q, ed_q = wrap_angle(q_ref - res.q), qd_ref - res.qd
    e_pred, _ = rrarm.predicted_error(res.t, e_q[0], ed_q[0], ctrl.kp, ctrl.kd)
    assert np.max(np.abs(e_q - e_pred)) < 1e-8
    # The run's record says the law is joint computed torque on the exact model: verify holds it to the joint
    # closed form by itself (the joint error given by hand is the record's to decide, and refused).
    verdict = rrarm.verify(res)
    assert verdict.passed, verdict.failed_checks
    assert verdict.design.space == "joint" and verdict.design.max_deviation_from_closed_form_rad < 1e-8
    with pytest.raises(ValueError, match="joint_error: the run's record decides these"):
        rrarm.verify(res, ctrl.kp, ctrl.kd, joint_error=(e_q, ed_q))


def test_joint_reference_is_consistent_with_the_task_reference():
    arm = rrarm.RRArm()
    ref = rrarm.Circle()
    t = np.linspace(0.0, 6.0, 61)
    q_ref, qd_ref, qdd_ref = joint_reference(arm, ref, t)
    p_ref, pd_ref, pdd_ref = ref(t)
    np.testing.assert_allclose(arm.tip_position(q_ref), p_ref, atol=1e-12)
    np.testing.assert_allclose(arm.tip_velocity(q_ref, qd_ref), pd_ref, atol=1e-12)
    pdd = np.einsum("nij,nj->ni", arm.jacobian(q_ref), qdd_ref) + np.einsum(
        "nij,nj->ni", arm.jacobian_dot(q_ref, qd_ref), qd_ref)  # fmt: skip
    np.testing.assert_allclose(pdd, pdd_ref, atol=1e-10)


@pytest.mark.parametrize("controller_class", [OperationalSpacePDController, JointPDController])
def test_pd_laws_regulate_a_fixed_point_in_the_vertical_plane(controller_class):
    ctrl = controller_class(ARM_V, FixedPoint((1.2, 0.7)))
    res = rrarm.simulate(ARM_V, ctrl, EXERCISE_Q0, [0.0, 0.0], 15.0)
    assert res.success and res.error_norm[-1] < 1e-6
    verdict = rrarm.verify(res)  # no designed error dynamics: convergence checks only
    assert verdict.passed, verdict.failed_checks
    assert "matches_error_dynamics" not in [c.name for c in verdict.checks]


def test_jacobian_transpose_pd_lags_a_moving_target_where_feedback_linearization_does_not():
    pd_run = rrarm.simulate(ARM_V, OperationalSpacePDController(ARM_V, rrarm.Circle()), EXERCISE_Q0, [0, 0], 10.0)
    _, fl_run = exercise(duration=10.0)
    assert np.sqrt(np.mean(pd_run.error_norm[-500:] ** 2)) > 1e-3 > 1e3 * fl_run.error_norm[-1]


def test_damped_inverse_keeps_torques_bounded_through_a_singular_pass():
    # A segment through the outer boundary region forces the arm to stretch.
    arm = rrarm.RRArm()
    reference = rrarm.Circle(center=(0.0, 0.0), radius=1.9, omega=0.5)
    exact = rrarm.OperationalSpaceController(arm, reference, kp=100.0, kd=2.0)
    stopped = rrarm.simulate(arm, exact, EXERCISE_Q0, [0, 0], 6.0)
    assert stopped.status == "singularity"
    damped = rrarm.OperationalSpaceController(arm, reference, kp=100.0, kd=2.0, damping=0.2)
    res = rrarm.simulate(arm, damped, EXERCISE_Q0, [0, 0], 6.0, singularity_threshold=0.0)
    assert res.success
    # It really went through the singularity: det J changed sign (the elbow flipped).
    assert np.any(np.sign(res.det_j) != np.sign(res.det_j[0]))
    # Bounded, and far below what the exact inverse demanded before it was stopped.
    assert np.max(np.abs(res.tau)) < 500.0
    assert np.max(np.abs(stopped.tau)) > 5 * np.max(np.abs(res.tau))


def test_payload_equivalent_arm_matches_point_mass_physics(rng):
    arm = rrarm.RRArm(g=9.81)
    loaded = with_payload(arm, 0.7)
    for q, qd in zip(rng.uniform(-3, 3, (20, 2)), rng.uniform(-2, 2, (20, 2))):
        tip_velocity = arm.tip_velocity(q, qd)
        jac = arm.jacobian(q)
        # Kinetic energy of the point mass: 1/2 m |J q'|^2, i.e. B gains m J^T J.
        np.testing.assert_allclose(loaded.mass_matrix(q), arm.mass_matrix(q) + 0.7 * jac.T @ jac, atol=1e-12)
        np.testing.assert_allclose(loaded.gravity_torque(q), arm.gravity_torque(q) + jac.T @ [0.0, 0.7 * 9.81],
                                   atol=1e-12)  # fmt: skip
        assert loaded.kinetic_energy(q, qd) == pytest.approx(
            arm.kinetic_energy(q, qd) + 0.35 * tip_velocity @ tip_velocity)  # fmt: skip


def test_relative_errors_and_seeded_perturbations():
    heavier = with_relative_errors(ARM_V, {"m2": 0.2, "iz1": -0.1})
    assert heavier.m2 == pytest.approx(1.2) and heavier.iz1 == pytest.approx(0.9) and heavier.m1 == 1.0
    with pytest.raises(ValueError, match="unknown arm parameter 'mass'"):
        with_relative_errors(ARM_V, {"mass": 0.1})
    assert with_relative_errors(ARM_V, m2=0.2, iz1=-0.1) == heavier  # the same errors as keywords
    with pytest.raises(ValueError, match="relative error of m2 given twice"):
        with_relative_errors(ARM_V, {"m2": 0.2}, m2=0.3)
    with pytest.raises(ValueError, match="r2 must lie on the link"):
        with_relative_errors(ARM_V, {"r2": 2.0})
    a = perturbed_arm(ARM_V, np.random.default_rng(5))
    b = perturbed_arm(ARM_V, np.random.default_rng(5))
    assert a == b and a != ARM_V
    for name in ("m1", "m2", "iz1", "iz2"):
        assert 0.8 <= getattr(a, name) / getattr(ARM_V, name) <= 1.2
