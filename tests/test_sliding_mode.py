"""Sliding-mode control in the operational space: the law's closed loop, its reaching condition and layer bound."""

import dataclasses

import numpy as np
import pytest

import rrarm
from rrarm.analysis.sliding_mode import sliding_mode_checks, sliding_surface
from rrarm.config.scenario import parse_scenario
from rrarm.control.sliding_mode import SlidingModeController

from helpers import EXERCISE_Q0, rrarm_cli

VERTICAL = rrarm.RRArm(g=9.81)


def test_with_the_exact_model_the_sliding_variable_obeys_its_law():
    law = SlidingModeController(VERTICAL, rrarm.Circle())
    result = rrarm.simulate(VERTICAL, law, EXERCISE_Q0, [0.0, 0.0], 4.0)
    s, sd = sliding_surface(result, VERTICAL, law.sliding_gain)
    phi, k = np.asarray(law.boundary_layer), np.asarray(law.switching_gain)
    # s' = -(rho + eta) sat(s / phi) exactly, at every sample, inside and outside the layer.
    np.testing.assert_allclose(sd, -k * np.clip(s / phi, -1.0, 1.0), rtol=0, atol=1e-8)
    checks = {c.name: c for c in sliding_mode_checks(result, VERTICAL, law, 1e-8, continuous=True)}
    # Outside the layer |s| shrinks at K = 3 m/s^2, eta = 1 below it: the margin is -rho = -2 m/s^2.
    assert checks["reaching_condition"].passed and checks["reaching_condition"].measured == pytest.approx(-2.0, abs=1e-6)
    assert checks["boundary_layer_bound"].passed


@pytest.mark.slow
def test_a_model_error_within_rho_keeps_the_reaching_condition_and_the_layers_bound():
    model = dataclasses.replace(VERTICAL, m1=1.2, m2=1.2)
    law = SlidingModeController(model, rrarm.Circle())
    result = rrarm.simulate(VERTICAL, law, EXERCISE_Q0, [0.0, 0.0], 6.0)
    checks = {c.name: c for c in sliding_mode_checks(result, VERTICAL, law, 1e-8, continuous=True)}
    assert checks["reaching_condition"].passed and checks["reaching_condition"].measured < -0.5
    assert checks["boundary_layer_bound"].passed
    # Once the transient inside the layer has decayed, each axis stays within phi / Lambda = 2 mm, and the
    # model error keeps it off zero (the layer's price against the ideal law's chattering).
    late = result.t > 4.5
    assert np.all(np.abs(result.e[late]) <= np.asarray(law.error_bound_m))
    assert np.max(np.abs(result.e[late])) > 1e-5


def test_a_rho_below_the_model_error_breaks_the_reaching_condition_and_the_verdict_says_so():
    scenario = parse_scenario({"initial": {"q_deg": [-60.0, 120.0]}, "arm": {"plane": "vertical"},
                               "controller": {"type": "sliding_mode", "disturbance_bound": 0.05,
                                              "model": {"relative_error": {"m1": 0.2, "m2": 0.2}}},
                               "simulation": {"duration": 6.0}})  # fmt: skip
    run = rrarm.run_scenario(scenario)
    rows = {c.name: c for c in run.verdict.checks}
    assert rows["reaching_condition"].passed is False and rows["reaching_condition"].measured > 0.0
    assert not run.verdict.passed
    # The telling check first, in full, then every other that failed with it, by name.
    assert run.verdict.reason.startswith("reaching_condition: FAIL")
    assert run.verdict.reason.endswith("also FAILed: boundary_layer_bound, settles, final_error, steady_state_rms")


def test_under_sampled_control_its_continuous_checks_are_not_evaluated():
    scenario = parse_scenario({"initial": {"q_deg": [-60.0, 120.0]},
                               "controller": {"type": "sliding_mode", "rate": 1000.0},
                               "simulation": {"duration": 1.0}})  # fmt: skip
    rows = {c.name: c for c in rrarm.run_scenario(scenario).verdict.checks}
    for name in ("reaching_condition", "boundary_layer_bound"):
        assert rows[name].passed is None and "sampled-data" in rows[name].reason


def test_the_law_refuses_bad_gains_naming_them():
    with pytest.raises(ValueError, match="boundary_layer must be two finite numbers > 0 m/s"):
        SlidingModeController(VERTICAL, rrarm.Circle(), boundary_layer=0.0)
    with pytest.raises(ValueError, match="disturbance_bound must be"):
        SlidingModeController(VERTICAL, rrarm.Circle(), disturbance_bound=(1.0, -1.0))


@pytest.mark.slow
def test_rrarm_run_of_a_sliding_mode_scenario(tmp_path):
    scenario = tmp_path / "smc.toml"
    scenario.write_text('[initial]\nq_deg = [-60.0, 120.0]\n[arm]\nplane = "vertical"\n[controller]\n'
                        'type = "sliding_mode"\n[controller.model.relative_error]\nm2 = 0.2\n'
                        '[simulation]\nduration = 8.0\n')  # fmt: skip
    # 8 s: the error enters the 1 mm band at 3.1 s and must then hold it for the last 4 s (the steady-state
    # window, half the run) to count as settled.
    result = rrarm_cli("run", scenario, "--out", tmp_path / "out", "--no-animation")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "reaching_condition" in result.stdout and "to spare)" in result.stdout  # the margin with its meaning
    assert (tmp_path / "out" / "tracking_error.png").is_file()
    bad = tmp_path / "bad.toml"
    bad.write_text('[initial]\nq_deg = [-60.0, 120.0]\n[controller]\ntype = "sliding_mode"\nwn = 5.0\n')
    refused = rrarm_cli("run", bad, "--out", tmp_path / "bad")
    assert refused.returncode == 2 and "[controller].wn: a sliding_mode controller does not take wn" in refused.stderr
