"""`[monte_carlo]` over an n-link base: seeded draws of the model's link errors and of the kinds' keys, each draw
a whole scenario judged as `rrarm run` judges it.

A draw's row is checked against `rrarm run` of the scenario its drawn values make (written out by hand from
runs.csv), the draws against the seed (the same seed, the same draws; the model errors uniform within their
half-width, every link its own), and every way a file can ask for what an n-link Monte Carlo does not draw is
refused in one line naming the key, nothing written.
"""

import csv
import json
import math

import numpy as np
import pytest

from helpers import rrarm_cli
from test_planar_scenarios import KIND_TABLES, _file, _with

BASE = _with(controller=KIND_TABLES["operational_space"], simulation={"duration": 0.5})


def _monte_carlo(tmp_path, body: str, base=None) -> "Path":
    base_path = _file(tmp_path, base or BASE, "base")
    path = tmp_path / "mc.toml"
    path.write_text(f'name = "mc"\nbase = "{base_path.name}"\n{body}')
    return path


def _rows(folder):
    with (folder / "runs.csv").open() as table:
        return list(csv.DictReader(table))


def test_a_draw_is_the_scenario_its_values_make_judged_as_rrarm_run_judges_it(tmp_path):
    body = "[monte_carlo]\ndraws = 3\nseed = 5\n[monte_carlo.model_relative]\nmass = 0.2\n[monte_carlo.uniform]\nwn = [4.0, 8.0]\n"
    out = rrarm_cli("sweep", _monte_carlo(tmp_path, body), "--out", tmp_path / "out")
    assert out.returncode == 0 and "3 runs (monte_carlo)" in out.stdout, out.stdout + out.stderr
    rows = _rows(tmp_path / "out")
    assert list(rows[0])[:5] == ["run", "model_mass_1", "model_mass_2", "model_mass_3", "wn"]
    drawn = np.array([[float(r[f"model_mass_{a}"]) for a in (1, 2, 3)] for r in rows])
    assert np.all(np.abs(drawn) <= 0.2) and len({*drawn.ravel()}) == 9  # every link its own draw
    row = rows[2]
    point = _with(controller=KIND_TABLES["operational_space"], simulation={"duration": 0.5})
    point["controller"] = {**point["controller"], "wn": float(row["wn"]),
                           "model": {"relative_error": {"mass": [float(row[f"model_mass_{a}"]) for a in (1, 2, 3)]}}}  # fmt: skip
    alone = rrarm_cli("run", _file(tmp_path, point, "alone"), "--out", tmp_path / "alone", "--no-animation")
    metrics = json.loads((tmp_path / "alone" / "metrics.json").read_text())
    assert row["verdict"] == metrics["verdict"] and alone.returncode in (0, 1)
    for check in metrics["checks"]:
        value = float(row[f"check_{check['name']}"])
        if check["passed"] is None:
            assert math.isnan(value), check["name"]
        elif check["measured"] is None:
            assert math.isinf(value), check["name"]
        else:  # the batch's run against rrarm run's: the same RK4, to round-off
            assert math.isclose(value, check["measured"], rel_tol=1e-6, abs_tol=1e-15), check["name"]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["kind"] == "monte_carlo" and summary["seed"] == 5 and sum(summary["verdicts"].values()) == 3
    columns = {c["name"]: c for c in json.loads((tmp_path / "out" / "runs.columns.json").read_text())["columns"]}
    assert columns["model_mass_2"]["relative_error"] and "link 2" in columns["model_mass_2"]["meaning"]
    assert not any(c.get("described_by_suffix") for c in columns.values())


def test_the_seed_fixes_the_draws(tmp_path):
    body = "[monte_carlo]\ndraws = 2\nseed = {seed}\n[monte_carlo.uniform]\nwn = [4.0, 8.0]\n"
    drawn = {}
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        folder = tmp_path / name
        folder.mkdir()
        out = rrarm_cli("sweep", _monte_carlo(folder, body.format(seed=seed)), "--out", folder / "out")
        assert out.returncode == 0, out.stderr
        drawn[name] = [r["wn"] for r in _rows(folder / "out")]
    assert drawn["a"] == drawn["b"] != drawn["c"]


@pytest.mark.slow
def test_a_kind_outside_the_batch_draws_the_same_way_one_run_per_process(tmp_path):
    base = _with(controller=KIND_TABLES["joint_computed_torque"], simulation={"duration": 0.3})
    body = "[monte_carlo]\ndraws = 2\n[monte_carlo.model_relative]\ninertia = 0.1\n"
    out = rrarm_cli("sweep", _monte_carlo(tmp_path, body, base), "--out", tmp_path / "out")
    assert out.returncode == 0 and "each as `rrarm run` runs it" in out.stdout, out.stdout + out.stderr
    assert [r["verdict"] for r in _rows(tmp_path / "out")] != []


