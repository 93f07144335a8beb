"""Sweeps: one row per run with the right parameters, seeded Monte Carlo, Dask equals local, bad files."""

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import rrarm_cli

import rrarm
from rrarm.studies.sweep import fallback_notice, load_sweep, run_sweep, sweep_parameters
from rrarm.sim.measured_rates import RATES_FILE_VARIABLE

REPO = Path(__file__).resolve().parents[1]


def write_sweep(tmp_path, body, name="s.toml"):
    path = tmp_path / name
    base = (REPO / "scenarios" / "vertical.toml").as_posix()
    path.write_text(f'base = "{base}"\nchunk_size = 5\n' + body)
    return path


def test_grid_table_has_one_row_per_run_with_its_parameters(tmp_path):
    path = write_sweep(tmp_path, "[grid]\nwn = [3.0, 5.0, 7.0]\nzeta = [0.8, 1.0]\n")
    sweep = load_sweep(path)
    result = run_sweep(sweep)
    header, rows = result.table()
    assert header[:3] == ["run", "wn", "zeta"] and len(rows) == 6
    assert [(r[1], r[2]) for r in rows] == [(3.0, 0.8), (3.0, 1.0), (5.0, 0.8), (5.0, 1.0), (7.0, 0.8), (7.0, 1.0)]
    # Each row is the run its parameters describe: compare one with a direct batch call.
    base = sweep.base
    direct = rrarm.simulate_batch(base.plant, base.q0, base.qd0, base.simulation.duration, kp=49.0, kd=2 * 0.8 * 7.0)
    assert rows[4][header.index("final_error_m")] == direct.final_error[0]
    assert result.metrics["settling_time_s"][3] == pytest.approx(1.89, abs=0.011)  # wn 5, zeta 1: the exercise


def test_monte_carlo_is_reproducible_and_seeded(tmp_path):
    body = "[monte_carlo]\ndraws = 12\nseed = 7\n[monte_carlo.model_relative]\nm1 = 0.2\nm2 = 0.2\n"
    a = run_sweep(load_sweep(write_sweep(tmp_path, body)))
    b = run_sweep(load_sweep(write_sweep(tmp_path, body, "b.toml")))
    np.testing.assert_array_equal(a.metrics["final_error_m"], b.metrics["final_error_m"])
    c = sweep_parameters(load_sweep(write_sweep(tmp_path, body.replace("seed = 7", "seed = 8"), "c.toml")))
    assert not np.array_equal(a.parameters["model_m1"], c["model_m1"])
    assert np.all(np.abs(a.parameters["model_m1"]) <= 0.2) and a.error_norm.shape == (12, 1001)
    # A model error leaves an error: no run keeps the exact model's 1e-10 steady state.
    assert np.all(a.metrics["steady_state_rms_error_m"] > 1e-6)


@pytest.mark.slow
def test_dask_path_equals_the_local_path_to_the_last_bit(tmp_path):
    from dask.distributed import Client, LocalCluster

    body = "[monte_carlo]\ndraws = 11\nseed = 3\n[monte_carlo.model_relative]\nm2 = 0.2\n[monte_carlo.plant_relative]\niz1 = 0.1\n"
    sweep = load_sweep(write_sweep(tmp_path, body))
    local = run_sweep(sweep)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:  # fmt: skip
        distributed = run_sweep(sweep, client=client)
    for key in local.metrics:
        np.testing.assert_array_equal(distributed.metrics[key], local.metrics[key])
    np.testing.assert_array_equal(distributed.error_norm, local.error_norm)


