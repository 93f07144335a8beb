"""Joint-space laws of a planar n-link arm (rrarm.control.planar_joint) against their theory: a tip path made a
joint path by closed-loop inverse kinematics (the CLIK path as the reference joint controllers track), computed
torque holding the joint error to the closed form of e'' + K_D e' + K_P e = 0, PD with gravity compensation
never letting V = T + e^T K_P e / 2 grow, and their refusals."""

import numpy as np
import pytest

import rrarm
from rrarm.analysis.planar_joint import verify_joint_tracking, verify_posture_regulation
from rrarm.control.planar_joint import JointPath, PlanarJointComputedTorque, PlanarJointPDGravity
from rrarm.model.planar import Link, PlanarArm, preset

CIRCLE = rrarm.Circle(center=(0.9, 0.3), radius=0.3, omega=1.0)
Q0 = np.array([0.2, 0.6, 0.4])


@pytest.fixture(scope="module")
def clik_path():
    arm = preset("siciliano_3r", g=9.81)
    settings = rrarm.ClikSettings(gain=20.0, secondary="manipulability", k0=2.0)
    return arm, JointPath.from_clik(rrarm.closed_loop_inverse_kinematics(arm, CIRCLE, Q0, 6.0, settings=settings), CIRCLE)


def test_the_joint_path_is_a_c2_spline_through_the_clik_samples(clik_path):
    arm, path = clik_path
    q_d, qd_d, qdd_d = path(path.t)
    assert np.max(np.abs(q_d - path.q)) < 1e-12
    assert np.max(np.abs(qd_d - path.qd)) < 1e-3  # the spline's rate against the loop's, at 1 ms samples
    h = 1e-6  # q_d'' is the derivative of q_d' (continuous across the knots)
    t = np.linspace(0.1, 5.9, 57) + 3.3e-4
    assert np.max(np.abs((path(t + h)[1] - path(t - h)[1]) / (2 * h) - path(t)[2])) < 1e-4
    with pytest.raises(ValueError, match="the joint path ends at t = 6 s: run for at most that long"):
        path(6.5)


def test_computed_torque_on_the_clik_path_holds_the_joint_error_to_its_closed_form_and_the_tip_to_the_circle(
    clik_path,
):
    arm, path = clik_path
    law = PlanarJointComputedTorque(arm, path, kp=100.0, kd=20.0)
    run = rrarm.simulate_planar(arm, law, Q0 + np.array([0.05, -0.05, 0.03]), np.zeros(3), 6.0)
    verdict = verify_joint_tracking(run)
    assert verdict.passed, verdict.reason
    rows = {c.name: c for c in verdict.checks}
    assert rows["matches_joint_error_dynamics"].measured < 1e-8  # measured 2.1e-9 rad (RK4 at 1 ms, C2 path)
    assert rows["matches_error_dynamics"].passed is None and "joints' error" in rows["matches_error_dynamics"].reason
    assert rows["final_error"].measured < 1e-9  # the tip on the circle the path was made for
    assert rows["plant_energy_balance"].passed


def test_computed_torque_with_a_wrong_model_leaves_the_closed_form_not_evaluated(clik_path):
    arm, path = clik_path
    heavier = PlanarArm(tuple(Link(k.length, k.com, 1.3 * k.mass, k.inertia) for k in arm.links), g=9.81)
    run = rrarm.simulate_planar(arm, PlanarJointComputedTorque(heavier, path), Q0, np.zeros(3), 1.0, step=2e-3)
    rows = {c.name: c for c in verify_joint_tracking(run).checks}
    assert rows["matches_joint_error_dynamics"].passed is None


def _rough_arm(scale=1.0):
    base = preset("siciliano_3r")
    links = tuple(Link(k.length, k.com, scale * k.mass, k.inertia, 0.1, 0.2) for k in base.links)
    return PlanarArm(links, g=9.81, coulomb_velocity=0.05)