@pytest.mark.parametrize("body, fragment", [
    ("[monte_carlo]\ndraws = 2\n[monte_carlo.plant_relative]\nmass = 0.1\n", "[monte_carlo].plant_relative: an n-link plant is the file's [[arm.links]]"),
    ("[monte_carlo]\ndraws = 2\nnoise_seed_per_draw = true\n", "[monte_carlo].noise_seed_per_draw: an arm of 3 or more links runs without"),
    ("[monte_carlo]\nseed = 2\n[monte_carlo.uniform]\nwn = [4.0, 5.0]\n", "[monte_carlo]: missing value: draws"),
    ("[monte_carlo]\ndraws = 0\n[monte_carlo.uniform]\nwn = [4.0, 5.0]\n", "[monte_carlo].draws: must be a whole number from 1 to"),
    ("[monte_carlo]\ndraws = 2\n", "missing value: [monte_carlo.model_relative] or [monte_carlo.uniform]"),
    ("[monte_carlo]\ndraws = 2\n[monte_carlo.model_relative]\nm1 = 0.1\n", "[monte_carlo.model_relative].m1: not a link parameter"),
    ("[monte_carlo]\ndraws = 2\n[monte_carlo.model_relative]\nmass = 1.5\n", "[monte_carlo.model_relative].mass: must be a number in [0, 1)"),
    ("[monte_carlo]\ndraws = 2\n[monte_carlo.uniform]\nwnn = [4.0, 5.0]\n", "[monte_carlo.uniform].wnn: not a number this base's kinds take (did you mean 'wn'?)"),
    ("[monte_carlo]\ndraws = 2\n[monte_carlo.uniform]\nwn = [5.0, 4.0]\n", "[monte_carlo.uniform].wn: must be [low, high] with low <= high"),
    ("[monte_carlo]\ndraws = 2\n[monte_carlo.uniform]\nwn = [4.0, 5.0]\n[grid]\nk0 = [1.0]\n", "give [grid] (key = [values]) or [monte_carlo]"),
    ("[monte_carlo]\ndraws = 100000\n[monte_carlo.uniform]\nwn = [4.0, 5.0]\n", "would take about"),
])  # fmt: skip
def test_what_an_n_link_monte_carlo_does_not_draw_is_refused_naming_the_key(tmp_path, body, fragment):
    base = dict(BASE, simulation={"duration": 30.0}) if "100000" in body else BASE
    out = rrarm_cli("sweep", _monte_carlo(tmp_path, body, base), "--out", tmp_path / "out")
    assert out.returncode == 2 and fragment in out.stderr and out.stderr.count("\n") == 1, out.stderr
    assert not (tmp_path / "out").exists()


def test_a_drawn_model_error_the_base_already_sets_is_refused(tmp_path):
    base = _with(controller={**KIND_TABLES["operational_space"], "model": {"relative_error": {"mass": 0.1}}})
    body = "[monte_carlo]\ndraws = 2\n[monte_carlo.model_relative]\nmass = 0.1\n"
    out = rrarm_cli("sweep", _monte_carlo(tmp_path, body, base), "--out", tmp_path / "out")
    assert out.returncode == 2 and "the base already sets [controller.model.relative_error].mass" in out.stderr


def test_the_shipped_n_link_monte_carlo_reads_every_draw_as_a_scenario():
    from helpers import REPO

    from rrarm.studies.sweep import load_sweep

    sweep = load_sweep(REPO / "scenarios" / "sweeps" / "redundancy_model_monte_carlo.toml")
    assert sweep.kind == "monte_carlo" and sweep.n_runs == 200 and sweep.seed == 2026
    columns = sweep.columns()
    assert set(columns) == {f"model_{p}_{a}" for p in ("mass", "inertia", "com") for a in (1, 2, 3)}
    assert max(abs(columns["model_com_2"])) <= 0.05 and max(abs(columns["model_mass_1"])) <= 0.1
    point = sweep.points[7]  # the draw laid over the base: its model's links are the plant's times (1 + error)
    mass = [link.mass for link in point.arm_hat.links]
    expected = [link.mass * (1.0 + columns[f"model_mass_{a + 1}"][7]) for a, link in enumerate(point.arm.links)]
    assert np.allclose(mass, expected, rtol=1e-15)


def test_a_two_link_monte_carlo_names_its_own_keys_for_an_n_link_parameter(tmp_path):
    from helpers import REPO

    path = tmp_path / "sweep.toml"
    path.write_text(f'base = "{REPO / "scenarios" / "vertical.toml"}"\n[monte_carlo]\ndraws = 2\n'
                    "[monte_carlo.model_relative]\ninertia = 0.1\n")  # fmt: skip
    out = rrarm_cli("sweep", path, "--out", tmp_path / "out")
    message = "[monte_carlo.model_relative].inertia: is a link parameter of an arm of 3 or more links; on this two-link arm give iz1, iz2"
    assert out.returncode == 2 and message in out.stderr and out.stderr.count("\n") == 1, out.stderr
