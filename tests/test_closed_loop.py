"""The closed loop: with a perfect model the task error follows its closed form exactly."""

import numpy as np
import pytest

import rrarm
from helpers import EXERCISE_Q0, random_arm


def run(arm, kp=25.0, kd=10.0, duration=6.0, reference=None, q0=EXERCISE_Q0, **options):
    ctrl = rrarm.OperationalSpaceController(arm, reference or rrarm.Circle(), kp=kp, kd=kd)
    return ctrl, rrarm.simulate(arm, ctrl, q0, [0.0, 0.0], duration, **options)


def deviation_from_closed_form(ctrl, res):
    e_pred, _ = rrarm.predicted_error(res.t, res.e[0], res.ed[0], ctrl.kp, ctrl.kd)
    return np.max(np.linalg.norm(res.e - e_pred, axis=-1))


@pytest.mark.parametrize("g", [0.0, 9.81])
def test_exercise_error_matches_closed_form(g):
    ctrl, res = run(rrarm.RRArm(g=g), duration=10.0)
    assert res.success, res.message
    assert deviation_from_closed_form(ctrl, res) < 1e-9
    # The initial error is the spec's: target at (1.5, 1), tip at (1, 0), target moving at (0, 0.5).
    np.testing.assert_allclose(res.e[0], [0.5, 1.0], atol=1e-15)
    np.testing.assert_allclose(res.ed[0], [0.0, 0.5], atol=1e-15)


@pytest.mark.parametrize("g", [0.0, 9.81])
def test_anisotropic_non_default_gains(g):
    # x underdamped (zeta = 0.3, wn = 4), y overdamped (zeta = 1.43, wn = 7).
    ctrl, res = run(rrarm.RRArm(g=g), kp=(16.0, 49.0), kd=(2.4, 20.0), duration=8.0)
    assert res.success, res.message
    assert deviation_from_closed_form(ctrl, res) < 1e-8
    # The two axes really behave differently: x overshoots (changes sign), y does not.
    assert np.any(np.diff(np.sign(res.e[:, 0])) != 0)


def test_both_planes_give_the_same_motion_but_different_torques():
    _, horizontal = run(rrarm.RRArm(), duration=4.0)
    _, vertical = run(rrarm.RRArm(g=9.81), duration=4.0)
    np.testing.assert_allclose(horizontal.q, vertical.q, atol=1e-9)
    arm_v = rrarm.RRArm(g=9.81)
    np.testing.assert_allclose(vertical.tau - horizontal.tau, arm_v.gravity_torque(vertical.q), atol=1e-6)


def test_random_arm_with_random_gains(rng):
    arm = random_arm(rng)
    reach = arm.reach
    center = 0.5 * (reach[0] + reach[1]) / np.sqrt(2)
    radius = 0.2 * (reach[1] - reach[0])
    reference = rrarm.Circle(center=(center, center), radius=radius, omega=0.7, phase=0.4, clockwise=True)
    q0 = arm.inverse_kinematics(reference(0.0)[0] + [0.05, -0.05])
    ctrl, res = run(arm, kp=(30.0, 12.0), kd=(9.0, 8.0), duration=6.0, reference=reference, q0=q0)
    assert res.success, res.message
    assert deviation_from_closed_form(ctrl, res) < 1e-8


def test_controller_cancels_dynamics_so_joint_acceleration_is_v(rng):
    arm = rrarm.RRArm(g=9.81)
    ctrl = rrarm.OperationalSpaceController(arm, rrarm.Circle())
    q, qd = np.array([0.2, 1.3]), np.array([0.4, -0.7])
    qdd = arm.forward_dynamics(q, qd, ctrl(0.7, q, qd))
    np.testing.assert_allclose(qdd, ctrl.commanded_acceleration(0.7, q, qd), rtol=1e-12)
    # ... and that gives the designed tip acceleration p'' = J q'' + J' q'.
    p_ref, pd_ref, pdd_ref = ctrl.reference(0.7)
    p, pd = arm.tip_position(q), arm.tip_velocity(q, qd)
    pdd = arm.jacobian(q) @ qdd + arm.jacobian_dot(q, qd) @ qd
    e, ed = p_ref - p, pd_ref - pd
    np.testing.assert_allclose(pdd_ref - pdd, -np.array(ctrl.kd) * ed - np.array(ctrl.kp) * e, atol=1e-12)


