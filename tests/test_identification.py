"""Identification: excitation design, the least squares and its uncertainty, `rrarm excitation` and `rrarm identify`.

The end-to-end case runs the shipped excitation scenario once (sampled-data control at 1 kHz, 0.01 deg
of angle noise, a torque limit, friction the controller does not know) and identifies from its folder:
every base parameter of the simulated plant must lie within three of its stated standard errors
(scenarios/sweeps/identification_monte_carlo.toml shows over 100 noise seeds that they are conservative).
"""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
from helpers import rrarm_cli

import rrarm
from rrarm.analysis.identification import filtered_motion, identify_parameters
from rrarm.control.excitation import FourierExcitation, design_excitation, regressor_condition_number
from rrarm.model.regressor import BASE_PARAMETERS, base_parameters, regressor

REPO = Path(__file__).resolve().parents[1]
EXCITATION = REPO / "scenarios" / "identification" / "excitation.toml"
STUDY = REPO / "scenarios" / "studies" / "model_learning.toml"


def test_fourier_excitation_derivatives_and_tip_reference_are_consistent():
    e = FourierExcitation(1.0, 0.8, 4.0, (0.1, 1.5), ((0.3, -0.2, 0.1), (0.2, 0.1, -0.3)), ((0.1, 0.2, 0.0), (-0.2, 0.1, 0.1)))
    t = np.linspace(0.0, 8.0, 80001)
    q, qd, qdd = e.joint(t)
    np.testing.assert_allclose(np.gradient(q, t, axis=0)[2:-2], qd[2:-2], atol=1e-7)
    np.testing.assert_allclose(np.gradient(qd, t, axis=0)[2:-2], qdd[2:-2], atol=1e-6)
    np.testing.assert_allclose(q[:40000], q[40000:80000], atol=1e-12)  # periodic in T
    p, pd, pdd = e(t)
    arm = rrarm.RRArm(l1=1.0, l2=0.8)
    np.testing.assert_allclose(p, arm.tip_position(q), atol=1e-14)
    np.testing.assert_allclose(np.gradient(p, t, axis=0)[2:-2], pd[2:-2], atol=1e-7)
    np.testing.assert_allclose(np.gradient(pd, t, axis=0)[2:-2], pdd[2:-2], atol=1e-6)
    with pytest.raises(ValueError, match="cosine must be 2 rows of 3 numbers"):
        FourierExcitation(1.0, 1.0, 4.0, (0.0, 1.0), ((0.1, 0.1, 0.1),) * 2, ((0.1, 0.1),) * 2)


def test_design_lowers_the_condition_number_within_the_limits_and_starts_at_rest():
    arm = rrarm.RRArm(g=9.81, fv1=0.3)
    design = design_excitation(arm, period=6.0, harmonics=3, torque_limit=15.0, starts=2, max_iterations=60, seed=4)
    e = design.excitation
    assert design.condition_number < 0.5 * design.starting_condition_number
    assert design.condition_number == pytest.approx(regressor_condition_number(arm, e))
    _, qd0, qdd0 = e.joint(0.0)
    np.testing.assert_allclose(qd0, 0.0, atol=1e-14)
    np.testing.assert_allclose(qdd0, 0.0, atol=1e-14)
    t = np.linspace(0.0, e.period, 4001)  # finer than the design's 256 instants
    q, qd, qdd = e.joint(t)
    assert np.min(np.sin(q[:, 1])) > 0.3 - 0.01
    assert np.max(np.abs(arm.inverse_dynamics(q, qd, qdd))) < 15.0 * 1.01
    assert np.max(np.abs(qd)) < 2.0 * 1.01
    with pytest.raises(ValueError, match="no excitation met the limits"):
        design_excitation(arm, torque_limit=0.5, starts=1, max_iterations=20)
    with pytest.raises(ValueError, match="harmonics must be a whole number from 2 to 20"):
        design_excitation(arm, harmonics=1)


