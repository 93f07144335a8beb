"""Kinds as rows: every controller and reference kind declared once, and everything else derived from the rows."""

import dataclasses
import json

import pytest

import rrarm
from rrarm.kinds.keys import FieldError
from rrarm.kinds.controllers import (CONTROLLERS, LOOP_KEYS, ControllerSettings, OperationalSpaceSettings,
                                     SlidingModeSettings)
from rrarm.kinds.registry import ALL_PATHS, Kind
from rrarm.studies.paths import FEATURES, PATHS, scenario_features
from rrarm.kinds.references import REFERENCES
from rrarm.config.scenario_format import help_text, keys_markdown
from rrarm.io.documents import CONTROLLER_TITLES


BASE = {"initial": {"q_deg": [-60.0, 120.0]}}


def example_value(key):
    """A value of the key's declared type, for checking that the reader takes every declared key."""
    return {"number": 0.5, "integer": 1, "boolean": True, "pair": [0.5, 0.5], "pair_or_number": 0.5,
            "numbers_or_number": 1.0, "list_of_numbers": [1.0], "rows": [[0.1], [0.1]],
            "string": key.choices[-1] if key.choices else "x"}[key.type]  # fmt: skip


@pytest.mark.parametrize("registry", [CONTROLLERS, REFERENCES], ids=["controller", "reference"])
def test_every_kind_is_a_complete_row(registry):
    for kind in registry:
        assert isinstance(kind, Kind) and kind.title and kind.doc and kind.theory.summary
        assert dataclasses.is_dataclass(kind.file.settings) or kind.file.settings is dict
        assert kind.backends.paths <= ALL_PATHS and "rrarm run" in kind.backends.paths  # the reference path runs every kind
        assert f"{registry.section}:{kind.name}" in FEATURES
        assert all(k.doc for k in kind.keys)


def test_titles_help_and_the_key_table_come_from_the_rows():
    assert CONTROLLER_TITLES == {k.name: k.title for k in CONTROLLERS}
    text = help_text()
    table = keys_markdown()
    for registry in (CONTROLLERS, REFERENCES):
        for kind in registry:
            assert f'type = "{kind.name}"' in text and kind.title in table
            for key in kind.keys:
                assert f"`{key.name}`" in table


def test_an_unknown_feature_name_raises_rather_than_being_dropped(monkeypatch):
    scenario = rrarm.parse_scenario(BASE)
    row = CONTROLLERS["operational_space"]
    # A row naming a feature no path declares (a typo, or a new feature not added to the path table).
    broken = dataclasses.replace(row, builder=dataclasses.replace(row.builder, features=lambda law: {"per_axis_gainz"}))
    monkeypatch.setitem(CONTROLLERS._kinds, "operational_space", broken)
    with pytest.raises(ValueError, match="unknown feature 'per_axis_gainz'"):
        scenario_features(scenario)


def test_a_path_runs_exactly_the_kinds_whose_rows_name_it():
    for command, path in PATHS.items():
        for registry in (CONTROLLERS, REFERENCES):
            for kind in registry:
                assert (f"{registry.section}:{kind.name}" in path.runs) == (command in kind.backends.paths)


@pytest.mark.parametrize("registry, section", [(CONTROLLERS, "controller"), (REFERENCES, "reference")])
def test_every_declared_key_of_every_kind_is_read(registry, section):
    # Each key alone, with a value of its declared type: the reader either takes it or refuses the value with a
    # message naming that key -- never "unknown key".
    for kind in registry:
        for key in kind.keys:
            table = {"type": kind.name, key.name: example_value(key)}
            if section == "reference" and kind.name == "excitation":
                table = {"type": "excitation", "period": 4.0, "offset_rad": [-0.2, 1.9], "sine_rad_s": [[0.3], [0.2]],
                         "cosine_rad_s": [[0.2], [-0.4]], key.name: example_value(key)}  # fmt: skip
            try:
                rrarm.parse_scenario({**BASE, section: table}, origin="k.toml")
            except rrarm.ScenarioError as exc:
                assert "unknown key" not in str(exc) and "does not take" not in str(exc), (kind.name, key.name, exc)


def test_python_construction_obeys_the_rules_a_file_does():
    with pytest.raises(FieldError, match="give either kp and kd, or wn and zeta"):
        OperationalSpaceSettings(kp=25.0, wn=5.0)
    with pytest.raises(FieldError, match="needs damping"):
        OperationalSpaceSettings(singularity_policy="damped")
    with pytest.raises(FieldError, match="rate: the joint-space adaptive controller runs under continuous control only"):
        ControllerSettings(type="adaptive_joint", rate=100.0)
    with pytest.raises(FieldError, match="type: must be one of 'operational_space'"):
        ControllerSettings(type="lqr")
    with pytest.raises(TypeError, match="law must be SlidingModeSettings for a sliding_mode controller"):
        ControllerSettings(type="sliding_mode", law=OperationalSpaceSettings())
    with pytest.raises(FieldError, match="boundary_layer: must be > 0"):
        SlidingModeSettings(boundary_layer=0.0)
    assert ControllerSettings(type="sliding_mode").law == SlidingModeSettings()


def test_a_kinds_keys_are_refused_by_the_kinds_that_do_not_take_them():
    with pytest.raises(rrarm.ScenarioError, match=r"\[controller\]\.boundary_layer: an operational_space controller "
                                                  r"does not take boundary_layer .*used by sliding_mode"):
        rrarm.parse_scenario({**BASE, "controller": {"boundary_layer": 0.01}})
    allowed = {k.name for k in LOOP_KEYS} | set(CONTROLLERS["sliding_mode"].key_names)
    with pytest.raises(rrarm.ScenarioError) as info:
        rrarm.parse_scenario({**BASE, "controller": {"type": "sliding_mode", "boundary_layr": 0.01}})
    assert "unknown key (did you mean 'boundary_layer'?); allowed keys: " in str(info.value)
    assert set(str(info.value).split("allowed keys: ")[1].split(", ")) == allowed


def test_the_report_names_a_reference_as_its_file_does(tmp_path):
    from rrarm.io.documents import scenario_summary

    scenario = rrarm.parse_scenario({**BASE, "reference": {"direction": "clockwise", "phase_deg": 30.0}})
    run = rrarm.run_scenario(dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation,
                                                                                          duration=0.2)))  # fmt: skip
    reference = scenario_summary(run)["reference"]
    assert reference == {"type": "circle", "center": [1.0, 1.0], "radius": 0.5, "omega": 1.0, "phase_deg": 30.0,
                         "direction": "clockwise"}  # fmt: skip
    json.dumps(reference)
