"""Interaction control against compliant walls: the environment, the events, and each law against its closed form."""

import dataclasses
import json
import tomllib

import numpy as np
import pytest

import rrarm
from rrarm.analysis.interaction import compliance_steady_state, impedance_checks, impedance_residual
from rrarm.control.interaction import ImpedanceController
from rrarm.model.environment import Environment, Wall
from rrarm.sim.result import SimulationResult

from helpers import REPO, rrarm_cli

INTERACTION = REPO / "scenarios" / "interaction"
ARM = rrarm.RRArm(g=9.81)
Q0 = np.radians([-20.0, 110.0])
WALL = Wall(point=(1.3, 0.0), normal=(-1.0, 0.0), stiffness=1e4, damping=50.0)


@pytest.fixture(scope="module")
def press():
    """The shipped compliance scenario: press on the wall at x = 1.3 m and hold 10 N (6 s)."""
    return rrarm.run_scenario(rrarm.load_scenario(INTERACTION / "press_compliance.toml"))


@pytest.fixture(scope="module")
def wipe():
    """The shipped impedance scenario: the exercise's circle crossing a wall, with force measurement (10 s)."""
    return rrarm.run_scenario(rrarm.load_scenario(INTERACTION / "circle_impedance.toml"))


def test_a_wall_pushes_along_its_normal_and_never_pulls():
    wall = Wall(point=(1.0, 0.0), normal=(-2.0, 0.0), stiffness=100.0, damping=10.0, friction=0.5)
    assert wall.normal == (-1.0, 0.0) and wall.tangent == (-0.0, -1.0)
    inside, outside = np.array([1.01, 0.2]), np.array([0.99, 0.2])
    assert wall.penetration(inside) == pytest.approx(0.01) and wall.penetration(outside) == pytest.approx(-0.01)
    # Moving in at 0.1 m/s: f_n = k delta + c delta' = 1 + 1 = 2 N, along -x; sliding fast along -y: mu f_n along +y.
    force = wall.force_on_tip(inside, np.array([0.1, -10.0]), True)
    assert force == pytest.approx([-2.0, 1.0 * np.tanh(10.0 / 1e-3)], rel=1e-12)
    assert np.all(wall.force_on_tip(inside, np.array([0.1, -10.0]), False) == 0.0)  # out of contact: no force
    assert wall.starts_in_contact(inside, np.zeros(2)) and not wall.starts_in_contact(outside, np.zeros(2))
    assert not wall.starts_in_contact(inside, np.array([-1.0, 0.0]))  # leaving fast: the law would pull
    hunt = dataclasses.replace(wall, law="hunt_crossley")
    assert hunt.normal_force_law(inside, np.array([0.1, 0.0])) == pytest.approx(100 * 0.01 + 10 * 0.01 * 0.1)


@pytest.mark.parametrize("field, value, message", [
    ("stiffness", 0.0, "stiffness must be a finite number > 0 N/m"),
    ("damping", -1.0, "damping must be a finite number >= 0 N s/m"),
    ("normal", (0.0, 0.0), "normal must be a non-zero direction"),
    ("friction", float("nan"), "friction must be a finite number >= 0"),
])  # fmt: skip
def test_a_non_physical_wall_is_refused_naming_its_parameter(field, value, message):
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(WALL, **{field: value})


def test_the_compliance_steady_state_is_the_textbook_closed_form():
    # One wall: x_inf = (K_P + K)^-1 (K_P x_d + K x_r) and h_inf = K (K_P + K)^-1 K_P (x_d - x_r), with K = k n n^T.
    wall = Wall(point=(1.3, 0.2), normal=(-0.6, -0.8), stiffness=3e3)
    kp, x_d = np.array([400.0, 900.0]), np.array([1.4, 0.5])
    x_inf, h_inf = compliance_steady_state(kp, x_d, [wall])
    stiffness, kp_matrix = wall.stiffness_matrix(), np.diag(kp)
    assert np.allclose(stiffness, 3e3 * np.outer([-0.6, -0.8], [-0.6, -0.8]), rtol=1e-15)
    assert x_inf == pytest.approx(np.linalg.inv(kp_matrix + stiffness) @ (kp_matrix @ x_d + stiffness @ wall.point))
    assert h_inf == pytest.approx(stiffness @ np.linalg.inv(kp_matrix + stiffness) @ kp_matrix @ (x_d - wall.point))
    assert np.allclose(kp_matrix @ (x_d - x_inf), h_inf, atol=1e-12)  # the PD's pull balances the wall's push
    assert compliance_steady_state(kp, x_d, [])[0] == pytest.approx(x_d)  # no wall touched: x_d itself


