"""The batch for every kind: the loop assembled from the rows, sweeps over the kinds' keys, the identification Monte Carlo.

The conformance matrix (tests/test_conformance.py) holds every kind's batch run to its single RK4 run;
here: a sweep's row equals the scenario file that states its values, the identification of a swept run
equals identifying that run alone, and what a sweep refuses it refuses naming the key.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from helpers import rrarm_cli

import rrarm
from rrarm.analysis.identification import identify_parameters
from rrarm.kinds.controllers import CONTROLLERS
from rrarm.kinds.registry import BATCH_COMMAND
from rrarm.kinds.references import REFERENCES
from rrarm.studies.sweep import load_sweep, run_sweep
from rrarm.control.adaptive import PROJECTION_MARGIN
from rrarm.compiled import kernel_laws, row_kernel

REPO = Path(__file__).resolve().parents[1]

#: The adaptive law test_batch_verdicts.py sweeps in the fast tier too: a new machine compiles its loop once.
ADAPTIVE_BASE = """
[arm]
plane = "vertical"
[initial]
q_deg = [-60.0, 120.0]
[controller]
type = "adaptive_joint"
{extra}
[controller.model.relative_error]
m2 = 0.2
[simulation]
duration = 2.0
[verification]
steady_state_window = 0.5
"""


def test_the_assembled_loop_compiles_the_batchs_own_kinds_in_place_of_the_placeholders(tmp_path, monkeypatch):
    # Every kind the batch runs has its compiled form, and only those (the interaction laws run on `rrarm run`).
    for registry in (CONTROLLERS, REFERENCES):
        assert all((k.backends.rows is not None) == (BATCH_COMMAND in k.backends.paths) for k in registry)
    for kind in (k for k in CONTROLLERS if k.backends.rows is not None):
        rows = kind.backends.rows
        circle = REFERENCES["circle"].backends.rows.function
        kinds = row_kernel.LoopKinds(rows.function, circle, rows.states, rows.elbow, 7, 5)
        source = row_kernel._source(kinds)
        module, function = rows.function.split(":")
        assert f"from {module} import {function} as law_at" in source
        assert f"STATES = {rows.states}\n" in source and "LAW_ROW_WIDTH = 7\n" in source
        assert "NotImplementedError" not in source  # no placeholder left
        assert ("joint_reference(arm, task, elbow)" in source) == (rows.elbow is not None)
        # the loop with walls: the same kinds, the lane loop's references, each wall written out, and the law
        # on one run's arrays writing its rate into them
        contact = row_kernel._source(dataclasses.replace(kinds, walls=2), "contact")
        assert f"from {module} import {function} as law_at" in contact and "WALLS = 2\n" in contact
        assert "NotImplementedError" not in contact and contact.count("def _references_ahead(") == 1
        assert "_lane_wall(X, j, 1)" in contact and "_lane_wall(X, j, 2)" not in contact
        assert contact.count("    rate[") == rows.states
    monkeypatch.setenv(row_kernel.KERNEL_DIRECTORY_VARIABLE, str(tmp_path))
    assert row_kernel.kernel_directory() == tmp_path
    # The compiled law repeats the projection's margin as a literal; it must be the control package's.
    assert kernel_laws.PROJECTION_MARGIN == PROJECTION_MARGIN


# Compiles a loop of its own on a new machine (the adaptive law's, which test_batch_verdicts.py compiles in another
# worker at the same time): half a minute.
@pytest.mark.slow
def test_a_swept_kind_key_is_the_scenario_file_that_states_it(tmp_path):
    base = tmp_path / "base.toml"
    base.write_text(ADAPTIVE_BASE.format(extra=""))
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{base.as_posix()}"\n[grid]\nadaptation_gain = [0.0, 3.0]\nsliding_gain = [1.0, 2.5]\n')
    result = run_sweep(load_sweep(sweep))
    header, rows = result.table()
    row = rows[[(r[1], r[2]) for r in rows].index((3.0, 2.5))]
    # The same values written in a file, run alone by the fixed-step single run (an independent path).
    stated = tmp_path / "stated.toml"
    stated.write_text(ADAPTIVE_BASE.format(extra="adaptation_gain = 3.0\nsliding_gain = 2.5"))
    scenario = rrarm.load_scenario(stated)
    alone = rrarm.run_scenario(dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation,
                                                                                             method="RK4")))
    assert row[header.index("final_error_m")] == pytest.approx(alone.verdict.loop.final_error_m, rel=1e-9, abs=1e-12)
    assert row[header.index("peak_torque1_n_m")] == pytest.approx(alone.verdict.loop.peak_torque_n_m[0], rel=1e-9)


@pytest.mark.slow
def test_an_identification_monte_carlo_run_is_that_run_identified_alone(tmp_path):
    base = rrarm.load_scenario(REPO / "scenarios" / "identification" / "excitation.toml")
    short = tmp_path / "excitation.toml"
    text = (REPO / "scenarios" / "identification" / "excitation.toml").read_text()
    short.write_text(text.replace("duration = 30.0", "duration = 10.0").replace("#:schema ../../", "#:schema "))
    sweep = tmp_path / "id.toml"
    sweep.write_text(f'base = "{short.as_posix()}"\n[monte_carlo]\ndraws = 2\nnoise_seed_per_draw = true\n'
                     '[identify]\nfriction = "both"\n')
    result = run_sweep(load_sweep(sweep))
    assert list(result.metrics["identified"]) == [True, True]
    # Draw 1 measures with the base's seed + 1: run that scenario alone and identify its controller log.
    scenario = rrarm.load_scenario(short)
    scenario = dataclasses.replace(scenario, noise=dataclasses.replace(scenario.noise, seed=base.noise.seed + 1))
    log = rrarm.run_scenario(scenario).result.control
    known = scenario.arm_hat
    alone = identify_parameters(log.t, log.q_measured, log.tau, l1=known.l1, g=known.g,
                                coulomb_velocity=known.coulomb_velocity, zero_order_hold=True, friction="both")
    swept = np.array([result.metrics[f"{p}_estimate"][1] for p in ("alpha", "beta", "delta", "gamma1", "gamma2",
                                                                   "fv1", "fv2", "fc1", "fc2")])  # fmt: skip
    assert np.allclose(swept, alone.estimate, rtol=1e-8, atol=1e-10)
    summary = result.summary()["identification"]
    assert summary["runs_identified"] == 2 and summary["parameters"]["alpha"]["true"] == pytest.approx(3.5)


@pytest.mark.parametrize("grid, fragment", [
    ("sliding_gain = [1.0]", "[grid].sliding_gain: not a key of the base's operational_space controller"),
    ("wn = [-1.0]", "[grid].wn: must be > 0, got -1.0"),
    ("plant_fv1 = [0.1]", "[grid].plant_fv1: the base's fv1 is 0"),
    ("radius = [0.95]", "[grid].radius: 0.95: circle leaves the reachable workspace"),
])  # fmt: skip
def test_a_sweep_refuses_what_its_base_cannot_take_naming_the_key(tmp_path, grid, fragment):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{(REPO / "scenarios" / "vertical.toml").as_posix()}"\n[grid]\n{grid}\n')
    out = rrarm_cli("sweep", str(sweep), "--out", str(tmp_path / "out"))
    assert out.returncode == 2 and fragment in out.stderr and out.stderr.count("\n") == 1, out.stderr
    assert not (tmp_path / "out").exists()


def test_identify_needs_the_controller_log_of_a_rate(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{(REPO / "scenarios" / "vertical.toml").as_posix()}"\n[monte_carlo]\ndraws = 2\n'
                     '[monte_carlo.model_relative]\nm1 = 0.1\n[identify]\n')
    out = rrarm_cli("sweep", str(sweep), "--out", str(tmp_path / "out"))
    assert out.returncode == 2 and "[identify]: identification reads each run's controller log" in out.stderr


@pytest.mark.slow  # compiles a loop of its own (about a minute on a new machine)
def test_the_loop_of_every_kind_runs_the_exercise_as_the_vectorized_kernel_does():
    scenario = rrarm.load_scenario(REPO / "scenarios" / "vertical.toml")
    from rrarm.studies.batch_runs import _kernel_kinds, batch_spec

    vectorized = batch_spec(scenario, {}, 3).simulate()
    rows = dataclasses.replace(batch_spec(scenario, {}, 3), kinds=_kernel_kinds([scenario], np.zeros(3, dtype=int)),
                               kp=0.0, kd=0.0).simulate()  # the rows path must not read the vectorized arguments
    assert rows.settings["kernel"] == "rows" and vectorized.settings["kernel"] == "vectorized"
    assert np.nanmax(np.abs(rows.samples.error_norm - vectorized.samples.error_norm)) < 1e-12
    assert abs(rows.final_error[0] - vectorized.final_error[0]) < 1e-15
    assert np.allclose(rows.peak_torque, vectorized.peak_torque, rtol=1e-12)


def test_monte_carlo_draws_a_kinds_key_uniformly_after_the_relative_errors_it_leaves_alone(tmp_path):
    from rrarm.studies.sweep import sweep_parameters

    base = tmp_path / "base.toml"
    base.write_text(ADAPTIVE_BASE.format(extra=""))
    common = f'base = "{base.as_posix()}"\n[monte_carlo]\ndraws = 50\nseed = 4\n[monte_carlo.model_relative]\nm1 = 0.1\n'
    plain, drawn = tmp_path / "plain.toml", tmp_path / "drawn.toml"
    plain.write_text(common)
    drawn.write_text(common + "[monte_carlo.uniform]\nsliding_gain = [0.5, 3.0]\n")
    before, after = sweep_parameters(load_sweep(plain)), sweep_parameters(load_sweep(drawn))
    assert np.array_equal(before["model_m1"], after["model_m1"])  # the relative draws are as they were
    assert np.all((after["sliding_gain"] >= 0.5) & (after["sliding_gain"] <= 3.0)) and np.ptp(after["sliding_gain"]) > 1
    assert np.array_equal(after["sliding_gain"], sweep_parameters(load_sweep(drawn))["sliding_gain"])  # seeded
    bad = tmp_path / "bad.toml"
    bad.write_text(common + "[monte_carlo.uniform]\nadaptation_gain = [-1.0, 2.0]\n")
    out = rrarm_cli("sweep", str(bad), "--out", str(tmp_path / "out"))
    assert out.returncode == 2 and "[monte_carlo.uniform].adaptation_gain: must be one number >= 0" in out.stderr


@pytest.mark.slow  # it compiles the excitation reference's loop (18 s on a new machine), as the slow tier's sweep of
# every reference kind does (tests/test_batch_verdicts.py); a data run's verdict is in the fast tier on the run path
# (tests/test_every_kind.py)
def test_a_sweep_of_data_runs_says_so_instead_of_judging_their_tracking(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{(REPO / "scenarios" / "identification" / "excitation.toml").as_posix()}"\n'
                     "[monte_carlo]\ndraws = 2\nnoise_seed_per_draw = true\n")
    out = rrarm_cli("sweep", str(sweep), "--out", str(tmp_path / "out"))
    assert out.returncode == 0 and "data runs (the reference is not a tracking task)" in out.stdout, out.stderr
    assert "settled below" not in out.stdout and not (tmp_path / "out" / "error_envelope.png").exists()


@pytest.mark.slow
@pytest.mark.parametrize("law", ["operational_space", "joint_pd"])
def test_the_lane_loops_stages_and_references_compile_to_packed_simd_instructions(tmp_path, monkeypatch, law):
    # A guard on structure, not on time: a library call, a branch or a row at a distance known only at run time
    # in the loop over a block's runs leaves it scalar (measured: 2 to 4 times slower).
    import re

    monkeypatch.setenv(row_kernel.KERNEL_DIRECTORY_VARIABLE, str(tmp_path))  # compiled here: its code inspectable
    rows = CONTROLLERS[law].backends.rows
    # The law's own row width (kp, kd per axis, then the damping and its band, or the elbow): a law is compiled as a
    # function of its own, every entry it may read typed (the circle's row: center, radius, omega, phase).
    width = {"operational_space": 6, "joint_pd": 5}[law]
    kinds = row_kernel.LoopKinds(
        rows.function, REFERENCES["circle"].backends.rows.function, rows.states, rows.elbow, width, 5, True, True
    )
    module = row_kernel.assemble(kinds)
    X = np.zeros(module._BLOCK_ROWS * module.LANES)
    module._evaluate(X, 1, 1e-3, False)
    module._references_ahead(X, 0.1, 0.2)
    # Packed divides appear only if the law's solves vectorized; the circle's reference has none, but packed products.
    references = "divpd" if rows.elbow else "mulpd"
    for function, packed in ((module._evaluate, "divpd"), (module._references_ahead, references)):
        asm = "\n".join(function.inspect_asm().values())
        assert re.search(rf"\bv{packed}\b[^\n]*ymm", asm), f"{function.__name__} of {law} is no longer vectorized"
        assert not re.search(r"call\w*\s+\S*\b(sin|cos|tanh|atan2|fmod|exp)\b", asm)
