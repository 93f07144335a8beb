"""Every shipped kind, with its documented example keys, runs through `rrarm run` and the library alike.

Each row of the controller and reference registries carries an ``example`` (the keys its manual entry shows).
Here each example becomes a scenario file on a base that suits the kind (the vertical exercise for free motion,
the first shipped interaction scenario of the kind for a law that needs a wall), and the test asks what a user
would see: `rrarm run` exits 0 (PASS) or 1 (FAIL), never with a traceback, and writes its folder; the verdict
in metrics.json is the one the library gives for the same file, check by check, as a user writes it
(``rrarm.simulate`` of the law, then ``rrarm.verify`` of the result alone). An internal error exits 3 with
one line naming the file that holds its traceback. Short runs (0.3 s): the point is that every row runs on
every path, not what a long run of it measures.
"""

import json
import tomllib
from pathlib import Path

import pytest

from helpers import REPO, rrarm_cli

import rrarm
from rrarm.kinds.controllers import CONTROLLERS
from rrarm.studies.experiment import build_controller
from rrarm.kinds.references import REFERENCES
from rrarm.io.toml_text import toml_text

#: The run's length: long enough to leave the first samples, short enough to walk every row in seconds.
DURATION_S = 0.3


def _shipped(path: str) -> dict:
    with open(REPO / "scenarios" / path, "rb") as file:
        return tomllib.load(file)


def _interaction_base(kind: str) -> dict | None:
    """The first shipped interaction scenario whose controller is ``kind`` (None for a free-motion law)."""
    for path in sorted((REPO / "scenarios" / "interaction").glob("*.toml")):
        document = _shipped(f"interaction/{path.name}")
        if document.get("controller", {}).get("type") == kind and "variants" not in document:
            return document
    return None


def _scenario_file(tmp_path: Path, document: dict, name: str) -> Path:
    document = {**document, "name": name, "simulation": {**document.get("simulation", {}), "duration": DURATION_S}}
    document.pop("animation", None)
    path = tmp_path / f"{name}.toml"
    path.write_text(toml_text(document))
    return path


def controller_example(kind) -> dict:
    """The scenario of a controller kind's documented example, on the base that suits it."""
    base = _interaction_base(kind.name) or _shipped("vertical.toml")
    return {**base, "controller": {"type": kind.name, **kind.file.example}}


def reference_example(kind) -> dict:
    """The scenario of a reference kind's documented example under the exercise's law."""
    base = _shipped("identification/excitation.toml" if kind.name == "excitation" else "vertical.toml")
    return {**base, "reference": {"type": kind.name, **kind.file.example}}


def _checks(document: dict) -> list[tuple]:
    return [(c["name"], c["status"], c["reason"]) for c in document["checks"]]


def library_verdict(scenario):
    """The library as a user calls it: the law simulated by rrarm.simulate, then rrarm.verify of the result alone."""
    options = {**scenario.simulation.options(), "singularity_threshold": scenario.singularity_threshold}
    alone = rrarm.simulate(scenario.plant, build_controller(scenario), scenario.q0, scenario.qd0,
                           scenario.simulation.duration, torque_limit=scenario.controller.torque_limit,
                           control_rate=scenario.controller.rate, noise=scenario.noise,
                           environment=scenario.environment, **options)  # fmt: skip
    return rrarm.verify(alone, settings=scenario.verification)


def _run_both_ways(tmp_path: Path, scenario_path: Path):
    """`rrarm run` of the file, and the library's run of the same file: (command result, metrics.json, run)."""
    out = tmp_path / "out"
    command = rrarm_cli("run", scenario_path, "--out", out, "--no-animation")
    assert "Traceback" not in command.stderr and "internal error" not in command.stderr, command.stderr
    assert command.returncode in (0, 1), (command.returncode, command.stderr)
    metrics = json.loads((out / "metrics.json").read_text())
    assert (out / "report.html").is_file() and (out / "timeseries.csv").is_file()
    library = library_verdict(rrarm.load_scenario(scenario_path))
    assert command.returncode == (0 if library.passed else 1)
    assert _checks(library.to_dict()) == _checks(metrics), "rrarm.verify and rrarm run disagree"
    _assert_the_folder_loads_back(out, metrics)
    return command, metrics, library