def test_compliance_presses_the_wall_with_the_force_of_its_closed_form(press):
    checks = {c.name: c for c in press.verdict.checks}
    assert press.verdict.passed and checks["steady_position"].passed and checks["steady_force"].passed
    assert checks["steady_position"].measured < 1e-9 and checks["steady_force"].measured < 1e-9
    # Tracking is not what an interaction law is held to (its reference lies inside the wall).
    assert checks["final_error"].passed is None and "interaction control" in checks["final_error"].reason
    log = press.result.contact
    assert [e.kind for e in log.events] == ["onset"] and log.contact[-1].all()
    assert log.exerted_force[-1] == pytest.approx([10.0, 0.0], abs=1e-9)  # the scenario's 10 N
    assert np.min(log.normal_force) >= 0.0


def test_the_contact_onset_is_located_where_the_free_motion_reaches_the_wall(press):
    # Before the onset the run is free motion: the same scenario without the wall, finely sampled, crosses the
    # wall's line at the event's time.
    scenario = dataclasses.replace(press.scenario, environment=None,
                                   simulation=dataclasses.replace(press.scenario.simulation, duration=1.0,
                                                                  output_rate=10_000.0))  # fmt: skip
    free = rrarm.run_scenario(scenario).result
    delta = WALL.penetration(free.p)
    k = int(np.argmax(delta > 0.0))
    t_cross = free.t[k - 1] - delta[k - 1] * (free.t[k] - free.t[k - 1]) / (delta[k] - delta[k - 1])
    (onset,) = press.result.contact.events
    assert onset.t == pytest.approx(t_cross, abs=1e-7)


def test_a_bouncing_tip_leaves_where_the_force_law_reaches_zero():
    # A soft PD flung at a stiff, lightly damped wall bounces: each loss is where k delta + c delta' reaches 0,
    # so the wall never pulls; the force is continuous at the loss and positive in between.
    ctrl = rrarm.OperationalSpacePDController(ARM, rrarm.FixedPoint((1.2, 0.8)), kp=(50.0, 50.0), kd=(1.0, 1.0))
    wall = dataclasses.replace(WALL, damping=20.0)
    result = rrarm.simulate(ARM, ctrl, Q0, [2.0, 0.0], 3.0, environment=Environment((wall,)), output_rate=2000.0)
    events = result.contact.events
    assert [e.kind for e in events[:4]] == ["onset", "loss", "onset", "loss"]
    log = result.contact
    assert np.min(log.normal_force) >= -1e-9 * np.max(log.normal_force)
    for loss in (e for e in events if e.kind == "loss"):
        before = np.flatnonzero(result.t < loss.t)[-1]
        assert log.contact[before, 0] and log.normal_force[before, 0] < 0.02 * np.max(log.normal_force)


@pytest.mark.parametrize("force_measurement", [True, False])
def test_impedance_follows_its_closed_loop_equation_along_the_whole_run(force_measurement):
    ctrl = ImpedanceController(ARM, rrarm.Circle(center=(1.1, 0.7), radius=0.3), md=(2.0, 1.5), kd=(60.0, 40.0),
                               kp=(500.0, 300.0), force_measurement=force_measurement)  # fmt: skip
    wall = dataclasses.replace(WALL, friction=0.3, damping=30.0)
    result = rrarm.simulate(ARM, ctrl, Q0, [0.0, 0.0], 4.0, environment=Environment((wall,)))
    assert result.success and len(result.contact.events) >= 2 and result.contact.normal_force.max() > 10.0
    (check,) = impedance_checks(result, ARM, ctrl, exact_model=True, saturated=False)
    assert check.passed and check.measured < 1e-12
    # The other law's equation does not hold on this run: the check can fail.
    other = dataclasses.replace(ctrl, force_measurement=not force_measurement)
    residual, scale = impedance_residual(result, ARM, other)
    assert np.max(np.hypot(*residual.T)) / np.max(scale) > 1e-3


