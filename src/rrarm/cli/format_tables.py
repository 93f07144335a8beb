"""The sweep and grading formats as Markdown tables, generated from their declared keys.

The manual's format reference (``docs/reference/formats.md``) is built from
these tables and :func:`rrarm.config.scenario_format.keys_markdown`: the same
declarations the readers read through and ``rrarm schema`` prints, so the
manual cannot say a key the reader does not take.
"""

from __future__ import annotations

from ..kinds.keys import Key
from ..grading.config import GRADING_KEYS, LIMITS_KEYS, POINTS_KEYS, VISIBILITY_KEYS
from ..studies.identification_sweep import IDENTIFY_KEYS
from ..config.scenario_format import _cell, key_row
from ..config.sweep_format import GRID_KEYS, MONTE_CARLO_KEYS, RELATIVE_KEYS, SWEEP_KEYS, UNIFORM_KEYS

__all__ = ["tables_markdown", "sweep_keys_markdown", "grading_keys_markdown"]


def tables_markdown(tables: tuple[tuple[str | None, str, tuple[Key, ...]], ...]) -> str:
    """One Markdown table of keys, a heading row per TOML table.

    Parameters
    ----------
    tables : tuple of (name, doc, keys)
        Each TOML table: its name as written in the file (None for the file's top level), one line on what it
        holds, and its keys. A key of type ``"table"`` is left out: the sub-table has its own heading row.

    Returns
    -------
    str
        ``| key | unit | default | meaning |`` rows, newline-terminated.
    """
    lines = ["| key | unit | default | meaning |", "|---|---|---|---|"]
    for name, doc, keys in tables:
        if name is not None:
            lines.append(f"| **[{name}]** | | | {_cell(doc)} |")
        lines += [key_row(k) for k in keys if k.type != "table"]
    return "\n".join(lines) + "\n"


def _doc(keys: tuple[Key, ...], name: str) -> str:
    """The one-line doc its parent declares for the sub-table ``name`` (its ``"table"`` key)."""
    return next(k.doc for k in keys if k.name == name and k.type == "table")


def sweep_keys_markdown() -> str:
    """The sweep file's keys: its own, ``[grid]``, ``[monte_carlo]`` and its sub-tables, ``[identify]``."""
    return tables_markdown(
        (
            (None, "", SWEEP_KEYS),
            ("grid", _doc(SWEEP_KEYS, "grid"), GRID_KEYS),
            ("monte_carlo", _doc(SWEEP_KEYS, "monte_carlo"), MONTE_CARLO_KEYS),
            ("monte_carlo.model_relative", _doc(MONTE_CARLO_KEYS, "model_relative"), RELATIVE_KEYS),
            ("monte_carlo.plant_relative", _doc(MONTE_CARLO_KEYS, "plant_relative"), RELATIVE_KEYS),
            ("monte_carlo.uniform", _doc(MONTE_CARLO_KEYS, "uniform"), UNIFORM_KEYS),
            ("identify", _doc(SWEEP_KEYS, "identify"), IDENTIFY_KEYS),
        )
    )


def grading_keys_markdown() -> str:
    """The grading file's keys: its own, ``[points]``, ``[limits]`` and ``[visibility]``."""
    return tables_markdown(
        (
            (None, "", GRADING_KEYS),
            ("points", _doc(GRADING_KEYS, "points"), POINTS_KEYS),
            ("limits", _doc(GRADING_KEYS, "limits"), LIMITS_KEYS),
            ("visibility", _doc(GRADING_KEYS, "visibility"), VISIBILITY_KEYS),
        )
    )
