"""Hybrid force/motion control (Siciliano et al., sec. 9.7): the wipe, the force and motion errors' closed forms,
the release from the wall, and the rigid-wall limit against Pinocchio."""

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


# ---------------------------------------------------------------- hybrid force/motion control (sec. 9.7)


@pytest.fixture(scope="module")
def hybrid():
    """The shipped hybrid scenario: the circle wiped along the wall at x = 1.4 m with 10 N (8 s)."""
    return rrarm.run_scenario(rrarm.load_scenario(INTERACTION / "wipe_hybrid.toml"))


def _short_wipe(law=None, *, duration=1.6):
    """The circle entering the wall at t = 0.4 s (from -60 deg): a short hybrid run through the library."""
    from rrarm.control.interaction import HybridController
    from rrarm.sim.simulate import simulate

    reference = rrarm.Circle(center=(1.0, 1.0), radius=0.5, omega=1.0, phase=np.radians(-60.0))
    x0 = reference(0.0)[0]
    law = law or HybridController(ARM, reference, normal=(-1.0, 0.0), force=10.0)
    wall = Wall(point=(1.4, 0.0), normal=(-1.0, 0.0), stiffness=5000.0, damping=50.0, friction=0.2)
    q0 = ARM.inverse_kinematics(x0)  # on the reference, moving with it
    result = simulate(ARM, law, q0, np.linalg.solve(ARM.jacobian(q0), reference(0.0)[1]), duration,
                      environment=Environment((wall,)))  # fmt: skip
    return result, law.with_environment(result.contact.environment)


@pytest.mark.slow
def test_hybrid_control_wipes_at_the_commanded_force_and_leaves_where_the_theory_says(hybrid):
    checks = {c.name: c for c in hybrid.verdict.checks}
    assert hybrid.verdict.passed
    assert checks["force_error_dynamics"].measured < 1e-12 and checks["motion_error_dynamics"].measured < 1e-12
    assert checks["leaves_with_reference"].measured < 1e-9  # seconds: the loss where the two loops' closed forms say
    law = hybrid.controller.with_environment(hybrid.result.contact.environment)
    # The circle (centre (1, 1), r = 0.5, from 90 deg) crosses x = 1.4 at -36.87 and +36.87 deg.
    crossing = np.arccos(0.4 / 0.5)
    enter, leave = law.switch_times(8.0)
    assert enter == pytest.approx(1.5 * np.pi - crossing, rel=1e-12)  # from 90 deg to 360 - 36.87 deg
    assert leave == pytest.approx(enter + 2 * crossing, rel=1e-12)
    onset, loss = hybrid.result.contact.events
    assert onset.kind == "onset" and abs(onset.t - enter) < 1e-6  # the tip followed the circle to the surface
    assert loss.kind == "loss" and leave < loss.t < leave + 0.05
    # Wiping (1 s after the onset): the normal force is f_d, the tip f_d / k inside, at the circle's height.
    i = np.searchsorted(hybrid.result.t, enter + 1.0)
    log = hybrid.result.contact
    assert log.normal_force[i, 0] == pytest.approx(10.0, rel=1e-6)
    assert log.penetration[i, 0] == pytest.approx(10.0 / 5000.0, rel=1e-6)
    assert hybrid.result.p[i, 1] == pytest.approx(hybrid.result.p_ref[i, 1], abs=1e-9)
    assert abs(log.exerted_force[i, 1]) == pytest.approx(0.2 * 10.0, rel=1e-6)  # the friction, sensed


@pytest.mark.slow
def test_the_hybrid_force_in_closed_form_is_the_measured_one(hybrid):
    from rrarm.analysis.hybrid import hybrid_force_in_closed_form

    law = hybrid.controller.with_environment(hybrid.result.contact.environment)
    theory = hybrid_force_in_closed_form(hybrid.result, law)
    assert np.nanmax(np.abs(theory - hybrid.result.contact.exerted_force)) < 1e-6  # N, of a 22 N peak
    assert np.count_nonzero(np.isnan(theory[:, 0])) == 0


def test_a_hybrid_law_that_does_not_compensate_the_contact_force_fails_its_force_check():
    from rrarm.analysis.hybrid import hybrid_checks
    from rrarm.control.interaction import HybridController

    class Uncompensated(HybridController):
        def with_force_sensor(self, sensor):
            return self  # J^T h_e left out: the wall's force is no longer decoupled

    reference = rrarm.Circle(center=(1.0, 1.0), radius=0.5, omega=1.0, phase=np.radians(-60.0))
    result, law = _short_wipe(Uncompensated(ARM, reference, normal=(-1.0, 0.0), force=10.0))
    checks = {c.name: c for c in hybrid_checks(result, ARM, law, exact_model=True, saturated=False)}
    assert checks["force_error_dynamics"].passed is False and checks["force_error_dynamics"].measured > 1e-3
    good, good_law = _short_wipe()
    checks = {c.name: c for c in hybrid_checks(good, ARM, good_law, exact_model=True, saturated=False)}
    assert checks["force_error_dynamics"].passed and checks["motion_error_dynamics"].passed
    assert checks["leaves_with_reference"].passed is None and "does not leave" in checks["leaves_with_reference"].reason


@pytest.mark.parametrize("controller, key, message", [
    ({"force": -1.0}, "[controller].force", "must be >= 0 N: the tip presses on the wall, it cannot pull it"),
    ({"normal": [1.0, 0.0]}, "[controller].normal", "no wall of [[environment.walls]] has the normal [1.0, 0.0]"),
    ({"force_wn": 0.0}, "[controller].force_wn", "must be > 0 rad/s"),
])  # fmt: skip
def test_a_hybrid_scenario_that_cannot_run_is_refused_naming_the_key(controller, key, message):
    data = tomllib.loads((INTERACTION / "wipe_hybrid.toml").read_text())
    data["controller"].update(controller)
    with pytest.raises(rrarm.ScenarioError) as caught:
        rrarm.parse_scenario(data, origin="wipe_hybrid.toml")
    assert f"wipe_hybrid.toml: {key}: {message}" in str(caught.value)


@pytest.mark.slow
def test_in_the_rigid_wall_limit_the_hybrid_force_is_pinocchios_constraint_force():
    # validation/crosscheck_rigid_wall.py: the wipe on a 1e6 N/m frictionless wall; at each settled sample the state
    # and rrarm's torque go to Pinocchio's constrained forward dynamics (one bilateral constraint along n).
    import importlib.util

    spec = importlib.util.spec_from_file_location("crosscheck_rigid_wall", REPO / "validation" / "crosscheck_rigid_wall.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    c = module.crosscheck()
    assert c["run"].verdict.passed and c["samples"] >= 40
    assert c["force_difference"] <= 1e-7  # Pinocchio's multiplier is rrarm's k delta
    assert c["commanded_difference"] <= 2e-6  # and f_d, as far as the settled samples have settled (1e-6)