def test_impedance_with_the_sensor_wipes_along_the_wall_and_passes(wipe):
    checks = {c.name: c for c in wipe.verdict.checks}
    assert wipe.verdict.passed and checks["matches_impedance"].passed
    kinds = [e.kind for e in wipe.result.contact.events]
    assert kinds[0] == "onset" and kinds[-1] == "loss"  # it leaves the wall where the circle does
    assert not wipe.result.contact.contact[-1].any()


def test_a_wrong_model_reads_not_evaluated_for_the_exact_model_checks():
    scenario = rrarm.load_scenario(INTERACTION / "press_compliance.toml")
    model = rrarm.with_relative_errors(scenario.arm, {"m2": 0.2})
    wrong = dataclasses.replace(scenario, controller=dataclasses.replace(scenario.controller, model=model),
                                simulation=dataclasses.replace(scenario.simulation, duration=2.0))  # fmt: skip
    checks = {c.name: c for c in rrarm.run_scenario(wrong).verdict.checks}
    assert checks["steady_position"].passed is None and "not the plant" in checks["steady_position"].reason


def test_a_free_motion_law_that_touches_a_wall_is_not_held_to_its_closed_form():
    data = tomllib.loads((REPO / "scenarios" / "vertical.toml").read_text())
    data["environment"] = {"walls": [{"point": [1.4, 0.0], "normal": [-1.0, 0.0], "stiffness": 5000.0}]}
    data["simulation"] = {"duration": 8.0}
    run = rrarm.run_scenario(rrarm.parse_scenario(data))
    checks = {c.name: c for c in run.verdict.checks}
    assert checks["matches_error_dynamics"].passed is None
    assert "touched wall 1" in checks["matches_error_dynamics"].reason
    assert not run.verdict.passed and checks["steady_state_rms"].passed is False  # the wall cut the circle


def test_the_contact_columns_round_trip_through_the_csv(press, tmp_path):
    path = tmp_path / "timeseries.csv"
    press.result.to_csv(path)
    data = SimulationResult.read_csv(path)
    assert list(data)[-5:] == ["hx", "hy", "penetration_1", "force_n_1", "contact_1"]
    assert np.array_equal(data["force_n_1"], press.result.contact.normal_force[:, 0])
    assert np.array_equal(data["contact_1"], press.result.contact.contact[:, 0].astype(float))


def test_the_run_folder_has_the_contact_figure_and_the_events(tmp_path):
    result = rrarm_cli("run", INTERACTION / "press_compliance.toml", "--out", tmp_path / "out", "--no-animation")
    assert result.returncode == 0, result.stderr
    import json

    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    (onset,) = metrics["contact"]["events"]
    assert onset["kind"] == "onset" and onset["wall"] == 0 and 0.0 < onset["t_s"] < 1.0
    assert metrics["scenario"]["environment"]["walls"][0]["stiffness_n_m"] == 1e4
    assert (tmp_path / "out" / "contact.png").stat().st_size > 10_000


WALL_TOML = '[initial]\nq_deg = [-20.0, 110.0]\n[controller]\ntype = "compliance"\n[reference]\ntype = "point"\n' \
            'point = [1.32, 0.8]\n'  # fmt: skip


@pytest.mark.parametrize("wall, extra, message", [
    ('point = [0.5, 0.0]\nnormal = [1.0, 0.0]\nstiffness = 1e4', "",
     "[environment.walls[0]]: the wall's half-plane holds the arm's base"),
    ('point = [2.5, 0.0]\nnormal = [-1.0, 0.0]\nstiffness = 1e4', "",
     "[environment.walls[0]]: the wall is 2.5 m from the base, beyond the arm's reach"),
    ('point = [1.3, 0.0]\nnormal = [-1.0, 0.0]\nstiffness = 0.0', "", "[environment.walls[0]].stiffness: stiffness must be"),
    ('point = [1.3, 0.0]\nnormal = [-1.0, 0.0]\nstiffness = 1e4\ndamping = -2.0', "",
     "[environment.walls[0]].damping: damping must be"),
    ('point = [1.3, 0.0]\nstiffness = 1e4', "", "[environment.walls[0]]: missing value: a wall needs normal"),
    ('point = [1.3, 0.0]\nnormal = [-1.0, 0.0]\nstiffness = 1e4\nspring = 3.0', "", "[environment.walls[0]].spring: unknown"),
    ('point = [1.3, 0.0]\nnormal = [-1.0, 0.0]\nstiffness = 1e4', '[simulation]\nmethod = "RK4"\n', None),
])  # fmt: skip
def test_bad_walls_are_refused_naming_the_key_and_nothing_is_written(tmp_path, wall, extra, message):
    text = WALL_TOML + f"\n[[environment.walls]]\n{wall}\n"
    text += extra
    path = tmp_path / "wall.toml"
    path.write_text(text)
    result = rrarm_cli("run", path, "--out", tmp_path / "out", "--no-animation")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert (message or "[simulation].method: walls need an adaptive method") in result.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.slow  # compiles a loop of its own (about a minute on a new machine)