def test_deviation_shrinks_as_the_tolerance_tightens():
    # The model is exact, so the deviation from the closed form is integration
    # error: it must fall roughly in proportion to the tolerance.
    arm = rrarm.RRArm(g=9.81)
    rtols = np.array([1e-6, 1e-7, 1e-8, 1e-9, 1e-10])
    deviations = []
    for rtol in rtols:
        ctrl, res = run(arm, duration=5.0, rtol=rtol, atol=rtol * 1e-2)
        deviations.append(deviation_from_closed_form(ctrl, res))
    deviations = np.array(deviations)
    assert np.all(np.diff(deviations) < 0)
    slope = np.polyfit(np.log10(rtols), np.log10(deviations), 1)[0]
    assert 0.6 < slope < 1.4, slope
    assert np.all(deviations < 10 * rtols)


def test_output_grid_and_record():
    ctrl, res = run(rrarm.RRArm(), duration=2.0, output_rate=50.0)
    assert res.t.shape == (101,)
    np.testing.assert_allclose(np.diff(res.t), 0.02, atol=1e-12)
    for name in ("q", "qd", "tau", "p", "pd", "p_ref", "pd_ref", "pdd_ref", "e", "ed"):
        assert getattr(res, name).shape == (101, 2), name
    np.testing.assert_allclose(res.tau[5], ctrl(res.t[5], res.q[5], res.qd[5]))
    np.testing.assert_allclose(res.p, rrarm.RRArm().tip_position(res.q))


def test_a_singular_pass_stops_the_run_with_a_message():
    # An underdamped design towards a target near the outer boundary overshoots past reach.
    arm = rrarm.RRArm()
    reference = rrarm.Circle(center=(0.0, 0.0), radius=1.9, omega=0.5)
    ctrl, res = run(arm, kp=100.0, kd=2.0, duration=5.0, reference=reference)
    assert not res.success
    assert res.status == "singularity"
    assert "stopped at t = " in res.message and "q = (" in res.message
    assert abs(res.det_j[-1]) == pytest.approx(res.settings.singularity_threshold_m2, rel=1e-6)
    assert res.t[-1] < 5.0
    verdict = rrarm.verify(res, ctrl.kp, ctrl.kd)
    assert not verdict.passed
    assert "completed" in verdict.failed_checks


def test_bad_simulation_input_is_named():
    arm = rrarm.RRArm()
    ctrl = rrarm.OperationalSpaceController(arm, rrarm.Circle())
    with pytest.raises(ValueError, match="duration"):
        rrarm.simulate(arm, ctrl, EXERCISE_Q0, [0, 0], 0.0)
    with pytest.raises(ValueError, match="q0"):
        rrarm.simulate(arm, ctrl, [0.0, 1.0, 2.0], [0, 0], 1.0)
    with pytest.raises(ValueError, match="singular"):
        rrarm.simulate(arm, ctrl, [0.3, 0.0], [0, 0], 1.0)
    with pytest.raises(TypeError):
        rrarm.simulate(arm, ctrl, EXERCISE_Q0, [0, 0], 1.0, tolerance=1e-3)
    with pytest.raises(ValueError, match="kp"):
        rrarm.OperationalSpaceController(arm, rrarm.Circle(), kp=(-1.0, 2.0))


def test_verdict_passes_the_exercise_and_fails_a_wrong_model():
    arm = rrarm.RRArm(g=9.81)
    ctrl, res = run(arm, duration=10.0)
    verdict = rrarm.verify(res, ctrl.kp, ctrl.kd)
    assert verdict.passed, verdict.failed_checks
    # A controller whose model ignores gravity leaves a steady error the verdict must catch.
    wrong = rrarm.OperationalSpaceController(rrarm.RRArm(), rrarm.Circle())
    res_wrong = rrarm.simulate(arm, wrong, EXERCISE_Q0, [0, 0], 10.0)
    verdict_wrong = rrarm.verify(res_wrong, wrong.kp, wrong.kd)
    assert not verdict_wrong.passed
    # Judged by what the run claims: not the ideal closed form (an exact-model check), but the forced error
    # equation of its model's mismatch, which the run meets; tracking then fails it.
    checks = {c.name: c for c in verdict_wrong.checks}
    assert checks["matches_error_dynamics"].passed is None and "not the plant" in checks["matches_error_dynamics"].reason
    assert checks["matches_forced_error_dynamics"].passed
    assert {"final_error", "steady_state_rms"} <= set(verdict_wrong.failed_checks)
    assert verdict_wrong.loop.steady_state_rms_error_m > 1e-3
