"""Direct force control (Siciliano et al., sec. 9.4): the force loop's rest, its Routh-Hurwitz limit, the inner
position and velocity loops."""

import dataclasses
import tomllib

import numpy as np
import pytest

import rrarm
from rrarm.model.environment import Wall

from helpers import REPO, rrarm_cli

INTERACTION = REPO / "scenarios" / "interaction"
ARM = rrarm.RRArm(g=9.81)
Q0 = np.radians([-20.0, 110.0])
WALL = Wall(point=(1.3, 0.0), normal=(-1.0, 0.0), stiffness=1e4, damping=50.0)


def _force_scenario(**controller):
    data = tomllib.loads((INTERACTION / "press_force.toml").read_text())
    data["controller"].update(controller)
    return rrarm.parse_scenario(data, origin="press_force.toml")


def test_direct_force_control_rests_at_the_commanded_force_and_its_closed_form_position():
    run = rrarm.run_scenario(rrarm.load_scenario(INTERACTION / "press_force.toml"))
    checks = {c.name: c for c in run.verdict.checks}
    assert run.verdict.passed
    assert checks["force_loop_stable"].measured == pytest.approx(1.0 * 2e-3 * 1e4 / 60.0, rel=1e-12)  # 1/3
    assert checks["steady_force"].measured < 1e-9 and checks["steady_position"].measured < 1e-9
    assert run.controller.pressing_force(run.result.contact.exerted_force[-1]) == pytest.approx(10.0, rel=1e-9)
    assert run.result.p[-1] == pytest.approx([1.3 + 10.0 / 1e4, 0.8], abs=1e-9)  # f_d / k = 1 mm inside


def test_with_p_only_the_force_error_is_the_closed_forms():
    # f_inf = k (n'(x_r - x_d) + k_F f_d) / (1 + k k_F): with x_d on the surface and k k_F = 1, half of f_d.
    scenario = _force_scenario(kf=1e-4, ki=0.0)
    run = rrarm.run_scenario(scenario)
    force = run.controller.pressing_force(run.result.contact.exerted_force[-1])
    assert run.verdict.passed and force == pytest.approx(5.0, rel=1e-9)


@pytest.mark.parametrize("controller, key, message", [
    ({"ki": 2e-2}, "[controller].ki", "the force loop is beyond its stability limit on the wall (k = 10000 N/m): "
                                      "Routh-Hurwitz needs k_D (1 + k_F k) = 60 > m_d k_I k = 200; lower ki below 0.006"),
    ({"force": -5.0}, "[controller].force", "must be >= 0 N: the tip presses on the wall, it cannot pull it"),
    ({"normal": [0.0, 1.0]}, "[controller].normal", "no wall of [[environment.walls]] has the normal [0.0, 1.0]"),
])  # fmt: skip
def test_a_force_loop_that_cannot_run_is_refused_before_running(controller, key, message):
    with pytest.raises(rrarm.ScenarioError, match=None) as caught:
        _force_scenario(**controller)
    assert f"press_force.toml: {key}: {message}" in str(caught.value)


def test_allow_unstable_runs_the_loop_and_the_verdict_says_it_is_unstable():
    scenario = _force_scenario(ki=2e-2, allow_unstable=True)
    short = dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation, duration=1.5))
    run = rrarm.run_scenario(short)
    checks = {c.name: c for c in run.verdict.checks}
    assert checks["force_loop_stable"].passed is False and checks["force_loop_stable"].measured == pytest.approx(10 / 3)
    assert not run.verdict.passed


def test_with_the_reference_off_the_wall_it_is_parallel_force_position_control():
    # x_d 5 cm outside the wall and elsewhere along it: the force wins along the normal (f_d, f_d / k inside), the
    # position along the wall, x_inf = x_d + (n'(x_r - x_d) - f_d / k) n.
    data = tomllib.loads((INTERACTION / "press_force.toml").read_text())
    data["reference"]["point"] = [1.25, 0.7]
    run = rrarm.run_scenario(rrarm.parse_scenario(data))
    n, x_d, x_r = np.array([-1.0, 0.0]), np.array([1.25, 0.7]), np.array([1.3, 0.0])
    x_inf = x_d + (n @ (x_r - x_d) - 10.0 / 1e4) * n
    assert run.verdict.passed and run.result.p[-1] == pytest.approx(x_inf, abs=1e-9)
    assert run.controller.pressing_force(run.result.contact.exerted_force[-1]) == pytest.approx(10.0, rel=1e-9)


