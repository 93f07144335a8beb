"""JSON Schemas (draft 2020-12) of the scenario and sweep files, generated from the declared keys.

The grading file's is :func:`rrarm.grading.config.grading_schema`; ``rrarm schema`` gives all three
(:mod:`rrarm.cli.schemas`).

An editor that reads a TOML file's ``#:schema`` line (VS Code's Even Better
TOML, Taplo) validates and completes its keys with these. They are derived
from the same declarations the readers read through (the kinds' rows,
:mod:`rrarm.config.scenario_format`, the sweep and grading keys), so a key the
reader takes is in the schema and a key it refuses is not. The schema checks
names and types; the reader also checks ranges and how keys combine, with
messages that name the key.
"""

from __future__ import annotations

import json

from .toml import SCHEMA_DIALECT, key_schema, keys_schema
from ..kinds.controllers import LOOP_KEYS
from ..kinds.registry import Registry
from ..model.planar import MAX_LINKS, MIN_LINKS
from .scenario_format import REQUIRED_LINK_KEYS, SECTIONS, TOP_KEYS
from .sweep_format import (
    GRID_KEYS,
    IDENTIFY_KEYS,
    LINK_RELATIVE_KEYS,
    MONTE_CARLO_KEYS,
    RELATIVE_KEYS,
    SWEEP_KEYS,
    UNIFORM_KEYS,
)

__all__ = ["SCHEMA_FILES", "scenario_schema", "sweep_schema", "schema_document", "schema_text"]

#: Where the package ships each schema, relative to the package's data (and the repository's root).
SCHEMA_FILES = {
    "scenario": "schemas/scenario.schema.json",
    "sweep": "schemas/sweep.schema.json",
    "grading": "schemas/grading.schema.json",
}


def _kinds_schema(doc: str, shared: tuple, registry: Registry, subtables: dict | None = None) -> dict:
    """A table whose ``type`` picks a kind: the shared keys, then each kind's keys where its type is given."""
    shared_schema = keys_schema(shared, doc=doc, closed=False, subtables=subtables)
    shared_schema["properties"]["type"] = {
        **key_schema(next(k for k in shared if k.name == "type")),
        "enum": list(registry.names),
    }
    branches = []
    for kind in registry:
        condition = {"properties": {"type": {"const": kind.name}}}
        if kind.name != registry.default:  # without a type the table is the default kind
            condition["required"] = ["type"]
        then = keys_schema(kind.keys, doc=f"{kind.title}: {kind.doc}", closed=False)
        required = kind.file.required
        if required:
            then["required"] = list(required)
        branches.append({"if": condition, "then": then})
    shared_schema["allOf"] = branches
    shared_schema["unevaluatedProperties"] = False
    return shared_schema


def _section_schemas() -> dict:
    by_name = {s.name: s for s in SECTIONS}
    relative = keys_schema(
        by_name["controller.model.relative_error"].keys, doc=by_name["controller.model.relative_error"].doc
    )
    model = keys_schema(
        by_name["controller.model"].keys, doc=by_name["controller.model"].doc, subtables={"relative_error": relative}
    )
    walls = by_name["environment.walls"]
    out = {}
    for section in SECTIONS:
        if "." in section.name:
            continue
        if section.name == "environment":  # its walls are an array of tables, each picking its kind by type
            out[section.name] = keys_schema(
                (),
                doc=section.doc,
                subtables={
                    "walls": {
                        "type": "array",
                        "minItems": 1,
                        "description": section.keys[0].doc,
                        "items": _kinds_schema(walls.doc, walls.keys, walls.registry),
                    }
                },
            )
            out[section.name]["required"] = ["walls"]
        elif section.name == "arm":  # its links are an array of tables, from the base out
            links = by_name["arm.links"]
            out[section.name] = keys_schema(
                section.keys,
                doc=section.doc,
                subtables={
                    "links": {
                        "type": "array",
                        "minItems": MIN_LINKS,
                        "maxItems": MAX_LINKS,
                        "description": next(k for k in section.keys if k.name == "links").doc,
                        "items": {
                            **keys_schema(links.keys, doc=links.doc),
                            "required": list(REQUIRED_LINK_KEYS),
                        },
                    }
                },
            )
        elif section.registry is not None:
            redundancy = by_name["controller.redundancy"]
            subtables = (
                {"model": model, "redundancy": keys_schema(redundancy.keys, doc=redundancy.doc)}
                if section.name == "controller"
                else None
            )
            keys = LOOP_KEYS if section.name == "controller" else section.keys
            out[section.name] = _kinds_schema(section.doc, keys, section.registry, subtables)
        else:
            out[section.name] = keys_schema(section.keys, doc=section.doc)
    return out