def test_the_explorer_refuses_walls_naming_the_key_and_the_sweep_runs_them_on_the_loop_with_walls(tmp_path):
    scenario = tmp_path / "free_law.toml"
    scenario.write_text('[initial]\nq_deg = [-60.0, 120.0]\n[[environment.walls]]\npoint = [1.4, 0.0]\n'
                        'normal = [-1.0, 0.0]\nstiffness = 5000.0\n')  # fmt: skip
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'base = "{scenario.name}"\n[grid]\nwn = [3.0, 5.0]\n')
    result = rrarm_cli("explore", scenario, "--no-browser", "--out", tmp_path / "e.html")
    assert result.returncode == 2 and "[[environment.walls]]: a Kelvin-Voigt wall is not run by" in result.stderr
    # The compiled batch runs them, each contact located inside its step (tests/test_wall_sweeps.py), each run
    # judged as `rrarm run` judges it.
    result = rrarm_cli("sweep", sweep, "--out", tmp_path / "s")
    assert result.returncode == 0 and "2 runs (grid), 2 completed" in result.stdout, result.stdout + result.stderr
    assert json.loads((tmp_path / "s" / "summary.json").read_text())["kernel"] == "contact"


@pytest.mark.slow
def test_mujoco_presses_the_exported_wall_to_the_same_force_and_position():
    # validation/crosscheck_contact.py: the scenario's arm and wall exported to MJCF (a plate on a slide joint),
    # pressed on by the same controller in MuJoCo.
    import importlib.util

    spec = importlib.util.spec_from_file_location("crosscheck_contact", REPO / "validation" / "crosscheck_contact.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    c = module.crosscheck()
    assert c["mujoco"]["speed"] < 1e-4  # at rest on the wall
    assert c["force_error"] <= c["tolerance"] and c["position_error"] <= c["tolerance"]
    assert c["onset_steps"] <= 1.0  # within one MuJoCo step of the onset rrarm locates
    assert c["run"].verdict.passed


def test_the_urdf_export_refuses_walls_and_the_mjcf_carries_them(tmp_path):
    result = rrarm_cli("export", INTERACTION / "press_compliance.toml", "--format", "urdf", "-o", tmp_path / "a.urdf")
    assert result.returncode == 2 and "[environment]: URDF has no contact model" in result.stderr
    result = rrarm_cli("export", INTERACTION / "press_compliance.toml", "--format", "mjcf", "-o", tmp_path / "a.xml")
    text = (tmp_path / "a.xml").read_text()
    assert result.returncode == 0 and 'type="slide"' in text and 'stiffness="10000.0"' in text


def test_a_hunt_crossley_wall_has_no_force_jump_at_impact_and_the_same_rest():
    # f_n = k delta + c delta delta': zero at delta = 0 whatever the speed, so the force rises from 0 at the onset
    # (a Kelvin-Voigt wall jumps to c delta'); at rest delta' = 0 and the steady state is the same closed form.
    ctrl = rrarm.OperationalSpacePDController(ARM, rrarm.FixedPoint((1.321, 0.8)), kp=(500.0, 500.0), kd=(100.0, 100.0))
    onset_force = {}
    for law, damping in (("kelvin_voigt", 50.0), ("hunt_crossley", 5e4)):
        wall = dataclasses.replace(WALL, law=law, damping=damping)
        impact = rrarm.simulate(ARM, ctrl, Q0, [0.0, 0.0], 0.6, environment=Environment((wall,)), output_rate=2e4)
        (onset,) = impact.contact.events
        onset_force[law] = impact.contact.normal_force[np.flatnonzero(impact.t > onset.t)[0], 0]
        rest = rrarm.simulate(ARM, ctrl, Q0, [0.0, 0.0], 6.0, environment=Environment((wall,)))
        assert rest.contact.exerted_force[-1] == pytest.approx([10.0, 0.0], rel=1e-9)
    assert onset_force["kelvin_voigt"] > 10.0 * onset_force["hunt_crossley"]


def test_the_ellipses_closed_forms_are_the_jacobians_singular_values():
    rng = np.random.default_rng(7)
    from helpers import random_arm

    for _ in range(20):
        arm = random_arm(rng)
        q = rng.uniform(-np.pi, np.pi, size=(50, 2))
        semi, angle = arm.velocity_ellipse(q)
        jac = arm.jacobian(q)
        u, sigma, _ = np.linalg.svd(jac)
        assert np.allclose(semi, sigma, rtol=1e-12, atol=1e-12)
        assert np.allclose(arm.manipulability(q), semi[:, 0] * semi[:, 1], rtol=1e-12, atol=1e-14)
        assert np.allclose(arm.manipulability(q), np.sqrt(np.linalg.det(jac @ np.swapaxes(jac, 1, 2))), rtol=1e-9)
        major = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
        assert np.allclose(np.abs(np.einsum("ni,ni->n", major, u[:, :, 0])), 1.0, atol=1e-8)  # the same axis
        force, force_angle = arm.force_ellipse(q)
        assert np.allclose(force, 1.0 / sigma, rtol=1e-12) and np.array_equal(force_angle, angle)
        # A force f = J^-T tau with |tau| = 1 reaches 1 / sigma_i along axis i.
        tau = np.einsum("nij,nj->ni", np.swapaxes(jac, 1, 2), major * force[:, :1])
        assert np.allclose(np.hypot(*tau.T), 1.0, rtol=1e-9)


def test_the_animation_draws_the_walls_the_force_arrow_and_the_ellipses(press):
    from rrarm.viz.animation import ArmAnimator

    animator = ArmAnimator(press.result, press.scenario.arm, press.scenario.reference, width_px=320, height_px=320,
                           ellipses=True)  # fmt: skip
    artists = animator.update_artists(3.0)
    assert animator.force_arrow in artists and animator.velocity_ellipse in artists
    q = np.array([np.interp(3.0, press.result.t, press.result.q[:, i]) for i in range(2)])
    semi, angle = press.scenario.arm.velocity_ellipse(q)
    assert animator.velocity_ellipse.width == pytest.approx(2 * animator._velocity_scale * semi[0])
    assert animator.force_ellipse.height == pytest.approx(2 * animator._force_scale / semi[1])
    assert animator.velocity_ellipse.angle == pytest.approx(np.degrees(angle))
    # The arrow is the wall's force on the tip (10 N along +x pushes back along -x), at the tip.
    assert animator.force_arrow.U[0] < 0.0 and animator.force_arrow.V[0] == pytest.approx(0.0, abs=1e-9)
    assert np.asarray(animator.frame(3.0)).shape == (320, 320, 4)


def test_metrics_json_states_what_the_gains_make_of_the_contact(wipe, press):
    from rrarm.io.documents import metrics_document

    (design,) = metrics_document(wipe)["contact"]["design_per_wall"]
    # M_d = 1 kg, K_P = 25 N/m, K_D = 10 N s/m on k = 5000 N/m: wn_c = sqrt(5025), zeta_c = 10 / (2 sqrt(5025)).
    assert design["wn_contact_rad_s"] == pytest.approx(np.sqrt(5025.0))
    assert design["zeta_contact"] == pytest.approx(10.0 / (2.0 * np.sqrt(5025.0)))
    assert metrics_document(press)["contact"]["design_per_wall"] is None  # compliance: no such design


def _trapezoid(t, values):
    return np.concatenate([[0.0], np.cumsum(0.5 * (values[1:] + values[:-1]) * np.diff(t))])


def _power_balance(output_rate: float):
    """The balances of a soft PD flung at a wall, bouncing and sliding along it with friction, sampled at
    ``output_rate``: (the arm's largest imbalance / the motors' work, each contact's imbalance / its work)."""
    ctrl = rrarm.OperationalSpacePDController(ARM, rrarm.FixedPoint((1.2, 0.4)), kp=(50.0, 50.0), kd=(1.0, 1.0))
    wall = dataclasses.replace(WALL, damping=0.0, friction=0.3)
    result = rrarm.simulate(ARM, ctrl, Q0, [2.0, 1.0], 1.5, environment=Environment((wall,)), output_rate=output_rate)
    log, t = result.contact, result.t
    into_walls = _trapezoid(t, np.einsum("ni,ni->n", log.exerted_force, result.pd))
    motors = _trapezoid(t, np.einsum("ni,ni->n", result.tau, result.qd))
    energy = ARM.kinetic_energy(result.q, result.qd) + ARM.potential_energy(result.q)
    arm_balance = np.max(np.abs(motors - into_walls - (energy - energy[0]))) / np.max(np.abs(motors))
    v_t = result.pd @ np.asarray(wall.tangent)
    friction = wall.friction * log.normal_force[:, 0] * np.tanh(v_t / wall.friction_velocity) * v_t
    dissipated = _trapezoid(t, np.where(log.contact[:, 0], friction, 0.0))
    times = [e.t for e in log.events]
    assert len(times) >= 4 and np.max(np.abs(v_t[log.contact[:, 0]])) > 0.1  # it bounces, and slides
    contacts = []
    for start, stop in zip(times[::2], times[1::2]):
        inside = np.flatnonzero((t > start) & (t < stop))
        i, j = inside[0], inside[-1]
        work = into_walls[j] - into_walls[i]
        stored = 0.5 * wall.stiffness * (log.penetration[j, 0] ** 2 - log.penetration[i, 0] ** 2)
        contacts.append(abs(work - stored - (dissipated[j] - dissipated[i])) / abs(work))
    return arm_balance, max(contacts)


@pytest.mark.slow
def test_the_power_balance_of_the_arm_and_the_walls_closes():
    # The motors' work = the arm's energy + the work into the walls, and, over each contact, the work into a
    # Kelvin-Voigt wall = its spring's energy + the friction's dissipation, by the trapezoid rule on the samples.
    # The wall has no damper here: a damper's force jumps at the onset, and the rule across a jump errs by the
    # jump times a step; without it every power is continuous, and the balances close as the rule's O(step^2).
    coarse, fine = _power_balance(20_000.0), _power_balance(40_000.0)
    for c, f in zip(coarse, fine):
        assert f < 5e-6 and c / f > 3.0  # halving the step at least quarters it: the rule's error, not physics


# ---------------------------------------------------------------- sampled-data control and a noisy force sensor


def _sampled(name, duration=3.0, **extra):
    data = tomllib.loads((INTERACTION / name).read_text())
    data["controller"]["rate"] = 200.0
    data["simulation"] = {"duration": duration}
    data.update(extra)
    return rrarm.run_scenario(rrarm.parse_scenario(data, origin=name))


def test_sampled_control_against_a_wall_holds_the_torque_and_still_stops_at_each_contact():
    run = _sampled("press_compliance.toml")
    result = run.result
    assert result.settings.method == "zero-order hold + DOP853 between ticks" and result.control.t.size == 600
    # The held torque at each sample is the last tick's; the contact's onset is an event between ticks.
    i = np.searchsorted(result.t, 1.0)
    tick = np.searchsorted(result.control.t, result.t[i], side="right") - 1
    assert np.array_equal(result.tau[i], result.control.tau[tick])
    (onset,) = [e for e in result.contact.events if e.kind == "onset"]
    assert onset.t * 200.0 % 1.0 != 0.0  # not at a tick: located by the solver
    # A held torque rests where the continuous law does (the same equilibrium), so its closed form still applies.
    checks = {c.name: c for c in run.verdict.checks}
    assert run.verdict.passed and checks["steady_force"].measured < 1e-6 and checks["steady_position"].passed


@pytest.mark.slow
def test_the_force_sensor_noise_is_its_own_stream_and_the_law_reads_it():
    noise = {"force_std": 0.5, "seed": 4}
    quiet, noisy = _sampled("press_compliance.toml", 1.0), _sampled("press_compliance.toml", 1.0, noise=noise)
    # Compliance control reads the joints only: the same run, its log's force differing by the sensor's noise.
    assert np.array_equal(quiet.result.q, noisy.result.q)
    deviation = noisy.result.control.h_measured - quiet.result.control.h_measured
    expected = rrarm.MeasurementNoise(force_std=0.5, seed=4).force_deviations(200)
    assert deviation == pytest.approx(expected, abs=1e-12) and 0.4 < float(np.std(expected)) < 0.6
    assert np.array_equal(rrarm.MeasurementNoise(q_std=1e-3, seed=4).deviations(5),
                          rrarm.MeasurementNoise(q_std=1e-3, force_std=0.5, seed=4).deviations(5))  # fmt: skip
    # Impedance control with the sensor reads it: its torque moves with the noise, and its equation (the
    # continuous law's) is not held against a held, noisy torque.
    run = _sampled("circle_impedance.toml", 6.0, noise=noise)
    checks = {c.name: c for c in run.verdict.checks}
    assert checks["matches_impedance"].passed is None and "sampled-data control" in checks["matches_impedance"].reason
    assert run.result.control.h_measured.shape == (1200, 2)


def test_a_force_sensor_without_walls_or_a_rate_is_refused(tmp_path):
    data = tomllib.loads((REPO / "scenarios" / "vertical.toml").read_text())
    data["controller"]["rate"] = 500.0
    data["noise"] = {"force_std": 0.1}
    with pytest.raises(rrarm.ScenarioError, match=r"\[noise\]\.force_std: the force sensor reads the walls' force"):
        rrarm.parse_scenario(data)
    data = tomllib.loads((INTERACTION / "press_compliance.toml").read_text())
    data["noise"] = {"force_std": 0.1}
    with pytest.raises(rrarm.ScenarioError, match=r"\[noise\]: measurement noise needs sampled-data control"):
        rrarm.parse_scenario(data)


def test_a_graze_within_one_step_is_an_onset_and_a_loss():
    # The exercise's circle (from its top) touches x = 1.5 m at t = 3 pi / 2; a wall 0.1 um inside that: the tip
    # is in it for 2 acos(1 - 2e-7) / omega = 1.26 ms, within one of the solver's steps.
    arm = rrarm.RRArm(g=9.81)
    reference = rrarm.Circle(phase=np.pi / 2)
    q0 = arm.inverse_kinematics(np.array([1.0, 1.5]))
    wall = Environment((Wall(point=(1.5 - 1e-7, 0.0), normal=(-1.0, 0.0), stiffness=5000.0),))
    result = rrarm.simulate(arm, rrarm.OperationalSpaceController(arm, reference), q0,
                            np.linalg.solve(arm.jacobian(q0), reference(0.0)[1]), 5.0, environment=wall)  # fmt: skip
    onset, loss = result.contact.events
    half = np.arccos(1.0 - 2e-7)
    assert (onset.kind, loss.kind) == ("onset", "loss")
    assert onset.t == pytest.approx(1.5 * np.pi - half, abs=1e-6) and loss.t - onset.t == pytest.approx(2 * half, rel=1e-2)
    # DOP853's steps (12 evaluations each, about 25 ms here) are over ten times the graze: both ends of the step
    # lie outside the wall, and the turn of the approach inside it is what shows the contact.
    assert 12 * 5.0 / result.settings.function_evaluations > 10 * (loss.t - onset.t)


def test_a_comparison_with_walls_tabulates_the_contact_force(press):
    from rrarm.io.documents import COMPARISON_COLUMNS, comparison_columns, comparison_markdown, comparison_rows

    free = rrarm.run_scenario(rrarm.load_scenario(REPO / "scenarios" / "horizontal.toml"))
    assert comparison_columns([free]) is COMPARISON_COLUMNS  # free space only: the tracking table as it was
    rows = comparison_rows([press, free])
    assert rows[0]["final_normal_force_n"] == pytest.approx(10.0, rel=1e-9) and rows[1]["final_normal_force_n"] is None
    table = comparison_markdown([press, free]).splitlines()
    assert "final normal force [N]" in table[0] and table[3].split(" | ")[-2] == "-"
