"""TOML text from plain data (the standard library reads TOML but does not write it).

Enough for rrarm's own documents: strings, booleans, numbers, lists of them
(nested lists too), tables of those and arrays of tables, written so that ``tomllib`` reads back
the same data (floats as their repr, which reads back as the same double).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

__all__ = ["toml_text"]


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"TOML has no place for {value!r} here")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} as TOML")


def toml_text(document: dict, *, header: str = "", schema=None, relative_to=None) -> str:
    """``document`` as TOML, tables after the top-level values, ``header`` lines as comments first.

    Parameters
    ----------
    document : dict
        str keys; values str, bool, int, float, lists of those, dicts of the same, or non-empty lists of
        dicts (an array of tables, ``[[environment.walls]]``).
    header : str
        Free text, each line written as a ``#`` comment.
    schema : path, optional
        A JSON Schema the file's first line names (``#:schema``), for editors; relative to ``relative_to``
        where one is given and the two share a root.
    relative_to : path, optional

    Returns
    -------
    str
    """
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    if schema is not None:
        target = Path(schema).resolve()
        try:
            target = Path(os.path.relpath(target, Path(relative_to).resolve())) if relative_to is not None else target
        except ValueError:  # another drive: keep the absolute path
            pass
        lines.insert(0, f"#:schema {target.as_posix()}")

    def array_of_tables(value) -> bool:
        return isinstance(value, (list, tuple)) and bool(value) and all(isinstance(v, dict) for v in value)

    def table(data: dict, path: tuple, header: str = "[{}]"):
        plain = {k: v for k, v in data.items() if not isinstance(v, dict) and not array_of_tables(v)}
        if path:
            lines.append("")
            lines.append(header.format(".".join(path)))
        lines.extend(f"{k} = {_value(v)}" for k, v in plain.items())
        for k, v in data.items():
            if isinstance(v, dict):
                table(v, path + (k,))
            elif array_of_tables(v):  # [[environment.walls]]: one table per item
                for item in v:
                    table(item, path + (k,), "[[{}]]")

    table(document, ())
    return "\n".join(lines).lstrip("\n") + "\n"