def test_pd_with_gravity_compensation_reaches_the_posture_and_v_never_grows_with_friction():
    arm = _rough_arm()
    law = PlanarJointPDGravity(arm, (0.0, 1.0, 1.0), kp=20.0, kd=2.0)
    run = rrarm.simulate_planar(arm, law, Q0, np.zeros(3), 8.0)
    verdict = verify_posture_regulation(run)
    assert verdict.passed, verdict.reason
    rows = {c.name: c for c in verdict.checks}
    assert rows["lyapunov_non_increasing"].measured == 0.0  # V strictly decreased between every two samples
    assert np.max(np.abs(run.q[-1] - law.target)) < 1e-5


@pytest.mark.slow  # 4.8 s; the fast tier's wrong model is computed torque's, whose closed form says it does not apply
def test_pd_with_a_wrong_gravity_settles_off_the_posture_and_says_why_v_is_not_judged():
    plant = _rough_arm(scale=1.3)
    law = PlanarJointPDGravity(_rough_arm(), (0.0, 1.0, 1.0), kp=20.0, kd=2.0)
    verdict = verify_posture_regulation(rrarm.simulate_planar(plant, law, Q0, np.zeros(3), 8.0))
    rows = {c.name: c for c in verdict.checks}
    assert rows["lyapunov_non_increasing"].passed is None and "gravity" in rows["lyapunov_non_increasing"].reason
    assert rows["final_error"].passed is False  # the uncompensated weight holds the tip off (by 0.34 m)


@pytest.mark.parametrize("law, arguments, fragment", [
    (PlanarJointComputedTorque, {"reference": CIRCLE, "kp": (1.0, 2.0)}, "kp must be one finite number > 0"),
    (PlanarJointComputedTorque, {"reference": CIRCLE, "kd": -1.0}, "kd must be one finite number > 0"),
    (PlanarJointPDGravity, {"target": (0.0, 1.0)}, "target must be 3 finite joint angles"),
    (PlanarJointPDGravity, {"target": (0.0, 1.0, 1.0), "kp": 0.0}, "kp must be one finite number > 0 N m/rad"),
])  # fmt: skip
def test_bad_gains_and_targets_are_refused_naming_them(law, arguments, fragment):
    with pytest.raises(ValueError, match=fragment):
        law(preset("siciliano_3r"), **arguments)


def test_a_run_writes_its_samples_as_csv_that_read_back_exactly_and_each_verdict_judges_its_own_law(tmp_path):
    arm = _rough_arm()
    run = rrarm.simulate_planar(arm, PlanarJointPDGravity(arm, (0.0, 1.0, 1.0)), Q0, np.zeros(3), 0.05)
    run.to_csv(tmp_path / "run.csv")
    header = (tmp_path / "run.csv").read_text().splitlines()[0].split(",")
    assert header == list(run.columns) and header[:4] == ["t", "q1", "q2", "q3"] and header[-3] == "work"
    back = np.loadtxt(tmp_path / "run.csv", delimiter=",", skiprows=1)
    assert np.array_equal(back, run.table()) and back.shape == (51, 3 * 3 + 6)
    with pytest.raises(TypeError, match="verify_joint_tracking judges runs of a PlanarJointComputedTorque"):
        verify_joint_tracking(run)
    with pytest.raises(TypeError, match="verify_redundant judges runs of a RedundantTaskController"):
        rrarm.verify_redundant(run)


def test_verify_planar_judges_each_law_by_its_own_verdict_and_a_notebook_shows_it():
    arm = _rough_arm()
    pd_run = rrarm.simulate_planar(arm, PlanarJointPDGravity(arm, (0.0, 1.0, 1.0), kp=20.0, kd=2.0), Q0,
                                   np.zeros(3), 0.5)  # fmt: skip
    assert [c.name for c in rrarm.verify_planar(pd_run).checks] == [
        c.name for c in verify_posture_regulation(pd_run).checks
    ]
    html = pd_run._repr_html_()
    assert "lyapunov_non_increasing" in html and "PlanarJointPDGravity" in html
    own = rrarm.simulate_planar(arm, lambda t, q, qd: arm.gravity_torque(q), Q0, np.zeros(3), 0.1)
    with pytest.raises(TypeError, match="a run of function has no verdict: rrarm judges the runs of"):
        rrarm.verify_planar(own)
    assert "has no verdict" in own._repr_html_()
    assert pd_run.animate(fps=10, width_px=240, height_px=240).frames == 5