def _assert_the_folder_loads_back(out: Path, metrics: dict) -> None:
    """The folder read back by rrarm.load_run is the run: judged again, the same verdict, check by check, and
    rrarm.verify of the loaded result alone agrees; every column of its tables has a meaning in its data
    dictionary."""
    loaded = rrarm.load_run(out)
    assert loaded.recorded.differences(loaded.verdict) == []
    assert _checks(rrarm.verify(loaded.result, settings=loaded.scenario.verification).to_dict()) == _checks(metrics)
    assert loaded.provenance["folder"] == "run" and loaded.provenance["command"].startswith("rrarm run")
    for table in ("timeseries", "control_log"):
        if (out / f"{table}.csv").is_file():
            dictionary = json.loads((out / f"{table}.columns.json").read_text())
            header = (out / f"{table}.csv").read_text().split("\n", 1)[0].split(",")
            assert [c["name"] for c in dictionary["columns"]] == header
            assert not [c["name"] for c in dictionary["columns"] if c.get("described_by_suffix")]


@pytest.mark.parametrize("kind", list(CONTROLLERS), ids=CONTROLLERS.names)
def test_every_controller_kind_runs_its_example_through_rrarm_run_and_the_library(tmp_path, kind):
    assert kind.file.example, f"the {kind.name} row documents no example"
    assert set(kind.file.example) <= set(kind.key_names), "an example key the kind does not declare"
    path = _scenario_file(tmp_path, controller_example(kind), f"example-{kind.name}")
    _, metrics, verdict = _run_both_ways(tmp_path, path)
    assert metrics["scenario"]["controller"]["type"] == kind.name
    assert metrics["verdict"] == verdict.label


@pytest.mark.parametrize("kind", list(REFERENCES), ids=REFERENCES.names)
def test_every_reference_kind_is_judged_alike_by_the_library_and_a_scenario_run(kind):
    # The fast tier's walk of the references (the circle and the point also run through `rrarm run` above):
    # the scenario path and rrarm.verify of the library's run give the same rows.
    assert kind.file.example and set(kind.file.example) <= set(kind.key_names)
    document = reference_example(kind)
    scenario = rrarm.parse_scenario({**document, "simulation": {**document.get("simulation", {}),
                                                                 "duration": DURATION_S}})  # fmt: skip
    run = rrarm.run_scenario(scenario)
    assert _checks(library_verdict(scenario).to_dict()) == _checks(run.verdict.to_dict())
    if not kind.theory.tracking:  # a data run (the excitation): its tracking is said not to apply, not failed
        rows = {c["name"]: c for c in run.verdict.to_dict()["checks"]}
        for name in ("settles", "final_error", "steady_state_rms"):
            assert rows[name]["status"] == "not evaluated" and "data run" in rows[name]["reason"], rows[name]


@pytest.mark.slow
@pytest.mark.parametrize("kind", list(REFERENCES), ids=REFERENCES.names)
def test_every_reference_kind_runs_its_example_through_rrarm_run_and_the_library(tmp_path, kind):
    assert kind.file.example and set(kind.file.example) <= set(kind.key_names)
    path = _scenario_file(tmp_path, reference_example(kind), f"example-{kind.name}")
    _, metrics, _ = _run_both_ways(tmp_path, path)
    assert metrics["scenario"]["reference"]["type"] == kind.name


def test_the_joint_computed_torque_law_writes_its_design_into_metrics_json(tmp_path):
    # The crash of f5130ac: the describe function read wn and zeta off a law that only declares its ErrorDesign.
    kind = CONTROLLERS["joint_computed_torque"]
    path = _scenario_file(tmp_path, {**_shipped("horizontal.toml"), "controller": {"type": kind.name, "wn": 4.0}},
                          "jct")  # fmt: skip
    _, metrics, _ = _run_both_ways(tmp_path, path)
    controller = metrics["scenario"]["controller"]
    assert controller["natural_frequency_rad_s"] == [4.0, 4.0] and controller["damping_ratio"] == [1.0, 1.0]
    assert controller["elbow"] == "up"


