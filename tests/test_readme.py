"""The README is the front page: short, its example runs, its links lead somewhere; the guides' examples run."""

import re
import tomllib
from pathlib import Path

import pytest

import rrarm

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()
#: The front page's budget: what rrarm is, the quick start, a figure, the commands, links into the manual.
MAX_README_LINES = 200


def blocks(text, language):
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


def test_the_readme_is_a_front_page():
    assert len(README.splitlines()) <= MAX_README_LINES, "move the new section into a page of docs/ and link it"
    (quick_start,) = [b for b in blocks(README, "sh") if "make demo" in b]
    assert [line.split()[:2] for line in quick_start.splitlines()] == [["make", "demo"], ["make", "test"]]


def test_every_link_of_the_readme_leads_to_a_file_of_the_repository():
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README)
    assert len(links) >= 15
    for link in links:
        assert (REPO / link).is_file(), f"README links to {link}, which is not in the repository"


def test_the_readme_example_runs(capsys, monkeypatch):
    (code,) = blocks(README, "python")
    monkeypatch.chdir(REPO)  # it loads scenarios/vertical.toml, as from the checkout's top
    exec(compile(code, "README.md", "exec"), {})
    label, deviation, unit = capsys.readouterr().out.split()
    assert label == "PASS" and float(deviation) < 1e-8 and unit == "m"


def test_the_library_guide_example_runs(capsys):
    guide = (REPO / "docs" / "guides" / "library.md").read_text()
    code = blocks(guide, "python")[0]  # the first recipe; the slow tier runs them all
    exec(compile(code, "docs/guides/library.md", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "True reached t = 10 s"
    assert out[1].startswith("PASS ")


@pytest.mark.slow
def test_every_recipe_of_the_library_guide_runs_and_says_what_the_page_says(capsys, tmp_path, monkeypatch):
    # From a folder holding the checkout's scenarios, as from its top: the recipes write under out/.
    (tmp_path / "scenarios").symlink_to(REPO / "scenarios")
    monkeypatch.chdir(tmp_path)
    guide = (REPO / "docs" / "guides" / "library.md").read_text()
    namespace = {}
    for k, code in enumerate(blocks(guide, "python")):
        exec(compile(code, f"docs/guides/library.md, recipe {k + 1}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "PASS []" in out  # a run loaded back: the same verdict, no difference check by check
    assert "sliding mode: PASS" in out and "matches_forced_error_dynamics PASS" in out
    assert "PASS 10.000 N at the end" in out
    assert "1 (relative: 0.2 = 20 % more than nominal) |" in out


def test_the_scenario_guide_block_is_the_vertical_exercise():
    guide = (REPO / "docs" / "guides" / "scenarios.md").read_text()
    text, redundancy = blocks(guide, "toml")
    shipped = tomllib.loads((REPO / "scenarios" / "redundant" / "siciliano_3r_joint_range.toml").read_text())
    assert tomllib.loads(redundancy)["controller"]["redundancy"] == shipped["controller"]["redundancy"]
    s = rrarm.parse_scenario(tomllib.loads(text))
    shipped = rrarm.load_scenario(REPO / "scenarios" / "vertical.toml")
    assert s.arm == shipped.arm and s.q0 == shipped.q0 and s.reference == shipped.reference
    assert (s.kp, s.kd) == (shipped.kp, shipped.kd)
    assert s.simulation == shipped.simulation and s.verification == shipped.verification
