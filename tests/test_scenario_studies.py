"""Scenario keys of the studies: references, controllers, loop conditions, variants; and rrarm compare."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers import rrarm_cli

import rrarm
from rrarm.studies.experiment import build_controller
from rrarm.config.scenario import load_scenarios

REPO = Path(__file__).resolve().parents[1]
STUDIES = sorted((REPO / "scenarios" / "studies").glob("*.toml"))


def parse(**sections):
    data = {"initial": {"q_deg": [-60.0, 120.0]}}
    data.update(sections)
    return rrarm.parse_scenario(data, origin="case.toml")


@pytest.mark.parametrize(
    "reference, expected",
    [
        ({"type": "point", "point": [1.2, 0.7]}, rrarm.FixedPoint((1.2, 0.7))),
        ({"type": "segment", "start": [1.0, 0.0], "end": [0.5, 1.2], "travel_time": 3.0, "start_time": 1.0},
         rrarm.Segment((1.0, 0.0), (0.5, 1.2), duration=3.0, t0=1.0)),
        ({"type": "ellipse", "center": [1.0, 0.8], "semi_axes": [0.5, 0.2], "rotation_deg": 30.0, "direction": "clockwise"},
         rrarm.Ellipse(center=(1.0, 0.8), semi_axes=(0.5, 0.2), rotation=math.radians(30.0), clockwise=True)),
        ({"type": "lemniscate", "center": [1.2, 0.6], "half_width": 0.4, "half_height": 0.5, "omega": 0.5},
         rrarm.Lemniscate(center=(1.2, 0.6), half_width=0.4, half_height=0.5, omega=0.5)),
    ],
    ids=["point", "segment", "ellipse", "lemniscate"],
)
def test_every_reference_type_maps_onto_its_class(reference, expected):
    assert parse(reference=reference).reference == expected


@pytest.mark.parametrize("kind", ["operational_space", "joint_computed_torque", "operational_pd", "joint_pd"])
def test_every_controller_type_builds_and_runs(kind):
    s = parse(controller={"type": kind}, arm={"plane": "vertical"}, simulation={"duration": 0.5})
    run = rrarm.run_scenario(s)
    assert run.result.success
    expected = {"operational_space": rrarm.OperationalSpaceController,
                "joint_computed_torque": rrarm.JointComputedTorqueController,
                "operational_pd": rrarm.OperationalSpacePDController, "joint_pd": rrarm.JointPDController}  # fmt: skip
    assert type(build_controller(s)) is expected[kind]


def test_loop_conditions_reach_the_simulation():
    s = parse(
        arm={"plane": "vertical"},
        controller={"rate": 200.0, "torque_limit": [60.0, 30.0], "model": {"relative_error": {"m2": 0.1}}},
        noise={"q_std_deg": 0.05, "qd_std_rad_s": [0.001, 0.002], "seed": 3},
        payload={"mass": 0.5, "known": False},
        simulation={"duration": 1.0},
    )
    assert s.plant == rrarm.with_payload(rrarm.RRArm(g=9.81), 0.5)
    assert s.arm_hat == rrarm.with_relative_errors(rrarm.RRArm(g=9.81), {"m2": 0.1})
    assert s.noise.q_std == pytest.approx((math.radians(0.05),) * 2) and s.noise.seed == 3
    run = rrarm.run_scenario(s)
    assert run.result.settings.control_rate_hz == 200.0
    assert run.result.settings.torque_limit_n_m == (60.0, 30.0)
    assert run.result.control.t.size == 201
    assert run.verdict.loop.saturation_fraction is not None
    known = parse(payload={"mass": 0.5, "known": True})
    assert known.arm_hat == known.plant


def test_explicit_controller_model():
    s = parse(controller={"model": {"m1": 1.3, "iz2": 0.8}})
    assert s.arm_hat == rrarm.RRArm(m1=1.3, iz2=0.8)


def test_damped_policy_does_not_stop_at_the_threshold_and_reports_what_it_did():
    s = parse(controller={"singularity_policy": "damped", "damping": 0.1})
    assert s.controller.damping == 0.1 and s.singularity_threshold == 0.0
    ctrl = build_controller(s)
    assert (ctrl.damping, ctrl.damping_band) == (0.1, 0.1) and ctrl.policy.name == "damped"
    near = parse(controller={"singularity_policy": "damped", "damping": 0.2},
                 reference={"center": [1.0, 1.0], "radius": 0.585686}, simulation={"duration": 8.0})  # fmt: skip
    v = rrarm.run_scenario(near).verdict
    assert v.singularity_policy == "damped" and v.damping_m == 0.2 and v.damping_band_m == 0.1
    assert 0.0 < v.loop.damping_active_fraction < 1.0
    assert v.loop.min_singular_value_m < 0.1
    exact = rrarm.run_scenario(parse(simulation={"duration": 1.0})).verdict
    assert exact.loop.damping_active_fraction is None and exact.singularity_policy == "stop"


def test_band_damping_is_exact_away_from_singularities_and_constant_damping_is_not():
    # The exercise's circle keeps sigma_min above 0.25 m, outside the 0.1 m band: the law is J^-1 itself.
    stop = rrarm.run_scenario(parse(arm={"plane": "vertical"}, simulation={"duration": 4.0}))
    band = rrarm.run_scenario(parse(arm={"plane": "vertical"}, simulation={"duration": 4.0},
                                    controller={"singularity_policy": "damped", "damping": 0.05}))  # fmt: skip
    constant = rrarm.run_scenario(parse(arm={"plane": "vertical"}, simulation={"duration": 4.0},
                                        controller={"singularity_policy": "damped_constant", "damping": 0.05}))  # fmt: skip
    np.testing.assert_array_equal(band.result.q, stop.result.q)
    assert band.verdict.passed and band.verdict.loop.damping_active_fraction == 0.0
    assert band.verdict.loop.min_singular_value_m > 0.25
    assert not constant.verdict.passed and constant.verdict.loop.steady_state_rms_error_m > 1e-5


BAD = [
    ({"reference": {"type": "point", "radius": 1.0}}, r"\[reference\]\.radius: a point reference does not take radius \(radius, used by circle\); allowed keys: type, point"),
    ({"reference": {"type": "segment", "travel_time": 0.0}}, r"\[reference\]\.travel_time: travel_time must be"),
    ({"reference": {"type": "segment", "end": [2.5, 0.0]}}, r"\[reference\]: reference leaves the reachable workspace"),
    ({"controller": {"type": "lqr"}}, r"\[controller\]\.type: must be one of 'operational_space'"),
    ({"controller": {"type": "joint_pd", "wn": 5.0}}, r"\[controller\]\.wn: a joint_pd controller does not take wn \(natural frequency"),
    ({"controller": {"elbow": "down"}}, r"\[controller\]\.elbow: an operational_space controller does not take elbow \(inverse-kinematics branch of the joint reference, used by joint_computed_torque, joint_pd, adaptive_joint, joint_robust\)"),
    ({"controller": {"singularity_policy": "damped"}}, r"\[controller\]: missing value: singularity_policy = 'damped' needs damping"),
    ({"controller": {"damping": 0.1}}, r"\[controller\]\.damping: is used only with singularity_policy = 'damped'"),
    ({"controller": {"singularity_policy": "damped_constant", "damping": 0.1, "damping_band": 0.2}},
     r"\[controller\]\.damping_band: is used only with singularity_policy = 'damped'"),
    ({"controller": {"singularity_policy": "damped", "damping": 0.1, "damping_band": -1.0}},
     r"\[controller\]\.damping_band: must be > 0 m"),
    ({"controller": {"rate": -100.0}}, r"\[controller\]\.rate: must be > 0 Hz"),
    ({"controller": {"torque_limit": 0.0}}, r"\[controller\]\.torque_limit: must be > 0 N m"),
    ({"controller": {"model": {"mass": 1.0}}}, r"\[controller.model\]\.mass: unknown key"),
    ({"controller": {"model": {"m1": -1.0}}}, r"\[controller.model\]\.m1: m1 must be > 0 kg"),
    ({"controller": {"model": {"relative_error": {"m9": 0.1}}}}, r"\[controller.model.relative_error\]\.m9: unknown key"),
    ({"controller": {"model": {"relative_error": {"m1": -1.5}}}}, r"relative error of m1 must be a finite number > -1"),
    ({"noise": {"q_std_deg": 0.1}}, r"\[noise\]: measurement noise needs sampled-data control"),
    ({"noise": {"q_std_deg": -0.1}, "controller": {"rate": 100.0}}, r"\[noise\]\.q_std_deg: must be >= 0"),
    ({"noise": {"seed": 1.5}, "controller": {"rate": 100.0}}, r"\[noise\]\.seed: must be a whole number"),
    ({"payload": {"mass": -0.5}}, r"\[payload\]\.mass: must be >= 0 kg"),
    ({"payload": {"known": "yes"}}, r"\[payload\]\.known: must be true or false"),
]


@pytest.mark.parametrize("sections, message", BAD, ids=[m.split(":")[0].replace("\\", "")[:40] for _, m in BAD])
def test_bad_study_keys_get_a_message_naming_the_key(sections, message):
    with pytest.raises(rrarm.ScenarioError, match=message) as info:
        parse(**sections)
    assert "\n" not in str(info.value)


def test_variants_merge_over_the_base(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(
        '[arm]\nplane = "vertical"\n[initial]\nq_deg = [-60, 120]\n[controller]\nwn = 5.0\nzeta = 1.0\n'
        '[[variants]]\nname = "a"\n'
        '[[variants]]\nname = "b"\n[variants.controller]\nzeta = 0.5\n[variants.arm]\nm2 = 2.0\n'
    )
    a, b = load_scenarios(path)
    assert (a.name, b.name) == ("a", "b")
    assert a.kd == (10.0, 10.0) and b.kd == (5.0, 5.0) and b.kp == (25.0, 25.0)
    assert b.arm.m2 == 2.0 and b.arm.g == 9.81 and a.arm.m2 == 1.0
    with pytest.raises(rrarm.ScenarioError, match=r"has \[\[variants\]\]; run it with `rrarm compare"):
        rrarm.load_scenario(path)


def test_bad_variants_are_named(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text('[initial]\nq_deg = [-60, 120]\n[[variants]]\nname = "x"\n[variants.controller]\nzeta = -1.0\n')
    with pytest.raises(rrarm.ScenarioError, match=r"\[\[variants\]\] 'x': \[controller\]\.zeta: must be > 0"):
        load_scenarios(path)
    path.write_text('[initial]\nq_deg = [-60, 120]\n[[variants]]\nzeta = 1\n')
    with pytest.raises(rrarm.ScenarioError, match="missing value: name"):
        load_scenarios(path)


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.stem)
def test_shipped_studies_load(path):
    scenarios = load_scenarios(path)
    assert len(scenarios) >= 2


def test_compare_writes_figures_and_tables_and_shows_the_lesson(tmp_path):
    out = tmp_path / "cmp"
    proc = rrarm_cli("compare", REPO / "scenarios/studies/mass_error.toml", "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert {p.name for p in out.iterdir()} == {"metrics.csv", "metrics.md", "runs.json", "compare_tip_paths.png",
                                               "compare_error_norms.png", "compare_torques.png", "index.html",
                                               "exact-model", "masses+20%", "masses-20%", "metrics.columns.json",
                                               "provenance.json"}  # fmt: skip
    # Each variant's own folder: its figures, data and report, as `rrarm run` writes them (no animation).
    for variant in ("exact-model", "masses+20%", "masses-20%"):
        assert {"report.html", "metrics.json", "timeseries.csv", "tracking_error.png"} <= {
            p.name for p in (out / variant).iterdir()}
        assert not (out / variant / "animation.mp4").exists()
    # A variant's folder loads back as its run: the variant's scenario, the verdict it recorded.
    heavy = rrarm.load_run(out / "masses+20%")
    assert heavy.scenario.name == "masses+20%" and heavy.recorded.differences(heavy.verdict) == []
    provenance = json.loads((out / "provenance.json").read_text())
    assert provenance["folder"] == "compare" and provenance["inputs"][0]["path"].endswith("mass_error.toml")
    rows = (out / "metrics.csv").read_text().splitlines()
    assert len(rows) == 4 and rows[0].startswith("name,controller,verdict")
    runs = json.loads((out / "runs.json").read_text())
    exact, heavier = runs[0]["metrics"], runs[1]["metrics"]
    assert runs[0]["verdict"] == "PASS" and runs[1]["verdict"] == "FAIL"
    # The lesson: a 20 % mass error leaves centimetres of steady error where the exact model leaves none.
    assert heavier["steady_state_rms_error_m"] > 1e-2 > 1e6 * exact["steady_state_rms_error_m"]
    assert "| masses+20% |" in proc.stdout and r"steady RMS \|e\| [m]" in proc.stdout


def test_compare_bad_input_exits_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[initial]\nq_deg = [-60, 120]\n[controller]\ntype = "magic"\n')
    proc = rrarm_cli("compare", bad, "--out", tmp_path / "o")
    assert proc.returncode == 2 and "[controller].type" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()


def test_run_writes_a_study_variant_with_every_figure(tmp_path):
    # A non-ideal single run (sampled, saturated, PD) through `rrarm run`, figures included.
    path = tmp_path / "pd.toml"
    path.write_text('[arm]\nplane = "vertical"\n[initial]\nq_deg = [-60, 120]\n[controller]\ntype = "operational_pd"\n'
                    'kp = 400.0\nkd = 80.0\nrate = 500.0\ntorque_limit = 200.0\n[simulation]\nduration = 2.0\n')  # fmt: skip
    proc = rrarm_cli("run", path, "--out", tmp_path / "o", "--no-animation")
    assert proc.returncode == 1, proc.stderr  # FAIL: the PD law lags the circle
    metrics = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert metrics["scenario"]["controller"]["type"] == "operational_pd"
    assert metrics["metrics"]["saturation_fraction"][0] > 0.0
    assert len(list((tmp_path / "o").glob("*.png"))) == 7
    assert np.isfinite(metrics["metrics"]["final_error_m"])
    # The controller's own grid is logged beside the output grid.
    log = np.loadtxt(tmp_path / "o" / "control_log.csv", delimiter=",", skiprows=1)
    assert log.shape == (1001, 19)
    np.testing.assert_allclose(np.diff(log[:, 0]), 1 / 500.0, atol=1e-12)
    assert np.max(np.abs(log[:, 11])) <= 200.0 < np.max(np.abs(log[:, 9]))  # applied vs demanded tau1


@pytest.mark.slow
def test_compare_gives_the_same_table_on_one_worker_or_several(tmp_path):
    study = tmp_path / "short.toml"
    study.write_text('[initial]\nq_deg = [-60.0, 120.0]\n[simulation]\nduration = 2.0\n'
                     '[[variants]]\nname = "a"\n[[variants]]\nname = "b"\n[variants.controller]\nwn = 3.0\n')  # fmt: skip
    one = rrarm_cli("compare", study, "--out", tmp_path / "one", "--workers", "1")
    two = rrarm_cli("compare", study, "--out", tmp_path / "two", "--workers", "2")
    assert one.returncode == two.returncode == 0, one.stderr + two.stderr
    assert (tmp_path / "one" / "metrics.csv").read_text() == (tmp_path / "two" / "metrics.csv").read_text()
    assert (tmp_path / "two" / "b" / "report.html").is_file() and (tmp_path / "two" / "index.html").is_file()
    clash = tmp_path / "clash.toml"
    clash.write_text('[initial]\nq_deg = [-60.0, 120.0]\n[[variants]]\nname = "index.html"\n')
    refused = rrarm_cli("compare", clash, "--out", tmp_path / "c")
    assert refused.returncode == 2 and "would overwrite the comparison's file" in refused.stderr
