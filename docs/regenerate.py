"""Rewrite the shipped JSON Schemas from the kinds' rows and the declared keys. Run after adding a kind or a key:

    .venv/bin/python docs/regenerate.py

tests/test_schema.py fails until the files agree with the code. The manual's tables of keys and paths need no
regenerating: they are written from the same declarations each time the manual is built (``make docs``,
docs/_ext/rrarm_generated.py).
"""

from pathlib import Path

from rrarm.cli.schemas import SCHEMA_FILES, schema_json

REPO = Path(__file__).resolve().parents[1]


def main():
    for name, relative in SCHEMA_FILES.items():
        (REPO / relative).write_text(schema_json(name))


if __name__ == "__main__":
    main()
