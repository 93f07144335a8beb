"""Sweeps of bases with walls on the batch's loop with walls: each run judged as `rrarm run` judges it, the force
loop's stability against Routh-Hurwitz."""

import csv
import json
import tomllib

import numpy as np
import pytest
from helpers import REPO, rrarm_cli

import rrarm
from rrarm.studies.points import scenario_at
from rrarm.studies.sweep import load_sweep

BASE = REPO / "scenarios" / "interaction" / "force_loop_base.toml"


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)


def _write_base(tmp_path, **simulation):
    """The shipped base, its run shortened (the tests' time)."""
    data = tomllib.loads(BASE.read_text())
    data["simulation"].update(simulation)
    lines = []
    for section, table in data.items():
        if section == "environment":
            for wall in table["walls"]:
                lines += ["[[environment.walls]]", *(f"{k} = {_toml_value(v)}" for k, v in wall.items())]
        elif isinstance(table, dict):
            lines += [f"[{section}]", *(f"{k} = {_toml_value(v)}" for k, v in table.items())]
        else:
            lines.insert(0, f"{section} = {_toml_value(table)}")
    path = tmp_path / "base.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _write_sweep(tmp_path, grid: str, base=None, extra: str = "") -> object:
    base = base or _write_base(tmp_path, duration=2.0)
    path = tmp_path / "sweep.toml"
    path.write_text(f'name = "walls"\nbase = "{base.as_posix()}"\n{extra}[grid]\n{grid}')
    return path