def test_sweep_command_writes_table_summary_and_figures(tmp_path):
    path = write_sweep(tmp_path, "[grid]\nwn = [4.0, 6.0]\nzeta = [0.7, 1.0, 1.3]\n")
    out = tmp_path / "out"
    proc = rrarm_cli("sweep", path, "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert {p.name for p in out.iterdir()} == {"runs.csv", "runs.parquet", "summary.json", "heatmap_settling_time.png",
                                               "heatmap_steady_state_rms.png", "heatmap_peak_torque.png",
                                               "runs.columns.json", "provenance.json"}  # fmt: skip
    with open(out / "runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6 and rows[0]["wn"] == "4.0" and rows[2]["zeta"] == "1.3"
    # The Parquet table holds the same values, typed (floats to the last bit: the CSV has their repr).
    import pyarrow.parquet as pq

    table = pq.read_table(out / "runs.parquet")
    assert table.column_names == list(rows[0]) and table.num_rows == 6
    for name, column in zip(table.column_names, table.columns, strict=True):
        for value, text in zip(column.to_pylist(), (row[name] for row in rows), strict=True):
            if isinstance(value, float):
                assert value == float(text) or (math.isnan(value) and text == "nan"), (name, value, text)
            else:
                assert str(value) == text, (name, value, text)  # int, bool, str
    assert table.schema.field("success").type == "bool" and table.schema.field("run").type == "int64"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 6 and summary["kind"] == "grid" and summary["succeeded"] == 6


def test_without_pyarrow_the_sweep_writes_csv_only(tmp_path, monkeypatch):
    from rrarm.io.folders import write_sweep as write_sweep_folder

    result = run_sweep(load_sweep(write_sweep(tmp_path, "[grid]\nwn = [4.0, 6.0]\n")))
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow now fails
    names = {p.name for p in write_sweep_folder(result, tmp_path / "out")}
    assert "runs.csv" in names and "runs.parquet" not in names and not (tmp_path / "out" / "runs.parquet").exists()


@pytest.mark.slow  # the fast tier: test_records.py's Monte Carlo, test_run_writes_every_file's animations
def test_monte_carlo_command_writes_the_envelope(tmp_path):
    path = write_sweep(tmp_path, "[monte_carlo]\ndraws = 8\n[monte_carlo.model_relative]\nm1 = 0.1\n")
    out = tmp_path / "out"
    proc = rrarm_cli("sweep", path, "--out", out, "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    assert (out / "error_envelope.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "body, message",
    [
        ("[grid]\nwn = [1.0]\n[monte_carlo]\ndraws = 3\n", "give exactly one of the two"),
        ("[grid]\ngain = [1.0]\n", r"\[grid\]\.gain: unknown key"),
        ("[grid]\nradiuss = [0.5]\n", r"\[grid\]\.radiuss: unknown key \(did you mean 'radius'\?\); allowed keys"),
        ("[monte_carlo]\ndraws = 5\n[monte_carlo.uniform]\nzetta = [0.5, 1.0]\n",
         r"uniform\]\.zetta: not a key of the base's kinds or the loop \(did you mean 'zeta'\?\)"),
        ("[grid]\nwn = []\n", r"\[grid\]\.wn: must be a non-empty list of numbers"),
        ("[monte_carlo]\ndraws = 0\n[monte_carlo.model_relative]\nm1 = 0.1\n", r"\[monte_carlo\]\.draws"),
        ("[monte_carlo]\ndraws = 5\n[monte_carlo.model_relative]\nm9 = 0.1\n", r"model_relative\]\.m9: unknown key"),
        ("[monte_carlo]\ndraws = 5\n[monte_carlo.model_relative]\nm1 = 1.5\n", r"must be a number in \[0, 1\)"),
        ("[monte_carlo]\ndraws = 5\n", "missing value: model_relative, plant_relative, uniform or noise_seed_per_draw"),
        ("speed = 2\n[grid]\nwn = [1.0]\n", "speed: unknown key"),
        ("[grid]\nwn = [4.0, -1.0]\n", r"\[grid\]\.wn: must be > 0, got -1.0"),
        ("[grid]\nzeta = [0.0]\n", r"\[grid\]\.zeta: must be > 0, got 0.0"),
        ("[grid]\nradius = [0.5, 5.0]\n", r"\[grid\]\.radius: 5.0: circle leaves the reachable workspace"),
        ("[grid]\nomega = [0.0]\n", r"\[grid\]\.omega: omega must be a finite number > 0 rad/s, got 0.0"),
        ("[grid]\nmodel_r1 = [1.5]\n", r"\[grid\]\.model_r1: a relative error of 1.5 gives an invalid arm: r1 must"),
    ],
)
def test_bad_sweep_files_get_one_line_naming_the_key(tmp_path, body, message):
    path = write_sweep(tmp_path, body)
    with pytest.raises(rrarm.ScenarioError, match=message):
        load_sweep(path)
    proc = rrarm_cli("sweep", path, "--out", tmp_path / "o")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and not (tmp_path / "o").exists()


def test_runs_that_simulate_batch_refuses_are_one_line_too(tmp_path):
    # Each value is fine alone, but 2e4 rad/s over the 10 s run leaves the kernel's angle range.
    path = write_sweep(tmp_path, "[grid]\nomega = [1.0, 2e4]\n")
    proc = rrarm_cli("sweep", path, "--out", tmp_path / "o")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and not (tmp_path / "o").exists()
    assert proc.stderr.strip().count("\n") == 0 and "|omega| * duration" in proc.stderr


@pytest.mark.parametrize("option, message", [
    (["--workers", "0"], "--workers: must be a whole number >= 1, got '0'"),
    (["--workers", "-2"], "--workers: must be a whole number >= 1, got '-2'"),
    (["--dask", "nonsense::"], "--dask nonsense::: cannot reach a Dask scheduler there"),
])  # fmt: skip
def test_bad_cluster_options_are_one_line(tmp_path, option, message):
    path = write_sweep(tmp_path, "[grid]\nwn = [4.0]\n")
    proc = rrarm_cli("sweep", path, "--out", tmp_path / "o", *option)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and not (tmp_path / "o").exists()
    assert message in proc.stderr


@pytest.mark.parametrize("name", ["gains", "mass_monte_carlo"])
def test_shipped_sweeps_load(name):
    sweep = load_sweep(REPO / "scenarios" / "sweeps" / f"{name}.toml")
    n = len(next(iter(sweep_parameters(sweep).values())))
    assert n == (64 if name == "gains" else 10_000)


@pytest.mark.parametrize("extra, scheme_is_the_same", [
    ('[controller]\nrate = 200.0\n[noise]\nq_std_deg = 0.2\nseed = 5\n', True),
    # The damped policies compile kernels of their own (14 s each on a new machine): the slow tier's, as the
    # conformance matrix's rows of both policies are.
    pytest.param('[controller]\nsingularity_policy = "damped_constant"\ndamping = 0.05\n', False, marks=pytest.mark.slow),
    pytest.param('[controller]\nsingularity_policy = "damped"\ndamping = 0.05\n', False, marks=pytest.mark.slow),
    pytest.param('[controller]\ntorque_limit = 60.0\nkp = [16.0, 36.0]\nkd = [8.0, 12.0]\n[payload]\nmass = 0.4\n', False,
                 marks=pytest.mark.slow),  # 6-8 s: a torque limit and a payload, each also in the conformance matrix
])  # fmt: skip
def test_a_one_point_sweep_gives_the_single_runs_answer(tmp_path, extra, scheme_is_the_same):
    # Each of these a sweep used to drop silently (noise, the damped policy, the y axis's gains).
    base = tmp_path / "base.toml"
    base.write_text('[arm]\nplane = "vertical"\n[initial]\nq_deg = [-60.0, 120.0]\n[simulation]\nduration = 4.0\n' + extra)
    sweep_file = tmp_path / "one.toml"
    sweep_file.write_text('base = "base.toml"\n[grid]\nzeta = [1.0]\n')
    swept = run_sweep(load_sweep(sweep_file))
    scenario = rrarm.load_scenario(base)
    if not scheme_is_the_same:  # continuous control: the batch runs the single run's fixed-step scheme
        import dataclasses

        scenario = dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation, method="RK4"))
    single = rrarm.run_scenario(scenario).verdict.loop
    for key in ("settling_time_s", "steady_state_rms_error_m", "final_error_m", "peak_torque1_n_m", "min_abs_det_j_m2"):
        name = "peak_torque_n_m" if key == "peak_torque1_n_m" else key
        expected = getattr(single, name)[0] if key == "peak_torque1_n_m" else getattr(single, name)
        assert swept.metrics[key][0] == pytest.approx(expected, rel=1e-9, abs=1e-13), key


