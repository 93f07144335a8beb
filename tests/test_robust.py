"""Joint-space robust control by Lyapunov redesign: its Lyapunov matrices, robustness condition and envelope."""

import dataclasses

import numpy as np
import pytest
from scipy.linalg import eigh, solve_continuous_lyapunov

import rrarm
from rrarm.analysis.robust import lyapunov_function, robust_checks, robust_error_dynamics
from rrarm.config.scenario import parse_scenario
from rrarm.control.robust import JointRobustController, lyapunov_matrices

from helpers import EXERCISE_Q0

VERTICAL = rrarm.RRArm(g=9.81)
HEAVY_MODEL = dataclasses.replace(VERTICAL, m1=1.2, m2=1.2)  # both links 20 % heavier in the controller's model


def _scenario(controller: dict, duration: float, kind: str = "joint_robust") -> rrarm.Scenario:
    return parse_scenario({"initial": {"q_deg": [-60.0, 120.0]}, "arm": {"plane": "vertical"},
                           "controller": {"type": kind, **controller},
                           "simulation": {"duration": duration}})  # fmt: skip


@pytest.mark.parametrize("kp, kd", [((25.0, 25.0), (10.0, 10.0)), ((400.0, 90.0), (40.0, 12.0))])
def test_q_solves_the_lyapunov_equation_and_mu_is_the_least_generalized_eigenvalue(kp, kd):
    p, q = lyapunov_matrices(kp, kd)
    law = JointRobustController(VERTICAL, rrarm.Circle(), kp=kp, kd=kd)
    mus = []
    for i in range(2):
        h = np.array([[0.0, 1.0], [-kp[i], -kd[i]]])
        np.testing.assert_allclose(q[i], solve_continuous_lyapunov(h.T, -p[i]), rtol=1e-12)
        assert np.all(np.linalg.eigvalsh(q[i]) > 0.0)
        mus.append(eigh(p[i], q[i], eigvals_only=True)[0])
    assert law.decay_rate == pytest.approx(min(mus), rel=1e-12)
    # The velocity block's Schur complement bounds |q~_i| by sqrt(V / s_i), s_i = k_D/4 + k_P/k_D.
    s = [q[i][0, 0] - q[i][0, 1] ** 2 / q[i][1, 1] for i in range(2)]
    assert law.error_bound_rad == pytest.approx(np.sqrt(law.ultimate_bound / min(s)), rel=1e-12)


def test_with_the_exact_model_eta_is_zero_and_v_stays_inside_its_envelope():
    law = JointRobustController(VERTICAL, rrarm.Circle(), kp=25.0, kd=10.0)
    result = rrarm.simulate(VERTICAL, law, EXERCISE_Q0, [0.0, 0.0], 3.0)
    error, error_rate, eta, z = robust_error_dynamics(result, VERTICAL, law)
    assert np.max(np.abs(eta)) < 1e-9  # nothing left for w to overcome
    rows = {c.name: c for c in robust_checks(result, VERTICAL, law, continuous=True)}
    assert rows["robustness_condition"].passed and rows["robustness_condition"].measured == pytest.approx(-10.0)
    assert rows["lyapunov_envelope"].passed
    # V' = -xi^T P xi + 2 z^T (eta - w) along the run, by finite differences of the samples' V.
    v = lyapunov_function(law, error, error_rate)
    p, _ = lyapunov_matrices(law.kp, law.kd)
    xi = np.stack([error, error_rate], axis=-1)
    w, _ = law.robust_term(error, error_rate)
    v_rate = -np.einsum("nai,aij,naj->n", xi, p, xi) + 2.0 * np.sum(z * (eta - w), axis=-1)
    np.testing.assert_allclose(np.gradient(v, result.t)[5:-5], v_rate[5:-5], rtol=2e-3, atol=1e-6 * v[0])


@pytest.mark.slow
def test_a_model_error_within_rho_keeps_the_condition_and_the_envelope_where_computed_torque_fails():
    run = rrarm.run_scenario(_scenario({"model": {"relative_error": {"m1": 0.2, "m2": 0.2}}}, 4.0))
    rows = {c.name: c for c in run.verdict.checks}
    # The model error as a joint acceleration peaks at 7.7 rad/s^2 at the start, within rho = 10.
    assert rows["robustness_condition"].passed and -2.5 < rows["robustness_condition"].measured < -2.0
    assert rows["lyapunov_envelope"].passed
    law = run.controller
    error, *_ = robust_error_dynamics(run.result, VERTICAL, law)
    late = run.result.t > 3.0
    assert np.max(np.abs(error[late])) < law.error_bound_rad  # the ultimate bound, here 0.083 rad
    computed_torque = rrarm.run_scenario(
        _scenario({"model": {"relative_error": {"m1": 0.2, "m2": 0.2}}}, 4.0, kind="joint_computed_torque"))
    robust_tip, plain_tip = (np.max(np.linalg.norm(r.result.e[late], axis=1)) for r in (run, computed_torque))
    assert robust_tip < plain_tip / 5.0  # 5 mm against 4 to 5 cm


def test_a_rho_below_the_model_error_breaks_the_robustness_condition_and_the_verdict_says_so():
    run = rrarm.run_scenario(_scenario({"robust_gain": 1.0, "model": {"relative_error": {"m1": 0.2, "m2": 0.2}}}, 2.0))
    rows = {c.name: c for c in run.verdict.checks}
    assert rows["robustness_condition"].passed is False and rows["robustness_condition"].measured > 5.0
    assert not run.verdict.passed and "robustness_condition" in run.verdict.failed_checks
    assert run.verdict.reason.startswith("robustness_condition: FAIL")  # the premise broken, before its effects


def test_under_sampled_control_its_continuous_checks_are_not_evaluated():
    rows = {c.name: c for c in rrarm.run_scenario(_scenario({"rate": 1000.0}, 0.5)).verdict.checks}
    for name in ("robustness_condition", "lyapunov_envelope"):
        assert rows[name].passed is None and "sampled-data" in rows[name].reason


def test_the_law_and_the_file_refuse_bad_gains_naming_them():
    with pytest.raises(ValueError, match="robust_gain must be a finite number > 0"):
        JointRobustController(VERTICAL, rrarm.Circle(), robust_gain=0.0)
    with pytest.raises(ValueError, match="boundary_layer must be a finite number > 0"):
        JointRobustController(VERTICAL, rrarm.Circle(), boundary_layer=float("nan"))
    with pytest.raises(ValueError, match=r"\[controller\]\.boundary_layer"):
        _scenario({"boundary_layer": -1.0}, 1.0)
