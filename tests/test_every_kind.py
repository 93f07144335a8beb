"""Every shipped kind, with its documented example keys, runs through `rrarm run` and the library alike.

Each row of the controller and reference registries carries an ``example`` (the keys its manual entry shows).
Here each example becomes a scenario file on a base that suits the kind (the vertical exercise for free motion,
the first shipped interaction scenario of the kind for a law that needs a wall), and the test asks what a user
would see: `rrarm run` exits 0 (PASS) or 1 (FAIL), never with a traceback, and writes its folder; the verdict
in metrics.json is the one the library gives for the same file, check by check. An internal error exits 3 with
one line naming the file that holds its traceback. Short runs (0.3 s): the point is that every row runs on
every path, not what a long run of it measures.
"""

import json
import tomllib
from pathlib import Path

import pytest

from helpers import REPO, rrarm_cli

import rrarm
from rrarm.app.controller_kinds import CONTROLLERS
from rrarm.app.reference_kinds import REFERENCES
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
    return {**base, "controller": {"type": kind.name, **kind.example}}


def reference_example(kind) -> dict:
    """The scenario of a reference kind's documented example under the exercise's law."""
    base = _shipped("identification/excitation.toml" if kind.name == "excitation" else "vertical.toml")
    return {**base, "reference": {"type": kind.name, **kind.example}}


def _checks(document: dict) -> list[tuple]:
    return [(c["name"], c["status"], c["reason"]) for c in document["checks"]]


def _run_both_ways(tmp_path: Path, scenario_path: Path):
    """`rrarm run` of the file, and the library's run of the same file: (command result, metrics.json, run)."""
    out = tmp_path / "out"
    command = rrarm_cli("run", scenario_path, "--out", out, "--no-animation")
    assert "Traceback" not in command.stderr and "internal error" not in command.stderr, command.stderr
    assert command.returncode in (0, 1), (command.returncode, command.stderr)
    metrics = json.loads((out / "metrics.json").read_text())
    assert (out / "report.html").is_file() and (out / "timeseries.csv").is_file()
    run = rrarm.run_scenario(rrarm.load_scenario(scenario_path))
    assert command.returncode == (0 if run.verdict.passed else 1)
    return command, metrics, run


@pytest.mark.parametrize("kind", list(CONTROLLERS), ids=CONTROLLERS.names)
def test_every_controller_kind_runs_its_example_through_rrarm_run_and_the_library(tmp_path, kind):
    assert kind.example, f"the {kind.name} row documents no example"
    assert set(kind.example) <= set(kind.key_names), "an example key the kind does not declare"
    path = _scenario_file(tmp_path, controller_example(kind), f"example-{kind.name}")
    _, metrics, run = _run_both_ways(tmp_path, path)
    assert metrics["scenario"]["controller"]["type"] == kind.name
    assert metrics["verdict"] == run.verdict.label
    assert _checks(metrics) == _checks(run.verdict.to_dict())


@pytest.mark.parametrize("kind", list(REFERENCES), ids=REFERENCES.names)
def test_every_reference_kind_runs_its_example_through_rrarm_run_and_the_library(tmp_path, kind):
    assert kind.example and set(kind.example) <= set(kind.key_names)
    path = _scenario_file(tmp_path, reference_example(kind), f"example-{kind.name}")
    _, metrics, run = _run_both_ways(tmp_path, path)
    assert metrics["scenario"]["reference"]["type"] == kind.name
    assert _checks(metrics) == _checks(run.verdict.to_dict())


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
    from rrarm.app import experiment

    def broken(scenario):
        raise ZeroDivisionError("a bug planted by the test")

    monkeypatch.setattr(experiment, "judge_run", lambda *a: broken(None))
    out = tmp_path / "out"
    command = rrarm_cli("run", REPO / "scenarios" / "horizontal.toml", "--out", out, "--no-animation")
    assert command.returncode == 3
    lines = command.stderr.strip().splitlines()
    assert len(lines) == 1 and "internal error (a bug in rrarm" in lines[0], command.stderr
    assert "ZeroDivisionError: a bug planted by the test" in lines[0]
    saved = Path(lines[0].split("the traceback is in ")[1].split(",")[0])
    text = saved.read_text()
    assert "Traceback (most recent call last)" in text and "rrarm run" in text and "broken" in text
    saved.unlink()
    assert not out.exists() and not list(tmp_path.glob(".out*"))