@pytest.mark.slow
def test_only_the_adaptive_laws_draw_an_adaptation_figure(tmp_path):
    out = tmp_path / "force"
    result = rrarm_cli("run", INTERACTION / "press_force.toml", "--out", out, "--no-animation")
    assert result.returncode == 0, result.stderr
    assert (out / "contact.png").exists() and not (out / "adaptation.png").exists()
    import json

    controller = json.loads((out / "metrics.json").read_text())["scenario"]["controller"]
    assert "estimates" not in controller and "force_error_integral" in controller["state"]


def test_with_the_inner_velocity_loop_p_only_holds_the_commanded_force():
    # Sec. 9.4.2: without position feedback along n, m_d x_n'' + k_D x_n' = -k_P k_F e_f; at rest e_f = 0 with P only
    # (the position loop's P-only rest keeps an error: half of f_d in the test above).
    # Free space, the tip approaches at k_P k_F f_d / k_D = 1.5 cm/s: it starts 1 cm from the wall.
    scenario = _force_scenario(inner_loop="velocity", kf=1e-4, ki=0.0)
    q0 = ARM.inverse_kinematics(np.array([1.29, 0.8]))
    scenario = dataclasses.replace(scenario, q0=tuple(float(v) for v in q0))
    run = rrarm.run_scenario(scenario)
    checks = {c.name: c for c in run.verdict.checks}
    assert run.verdict.passed and checks["force_loop_stable"].measured == 0.0
    assert run.controller.pressing_force(run.result.contact.exerted_force[-1]) == pytest.approx(10.0, rel=1e-9)
    assert run.result.p[-1] == pytest.approx([1.3 + 10.0 / 1e4, 0.8], abs=1e-9)
    # PI on the velocity loop: stable iff k_D k_F > m_d k_I, i.e. k_I < 6e-3 m/(N s) here.
    pi = rrarm.run_scenario(dataclasses.replace(_force_scenario(inner_loop="velocity", kf=1e-4, ki=3e-3),
                                                q0=scenario.q0))
    assert pi.verdict.passed and {c.name: c for c in pi.verdict.checks}["steady_force"].measured < 1e-9
    with pytest.raises(rrarm.ScenarioError, match=r"\[controller\]\.ki: .*k_D k_F k = 60 > m_d k_I k = 80; lower ki "
                                                  r"below 0\.006"):
        _force_scenario(inner_loop="velocity", kf=1e-4, ki=8e-3)
    with pytest.raises(rrarm.ScenarioError, match=r"\[controller\]\.kf: must be > 0 m/N with the inner velocity loop"):
        _force_scenario(inner_loop="velocity", kf=0.0)


def test_a_force_loop_bouncing_off_the_wall_is_named_a_limit_cycle_not_a_run_too_short():
    # Beyond the Routh-Hurwitz limit on a stiff wall (k_I = 8e-3 against 1.2e-3): the tip hits and leaves the wall
    # over and over; a longer run would not bring it to rest, and the rest's checks say so.
    data = tomllib.loads((REPO / "scenarios" / "interaction" / "force_loop_base.toml").read_text())
    data["controller"]["ki"] = 8.0e-3
    data["environment"]["walls"][0]["stiffness"] = 5.0e4
    data["simulation"]["duration"] = 2.0
    run = rrarm.run_scenario(rrarm.parse_scenario(data))
    rows = {c.name: c for c in run.verdict.checks}
    assert rows["force_loop_stable"].passed is False
    assert rows["steady_force"].passed is None and "a limit cycle" in rows["steady_force"].reason
    assert "lengthen the run" not in rows["steady_force"].reason


def test_the_contact_figure_draws_each_walls_normal_force_against_the_set_point_and_friction_against_mu_f_n():
    from rrarm.io.folders import _contact_theory
    from rrarm.viz.contact_figures import plot_contact

    data = tomllib.loads((REPO / "scenarios" / "interaction" / "press_force.toml").read_text())
    data["simulation"]["duration"] = 1.0
    data["environment"]["walls"][0]["friction"] = 0.25
    run = rrarm.run_scenario(rrarm.parse_scenario(data))
    theory = _contact_theory(run)
    assert theory.set_point == 10.0
    fig = plot_contact(run.result, theory)
    lines = {line.get_label(): line for line in fig.axes[0].get_lines()}
    assert "f_d = 10 N, the set-point" in lines
    assert "wall: f_n as f_inf, the rest the force loop comes to" in lines
    normal = lines["wall: normal force f_n"].get_ydata()
    np.testing.assert_allclose(normal, run.result.contact.normal_force[:, 0])
    bound = lines["wall: mu f_n = 0.25 f_n, friction's bound"].get_ydata()
    friction = lines["wall: friction |f_t| along it"].get_ydata()
    assert np.all(friction <= bound + 1e-12) and np.max(bound) > 0.0  # Coulomb's law, mu f_n tanh(...)
