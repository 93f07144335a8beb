"""The n-link Slotine-Li law and its regressor, held to their theory.

The regressor Y(q, q', q_r', q_r'') pi is checked against the arm's own B, C (its Christoffel symbols) and N on
2 to 7 random links, against the two-link closed form written out by hand in `rrarm.model.regressor`, and for
minimality by its rank. The law is checked by what Slotine and Li prove: the sliding surface sigma = 0 is invariant
(with the exact model, a start on it stays on it and nothing is learnt), V never grows, and V(t) - V(0) equals
minus the dissipation the theory names, which the integrator carries beside the motion; the numerical derivative
of V on the samples agrees with that dissipation rate, a check that does not go through the integral. A frozen
parameter's error and a plant outside the regressor are said, not failed.
"""

import math

import numpy as np
import pytest

from helpers import rrarm_cli
from test_planar_scenarios import BASE, CIRCLE, ON_CIRCLE_DEG, _file

import rrarm
from rrarm.analysis.planar_adaptive import planar_energy_balance
from rrarm.control.clik import ClikSettings, closed_loop_inverse_kinematics
from rrarm.model.planar import Link, PlanarArm, preset
from rrarm.model.planar_regressor import (
    planar_base_parameter_names,
    planar_base_parameters,
    planar_slotine_li_regressor,
)
from rrarm.model.regressor import base_parameters, slotine_li_regressor
from rrarm.model.uncertainty import with_link_errors

Q0 = np.radians(ON_CIRCLE_DEG)
DURATION = 1.0  # [s]


def _random_arm(rng, n, g=9.81):
    links = []
    for _ in range(n):
        length = rng.uniform(0.3, 1.0)
        links.append(
            Link(length, rng.uniform(0.0, length), rng.uniform(0.5, 5.0), rng.uniform(0.01, 0.5),
                 rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0))
        )  # fmt: skip
    return PlanarArm(tuple(links), g=g)


@pytest.mark.parametrize("n", [2, 3, 5, 7])
def test_the_regressor_times_the_base_parameters_is_the_arm_s_own_b_c_n_and_friction(n):
    rng = np.random.default_rng(n)
    arm = _random_arm(rng, n)
    q, qd, qrd, qrdd = (rng.normal(size=(50, n)) for _ in range(4))
    y = planar_slotine_li_regressor(arm, q, qd, qrd, qrdd)
    assert y.shape == (50, n, 4 * n)
    # C from the arm's Christoffel symbols (its own derivative tensors), so B' - 2C is skew-symmetric for this C.
    expected = (
        np.einsum("kij,kj->ki", arm.mass_matrix(q), qrdd)
        + np.einsum("kij,kj->ki", arm.coriolis_matrix(q, qd), qrd)
        + arm.gravity_torque(q)
        + arm.friction_torque(qrd)
    )
    assert np.max(np.abs(y @ planar_base_parameters(arm) - expected)) <= 1e-12 * np.max(np.abs(expected))
    # q_r = q: the inverse dynamics.
    same = planar_slotine_li_regressor(arm, q, qd, qd, qrdd) @ planar_base_parameters(arm)
    assert np.allclose(same, arm.inverse_dynamics(q, qd, qrdd), rtol=0, atol=1e-12 * np.max(np.abs(same)))


def test_two_links_are_the_hand_written_closed_form_regrouped():
    two = rrarm.RRArm(g=9.81, fv1=0.3, fv2=0.1, fc1=0.2, fc2=0.4)
    arm = PlanarArm.from_two_link(two)
    pi = planar_base_parameters(arm)  # J1, J2, h1, h2, fv1, fv2, fc1, fc2
    l1 = arm.links[0].length
    regrouped = [pi[0] + pi[1], l1 * pi[3], pi[1], two.g * pi[2], two.g * pi[3], pi[4], pi[5], pi[6], pi[7]]
    assert np.allclose(regrouped, base_parameters(two), rtol=1e-14, atol=0)
    rng = np.random.default_rng(0)
    q, qd, qrd, qrdd = (rng.normal(size=(40, 2)) for _ in range(4))
    planar = planar_slotine_li_regressor(arm, q, qd, qrd, qrdd) @ pi
    closed = slotine_li_regressor(q, qd, qrd, qrdd, coulomb_velocity=two.coulomb_velocity) @ base_parameters(two)
    assert np.allclose(planar, closed, rtol=0, atol=1e-12 * np.max(np.abs(closed)))


@pytest.mark.parametrize("n, g, rank", [(3, 9.81, 12), (5, 9.81, 20), (3, 0.0, 11), (7, 0.0, 27)])
def test_the_base_parameters_are_minimal_in_the_vertical_plane_and_h1_acts_through_gravity_alone(n, g, rank):
    rng = np.random.default_rng(7)
    arm = _random_arm(rng, n, g)
    stacked = planar_slotine_li_regressor(arm, *(rng.normal(size=(300, n)) for _ in range(4))).reshape(-1, 4 * n)
    assert np.linalg.matrix_rank(stacked) == rank
    if g == 0.0:  # the one column that vanishes is link 1's first moment
        assert np.all(stacked[:, planar_base_parameter_names(n).index("h1")] == 0.0)


