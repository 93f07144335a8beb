"""The JSON Schemas: generated from the readers' declarations, shipped, named by every shipped file, with teeth."""

import json
import tomllib

import jsonschema
import pytest

from rrarm.kinds.controllers import CONTROLLERS, LOOP_KEYS
from rrarm.grading.config import GRADING_KEYS
from rrarm.kinds.references import REFERENCES
from rrarm.cli.schemas import SCHEMA_FILES, schema, schema_json
from rrarm.config.scenario_format import SECTIONS, TOP_KEYS
from rrarm.config.shipped import shipped_schema_path
from rrarm.config.sweep_format import GRID_KEYS, SWEEP_KEYS

from helpers import REPO, rrarm_cli

SHIPPED = sorted(REPO.glob("scenarios/**/*.toml"))


def validator(name):
    return jsonschema.Draft202012Validator(schema(name))


@pytest.mark.parametrize("name", ["scenario", "sweep", "grading"])
def test_each_schema_is_valid_draft_2020_12_and_shipped_as_generated(name):
    jsonschema.Draft202012Validator.check_schema(schema(name))
    assert schema(name)["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert (REPO / SCHEMA_FILES[name]).read_text() == schema_json(name), "regenerate: python docs/regenerate.py"
    assert shipped_schema_path(name).read_text() == schema_json(name)


@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.relative_to(REPO / "scenarios")) for p in SHIPPED])
def test_every_shipped_file_names_its_schema_and_is_valid_under_it(path):
    kind = "sweep" if path.parent.name == "sweeps" else "scenario"
    first = path.read_text().splitlines()[0]
    assert first.startswith("#:schema ") and first.endswith(f"schemas/{kind}.schema.json"), first
    assert (path.parent / first.split(" ", 1)[1]).resolve() == (REPO / SCHEMA_FILES[kind]).resolve()
    errors = list(validator(kind).iter_errors(tomllib.loads(path.read_text())))
    assert errors == [], [e.message for e in errors]


BASE = {"initial": {"q_deg": [-60.0, 120.0]}}


@pytest.mark.parametrize("document, fragment", [
    ({**BASE, "arm": {"mass1": 1.0}}, "'mass1' was unexpected"),
    ({**BASE, "arm": {"m1": "heavy"}}, "'heavy' is not of type 'number'"),
    ({**BASE, "controller": {"type": "lqr"}}, "'lqr' is not one of"),
    ({**BASE, "reference": {"type": "square"}}, "'square' is not one of"),
    ({**BASE, "controller": {"type": "joint_pd", "wn": 5.0}}, "'wn' was unexpected"),
    ({**BASE, "controller": {"boundary_layer": 0.1}}, "'boundary_layer' was unexpected"),
    ({**BASE, "reference": {"type": "excitation", "period": 1.0}}, "'offset_rad' is a required property"),
    ({"arm": {}}, "is not valid under any of the given schemas"),
])  # fmt: skip
def test_a_misspelt_key_a_string_for_a_number_and_an_unknown_type_are_invalid(document, fragment):
    messages = [e.message for e in validator("scenario").iter_errors(document)]
    messages += [c.message for e in validator("scenario").iter_errors(document) for c in (e.context or ())]
    assert any(fragment in m for m in messages), messages


def test_every_kind_with_its_own_keys_is_valid():
    v = validator("scenario")
    for kind in CONTROLLERS:
        # Each default as a TOML file writes it (a pair is an array).
        document = {**BASE, "controller": {"type": kind.name, **{k.name: list(k.default) if isinstance(k.default, tuple)
                                                                  else k.default for k in kind.keys
                                                                  if k.default is not None}}}  # fmt: skip
        assert list(v.iter_errors(document)) == [], kind.name


def _properties(node):
    return set(node.get("properties", {}))


def test_the_schemas_keys_are_the_readers_keys():
    scenario = schema("scenario")
    assert _properties(scenario) == {k.name for k in TOP_KEYS} | {s.name for s in SECTIONS if "." not in s.name} | {"variants"}
    defs = scenario["$defs"]
    for section in SECTIONS:
        if "." in section.name:
            continue
        node = defs[section.name]
        if section.registry is None:
            assert _properties(node) == {k.name for k in section.keys}, section.name
            continue
        shared = LOOP_KEYS if section.name == "controller" else section.keys
        assert _properties(node) == {k.name for k in shared}
        registry = CONTROLLERS if section.name == "controller" else REFERENCES
        branches = {b["if"]["properties"]["type"]["const"]: _properties(b["then"]) for b in node["allOf"]}
        assert branches == {kind.name: set(kind.key_names) for kind in registry}
    model = defs["controller"]["properties"]["model"]
    assert _properties(model) == {k.name for k in next(s for s in SECTIONS if s.name == "controller.model").keys}
    redundancy = defs["controller"]["properties"]["redundancy"]
    assert _properties(redundancy) == {k.name for k in next(s for s in SECTIONS if s.name == "controller.redundancy").keys}
    sweep = schema("sweep")
    assert _properties(sweep) == {k.name for k in SWEEP_KEYS}
    assert _properties(sweep["properties"]["grid"]) == {k.name for k in GRID_KEYS}
    assert _properties(schema("grading")) == {k.name for k in GRADING_KEYS}


def test_rrarm_schema_prints_and_writes_them(tmp_path):
    printed = rrarm_cli("schema")
    assert printed.returncode == 0 and json.loads(printed.stdout) == schema("scenario")
    written = rrarm_cli("schema", "sweep", "-o", tmp_path / "s.json")
    assert written.returncode == 0 and json.loads((tmp_path / "s.json").read_text()) == schema("sweep")
    bad = rrarm_cli("schema", "movie")
    assert bad.returncode == 2 and "invalid choice: 'movie'" in bad.stderr


def test_the_grading_template_names_the_schema_it_writes_beside_it(tmp_path):
    assert rrarm_cli("grade", "--template", tmp_path / "course").returncode == 0
    text = (tmp_path / "course" / "grading.toml").read_text()
    assert text.startswith("#:schema grading.schema.json\n")
    shipped = json.loads((tmp_path / "course" / "grading.schema.json").read_text())
    assert list(jsonschema.Draft202012Validator(shipped).iter_errors(tomllib.loads(text))) == []
