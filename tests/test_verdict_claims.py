"""A verdict judges what the run claims: each check applies where its theory's premise holds, and says so where not."""

import dataclasses

import numpy as np
import pytest

import rrarm
from rrarm.analysis.forced_error import ForcedErrorCompanion, forced_error_check
from rrarm.config.scenario import parse_scenario

from helpers import EXERCISE_Q0

BASE = {"initial": {"q_deg": [-60.0, 120.0]}}


def judged(document, duration=None):
    scenario = parse_scenario({**BASE, **document}, origin="case.toml")
    if duration is not None:
        scenario = dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation, duration=duration))
    run = rrarm.run_scenario(scenario)
    return run, {c.name: c for c in run.verdict.checks}


def test_a_wrong_model_is_held_to_the_forced_equation_and_tracking_decides():
    # The case: a 5 % heavier m2 tracks to 0.3 mm against a 1 cm tolerance; it used to FAIL on the
    # exact-model check.
    run, rows = judged({"controller": {"model": {"relative_error": {"m2": 0.05}}}, "verification": {"tolerance": 1e-2}})
    assert run.verdict.passed, run.verdict.reason
    assert rows["matches_error_dynamics"].passed is None and "not the plant" in rows["matches_error_dynamics"].reason
    assert rows["matches_forced_error_dynamics"].passed and rows["matches_forced_error_dynamics"].measured < 1e-9
    # The closed form of the unforced equation is off by far more: the mismatch is real.
    e_pred, _ = rrarm.predicted_error(run.result.t, run.result.e[0], run.result.ed[0], (25.0, 25.0), (10.0, 10.0))
    assert np.max(np.linalg.norm(run.result.e - e_pred, axis=-1)) > 1e-4
    # The same run against a 1 mm tolerance FAILs on tracking, with the reason in one line.
    strict, _ = judged({"arm": {"plane": "vertical"}, "controller": {"model": {"relative_error": {"m2": 0.2}}}},
                       duration=4.0)  # fmt: skip
    assert not strict.verdict.passed and strict.verdict.reason.startswith(("settles: FAIL", "final_error: FAIL"))
    assert "\n" not in strict.verdict.reason


def test_the_joint_space_law_with_a_wrong_model_meets_its_forced_equation():
    run, rows = judged({"arm": {"plane": "vertical"},
                        "controller": {"type": "joint_computed_torque", "model": {"relative_error": {"m1": 0.2}}}},
                       duration=3.0)  # fmt: skip
    assert rows["matches_forced_error_dynamics"].unit == "rad"
    assert rows["matches_forced_error_dynamics"].passed and rows["matches_forced_error_dynamics"].measured < 1e-9


def test_the_forced_check_fails_when_the_run_departs_from_its_theory():
    # The companion's plant is 2 % off the one simulated: the forced equation it integrates is not this run's.
    plant = rrarm.RRArm(g=9.81)
    model = dataclasses.replace(plant, m2=1.2)
    controller = rrarm.OperationalSpaceController(model, rrarm.Circle())
    p_ref, pd_ref, _ = controller.reference(0.0)
    e0, ed0 = np.asarray(p_ref) - plant.tip_position(EXERCISE_Q0), np.asarray(pd_ref)

    def deviation(companion_plant, rtol):
        companion = ForcedErrorCompanion(companion_plant, controller, "task", e0, ed0)
        result = rrarm.simulate(plant, controller, EXERCISE_Q0, [0.0, 0.0], 3.0, integrand=companion, rtol=rtol,
                                atol=rtol / 10)  # fmt: skip
        return forced_error_check(result, (result.e, result.ed), 1e-8, "task")

    assert deviation(plant, 1e-11).passed
    wrong = deviation(dataclasses.replace(plant, m1=1.02), 1e-11)
    assert not wrong.passed and wrong.measured > 1e-6
    # The deviation is the integrator's: it shrinks as the tolerance does.
    assert deviation(plant, 1e-6).measured > 10 * deviation(plant, 1e-11).measured


def test_sampled_control_is_judged_on_tracking_not_on_the_continuous_closed_form():
    run, rows = judged({"controller": {"rate": 1000.0}}, duration=6.0)
    assert rows["matches_error_dynamics"].passed is None and "sampled-data" in rows["matches_error_dynamics"].reason
    assert run.verdict.passed, run.verdict.reason


def test_a_run_that_stops_early_fails_completed_and_evaluates_nothing_else():
    run, rows = judged({"arm": {"plane": "horizontal"}, "reference": {"center": [0.0, 0.0], "radius": 1.9, "omega": 0.5},
                        "controller": {"kp": 100.0, "kd": 2.0}, "simulation": {"duration": 3.0,
                                                                               "singularity_threshold": 0.1}})  # fmt: skip
    assert run.result.status == "singularity" and not run.verdict.passed
    assert rows["completed"].passed is False and "stopped early" in rows["completed"].description
    assert run.verdict.reason.startswith("completed: FAIL")
    others = [c for name, c in rows.items() if name != "completed"]
    assert others and all(c.passed is None for c in others)
    assert all(c.reason.startswith("stopped at t = ") and c.reason.endswith("s (singularity)") for c in others)
    assert run.verdict.failed_checks == ["completed"]


def test_metrics_json_says_what_was_not_evaluated_and_why(tmp_path):
    from rrarm.io.documents import metrics_document

    run, _ = judged({"controller": {"model": {"relative_error": {"m2": 0.05}}}, "verification": {"tolerance": 1e-2}},
                    duration=6.0)  # fmt: skip
    document = metrics_document(run)
    assert document["schema_version"] == 5 and document["not_evaluated_checks"] == ["matches_error_dynamics"]
    row = next(c for c in document["checks"] if c["name"] == "matches_error_dynamics")
    assert row["passed"] is None and row["status"] == "not evaluated" and row["reason"]
    assert document["reason"] == "" and document["verdict"] == "PASS"


@pytest.mark.parametrize("name", ["horizontal", "vertical", pytest.param("identification/plant", marks=pytest.mark.slow)])
def test_shipped_plain_scenarios_pass(name):
    from helpers import REPO

    run = rrarm.run_scenario(rrarm.load_scenario(REPO / "scenarios" / f"{name}.toml"))
    assert run.verdict.passed, run.verdict.reason
