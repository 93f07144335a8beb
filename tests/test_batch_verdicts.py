"""Each run of a batch sweep judged by its own kinds: its verdict and every check's figure are `rrarm run`'s.

A sweep on the batch path judges each of its runs with the function `rrarm run` judges a run with
(rrarm.studies.batch_verdicts); here a few runs are drawn from a sweep of every kind the batch runs, and each is
compared, check by check, with `rrarm run` of the scenario its point describes (rrarm.studies.points.scenario_at):
the same rows in the same order, the same status, the same figure. The runs use the batch's integrator
(method = "RK4"), so that a figure differs only where the two paths round differently; one test holds the
exercise's sweep to the default adaptive integrator too, and the interaction laws, against their walls, are held to
it (`rrarm run` integrates walls by DOP853 only). What only `rrarm run` integrates beside the motion (a
mismatched model's forced error equation, the adaptive law's dissipation) the batch must say it did not evaluate.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from helpers import REPO, rrarm_cli
from test_every_kind import controller_example, reference_example

import rrarm
from rrarm.analysis.verdict_table import CheckTally, reason_kind
from rrarm.io.toml_text import toml_text
from rrarm.kinds.controllers import CONTROLLERS
from rrarm.kinds.references import REFERENCES
from rrarm.studies.points import scenario_at
from rrarm.studies.sweep import load_sweep, run_sweep

BATCH_CONTROLLERS = [k for k in CONTROLLERS if k.backends.rows is not None]
BATCH_REFERENCES = [k for k in REFERENCES if k.backends.rows is not None]
#: What the batch may leave to `rrarm run` (each says so in its reason).
IN_THE_BATCH = "not evaluated in the batch"
#: The fast tier's kind: one with its own checks on the samples (V's growth), the law the summary's test sweeps too,
#: so that a new machine compiles its loop once (the exercise's law is below with its own integrator; every kind
#: runs in the slow tier).
FAST = {"adaptive_joint"}


def _sweep_file(tmp_path: Path, document: dict, *, method: str | None = "RK4", draws: int = 3) -> Path:
    """A Monte Carlo over the model's m2 and the plant's m1 of the scenario ``document``, 1 s runs."""
    simulation = {**document.get("simulation", {}), "duration": 1.0}
    if method is not None:
        simulation["method"] = method
    base = {**document, "name": "base", "simulation": simulation}
    base.pop("animation", None)
    (tmp_path / "base.toml").write_text(toml_text(base))
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        f'name = "drawn"\nbase = "base.toml"\n[monte_carlo]\ndraws = {draws}\nseed = 3\n'
        "[monte_carlo.model_relative]\nm2 = 0.2\n[monte_carlo.plant_relative]\nm1 = 0.1\n"
    )
    return sweep


def _batch_status(result, name: str, i: int) -> str:
    failed = str(result.metrics["failed_checks"][i]).split()
    if name in failed:
        return "FAIL"
    value = result.metrics.get(f"check_{name}")
    return "not evaluated" if value is None or math.isnan(value[i]) else "PASS"


def _assert_each_drawn_run_is_rrarm_runs(sweep_path: Path, runs=(0, 2), rtol=1e-7):
    sweep = load_sweep(sweep_path)
    result = run_sweep(sweep)
    reasons = {name: set(c["not_evaluated_because"]) for name, c in result.checks["checks"].items()}
    for i in runs:
        point = {key: values[i] for key, values in result.parameters.items()}
        alone = rrarm.run_scenario(scenario_at(sweep.base, point)).verdict
        columns = [c[len("check_") :] for c in result.metrics if c.startswith("check_")]
        names = [c.name for c in alone.checks]
        assert [n for n in columns if n in names] == names  # every row of the run's, in its order
        left_to_run = []
        for check in alone.checks:
            status = _batch_status(result, check.name, i)
            if status == "not evaluated" and check.passed is not None:
                # Only what the batch cannot make, and it says so.
                assert any(r.startswith(IN_THE_BATCH) for r in reasons[check.name]), (check.name, reasons)
                left_to_run.append(check.name)
                continue
            assert status == check.status, (i, check.name, status, check.status, check.reason)
            if check.passed is not None and check.measured is not None:
                swept = result.metrics[f"check_{check.name}"][i]
                # A residual (the closed form's deviation) is the integration's error: held to a hundredth of its
                # bound, where a figure of the motion is held to rtol.
                floor = 1e-2 * abs(check.threshold) if check.threshold else 1e-12
                assert swept == pytest.approx(check.measured, rel=rtol, abs=floor), (i, check.name)
        if not left_to_run:
            assert result.metrics["verdict"][i] == alone.label, (i, alone.reason)
    return result


@pytest.mark.parametrize(
    "kind",
    [pytest.param(k, marks=() if k.name in FAST else pytest.mark.slow) for k in BATCH_CONTROLLERS],
    ids=[k.name for k in BATCH_CONTROLLERS],
)
def test_every_controller_kinds_swept_runs_are_judged_as_rrarm_run_judges_their_points(tmp_path, kind):
    document = controller_example(kind)
    if "environment" in document:
        # An interaction law against its walls: `rrarm run` integrates walls by DOP853 only, stopping at each
        # contact event, so the figures agree to the two integrations (tests/test_conformance.py holds the loop
        # with walls to its contacts' tolerances).
        _assert_each_drawn_run_is_rrarm_runs(_sweep_file(tmp_path, document, method=None), rtol=1e-6)
    else:
        _assert_each_drawn_run_is_rrarm_runs(_sweep_file(tmp_path, document))


@pytest.mark.slow
@pytest.mark.parametrize("kind", BATCH_REFERENCES, ids=[k.name for k in BATCH_REFERENCES])
def test_every_reference_kinds_swept_runs_are_judged_as_rrarm_run_judges_their_points(tmp_path, kind):
    _assert_each_drawn_run_is_rrarm_runs(_sweep_file(tmp_path, reference_example(kind)))


def test_the_exercises_sweep_is_judged_as_rrarm_run_judges_it_with_its_own_integrator(tmp_path):
    # The batch's RK4 against the default adaptive integrator of `rrarm run`: the figures agree to what the two
    # integrations do, and the exact-model closed form holds on both to its 1e-8 m.
    document = json.loads(json.dumps(controller_example(CONTROLLERS["operational_space"])))
    sweep = tmp_path / "sweep.toml"
    base = {**document, "name": "base", "simulation": {"duration": 1.0}}
    base.pop("animation", None)
    (tmp_path / "base.toml").write_text(toml_text(base))
    sweep.write_text('name = "wn"\nbase = "base.toml"\n[grid]\nwn = [4.0, 6.0]\n')
    result = _assert_each_drawn_run_is_rrarm_runs(sweep, runs=(0, 1), rtol=1e-6)
    assert list(result.metrics["check_matches_error_dynamics"]) == pytest.approx([0.0, 0.0], abs=1e-8)


def test_a_sweeps_summary_counts_each_check_as_its_table_holds_it(tmp_path):
    result = run_sweep(load_sweep(_sweep_file(tmp_path, controller_example(CONTROLLERS["adaptive_joint"]), draws=5)))
    summary = result.summary()
    labels = list(result.metrics["verdict"])
    assert summary["verdicts"] == {label: labels.count(label) for label in set(labels)}
    for name, count in summary["checks"].items():
        statuses = [_batch_status(result, name, i) for i in range(result.n_runs)]
        assert {s: count[s] for s in ("PASS", "FAIL")} == {s: statuses.count(s) for s in ("PASS", "FAIL")}, name
        assert count["PASS"] + count["FAIL"] + count["not evaluated"] + count.get("absent", 0) == result.n_runs
    # The adaptive law's V is judged on the batch's samples; its balance needs the dissipation rrarm run integrates.
    assert summary["checks"]["lyapunov_non_increasing"]["not evaluated"] == 0
    balance = summary["checks"]["energy_balance"]
    assert balance["not evaluated"] == result.n_runs
    assert all(reason.startswith(IN_THE_BATCH) for reason in balance["not_evaluated_because"])


def test_a_tally_groups_the_runs_own_figures_and_merges_chunks():
    first, second = CheckTally(), CheckTally()
    first.add("FAIL", {"completed": ("FAIL", "s", ""), "settles": ("not evaluated", "s", "stopped at t = 1.5 s")})
    second.add("FAIL", {"completed": ("FAIL", "s", ""), "settles": ("not evaluated", "s", "stopped at t = 0.25 s")})
    second.add("PASS", {"completed": ("PASS", "s", "")})
    summary = first.merge(second).summary()
    assert summary["verdicts"] == {"FAIL": 2, "PASS": 1}
    assert summary["checks"]["settles"]["not_evaluated_because"] == {reason_kind("stopped at t = 9 s"): 2}
    assert summary["checks"]["settles"]["absent"] == 1 and summary["checks"]["completed"]["FAIL"] == 2


def test_rrarm_sweep_prints_the_verdicts_and_writes_them_per_run(tmp_path):
    # The fast tier's kind (FAST): its loop is compiled once for this module.
    sweep = _sweep_file(tmp_path, controller_example(CONTROLLERS["adaptive_joint"]), draws=4)
    run_sweep(load_sweep(sweep))  # its loop compiled (as by this module's other sweeps) before the command starts
    out = tmp_path / "out"
    command = rrarm_cli("sweep", sweep, "--out", out)
    assert command.returncode == 0, command.stderr
    assert "verdicts (each run judged as `rrarm run` judges it): " in command.stdout
    header = (out / "runs.csv").read_text().split("\n", 1)[0].split(",")
    assert {"verdict", "failed_checks", "check_lyapunov_non_increasing", "check_energy_balance"} <= set(header)
    summary = json.loads((out / "summary.json").read_text())
    assert sum(summary["verdicts"].values()) == 4 and "lyapunov_non_increasing" in summary["checks"]
    dictionary = json.loads((out / "runs.columns.json").read_text())
    units = {c["name"]: c["unit"] for c in dictionary["columns"]}
    assert units["check_completed"] == "s" and units["check_settles"] == "s"
    loaded = rrarm.load_sweep(out)
    assert list(loaded.table["verdict"]) == [str(v) for v in np.asarray(loaded.table["verdict"])]
    # Its loop was compiled: the command recorded what it took beyond the runs, for the next quote.
    from rrarm.sim.measured_rates import measured_rate
    from rrarm.studies.sweep_time import fixed_key

    assert measured_rate(fixed_key(load_sweep(sweep))) is not None


def test_one_compile_serves_runs_padded_to_whole_blocks_and_runs_that_fill_them(tmp_path):
    # 4 draws fill whole blocks of LANES runs, so their rows reach the loop as the draws made them (read-only views);
    # 3 are padded (copies). Numba types a read-only array apart: both must run the one compiled signature, where
    # the second used to compile the whole loop again.
    from rrarm.compiled import row_kernel
    from rrarm.compiled.kernel import LANES

    from rrarm.studies.batch_runs import rows_loop

    document = controller_example(CONTROLLERS["adaptive_joint"])
    for draws in (LANES - 1, LANES):
        sweep = load_sweep(_sweep_file(tmp_path, document, draws=draws))
        run_sweep(sweep)
    # This loop's own signatures: another test in the same process may have compiled another loop its own way.
    loop = rows_loop(sweep.base)
    assert loop.__name__ in row_kernel._loaded
    assert len(loop.run_blocks.signatures) == 1, loop.run_blocks.signatures


def test_a_swept_runs_scenario_is_the_file_that_states_its_noise(tmp_path):
    base = rrarm.load_scenario(REPO / "scenarios" / "vertical.toml")
    varied = scenario_at(base, {"noise_q_std_deg": 0.1, "noise_seed": 7})
    assert varied.noise.q_std == pytest.approx((math.radians(0.1),) * 2) and varied.noise.seed == 7
    assert scenario_at(base, {}) is base


def test_the_sweeps_line_says_which_checks_some_runs_could_not_judge():
    from rrarm.io.summaries import sweep_verdict_line

    summary = {"verdicts": {"PASS": 9, "FAIL": 1}, "checks": {
        "steady_force": {"PASS": 3, "FAIL": 1, "not evaluated": 6,
                         "not_evaluated_because": {"the tip is still moving at the end: lengthen the run": 6}},
        "settles": {"PASS": 0, "FAIL": 0, "not evaluated": 10, "not_evaluated_because": {"interaction control": 10}},
    }}  # fmt: skip
    line = sweep_verdict_line(summary)
    assert line.startswith("verdicts (each run judged as `rrarm run` judges it): 9 PASS, 1 FAIL")
    # A check no run is judged by (tracking under interaction control) is the kind's design, not news; one that
    # some runs could not judge is: their PASS claims less.
    assert "not evaluated in some runs: steady_force in 6 (the tip is still moving at the end: lengthen the run)" in line
    assert "settles" not in line