def schema_document(title: str, body: dict) -> dict:
    """A schema document: the dialect, its title and ``body``."""
    return {"$schema": SCHEMA_DIALECT, "title": title, **body}


def scenario_schema() -> dict:
    """The scenario (and study) file's schema: every table, every kind, and ``[[variants]]``."""
    definitions = _section_schemas()
    sections = {name: {"$ref": f"#/$defs/{name}"} for name in definitions}
    variant = {
        "type": "object",
        "description": "a variant of the study: a name and any tables, merged over the base",
        "properties": {
            "name": {"type": "string", "description": "the variant's name; names its folder"},
            "description": key_schema(TOP_KEYS[1]),
            **sections,
        },
        "required": ["name"],
        "additionalProperties": False,
    }
    properties = {k.name: key_schema(k) for k in TOP_KEYS}
    properties.update(sections)
    properties["variants"] = {
        "type": "array",
        "minItems": 1,
        "items": variant,
        "description": "[[variants]]: the study's variants (rrarm compare)",
    }
    return schema_document(
        "rrarm scenario",
        {
            "description": "A scenario for `rrarm run` (or, with [[variants]], a study for `rrarm compare`).",
            "type": "object",
            "properties": properties,
            "additionalProperties": False,
            "anyOf": [{"required": ["initial"]}, {"required": ["variants"]}],
            "$defs": definitions,
        },
    )


def sweep_schema() -> dict:
    """The sweep file's schema."""
    relative = keys_schema(RELATIVE_KEYS, doc="parameter = half-width of the relative draw, in [0, 1)")
    # The model's may also be an n-link base's link parameters (mass, com, ...: each link drawn on its own).
    model = keys_schema((*RELATIVE_KEYS, *LINK_RELATIVE_KEYS), doc="parameter = half-width of the relative draw")
    mc_keys = tuple(k for k in MONTE_CARLO_KEYS if k.type != "table")
    uniform = keys_schema(UNIFORM_KEYS, doc="key = [low, high] of a key of the base's kinds")
    monte_carlo = keys_schema(
        mc_keys,
        doc="seeded random draws",
        subtables={"model_relative": model, "plant_relative": relative, "uniform": uniform},
    )
    monte_carlo["required"] = ["draws"]
    grid = keys_schema(GRID_KEYS, doc="every combination of the lists")
    grid["minProperties"] = 1
    identify = keys_schema(IDENTIFY_KEYS, doc="identify each run from its controller log")
    body = keys_schema(
        tuple(k for k in SWEEP_KEYS if k.type != "table"),
        subtables={"grid": grid, "monte_carlo": monte_carlo, "identify": identify},
    )
    body["required"] = ["base"]
    body["oneOf"] = [{"required": ["grid"]}, {"required": ["monte_carlo"]}]
    return schema_document(
        "rrarm sweep",
        {"description": "A sweep for `rrarm sweep`: a base scenario, then a grid or Monte Carlo draws.", **body},
    )


def schema_text(document: dict) -> str:
    """A schema as the package ships it: indented JSON ending in a newline."""
    return json.dumps(document, indent=2, ensure_ascii=False) + "\n"