@pytest.fixture(scope="module")
def stability(tmp_path_factory):
    """A 2 x 2 grid across the Routh-Hurwitz boundary, through the command line (2 s runs)."""
    tmp = tmp_path_factory.mktemp("stability")
    path = _write_sweep(tmp, "wall_stiffness = [5000.0, 50000.0]\nki = [1.0e-3, 8.0e-3]\n")
    out = tmp / "out"
    result = rrarm_cli("sweep", path, "--out", out)
    assert result.returncode == 0, result.stderr
    with open(out / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    return path, out, rows, result.stdout


@pytest.mark.slow  # compiles a loop of its own (about a minute on a new machine)
def test_a_sweep_with_walls_runs_on_the_loop_with_walls_and_judges_each_run(stability):
    path, out, rows, stdout = stability
    assert "4 runs (grid), 4 completed" in stdout and "verdicts (each run judged as `rrarm run` judges it)" in stdout
    assert {p.name for p in out.iterdir()} >= {"runs.csv", "summary.json", "force_loop_stability.png"}
    # Every column has its meaning, each check's figure its check's unit (none read off a name alone).
    columns = {c["name"]: c for c in json.loads((out / "runs.columns.json").read_text())["columns"]}
    assert list(columns) == list(rows[0]) and not [c for c in columns.values() if c.get("described_by_suffix")]
    assert columns["check_final_error"]["unit"] == "m" and columns["wall_stiffness"]["unit"] == "N/m"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["kernel"] == "contact" and summary["runs"] == 4 and summary["step_s"] == 1e-3
    # The contact's columns, not the tracking ones: the reference lies inside the wall by design.
    assert "peak_normal_force_n" in columns and "settling_time_s" not in columns
    # The Routh-Hurwitz limit k_D / (m_d k): 0.012 on the soft wall, 0.0012 on the stiff one.
    outcome = {(float(r["wall_stiffness"]), float(r["ki"])): r for r in rows}
    for (k, ki), row in outcome.items():
        stable = ki < 60.0 / k
        assert float(row["check_force_loop_stable"]) == pytest.approx(ki * k / 60.0, rel=1e-12)
        assert (row["verdict"] == "PASS") is stable, (k, ki, row["verdict"])
    # The unstable one on the stiff wall ends in a limit cycle, bouncing off the wall.
    assert int(float(outcome[(50000.0, 8e-3)]["late_contact_losses"])) > 0


@pytest.mark.slow
def test_each_point_is_judged_as_rrarm_run_judges_its_scenario(stability):
    # rrarm run integrates the point by DOP853, stopping at each contact event; the batch by RK4 at 1 ms, each
    # event located inside its step: their checks agree to the integrators' accuracy, their verdicts exactly.
    path, _, rows, _ = stability
    sweep = load_sweep(path)
    for values in ({"wall_stiffness": 5000.0, "ki": 8e-3}, {"wall_stiffness": 5000.0, "ki": 1e-3}):
        row = next(r for r in rows if all(float(r[k]) == v for k, v in values.items()))
        single = rrarm.run_scenario(scenario_at(sweep.base, values))
        assert row["verdict"] == single.verdict.label
        for check in single.verdict.checks:
            measured = float(row[f"check_{check.name}"])
            # A check not evaluated has no figure in the table (tracking under interaction control, say).
            if check.passed is None or check.measured is None:
                assert np.isnan(measured), check.name
            else:
                assert measured == pytest.approx(check.measured, rel=1e-6, abs=1e-9), check.name
        peak = float(np.max(single.result.contact.normal_force))
        assert float(row["peak_normal_force_n"]) == pytest.approx(peak, rel=1e-6)


@pytest.mark.slow
def test_the_measured_decay_of_the_force_error_is_the_dominant_roots(stability):
    _, _, rows, _ = stability
    measured = [
        (float(r["force_error_growth_rate_1_s"]), float(r["design_dominant_rate_1_s"]))
        for r in rows
        if r["verdict"] == "PASS"
    ]
    assert len(measured) == 3
    for growth, predicted in measured:
        assert predicted < 0.0 and growth == pytest.approx(predicted, rel=0.05)


def test_the_dominant_root_decides_stability_as_routh_hurwitz_does():
    # On an elastic wall the sign of the dominant root's real part flips exactly at k_I = k_D (1 + k_F k) / (m_d k).
    from rrarm.control.interaction import ForceController
    from rrarm.model.environment import Wall

    wall = Wall(point=(1.3, 0.0), normal=(-1.0, 0.0), stiffness=2e4)
    arm = rrarm.RRArm(g=9.81)
    for kf in (0.0, 1e-4):
        limit = 60.0 * (1.0 + kf * 2e4) / 2e4
        for ki, sign in ((0.99 * limit, -1.0), (1.01 * limit, 1.0)):
            law = ForceController(arm, rrarm.FixedPoint((1.3, 0.8)), (-1.0, 0.0), 10.0, kd=60.0, kf=kf, ki=ki)
            assert np.sign(law.dominant_rate(wall)) == sign and np.sign(law.routh_margin(2e4)) == -sign


@pytest.mark.parametrize("grid, base, key, message", [
    ("wall_stiffness = [0.0, 1000.0]\n", None, "[grid].wall_stiffness", "stiffness must be a finite number > 0"),
    ("wall_stiffness = [1000.0]\n", REPO / "scenarios" / "vertical.toml", "[grid].wall_stiffness",
     "the base has no [[environment.walls]]"),
    ("ki = [1.0e-3, 2.0e-2]\n", REPO / "scenarios" / "interaction" / "press_force.toml", "[grid]",
     "at ki = 0.02: [controller].ki: the force loop is beyond its stability limit on the wall"),
])  # fmt: skip
def test_a_wall_sweep_that_cannot_run_is_refused_naming_the_key(tmp_path, grid, base, key, message):
    path = _write_sweep(tmp_path, grid, base=base)
    result = rrarm_cli("sweep", path, "--out", tmp_path / "out")
    assert result.returncode == 2 and f"{key}: " in result.stderr and message in result.stderr, result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "out").exists()


def test_identification_is_refused_on_a_base_with_walls(tmp_path):
    path = _write_sweep(tmp_path, "ki = [1.0e-3]\n", extra="")
    path.write_text(path.read_text() + "[identify]\n")
    result = rrarm_cli("sweep", path, "--out", tmp_path / "out")
    assert (
        result.returncode == 2 and "identify: identification's model has no term for the walls' force" in result.stderr
    )


def test_a_point_varies_the_plant_and_keeps_the_model():
    base = rrarm.load_scenario(BASE)
    varied = scenario_at(base, {"plant_m2": 0.2, "wall_damping": 30.0})
    assert varied.plant.m2 == pytest.approx(1.2 * base.plant.m2) and varied.arm_hat.m2 == base.arm_hat.m2
    assert varied.environment.walls[0].damping == 30.0 and base.environment.walls[0].damping == 0.0