def synthetic_samples(pi, *, duration=30.0, rate=500.0, noise=0.0, seed=0):
    """t, q, tau with tau = Y(q, q', q'') pi exactly along a Fourier motion (no simulation)."""
    e = rrarm.load_scenario(EXCITATION).reference
    t = np.arange(0.0, duration, 1.0 / rate)
    q, qd, qdd = e.joint(t)
    tau = regressor(q, qd, qdd) @ np.asarray(pi)
    return t, q + np.random.default_rng(seed).normal(0.0, noise, q.shape), tau


def test_least_squares_recovers_exact_data_and_states_an_uncertainty_that_bounds_its_error():
    pi = base_parameters(rrarm.RRArm(g=9.81, fv1=0.4, fv2=0.25, fc1=0.3, fc2=0.2))
    clean = identify_parameters(*synthetic_samples(pi), l1=1.0, g=9.81)
    np.testing.assert_allclose(clean.estimate, pi, rtol=2e-3, atol=2e-3)  # the filter's only error
    assert clean.physically_consistent and clean.condition_number < 10
    assert abs(clean.gravity_mismatch_sigma) < 3
    z = []
    for seed in range(6):
        noisy = identify_parameters(*synthetic_samples(pi, noise=3e-4, seed=seed), l1=1.0, g=9.81)
        z.append((noisy.estimate - pi) / noisy.standard_error)
        assert np.all(noisy.standard_error > 2 * clean.standard_error)  # the noise widens the stated uncertainty
    # Conservative, not optimistic: over seeds the errors stay well within their stated standard errors.
    assert np.max(np.abs(z)) < 3 and np.sqrt(np.mean(np.square(z))) < 1.0


def test_inconsistent_estimates_are_named():
    # delta (alpha - delta) < beta^2: no physical arm; the data are exact, so least squares finds it.
    bad = np.array([1.0, 0.9, 0.5, 3.0, 1.0, 0.1, -0.5, 0.1, 0.1])
    model = identify_parameters(*synthetic_samples(bad), l1=1.0, g=9.81)
    assert not model.physically_consistent
    problems = " ".join(model.problems())
    assert "B(q) is not positive definite" in problems
    # A friction the data push below zero is held at zero by the bounded least squares, and said so.
    assert "fv2" in model.at_bound and model.estimate[6] == 0.0 and model.friction == "both"


