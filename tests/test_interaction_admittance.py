"""Admittance control (Siciliano et al., sec. 9.3): the compliant frame's rest on the walls and its inner loop."""

import tomllib

import numpy as np
import pytest

import rrarm
from rrarm.model.environment import Environment, Wall

from helpers import REPO

INTERACTION = REPO / "scenarios" / "interaction"
ARM = rrarm.RRArm(g=9.81)
Q0 = np.radians([-20.0, 110.0])
WALL = Wall(point=(1.3, 0.0), normal=(-1.0, 0.0), stiffness=1e4, damping=50.0)


# ---------------------------------------------------------------- admittance control (sec. 9.3)


def test_admittance_control_rests_where_compliance_control_with_its_frames_stiffness_would():
    run = rrarm.run_scenario(rrarm.load_scenario(INTERACTION / "press_admittance.toml"))
    checks = {c.name: c for c in run.verdict.checks}
    assert run.verdict.passed
    assert checks["inner_loop_dynamics"].measured < 1e-12
    assert checks["steady_position"].passed and checks["steady_force"].measured < 1e-9
    # h_inf = k k_Pt / (k_Pt + k) (x_d - x_r) = 1e4 * 500 / 10500 * 0.021 = 10 N, and the frame ends on the tip.
    assert run.result.contact.exerted_force[-1] == pytest.approx([10.0, 0.0], abs=1e-8)
    assert run.result.controller_state[-1, :2] == pytest.approx(run.result.p[-1], abs=1e-9)
    assert run.result.controller_state[0, :2] == pytest.approx(run.result.p[0], abs=1e-15)  # it starts at the tip
    assert run.result.columns[-4 - 5:-5] == ("xt", "yt", "xt_rate", "yt_rate")  # before the 5 contact columns


def test_an_admittance_whose_inner_loop_ignores_the_force_fails_its_inner_check():
    from rrarm.analysis.interaction import admittance_checks
    from rrarm.control.interaction import AdmittanceController
    from rrarm.sim.simulate import simulate

    class Uncompensated(AdmittanceController):
        def torque_and_rate(self, t, q, qd, state):
            tau, rate = super().torque_and_rate(t, q, qd, state)
            h_e = np.asarray(self.sensor(q, qd), dtype=float)
            return tau - self.arm_hat.jacobian(q).T @ h_e, rate  # J^T h_e left out of the inner loop

    for law, passes in ((AdmittanceController, True), (Uncompensated, False)):
        controller = law(ARM, rrarm.FixedPoint((1.321, 0.8)), mt=5.0, kdt=200.0, kpt=500.0)
        result = simulate(ARM, controller, Q0, np.zeros(2), 1.5, environment=Environment((WALL,)))
        check = admittance_checks(result, ARM, controller, exact_model=True, saturated=False)[0]
        assert check.name == "inner_loop_dynamics" and check.passed is passes, check


@pytest.mark.parametrize("controller, key, message", [
    ({"mt": 0.0}, "[controller].mt", "must be > 0"),
    ({"wn": -3.0}, "[controller].wn", "must be > 0 rad/s"),
])  # fmt: skip
def test_an_admittance_scenario_that_cannot_run_is_refused_naming_the_key(controller, key, message):
    data = tomllib.loads((INTERACTION / "press_admittance.toml").read_text())
    data["controller"].update(controller)
    with pytest.raises(rrarm.ScenarioError) as caught:
        rrarm.parse_scenario(data, origin="press_admittance.toml")
    assert f"press_admittance.toml: {key}: {message}" in str(caught.value)