def _path(arm, q0=Q0, duration=DURATION):
    clik = closed_loop_inverse_kinematics(arm, CIRCLE, q0, duration, settings=ClikSettings(gain=10.0))
    return rrarm.JointPath.from_clik(clik, CIRCLE)


def test_with_the_exact_model_a_start_on_the_surface_stays_on_it_and_nothing_is_learnt():
    arm = preset("siciliano_3r", g=9.81)
    path = _path(arm)
    law = rrarm.PlanarAdaptiveController(arm, path, sliding_gain=10.0, kd=2.0, adaptation_gain=5.0)
    q_d, qd_d, _ = path(0.0)
    run = rrarm.simulate_planar(arm, law, q_d, qd_d, DURATION)  # sigma(0) = 0, pi_hat(0) = pi
    _, _, sigma = law.sliding(run.t, run.q, run.qd)
    assert np.max(np.abs(sigma)) < 1e-9  # rad/s: round-off, over a second of the circle
    assert np.max(np.abs(run.controller_state - planar_base_parameters(arm))) < 1e-9
    assert np.max(np.abs(path(run.t)[0] - run.q)) < 1e-10
    rows = {c.name: c for c in rrarm.verify_planar(run).checks}
    for name in ("energy_balance", "lyapunov_non_increasing"):
        assert rows[name].passed is None and "V(0) = 0" in rows[name].reason


def test_v_never_grows_and_its_fall_is_the_dissipation_the_theory_names():
    plant = PlanarArm(preset("siciliano_3r").links, g=9.81)
    plant = PlanarArm(tuple(Link(l.length, l.com, l.mass, l.inertia, 0.2, 0.1) for l in plant.links), g=9.81)
    model = with_link_errors(plant, {"mass": [0.3, -0.2, 0.25], "inertia": [0.2] * 3, "fv": [0.5] * 3})
    law = rrarm.PlanarAdaptiveController(model, _path(model), sliding_gain=10.0, kd=2.0, adaptation_gain=5.0)
    run = rrarm.simulate_planar(plant, law, Q0, np.zeros(3), DURATION)
    balance = planar_energy_balance(run)
    assert balance.lyapunov_j[0] > 0.0 and balance.relative_residual < 1e-6 and balance.max_relative_increase == 0.0
    # The residual is the integrator's: halving the step divides it by RK4's 2^4 (measured 14 at 1 ms -> 0.5 ms;
    # a term missing from the law, the regressor or the integrand would stay).
    finer = rrarm.simulate_planar(plant, law, Q0, np.zeros(3), DURATION, step=0.5e-3)
    assert planar_energy_balance(finer).relative_residual < balance.relative_residual / 8.0
    # Independently of the integral: the samples' derivative of V against minus the dissipation rate.
    integrand = law.theory_integrand(plant)
    k = np.arange(200, run.t.size - 1, 97)
    derivative = (balance.lyapunov_j[k + 1] - balance.lyapunov_j[k - 1]) / (2.0 * run.step)
    rate = np.array([-integrand(run.t[i], run.q[i], run.qd[i], run.controller_state[i]) for i in k])
    assert np.allclose(derivative, rate, rtol=2e-2, atol=1e-4 * abs(rate).max())  # central differences at 1 ms
    # The estimates did move: this is the law learning, not a frozen one.
    assert np.max(np.abs(run.controller_state[-1] - run.controller_state[0])) > 1e-3
    rows = {c.name: c for c in rrarm.verify_planar(run).checks}
    assert rows["energy_balance"].passed and rows["lyapunov_non_increasing"].passed
    assert rows["plant_energy_balance"].passed


def test_a_frozen_wrong_parameter_enters_the_balance_and_v_s_growth_is_said_not_judged():
    arm = preset("siciliano_3r", g=9.81)
    model = with_link_errors(arm, {"mass": [0.2] * 3})
    gains, h2 = np.full(12, 5.0), planar_base_parameter_names(3).index("h2")
    gains[h2] = 0.0  # frozen at the model's wrong value
    law = rrarm.PlanarAdaptiveController(model, _path(model), sliding_gain=10.0, kd=2.0, adaptation_gain=gains)
    run = rrarm.simulate_planar(arm, law, Q0, np.zeros(3), DURATION)
    assert np.all(run.controller_state[:, h2] == run.controller_state[0, h2])
    rows = {c.name: c for c in rrarm.verify_planar(run).checks}
    assert rows["energy_balance"].passed, rows["energy_balance"]
    assert rows["lyapunov_non_increasing"].passed is None and "frozen" in rows["lyapunov_non_increasing"].reason


