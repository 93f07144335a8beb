"""``rrarm schema``: the JSON Schema of each file format by its name, as the package ships it (``schemas/``).

The scenario's and the sweep's come from :mod:`rrarm.config.schema`, the grading file's from
:func:`rrarm.grading.config.grading_schema`: each from the declarations its reader reads through.
"""

from __future__ import annotations

from ..config.schema import SCHEMA_FILES, scenario_schema, schema_text, sweep_schema
from ..grading.config import grading_schema

__all__ = ["SCHEMAS", "schema", "schema_json", "SCHEMA_FILES"]

#: Every schema by the name `rrarm schema` takes.
SCHEMAS = {"scenario": scenario_schema, "sweep": sweep_schema, "grading": grading_schema}


def schema(name: str = "scenario") -> dict:
    """The JSON Schema called ``name`` ("scenario", "sweep" or "grading") as a dict."""
    if name not in SCHEMAS:
        raise ValueError(f"no schema {name!r}; schemas: {', '.join(SCHEMAS)}")
    return SCHEMAS[name]()


def schema_json(name: str = "scenario") -> str:
    """The schema as the package ships it: indented JSON ending in a newline."""
    return schema_text(schema(name))