def test_without_the_compiled_batch_a_sweep_says_so_with_its_estimate(tmp_path, monkeypatch):
    monkeypatch.setenv(RATES_FILE_VARIABLE, str(tmp_path / "rates.json"))  # no rate of this machine's recorded yet
    sweep = load_sweep(REPO / "scenarios" / "sweeps" / "mass_monte_carlo.toml")
    assert fallback_notice(sweep, compiled=True) is None
    notice = fallback_notice(sweep, compiled=False)
    # 10,000 runs of 10 s at 1 ms: 1e8 RK4 steps, hours in plain Python against seconds compiled.
    assert "10,000 runs" in notice and "about 2.78 h" in notice and "compiled: about 3.3 s" in notice, notice
    assert "pip install numba" in notice and "\n" not in notice


def test_workers_without_dask_name_the_extra_before_any_estimate(tmp_path, monkeypatch, capsys):
    import importlib.util

    from rrarm.cli import main

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name.startswith("dask") else real(name, *a))
    path = write_sweep(tmp_path, "[grid]\nwn = [4.0, 5.0]\n")
    status = main(["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "2"])
    out, err = capsys.readouterr()
    assert status == 2 and not (tmp_path / "o").exists()
    assert out == "" and err.strip() == "rrarm: error: --dask and --workers need Dask, which is not installed: pip install 'rrarm[dask]'"


def test_a_sweep_counts_settled_runs_as_their_single_runs_verdicts_do(tmp_path):
    # wn = 1.2 rad/s reaches the 1 mm band only after 5 s of the 10 s run, less than the 5 s window before the
    # end: neither its single run's `settles` nor the sweep's count calls it settled; wn = 5 settles at 1.9 s.
    from rrarm.analysis.metrics import settling_counts

    assert settling_counts(1.9, 10.0, 5.0) and not settling_counts(9.738, 10.0, 5.0)
    assert not settling_counts(math.inf, 10.0, 5.0)
    result = run_sweep(load_sweep(write_sweep(tmp_path, "[grid]\nwn = [1.2, 5.0]\n")))
    times = np.asarray(result.metrics["settling_time_s"])
    assert 5.0 < times[0] < 10.0 and times[1] < 2.0
    assert result.summary()["settled"] == 1 and list(result.settled()) == [False, True]
    for wn, counted in zip((1.2, 5.0), result.settled()):
        base = result.sweep.base
        scenario = rrarm.parse_scenario({"initial": {"q_deg": [-60.0, 120.0]}, "arm": {"plane": "vertical"},
                                         "controller": {"wn": wn}})  # fmt: skip
        assert scenario.arm == base.arm
        settles = next(c for c in rrarm.run_scenario(scenario).verdict.checks if c.name == "settles")
        assert settles.passed is bool(counted), (wn, settles.summary)
