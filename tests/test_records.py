"""The researcher's record: every folder says where it came from, every table what its columns mean, and a run's
or a sweep's folder loads back as what was written.

A run read back by rrarm.load_run must be the run: every array bit for bit, the settings that made it, the
controller's grid and the contact log, so that judging it again gives the verdict its folder recorded (the walk
of every kind in test_every_kind.py asserts that row by row for each shipped kind). The provenance is checked
against the files themselves (their SHA-256 recomputed here), not against itself.
"""

import dataclasses
import hashlib
import json
from datetime import datetime

import numpy as np
import pytest
from helpers import REPO, rrarm_cli

import rrarm
from rrarm.io.columns import STATE_COLUMNS, describe_column
from rrarm.io.documents import scenario_text
from rrarm.io.folders import write_run, write_sweep
from rrarm.io.provenance import PROVENANCE_SCHEMA
from rrarm.studies.sweep import load_sweep as read_sweep_file, run_sweep

#: Sampled-data control with noise and a torque limit: the record holds the controller's grid, the demanded
#: torque before saturation and a noise seed.
SAMPLED = """
name = "sampled"
[arm]
plane = "vertical"
[initial]
q_deg = [-60.0, 120.0]
[reference]
type = "circle"
[controller]
type = "operational_space"
rate = 200.0
torque_limit = 60.0
[noise]
q_std_deg = 0.01
seed = 4
[simulation]
duration = 0.6
"""


def _sha256(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def sampled_folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("sampled")
    path = root / "sampled.toml"
    path.write_text(SAMPLED)
    out = root / "out"
    proc = rrarm_cli("run", path, "--out", out, "--no-animation")
    assert proc.returncode in (0, 1), proc.stderr
    return path, out


def test_a_run_loads_back_bit_for_bit_and_judges_as_recorded(sampled_folder):
    path, out = sampled_folder
    original = rrarm.run_scenario(rrarm.load_scenario(path))
    loaded = rrarm.load_run(out)
    a, b = original.result, loaded.result
    for name in ("t", "q", "qd", "tau", "tau_demand", "p", "pd", "p_ref", "pd_ref", "pdd_ref", "det_j"):
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name), err_msg=name)
    for field in dataclasses.fields(a.control):
        np.testing.assert_array_equal(getattr(b.control, field.name), getattr(a.control, field.name))
    assert b.settings == a.settings  # the integrator, the loop's rate and limit, the noise, the design
    assert (b.success, b.status, b.message) == (a.success, a.status, a.message)
    assert loaded.recorded.differences(loaded.verdict) == []
    assert [(c.name, c.status) for c in loaded.recorded.checks] == [(c.name, c.status) for c in original.verdict.checks]
    # Re-plotted and re-written from what was read: the same metrics.json, check for check.
    again = out.parent / "again"
    write_run(loaded, again, animation_formats=())
    recorded = json.loads((out / "metrics.json").read_text())
    rewritten = json.loads((again / "metrics.json").read_text())
    assert rewritten["checks"] == recorded["checks"] and rewritten["metrics"] == recorded["metrics"]


def test_a_run_folder_records_its_provenance_and_column_meanings(sampled_folder):
    path, out = sampled_folder
    provenance = json.loads((out / "provenance.json").read_text())
    assert provenance["schema"] == PROVENANCE_SCHEMA and provenance["folder"] == "run"
    assert provenance["command"].startswith("rrarm run ") and str(path) in provenance["command"]
    started, finished = (datetime.fromisoformat(provenance[k]) for k in ("started", "finished"))
    assert started <= finished and provenance["elapsed_s"] >= 0
    by_role = {i["role"]: i for i in provenance["inputs"]}
    assert by_role["scenario file"]["sha256"] == _sha256(path) and by_role["scenario file"]["text"] == SAMPLED
    assert by_role["scenario as run"]["sha256"] == _sha256(out / "scenario.toml")
    assert provenance["seeds"] == {"noise": 4}
    import numpy
    import scipy

    assert provenance["software"]["numpy"] == numpy.__version__ and provenance["software"]["scipy"] == scipy.__version__
    assert provenance["machine"]["cores"] >= 1
    # The checkout's commit, as git names it (the tests run from a checkout).
    source = provenance["software"]["rrarm_source"]
    assert source is None or len(source["commit"]) == 40
    columns = json.loads((out / "control_log.columns.json").read_text())["columns"]
    by_name = {c["name"]: c for c in columns}
    assert by_name["tau1_demand"]["unit"] == "N m" and "before saturation" in by_name["tau1_demand"]["meaning"]
    assert by_name["q1_measured"]["unit"] == "rad"


