"""The manual's sources agree with the code, without building it (``make docs`` builds and checks the site).

The reference pages include what docs/_ext/rrarm_generated.py writes from the declarations; every public name has
its entry in the API page; every page is in the table of contents.
"""

import importlib.util
import re
from pathlib import Path

import rrarm
from rrarm.kinds.keys import Key
from rrarm.cli.format_tables import grading_keys_markdown, sweep_keys_markdown
from rrarm.grading.config import GRADING_KEYS, LIMITS_KEYS
from rrarm.studies.identification_sweep import IDENTIFY_KEYS
from rrarm.studies.paths import path_table_markdown
from rrarm.config.scenario_format import SECTIONS, keys_markdown
from rrarm.config.sweep_format import GRID_KEYS, MONTE_CARLO_KEYS, SWEEP_KEYS, UNIFORM_KEYS

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _generator():
    spec = importlib.util.spec_from_file_location("rrarm_generated", DOCS / "_ext" / "rrarm_generated.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _rows(table: str) -> dict[str, str]:
    """Each key row of a generated table by its key name (the last row of a name that repeats)."""
    return {m.group(1): m.group(0) for m in re.finditer(r"^\| `([^`]+)` \|.*$", table, flags=re.M)}


def _assert_rows(table: str, keys: tuple[Key, ...]):
    rows = _rows(table)
    for key in keys:
        if key.type == "table":
            continue
        assert key.name in rows, f"{key.name} missing from the generated table"
        assert key.doc.replace("|", "\\|") in rows[key.name] or key.doc in table


def test_the_reference_pages_include_what_the_generator_writes_from_the_code():
    files = _generator().generated_files()
    assert files["scenario_keys.md"] == keys_markdown()
    assert files["sweep_keys.md"] == sweep_keys_markdown()
    assert files["grading_keys.md"] == grading_keys_markdown()
    assert files["paths.md"] == path_table_markdown()
    formats = (DOCS / "reference" / "formats.md").read_text()
    for name in ("scenario_keys.md", "sweep_keys.md", "grading_keys.md"):
        assert f"```{{include}} _generated/{name}" in formats
    assert "```{include} _generated/paths.md" in (DOCS / "reference" / "paths.md").read_text()
    assert "```{include} _generated/cli.md" in (DOCS / "reference" / "cli.md").read_text()
    # The teaching guide's table of what each catalogued mistake costs, one row per mistake of the catalogue.
    from rrarm.grading.catalogue import MISTAKES

    assert "```{include} ../reference/_generated/mistakes.md" in (DOCS / "guides" / "teaching.md").read_text()
    assert len(files["mistakes.md"].splitlines()) == 2 + len(MISTAKES)


def test_every_key_of_every_format_has_its_row_with_unit_and_default():
    table = keys_markdown()
    for section in SECTIONS:
        _assert_rows(table, section.keys)
    _assert_rows(sweep_keys_markdown(), SWEEP_KEYS + GRID_KEYS + MONTE_CARLO_KEYS + UNIFORM_KEYS + IDENTIFY_KEYS)
    _assert_rows(grading_keys_markdown(), GRADING_KEYS + LIMITS_KEYS)
    rows = _rows(sweep_keys_markdown())
    assert rows["step"] == "| `step` | s | 0.001 | RK4 step of the batch |"
    assert _rows(grading_keys_markdown())["cases"].startswith('| `cases` | - | ["horizontal", "vertical", "hidden"] |')


def test_every_command_has_its_help_on_the_commands_page():
    from rrarm.cli import build_parser

    text = _generator().generated_files()["cli.md"]
    (commands,) = [a for a in build_parser()._actions if hasattr(a, "choices") and isinstance(a.choices, dict)]
    for name in commands.choices:
        assert f"## `rrarm {name}`" in text and f"usage: rrarm {name}" in text


def test_every_public_name_has_its_entry_in_the_api_reference():
    api = (DOCS / "reference" / "api.rst").read_text()
    documented = set(re.findall(r"^\.\. auto(?:class|function|data|exception):: (\w+)$", api, flags=re.M))
    assert documented == set(rrarm.__all__) - {"__version__"}


def test_every_page_is_in_the_table_of_contents():
    index = (DOCS / "index.md").read_text()
    for page in [*sorted((DOCS / "guides").glob("*.md")), *sorted((DOCS / "reference").glob("*.*")),
                 DOCS / "checks.md", DOCS / "exercise.md"]:  # fmt: skip
        entry = page.relative_to(DOCS).with_suffix("").as_posix()
        assert f"\n{entry}\n" in index, f"{entry} is not in docs/index.md's table of contents"


def test_every_guide_opens_with_how_do_i_recipes_whose_files_exist():
    repo = DOCS.parent
    for guide in sorted((DOCS / "guides").glob("*.md")):
        text = guide.read_text()
        first = re.search(r"^## .*$", text, flags=re.M)
        assert first is not None and first.group(0).startswith("## How do I"), f"{guide.name} opens with {first}"
        # Every shipped file a guide names is in the repository (a recipe that cannot be typed is worse than none).
        named = set(re.findall(r"\b((?:scenarios|benchmarks)/[\w/.-]+\.(?:toml|py))", text))
        for path in named - {"scenarios/studies/NAME.toml"}:  # a placeholder, not a file
            assert (repo / path).is_file(), f"{guide.name} names {path}, which is not in the repository"
