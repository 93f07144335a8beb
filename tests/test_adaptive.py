"""The Slotine-Li adaptive controllers against their own theory.

V = 1/2 sigma' B sigma + 1/2 pi_err' Gamma^-1 pi_err never grows, and V(0) - V(t) equals the energy
the law dissipates (sigma' K_D sigma, plus the plant's friction, minus what saturation takes), which
the integrator computes beside the motion: the balance holds to its tolerance, and breaks when any
part (the plant's parameters in V, say) is wrong. On the persistently exciting trajectory the
estimates move towards the plant's parameters.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from helpers import EXERCISE_Q0, rrarm_cli

import rrarm
from rrarm.kinds.controllers import AdaptiveOperationalSettings, ControllerSettings
from rrarm.analysis.adaptive import dissipation_integrand, energy_balance
from rrarm.studies.experiment import ENERGY_BALANCE_TOLERANCE
from rrarm.control.adaptive import AdaptiveController
from rrarm.model.regressor import base_parameters
from rrarm.sim.result import SimulationResult

REPO = Path(__file__).resolve().parents[1]
EXCITATION = REPO / "scenarios" / "identification" / "excitation.toml"


@pytest.fixture(scope="module")
def excited():
    """The adaptive operational-space law on the designed excitation for 6 s, from the 20 % wrong model."""
    base = rrarm.load_scenario(EXCITATION)
    law = AdaptiveOperationalSettings(kd=40.0, sliding_gain=(2.0, 2.0))
    controller = ControllerSettings(type="adaptive_operational", law=law, torque_limit=base.controller.torque_limit,
                                    model=base.controller.model)  # fmt: skip
    scenario = dataclasses.replace(base, controller=controller, noise=None,
                                   simulation=dataclasses.replace(base.simulation, duration=6.0))  # fmt: skip
    return rrarm.run_scenario(scenario)


def test_energy_balance_holds_to_the_integrators_tolerance_and_v_never_grows(excited):
    assert excited.result.success
    checks = {c.name: c for c in excited.verdict.checks}
    assert checks["energy_balance"].passed and checks["lyapunov_non_increasing"].passed
    assert excited.energy.relative_residual < ENERGY_BALANCE_TOLERANCE
    assert np.all(np.diff(excited.energy.lyapunov_j) <= 1e-9 * excited.energy.lyapunov_j[0])
    assert excited.energy.lyapunov_j[-1] < 0.3 * excited.energy.lyapunov_j[0]


def test_the_balance_has_teeth(excited):
    # V built with a plant 5 % lighter on link 2 than the one simulated: the balance no longer closes.
    wrong = dataclasses.replace(excited.result, arm=dataclasses.replace(excited.result.arm, m2=0.95))
    assert energy_balance(wrong, excited.controller).relative_residual > 1e-3
    # The quadrature of the samples, instead of the integrator's integral, is only as good as 100 Hz allows.
    sampled = dataclasses.replace(excited.result, integrals=None)
    assert energy_balance(sampled, excited.controller).relative_residual > 10 * excited.energy.relative_residual


def test_estimates_move_towards_the_plant_on_a_persistently_exciting_reference(excited):
    truth = base_parameters(excited.scenario.plant)
    error = np.linalg.norm((excited.result.controller_state - truth) / truth, axis=1)
    assert error[-1] < 0.7 * error[0]
    assert excited.result.controller_state_names[0] == "alpha_hat"


def test_joint_space_law_under_saturation_still_balances():
    plant = rrarm.RRArm(g=9.81, fv1=0.3, fc2=0.2)
    model = dataclasses.replace(plant, m2=1.2, fv1=0.0, fc2=0.0)
    controller = AdaptiveController(model, rrarm.Circle(), space="joint", kd=40.0, sliding_gain=2.0)
    result = rrarm.simulate(plant, controller, EXERCISE_Q0, [0.0, 0.0], 3.0, torque_limit=30.0,
                            integrand=dissipation_integrand(plant, controller))  # fmt: skip
    assert result.success and np.any(result.tau != result.tau_demand)  # it saturated
    balance = energy_balance(result, controller)
    assert balance.saturated and balance.relative_residual < ENERGY_BALANCE_TOLERANCE


def test_an_adaptive_controller_refuses_what_it_cannot_do(tmp_path):
    controller = AdaptiveController(rrarm.RRArm(), rrarm.Circle())
    with pytest.raises(TypeError, match="torque_and_rate"):
        controller(0.0, EXERCISE_Q0, [0.0, 0.0])
    with pytest.raises(ValueError, match="continuous control only"):
        rrarm.simulate(rrarm.RRArm(), controller, EXERCISE_Q0, [0.0, 0.0], 1.0, control_rate=100.0)
    with pytest.raises(ValueError, match="adaptation_gain must be"):
        AdaptiveController(rrarm.RRArm(), rrarm.Circle(), adaptation_gain=(1.0, 2.0))
    scenario = tmp_path / "a.toml"
    for controller_table, message in (('type = "adaptive_joint"\nrate = 200.0', "runs under continuous control"),
                                      ('type = "adaptive_operational"\nwn = 5.0', "does not take wn"),
                                      ('type = "adaptive_joint"\nadaptation_gain = [1.0, 2.0]', "one per base parameter"),
                                      ('sliding_gain = 2.0', "used by adaptive_operational, adaptive_joint, sliding_mode")):  # fmt: skip
        scenario.write_text(f"[initial]\nq_deg = [-60.0, 120.0]\n[controller]\n{controller_table}\n")
        result = rrarm_cli("run", str(scenario), "--out", str(tmp_path / "out"))
        assert result.returncode == 2 and message in result.stderr, result.stderr
    scenario.write_text('[initial]\nq_deg = [-60.0, 120.0]\n[controller]\ntype = "adaptive_joint"\n')
    refused = rrarm_cli("explore", str(scenario), "--no-browser", "--out", str(tmp_path / "x.html"))
    assert refused.returncode == 2 and "the joint-space adaptive controller is not run by `rrarm explore`" in refused.stderr


def test_the_estimates_are_in_the_csv_and_the_report(tmp_path):
    scenario = tmp_path / "adaptive.toml"
    scenario.write_text('name = "adaptive"\n[arm]\nplane = "vertical"\n[initial]\nq_deg = [-60.0, 120.0]\n'
                        '[controller]\ntype = "adaptive_operational"\n[controller.model.relative_error]\nm2 = 0.2\n'
                        '[simulation]\nduration = 1.0\n')  # fmt: skip
    result = rrarm_cli("run", str(scenario), "--out", str(tmp_path / "out"), "--no-animation")
    assert result.returncode in (0, 1) and "energy balance of V" in result.stdout, result.stderr
    columns = SimulationResult.read_csv(tmp_path / "out" / "timeseries.csv")
    assert columns["alpha_hat"][0] == pytest.approx(base_parameters(rrarm.load_scenario(scenario).arm_hat)[0])
    assert (tmp_path / "out" / "adaptation.png").stat().st_size > 10_000
    assert "adaptation.png" not in (tmp_path / "out" / "report.html").read_text()  # embedded, not linked
    assert "Adaptive control: the estimates" in (tmp_path / "out" / "report.html").read_text()


@pytest.mark.slow
def test_an_adaptation_gain_of_zero_freezes_a_parameter_and_the_balance_still_closes():
    base = rrarm.load_scenario(EXCITATION)
    plant = base.plant
    gain = np.array(AdaptiveController(plant, base.reference).adaptation_gain)
    for frozen_model, frozen in ((dataclasses.replace(base.controller.model, m1=plant.m1), [3]),  # gamma1 exact
                                 (base.controller.model, [3, 4])):  # gamma1, gamma2 20 % off, held there
        g = gain.copy()
        g[frozen] = 0.0
        law = AdaptiveOperationalSettings(kd=40.0, sliding_gain=(2.0, 2.0), adaptation_gain=tuple(g))
        controller = ControllerSettings(type="adaptive_operational", law=law, model=frozen_model)
        scenario = dataclasses.replace(base, controller=controller, noise=None,
                                       simulation=dataclasses.replace(base.simulation, duration=3.0))  # fmt: skip
        run = rrarm.run_scenario(scenario)
        states = run.result.controller_state
        assert np.all(states[:, frozen] == states[0, frozen])  # frozen: not adapted at all
        assert np.any(states[-1, 5:] != states[0, 5:])  # the others move
        rows = {c.name: c for c in run.verdict.checks}
        assert rows["energy_balance"].passed, rows["energy_balance"]
        assert run.energy.relative_residual < 1e-8
        mismatched = not np.allclose(base_parameters(frozen_model)[frozen], base_parameters(plant)[frozen])
        assert run.energy.frozen_mismatch == mismatched
        assert (rows["lyapunov_non_increasing"].passed is None) == mismatched
    with pytest.raises(rrarm.ScenarioError, match="must be one number >= 0 or nine"):
        rrarm.parse_scenario({"initial": {"q_deg": [-60.0, 120.0]},
                              "controller": {"type": "adaptive_joint", "adaptation_gain": -1.0}})  # fmt: skip


@pytest.mark.slow
def test_the_default_adaptive_gains_beat_plain_feedback_linearization_on_a_20_percent_mass_error():
    # The issue: the former defaults tracked worse (35 mm) with a 501 N m peak against 43 mm and 116 N m.
    def loop(kind):
        scenario = rrarm.parse_scenario({"initial": {"q_deg": [-60.0, 120.0]}, "arm": {"plane": "vertical"},
                                         "controller": {"type": kind, "model": {"relative_error": {"m1": 0.2, "m2": 0.2}}}})
        return rrarm.run_scenario(scenario).verdict.loop

    plain, adaptive = loop("operational_space"), loop("adaptive_operational")
    assert adaptive.steady_state_rms_error_m < 0.2 * plain.steady_state_rms_error_m
    assert max(adaptive.peak_torque_n_m) < max(plain.peak_torque_n_m)


@pytest.mark.slow
def test_the_projection_keeps_the_estimates_physical_and_the_balance_counts_what_it_took():
    from rrarm.studies.experiment import build_controller
    from rrarm.model.regressor import mass_matrix_margin

    # 3 s: the textbook law has driven a friction estimate to -0.14 N m by then (-0.19 at 10 s).
    document = {"initial": {"q_deg": [-60.0, 120.0]}, "arm": {"plane": "vertical"}, "simulation": {"duration": 3.0},
                "controller": {"type": "adaptive_operational", "model": {"relative_error": {"m1": 0.2, "m2": 0.2}}}}
    free = rrarm.run_scenario(rrarm.parse_scenario(document))
    assert free.result.controller_state[:, 5:].min() < -0.05  # on the circle the textbook law drives friction < 0
    document["controller"]["projection"] = True
    scenario = rrarm.parse_scenario(document)
    projected = rrarm.run_scenario(scenario)
    states = projected.result.controller_state
    assert states[:, 5:].min() > -1e-9  # held at the boundary, to the integrator's step
    assert min(mass_matrix_margin(z) for z in states[::50]) > 0.0
    assert projected.verdict.checks[[c.name for c in projected.verdict.checks].index("energy_balance")].passed
    # The balance's projection term has teeth: without it the same run misses by a few percent of V(0).
    controller = build_controller(scenario)
    blind = dissipation_integrand(scenario.plant, dataclasses.replace(controller, projection=False))
    result = rrarm.simulate(scenario.plant, controller, scenario.q0, scenario.qd0, 3.0, integrand=blind)
    assert energy_balance(result, controller).relative_residual > 1e-3