def test_filtered_motion_refuses_what_it_cannot_use():
    t = np.linspace(0, 1, 1001)
    q = np.zeros((1001, 2))
    with pytest.raises(ValueError, match="uniformly spaced"):
        filtered_motion(t**2, q, q)
    with pytest.raises(ValueError, match="too few"):
        filtered_motion(t, q, q)
    with pytest.raises(ValueError, match="Nyquist"):
        filtered_motion(t, q, q, cutoff_hz=600.0)
    q[5, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        filtered_motion(t, q, q)


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    """The shipped excitation run and its identification through the command line (shared).

    The run's folder holds what `rrarm run` writes there for identify (metrics.json, control_log.csv), written by
    the same functions; the figures and the report, which identify does not read, are left out to save seconds.
    """
    from rrarm.io.documents import metrics_document

    root = tmp_path_factory.mktemp("identify")
    run = rrarm.run_scenario(rrarm.load_scenario(EXCITATION))
    (root / "run").mkdir()
    (root / "run" / "metrics.json").write_text(json.dumps(metrics_document(run)))
    run.result.control.to_csv(root / "run" / "control_log.csv")
    # Without --out, from another folder: the identification is written beside the run, as identify-RUN.
    elsewhere = tmp_path_factory.mktemp("elsewhere")
    result = rrarm_cli("identify", str(root / "run"), cwd=elsewhere)
    assert not any(elsewhere.iterdir()), "identify wrote into the current folder"
    return root, result


@pytest.mark.slow
def test_the_shipped_excitation_run_is_judged_as_data_and_passes(identified):
    root, _ = identified
    document = json.loads((root / "run" / "metrics.json").read_text())
    status = {c["name"]: c["status"] for c in document["checks"]}
    assert document["verdict"] == "PASS", document["reason"]
    assert status["data_condition"] == status["rates_within_limit"] == status["no_saturation"] == "PASS"
    for name in ("settles", "final_error", "steady_state_rms"):
        assert status[name] == "not evaluated"
        assert "identification data run" in next(c["reason"] for c in document["checks"] if c["name"] == name)


@pytest.mark.slow
def test_identify_recovers_the_simulated_plant_within_its_stated_uncertainty(identified):
    root, result = identified
    assert result.returncode == 0, result.stderr
    assert "physically consistent: yes" in result.stdout
    document = json.loads((root / "identify-run" / "identification.json").read_text())
    truth = document["true_values"]
    assert set(truth) == set(BASE_PARAMETERS)
    for name, row in truth.items():
        assert abs(row["z"]) < 3.0, (name, row)
        assert abs(row["error"]) < 0.02 * abs(row["value"]), (name, row)  # and within 2 % of the plant
    assert document["zero_order_hold"] and "control_log.csv" in document["source"]
    for name in ("torque_fit.png", "residuals.png", "estimates.png", "controller_model.toml"):
        assert (root / "identify-run" / name).stat().st_size > 500


@pytest.mark.slow
def test_identified_table_pastes_into_a_scenario_and_is_the_studys(identified):
    root, _ = identified
    table = tomllib.loads((root / "identify-run" / "controller_model.toml").read_text())["controller"]["model"]
    scenario = rrarm.parse_scenario({"arm": {"plane": "vertical"}, "initial": {"q_deg": [-60.0, 120.0]},
                                     "controller": {"model": table}})  # fmt: skip
    document = json.loads((root / "identify-run" / "identification.json").read_text())
    estimate = np.array([document["parameters"][n]["estimate"] for n in BASE_PARAMETERS])
    se = np.array([document["parameters"][n]["standard_error"] for n in BASE_PARAMETERS])
    realized = base_parameters(scenario.arm_hat)
    exact = [0, 2, 3, 5, 6, 7, 8]  # alpha, delta, gamma1 and friction are reproduced; beta, gamma2 reconciled
    np.testing.assert_allclose(realized[exact], estimate[exact], rtol=1e-12)
    assert np.all(np.abs(realized[[1, 4]] - estimate[[1, 4]]) < 2 * se[[1, 4]])
    study = tomllib.loads(STUDY.read_text())
    pasted = next(v for v in study["variants"] if v["name"] == "identified-model")["controller"]["model"]
    assert set(pasted) == set(table)
    for key, value in table.items():
        # To 1e-6: another machine's LAPACK moves the least-squares fit by a few 1e-9 (seen: 4.7e-9 on r1),
        # a millionth of the standard errors; a stale table differs by far more.
        assert pasted[key] == pytest.approx(value, rel=1e-6, abs=1e-12), key


def test_identify_bad_input_is_refused_with_a_clear_line(tmp_path):
    csv = tmp_path / "log.csv"
    csv.write_text("t,q1,q2,tau1\n0,0,0,0\n")
    no_scenario = rrarm_cli("identify", str(csv))
    assert no_scenario.returncode == 2 and "give --scenario" in no_scenario.stderr
    missing = rrarm_cli("identify", str(csv), "--scenario", str(EXCITATION))
    assert missing.returncode == 2 and "no column 'tau2'" in missing.stderr
    assert rrarm_cli("identify", str(tmp_path)).stderr.count("not an rrarm run folder") == 1
    assert "no such file" in rrarm_cli("identify", str(tmp_path / "nothing.csv")).stderr
    for result in (no_scenario, missing):
        assert "Traceback" not in result.stderr


def test_identify_reads_any_csv_of_t_q_tau(tmp_path):
    pi = base_parameters(rrarm.RRArm(g=9.81, fc1=0.2))
    t, q, tau = synthetic_samples(pi)
    csv = tmp_path / "lab.csv"
    np.savetxt(csv, np.column_stack([t, q, tau, q]), delimiter=",", header="t,q1,q2,tau1,tau2,extra1,extra2",
               comments="")  # fmt: skip
    plant = tmp_path / "arm.toml"
    plant.write_text('[arm]\nplane = "vertical"\n[initial]\nq_deg = [-60.0, 120.0]\n')
    result = rrarm_cli("identify", str(csv), "--scenario", str(plant), "--out", str(tmp_path / "out"))
    assert result.returncode == 0, result.stderr
    document = json.loads((tmp_path / "out" / "identification.json").read_text())
    assert "true_values" not in document  # a measured log has no truth to compare with
    estimate = [document["parameters"][n]["estimate"] for n in BASE_PARAMETERS]
    np.testing.assert_allclose(estimate, pi, rtol=2e-3, atol=2e-3)


def test_frictionless_data_identify_no_friction_and_a_consistent_model(tmp_path):
    # The issue: fv2 came out -0.0017, "inconsistent", exit 1, no controller_model.toml.
    pi = base_parameters(rrarm.RRArm(g=9.81))
    t, q, tau = synthetic_samples(pi, noise=1e-4, seed=3)
    auto = identify_parameters(t, q, tau, l1=1.0, g=9.81)
    assert auto.friction == "none" and auto.friction_chosen and auto.physically_consistent
    assert np.all(auto.estimate[5:] == 0.0) and np.all(auto.standard_error[5:] == 0.0)
    both = identify_parameters(t, q, tau, l1=1.0, g=9.81, friction="both")
    assert both.friction == "both" and not both.friction_chosen and np.all(both.estimate[5:] >= 0.0)
    assert both.physically_consistent
    viscous = identify_parameters(*synthetic_samples(base_parameters(rrarm.RRArm(g=9.81, fv1=0.4, fv2=0.25))),
                                  l1=1.0, g=9.81)  # fmt: skip
    assert viscous.friction == "viscous"  # the data support viscous friction alone
    np.testing.assert_allclose(viscous.estimate[5:7], [0.4, 0.25], rtol=5e-3)
    with pytest.raises(ValueError, match="friction must be one of none, viscous, coulomb, both"):
        identify_parameters(t, q, tau, l1=1.0, g=9.81, friction="stiction")


def test_identify_maps_a_foreign_csvs_columns_and_states_the_decimation(tmp_path):
    pi = base_parameters(rrarm.RRArm(g=9.81, fc1=0.2))
    t, q, tau = synthetic_samples(pi)
    csv = tmp_path / "robot.csv"
    np.savetxt(csv, np.column_stack([tau, q, t]), delimiter=",", header="torque1,torque2,joint1,joint2,time",
               comments="")  # fmt: skip
    plant = tmp_path / "arm.toml"
    plant.write_text('[arm]\nplane = "vertical"\n[initial]\nq_deg = [-60.0, 120.0]\n')
    mapping = "t=time,q1=joint1,q2=joint2,tau1=torque1,tau2=torque2"
    result = rrarm_cli("identify", csv, "--scenario", plant, "--columns", mapping, "--out", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    assert f"decimated 1 in 40 from {t.size:,}" in result.stdout and "friction: coulomb (chosen from the data" in result.stdout
    document = json.loads((tmp_path / "out" / "identification.json").read_text())
    assert document["source_samples"] == t.size and document["decimation"] == 40
    estimate = [document["parameters"][n]["estimate"] for n in BASE_PARAMETERS]
    np.testing.assert_allclose(estimate, pi, rtol=2e-3, atol=2e-3)
    for bad, message in (("t=time,speed=joint1", "'speed' is not a column identify reads"), ("t", "is not NAME=HEADER"),
                         ("t=time,t=clock", "'t' is given twice"), ("t=clock", "no column 'clock'")):  # fmt: skip
        refused = rrarm_cli("identify", csv, "--scenario", plant, "--columns", bad, "--out", tmp_path / "bad")
        assert refused.returncode == 2 and message in refused.stderr and not (tmp_path / "bad").exists(), refused.stderr


def test_a_written_scenario_names_no_schema_inside_an_environments_site_packages(monkeypatch):
    from rrarm.config import shipped

    installed = Path("/venv/lib/python3.11/site-packages/rrarm/schemas/scenario.schema.json")
    monkeypatch.setattr(shipped, "shipped_schema_path", lambda name: installed)
    assert shipped.checkout_schema_path("scenario") is None
    checkout = Path("/work/rrarm/schemas/scenario.schema.json")
    monkeypatch.setattr(shipped, "shipped_schema_path", lambda name: checkout)
    assert shipped.checkout_schema_path("scenario") == checkout


def test_excitation_command_writes_a_scenario_that_runs_the_design(tmp_path):
    out = tmp_path / "excite.toml"
    result = rrarm_cli("excitation", str(REPO / "scenarios" / "vertical.toml"), "-o", str(out), "--starts", "1",
                       "--harmonics", "3", "--period", "6", "--periods", "1")  # fmt: skip
    assert result.returncode == 0, result.stderr
    first = out.read_text().splitlines()[0]
    assert first.startswith("#:schema ") and (out.parent / first.split(" ", 1)[1]).resolve().is_file()
    scenario = rrarm.load_scenario(out)
    assert isinstance(scenario.reference, FourierExcitation) and scenario.simulation.duration == 6.0
    assert scenario.reference.rate_limit == 2.0  # the design's bound travels with it, for the data's verdict
    assert scenario.q0 == pytest.approx(scenario.reference.start())
    assert "cond(Y)" in result.stdout
    refused = rrarm_cli("explore", str(out), "--no-browser", "--out", str(tmp_path / "x.html"))
    assert refused.returncode == 2 and "an excitation trajectory is not run by `rrarm explore`" in refused.stderr
    bad = rrarm_cli("excitation", str(REPO / "scenarios" / "vertical.toml"), "--harmonics", "0")
    assert bad.returncode == 2


#: A lab's own arm, not a shipped one: its model 20 % heavy and frictionless, the plant with friction, encoder
#: noise, sampled control. With the default wn = 5 the run tracks the design about 4 cm off and its data check
#: FAILs (cond(Y) 4.22 against 3.76); rrarm excitation must write gains whose run passes.
LAB_PLANT = """
name = "lab"
[arm]
plane = "vertical"
l1 = 0.8
l2 = 0.6
r1 = 0.35
r2 = 0.25
m1 = 3.0
m2 = 1.5
iz1 = 0.2
iz2 = 0.06
fv1 = 0.5
fv2 = 0.3
fc1 = 0.4
fc2 = 0.25
[initial]
q_deg = [-40.0, 100.0]
[reference]
type = "circle"
center = [0.7, 0.3]
radius = 0.2
[controller]
rate = 1000.0
torque_limit = 60.0
[controller.model]
fv1 = 0.0
fv2 = 0.0
fc1 = 0.0
fc2 = 0.0
[controller.model.relative_error]
m1 = 0.2
m2 = 0.2
[noise]
q_std_deg = 0.01
seed = 3
[verification]
tolerance = 0.1
"""


@pytest.mark.slow
def test_the_chain_excitation_run_identify_run_with_the_model_goes_through_on_a_lab_arm(tmp_path):
    plant = tmp_path / "lab.toml"
    plant.write_text(LAB_PLANT)
    designed = rrarm_cli("excitation", plant, "--starts", "3", "--periods", "2")
    assert designed.returncode == 0, designed.stderr
    assert "gains: raised the controller's wn from 5 to" in designed.stdout
    excitation = tmp_path / "lab-excitation.toml"
    provenance = json.loads((tmp_path / "lab-excitation.provenance.json").read_text())
    assert provenance["folder"] == "excitation" and provenance["inputs"][0]["text"] == LAB_PLANT
    run = rrarm_cli("run", excitation, "--no-animation", "--out", tmp_path / "data")
    assert run.returncode == 0, run.stdout  # the data check passes with the gains it wrote
    identified = rrarm_cli("identify", tmp_path / "data")
    assert identified.returncode == 0, identified.stdout
    model = tmp_path / "identify-data" / "controller_model.toml"
    assert json.loads((tmp_path / "identify-data" / "provenance.json").read_text())["folder"] == "identify"
    before = rrarm_cli("run", plant, "--no-animation", "--out", tmp_path / "before")
    after = rrarm_cli("run", plant, "--model", model, "--no-animation", "--out", tmp_path / "after")
    assert before.returncode == 1 and after.returncode == 0, after.stdout
    rms = [json.loads((tmp_path / f / "metrics.json").read_text())["metrics"]["steady_state_rms_error_m"]
           for f in ("before", "after")]  # fmt: skip
    assert rms[1] < rms[0] / 100  # the identified model tracks a hundred times closer