def test_a_plant_outside_the_regressor_is_said_not_failed():
    arm = preset("siciliano_3r", g=9.81)
    coulomb = tuple(Link(l.length, l.com, l.mass, l.inertia, 0.0, 0.5) for l in arm.links)
    plant = PlanarArm(coulomb, g=9.81, coulomb_velocity=0.05)
    model = PlanarArm(coulomb, g=9.81, coulomb_velocity=0.01)
    law = rrarm.PlanarAdaptiveController(model, _path(model, duration=0.2), kd=2.0)
    run = rrarm.simulate_planar(plant, law, Q0, np.zeros(3), 0.2)
    rows = {c.name: c for c in rrarm.verify_planar(run).checks}
    assert rows["energy_balance"].passed is None and "Coulomb smoothing" in rows["energy_balance"].reason


def test_the_law_refuses_gains_of_the_wrong_shape_naming_them():
    arm, path = preset("siciliano_3r"), rrarm.JointPath([0.0, 1.0], [[0.0] * 3] * 2, [[0.0] * 3] * 2)
    with pytest.raises(ValueError, match="adaptation_gain must be one finite number >= 0 or 12, one per base"):
        rrarm.PlanarAdaptiveController(arm, path, adaptation_gain=[1.0] * 9)
    with pytest.raises(ValueError, match=r"kd must be one finite number > 0 N m s/rad or one per joint \(3\)"):
        rrarm.PlanarAdaptiveController(arm, path, kd=-1.0)
    with pytest.raises(TypeError, match="has state"):
        rrarm.PlanarAdaptiveController(arm, path)(0.0, [0.0] * 3, [0.0] * 3)


def _adaptive_file(tmp_path, **controller):
    document = {
        **BASE,
        "initial": {"q_deg": ON_CIRCLE_DEG},
        "simulation": {"duration": 0.2},
        "controller": {"type": "adaptive_joint", "kd": 2.0, **controller},
    }
    return _file(tmp_path, document, "adaptive")


@pytest.mark.parametrize("controller, fragment", [
    ({"projection": True}, "[controller].projection: keeps the two-link estimates in their physical set"),
    ({"adaptation_gain": [1.0] * 8 + [2.0]}, "[controller].adaptation_gain: on an arm of 3 or more links give one number"),
    ({"elbow": "down"}, "[controller].elbow: is the two-link inverse kinematics' branch"),
    ({"sliding_gain": [5.0, 6.0]}, "[controller].sliding_gain: on an arm of 3 or more links give one number"),
])  # fmt: skip
def test_what_the_n_link_adaptive_law_cannot_take_is_refused_naming_the_key(tmp_path, controller, fragment):
    out = rrarm_cli("run", _adaptive_file(tmp_path, **controller), "--out", tmp_path / "out")
    assert out.returncode == 2 and fragment in out.stderr and out.stderr.count("\n") == 1, out.stderr
    assert not (tmp_path / "out").exists()


def test_rrarm_run_writes_the_estimates_and_the_dissipation_with_their_units(tmp_path):
    out = rrarm_cli("run", _adaptive_file(tmp_path, adaptation_gain=3.0), "--out", tmp_path / "out", "--no-animation")
    assert out.returncode in (0, 1) and "energy_balance" in out.stdout, out.stdout + out.stderr
    import json

    columns = {c["name"]: c for c in json.loads((tmp_path / "out" / "timeseries.columns.json").read_text())["columns"]}
    assert columns["J3_hat"]["unit"] == "kg m^2" and columns["h1_hat"]["unit"] == "kg m"
    assert columns["fc2_hat"]["unit"] == "N m" and columns["dissipated"]["unit"] == "J"
    assert not any(c.get("described_by_suffix") for c in columns.values())
    table = np.genfromtxt(tmp_path / "out" / "timeseries.csv", delimiter=",", names=True)
    arm = preset("siciliano_3r", g=9.81)
    assert math.isclose(table["J1_hat"][0], planar_base_parameters(arm)[0], rel_tol=1e-15)


@pytest.mark.slow
def test_a_grid_over_an_adaptive_base_judges_each_point_by_the_law_s_own_balance(tmp_path):
    base = _adaptive_file(tmp_path)
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'name = "gains"\nbase = "{base.name}"\n[grid]\nadaptation_gain = [1.0, 10.0]\n')
    out = rrarm_cli("sweep", sweep, "--out", tmp_path / "out")
    assert out.returncode == 0, out.stdout + out.stderr
    import csv
    import json

    with (tmp_path / "out" / "runs.csv").open() as table:
        rows = list(csv.DictReader(table))
    alone = rrarm_cli("run", _adaptive_file(tmp_path, adaptation_gain=10.0), "--out", tmp_path / "alone", "--no-animation")
    assert alone.returncode in (0, 1), alone.stderr
    checks = {c["name"]: c for c in json.loads((tmp_path / "alone" / "metrics.json").read_text())["checks"]}
    for name in ("energy_balance", "lyapunov_non_increasing"):
        assert math.isclose(float(rows[1][f"check_{name}"]), checks[name]["measured"], rel_tol=1e-5, abs_tol=1e-15)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["checks"]["energy_balance"]["PASS"] == 2, summary["checks"]["energy_balance"]
