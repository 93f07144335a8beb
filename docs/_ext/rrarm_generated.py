"""Sphinx extension: write the manual's generated reference from the code before the build reads a page.

Into ``docs/reference/_generated/`` (not in git), each file included by a page of ``docs/reference/``:

- ``scenario_keys.md``, ``sweep_keys.md``, ``grading_keys.md``: the file formats' tables, from the declared keys and
  the kinds' rows (the same declarations the readers read through and ``rrarm schema`` prints);
- ``paths.md``: which way of running a scenario runs which feature, from the kinds' rows;
- ``cli.md``: every command's ``--help``, from the argument parser the ``rrarm`` command builds;
- ``mistakes.md``: every catalogued mistake of ``rrarm grade``, what the student reads and what it costs.

A file is rewritten only when its text changed, so an unchanged build stays incremental.
"""

import argparse
import os
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "reference" / "_generated"
#: Width of the generated ``--help`` text: what an 100-column terminal shows, and what fits the page.
HELP_COLUMNS = 100


def _cli_markdown() -> str:
    os.environ["COLUMNS"] = str(HELP_COLUMNS)  # argparse wraps to the terminal's width, read when formatting
    from rrarm.cli import build_parser

    parser = build_parser()
    (commands,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    parts = ["## `rrarm`\n", "```text", parser.format_help().rstrip(), "```\n"]
    for name, command in commands.choices.items():
        parts += [f"## `rrarm {name}`\n", "```text", command.format_help().rstrip(), "```\n"]
    return "\n".join(parts)


def generated_files() -> dict[str, str]:
    """Every generated file's name and text."""
    from rrarm.cli.format_tables import grading_keys_markdown, sweep_keys_markdown
    from rrarm.grading.output import mistakes_markdown
    from rrarm.studies.paths import path_table_markdown
    from rrarm.config.scenario_format import keys_markdown

    return {"scenario_keys.md": keys_markdown(), "sweep_keys.md": sweep_keys_markdown(),
            "grading_keys.md": grading_keys_markdown(), "paths.md": path_table_markdown(),
            "cli.md": _cli_markdown(), "mistakes.md": mistakes_markdown()}  # fmt: skip


def write_generated(app=None) -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for name, text in generated_files().items():
        path = OUT / name
        if not path.exists() or path.read_text() != text:
            path.write_text(text)


def setup(app):
    app.connect("builder-inited", write_generated)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
