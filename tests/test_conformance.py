"""One scenario, one answer: every feature along every path that claims it equals the reference path.

The matrix and the comparisons are ``validation/conformance.py`` (run it to print the deviations); this
test runs it with the browser (CI never skips the page) and holds every pair to its tolerance, every
path's declaration to the matrix (a feature a path claims has a row; one it does not claim is refused).
"""

import importlib
import sys
from pathlib import Path

import pytest

#: The conformance matrix: every path against the reference path (make test-all).
pytestmark = pytest.mark.slow

from rrarm.studies.paths import BATCH, EXPLORER, FEATURES, RUN, scenario_features

# Imported as a module from its folder (not run as a file): its worker processes find its functions by name.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "validation"))
CONFORMANCE = vars(importlib.import_module("conformance"))


@pytest.fixture(scope="module")
def matrix(browser):
    page = browser.browser.new_page()
    rows, refusals = CONFORMANCE["run_matrix"](page)
    page.close()
    return rows, refusals


def test_every_feature_a_path_claims_has_a_row_and_every_other_is_refused():
    covered = {path.command: set() for path in (RUN, BATCH, EXPLORER)}
    rows = [CONFORMANCE["scenario_of"](name) for name in CONFORMANCE["MATRIX"]]
    rows += [CONFORMANCE["wall_scenario_of"](name) for name in CONFORMANCE["WALL_MATRIX"]]
    for scenario in rows:
        features = {f.name for f in scenario_features(scenario)}
        for path in (RUN, BATCH, EXPLORER):
            if features <= path.runs:
                covered[path.command] |= features
    # Every feature runs on at least one path beside the reference, which a row compares with it.
    assert RUN.runs - BATCH.runs - EXPLORER.runs == set()
    for path in (RUN, BATCH, EXPLORER):
        assert path.runs <= covered[path.command], (
            f"{path.command}: no row runs {sorted(path.runs - covered[path.command])}"
        )
    assert set(RUN.runs) == set(FEATURES)  # the reference path runs everything


def test_the_batch_against_walls_meets_rrarm_run_to_the_contacts_tolerances():
    # The loop with walls (each onset and loss located inside its step) against DOP853 stopping at each event:
    # every event's time within 1e-6 s, the tip within 1e-7 m and the normal force within 1e-6 of its scale at
    # every sample, the same verdict.
    rows = CONFORMANCE["run_wall_matrix"]()
    tolerance = CONFORMANCE["WALL_TOLERANCES"]
    assert len(rows) >= 10
    failures = [f"{name}: {kind} {value:.2e} > {tolerance[kind]:g}" for name, row in rows.items()
                for kind, value in row.items() if not value <= tolerance[kind]]  # fmt: skip
    assert failures == [], "\n".join(failures)


@pytest.mark.parametrize("pair", ["batch vs run-rk4", "explorer vs run-rk4", "run-rk4 vs run"])
def test_each_pair_meets_its_tolerance(matrix, pair):
    rows, _ = matrix
    tolerance = CONFORMANCE["tolerance_of"](pair)
    compared = [name for name, pairs in rows.items() if pair in pairs]
    assert len(compared) >= 10
    failures = [f"{name}: {kind} {value:.2e} > {tolerance.get(kind, 0.0):g}"
                for name in compared for kind, value in rows[name][pair].items()
                if not value <= tolerance.get(kind, 0.0)]  # fmt: skip
    assert failures == [], "\n".join(failures)


def test_paths_refuse_what_they_do_not_run_in_one_line(matrix):
    _, refusals = matrix
    assert refusals, "the matrix has rows some path must refuse"
    not_refused = [f"{name}: {command}" for name, paths in refusals.items() for command, ok in paths.items() if not ok]
    assert not_refused == []
    # The refusals the paths' declarations predict, no more and no fewer.
    for name, paths in refusals.items():
        features = {f.name for f in scenario_features(CONFORMANCE["scenario_of"](name))}
        assert ("rrarm sweep" in paths) == (not features <= BATCH.runs)
        assert ("rrarm explore" in paths) == (not features <= EXPLORER.runs)


def test_the_n_link_batch_meets_rrarm_run_to_rounding_row_by_row():
    # The compiled n-link batch (the sweeps' path for the redundant task law) against simulate_planar, the
    # same RK4: every sample to round-off, the same end and message, the same verdict check by check.
    rows = CONFORMANCE["run_planar_matrix"]()
    tolerance = CONFORMANCE["PLANAR_TOLERANCES"]
    assert len(rows) >= 8
    failures = [f"{name}: {kind} {value:.2e} > {tolerance[kind]:g}" for name, row in rows.items()
                for kind, value in row.items() if not value <= tolerance[kind]]  # fmt: skip
    assert failures == [], "\n".join(failures)