def test_an_internal_error_exits_3_with_one_line_naming_its_traceback_and_writes_nothing(tmp_path, monkeypatch):
    from rrarm.studies import experiment

    def broken(scenario):
        raise ZeroDivisionError("a bug planted by the test")

    monkeypatch.setattr(experiment, "judge_run", lambda *a: broken(None))
    out = tmp_path / "out"
    command = rrarm_cli("run", REPO / "scenarios" / "horizontal.toml", "--out", out, "--no-animation")
    assert command.returncode == 3
    lines = [line for line in command.stderr.strip().splitlines() if not line.startswith("running ")]  # its quote
    assert len(lines) == 1 and "internal error (a bug in rrarm" in lines[0], command.stderr
    assert "ZeroDivisionError: a bug planted by the test" in lines[0]
    saved = Path(lines[0].split("the traceback is in ")[1].split(",")[0])
    text = saved.read_text()
    assert "Traceback (most recent call last)" in text and "rrarm run" in text and "broken" in text
    saved.unlink()
    assert not out.exists() and not list(tmp_path.glob(".out*"))


#: The free-motion laws on a model 20 % off in m2, each with the rows of its own theory that the record must carry.
MISMATCH_ROWS = {"operational_space": "matches_forced_error_dynamics", "joint_computed_torque":
                 "matches_forced_error_dynamics", "adaptive_operational": "energy_balance",
                 "adaptive_joint": "lyapunov_non_increasing", "sliding_mode": "reaching_condition"}  # fmt: skip


@pytest.mark.parametrize("name", list(MISMATCH_ROWS))
def test_on_a_mismatched_model_rrarm_verify_judges_as_rrarm_run_does(name):
    # The finding of f5130ac: from the library the kinds' own rows were missing (no forced equation, no balance,
    # no reaching condition). An arm that ships nowhere, a model 20 % heavy in m2.
    document = {**_shipped("vertical.toml"), "controller": {"type": name, "model": {"relative_error": {"m2": 0.2}}},
                "arm": {"plane": "vertical", "l1": 0.9, "l2": 0.7, "m1": 1.4, "m2": 0.8, "iz1": 0.3, "iz2": 0.2,
                        "r1": 0.4, "r2": 0.3}, "simulation": {"duration": 0.4},
                "reference": {"type": "circle", "center": [0.9, 0.6], "radius": 0.3}}  # fmt: skip
    scenario = rrarm.parse_scenario(document)
    run = rrarm.run_scenario(scenario)
    result = rrarm.simulate(scenario.plant, build_controller(scenario), scenario.q0, scenario.qd0, 0.4)
    library = rrarm.verify(result, settings=scenario.verification)
    assert _checks(library.to_dict()) == _checks(run.verdict.to_dict())
    row = next(c for c in library.checks if c.name == MISMATCH_ROWS[name])
    assert row.passed is not None, row.summary  # evaluated, not left out


def test_verify_refuses_gains_that_are_not_the_laws_own():
    plant = rrarm.RRArm(g=9.81)
    law = rrarm.OperationalSpaceController(plant, rrarm.Circle(), kp=25.0, kd=10.0)
    result = rrarm.simulate(plant, law, [-1.0471975511965976, 2.0943951023931953], [0.0, 0.0], 0.3)
    assert rrarm.verify(result, 25.0, 10.0).checks == rrarm.verify(result).checks
    with pytest.raises(ValueError, match=r"kp = 16.0 is not the OperationalSpaceController's own \(\[25.0, 25.0\]\)"):
        rrarm.verify(result, 16.0, 8.0)


def test_a_run_without_its_theorys_integrand_says_its_forced_check_was_not_evaluated():
    plant = rrarm.RRArm(g=9.81)
    law = rrarm.OperationalSpaceController(rrarm.with_relative_errors(plant, {"m2": 0.2}), rrarm.Circle())
    q0 = [-1.0471975511965976, 2.0943951023931953]
    skipped = rrarm.simulate(plant, law, q0, [0.0, 0.0], 0.3, theory_integrand=False)
    assert skipped.integrals is None and not skipped.settings.theory_integrals
    row = next(c for c in rrarm.verify(skipped).checks if c.name == "matches_forced_error_dynamics")
    assert row.passed is None and "theory_integrand=False" in row.reason
    full = rrarm.simulate(plant, law, q0, [0.0, 0.0], 0.3)
    assert next(c for c in rrarm.verify(full).checks if c.name == "matches_forced_error_dynamics").passed