def test_a_scenario_changed_in_python_writes_no_scenario_file_and_loading_says_why(tmp_path):
    scenario = rrarm.load_scenario(REPO / "scenarios" / "vertical.toml")
    assert scenario_text(scenario) is not None
    changed = dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation, duration=0.2))
    assert scenario_text(changed) is None  # its document no longer says what runs
    run = rrarm.run_scenario(changed)
    write_run(run, tmp_path / "out", animation_formats=())
    assert not (tmp_path / "out" / "scenario.toml").exists()
    with pytest.raises(rrarm.FolderError, match="no scenario.toml"):
        rrarm.load_run(tmp_path / "out")
    with pytest.raises(rrarm.FolderError, match="no such folder"):
        rrarm.load_run(tmp_path / "nowhere")


def test_every_law_state_column_has_a_meaning():
    stateful = [rrarm.AdaptiveController, rrarm.ForceController, rrarm.AdmittanceController]
    names = [name for law in stateful for name in law.state_names]
    assert names and all(name in STATE_COLUMNS for name in names)
    assert describe_column("xt", "timeseries.csv")["unit"] == "m"
    assert describe_column("force_n_2", "timeseries.csv")["meaning"].startswith("normal force of wall 2")


MONTE_CARLO = """
name = "small_mc"
base = "{base}"
step = 0.002
[monte_carlo]
draws = 24
seed = 5
[monte_carlo.model_relative]
m2 = 0.2
"""


def test_a_sweep_folder_loads_back_with_its_envelope_units_and_provenance(tmp_path):
    path = tmp_path / "small_mc.toml"
    path.write_text(MONTE_CARLO.format(base=(REPO / "scenarios" / "vertical.toml").as_posix()))
    sweep = read_sweep_file(path)
    result = run_sweep(sweep)
    write_sweep(result, tmp_path / "out")
    loaded = rrarm.load_sweep(tmp_path / "out")
    assert loaded.parameters == ("model_m2",)
    np.testing.assert_array_equal(loaded.table["model_m2"], result.parameters["model_m2"])  # to the last bit
    np.testing.assert_array_equal(loaded.table["steady_state_rms_error_m"], result.metrics["steady_state_rms_error_m"])
    assert loaded.table["success"].dtype == bool and loaded.table["status"][0] == "completed"
    assert loaded.columns["model_m2"]["relative_error"] and loaded.columns["settling_time_s"]["unit"] == "s"
    assert not [c for c in loaded.columns.values() if c.get("described_by_suffix")]
    assert loaded.summary["relative_error_parameters"] == ["model_m2"] and loaded.summary["seed"] == 5
    envelope = result.error_envelope()
    for name, values in envelope.items():
        np.testing.assert_array_equal(loaded.envelope[name], values)
    assert loaded.provenance["folder"] == "sweep" and loaded.provenance["seeds"] == {"draws": 5}
    roles = {i["role"]: i for i in loaded.provenance["inputs"]}
    assert roles["sweep file"]["sha256"] == _sha256(path)
    assert roles["base scenario file"]["sha256"] == _sha256(REPO / "scenarios" / "vertical.toml")


def test_run_model_takes_the_table_identify_writes_or_refuses_in_one_line(tmp_path):
    model = tmp_path / "controller_model.toml"
    model.write_text("[controller.model]\nm2 = 1.2\n")
    out = tmp_path / "out"
    proc = rrarm_cli("run", REPO / "scenarios" / "vertical.toml", "--model", model, "--out", out, "--no-animation")
    assert proc.returncode == 1, proc.stderr  # a 20 % wrong model no longer meets the exact-model claim
    assert "m2 = 1.2" in (out / "scenario.toml").read_text()
    assert rrarm.load_run(out).scenario.arm_hat.m2 == 1.2
    empty = tmp_path / "empty.toml"
    empty.write_text("[arm]\nm2 = 1.0\n")
    proc = rrarm_cli("run", REPO / "scenarios" / "vertical.toml", "--model", empty, "--out", tmp_path / "no")
    assert proc.returncode == 2 and "no [controller.model] table" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "no").exists()
