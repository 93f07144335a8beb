"""One grade for one submission wherever it is graded, and feedback a student's own words cannot break.

A solution split into submission.py and a helper module scores the same alone, in a class and as Gradescope
runs it; a tie between two candidate files is reported; feedback.md shows what a student's code said as text
(no table broken, no markup, no script); the Gradescope bundle and the Classroom template install the rrarm
that wrote them, from a wheel they carry.
"""

import json
import os
import re
import zipfile
from pathlib import Path

import pytest
from helpers import rrarm_cli

from rrarm.grading.config import GradingConfig
from rrarm.grading.grade import GradeReport, GradeTest, grade_submission, helper_modules
from rrarm.grading.output import feedback_markdown, markdown_text
from rrarm.grading.sandbox import Limits
from rrarm.io.documents import package_version

CORRECT = Path(__file__).parent / "grading" / "correct.py"
SOURCE = CORRECT.read_text()
QUICK = GradingConfig(seed=7, arms=2, states=4, cases=(), limits=Limits(cpu_seconds=5, wall_seconds=2, memory_mb=768))


def _split(folder: Path) -> Path:
    """The correct solution with its model in helpers.py and its controller in submission.py."""
    model, controller = SOURCE.split("def control_torque", 1)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "helpers.py").write_text(model)
    (folder / "submission.py").write_text(
        "import numpy as np\nfrom helpers import *  # noqa: F403\n\n\ndef control_torque" + controller
    )
    return folder / "submission.py"


def test_a_solution_split_into_a_helper_module_scores_the_same_alone_and_in_a_class(tmp_path):
    path = _split(tmp_path / "class" / "bob")
    assert set(helper_modules(path)) == {"helpers.py"}
    alone = grade_submission(path, QUICK)
    assert alone.score == alone.max_score == 40, [t.output for t in alone.tests if not t.passed]
    (tmp_path / "grading.toml").write_text('seed = 7\narms = 2\nstates = 4\ncases = ["horizontal"]\n')
    result = rrarm_cli("grade", tmp_path / "class", "--out", tmp_path / "grades", "--config", tmp_path / "grading.toml")
    assert result.returncode == 0, result.stderr
    row = (tmp_path / "grades" / "gradebook.csv").read_text().splitlines()[1].split(",")
    assert row[:3] == ["bob", "46", "46"]


def test_a_file_among_other_students_files_brings_none_of_theirs(tmp_path):
    # A flat class folder: alice.py imports bob (another student's file): bob's code does not travel with hers.
    (tmp_path / "bob.py").write_text(SOURCE)
    (tmp_path / "alice.py").write_text("from bob import *  # noqa: F403\n")
    (tmp_path / "grading.toml").write_text('seed = 7\narms = 2\nstates = 4\ncases = ["horizontal"]\n')
    result = rrarm_cli("grade", tmp_path, "--out", tmp_path / "grades", "--config", tmp_path / "grading.toml")
    assert result.returncode == 0, result.stderr
    rows = dict(line.split(",")[:2] for line in (tmp_path / "grades" / "gradebook.csv").read_text().splitlines()[1:])
    assert rows == {"alice": "0", "bob": "46"}


def test_a_tie_between_two_files_is_reported(tmp_path):
    folder = tmp_path / "class" / "carol"
    folder.mkdir(parents=True)
    (folder / "submission.py").write_text(SOURCE)
    (folder / "draft.py").write_text(SOURCE)
    (tmp_path / "grading.toml").write_text('seed = 7\narms = 2\nstates = 4\ncases = ["horizontal"]\n')
    result = rrarm_cli("grade", tmp_path / "class", "--out", tmp_path / "grades", "--config", tmp_path / "grading.toml")
    assert result.returncode == 0, result.stderr
    feedback = (tmp_path / "grades" / "carol" / "feedback.md").read_text()
    assert "a tie: draft.py, submission.py" in feedback and "graded submission.py by its name" in feedback


def test_feedback_shows_what_a_student_wrote_as_text():
    said = "it raised RuntimeError: |e| is <script>alert(1)</script> **bold** [link](x) `code`\nline two"
    report = GradeReport("sub.py", 1, (GradeTest("mass_matrix: values", "mass_matrix", 0.0, 6, said),))
    markdown = feedback_markdown(report)
    row = next(line for line in markdown.splitlines() if "mass_matrix: values" in line)
    assert row.count("|") == 4  # the table's own four bars: none from the student's text
    assert "<script>" not in markdown and "**bold**" not in markdown and "`code`" not in markdown
    assert "&#124;e&#124;" in row and "line two" in row  # |e| reads |e|, and the message stays on its row
    assert markdown_text("a < b") == "a &lt; b"


def test_the_gradescope_bundle_and_the_classroom_template_install_the_rrarm_that_wrote_them(tmp_path):
    made = rrarm_cli("grade", "--gradescope-bundle", tmp_path / "bundle")
    assert made.returncode == 0, made.stderr
    wheel_name = f"rrarm-{package_version()}-py3-none-any.whl"
    with zipfile.ZipFile(tmp_path / "bundle" / "autograder.zip") as bundle:
        assert wheel_name in bundle.namelist()
        assert f'pip install "$(dirname "$0")/{wheel_name}"' in bundle.read("setup.sh").decode()
    with zipfile.ZipFile(tmp_path / "bundle" / wheel_name) as wheel:
        names = wheel.namelist()
        assert "rrarm/grading/child.py" in names and "rrarm/__init__.py" in names
        assert not [n for n in names if "__pycache__" in n]
        metadata = wheel.read(f"rrarm-{package_version()}.dist-info/METADATA").decode()
        assert re.search(rf"^Version: {re.escape(package_version())}$", metadata, flags=re.M)
        assert "rrarm = rrarm.cli:command" in wheel.read(f"rrarm-{package_version()}.dist-info/entry_points.txt").decode()
    assert rrarm_cli("grade", "--template", tmp_path / "course").returncode == 0
    workflow = (tmp_path / "course" / ".github" / "workflows" / "classroom.yml").read_text()
    assert f"pip install ./{wheel_name}" in workflow and (tmp_path / "course" / wheel_name).is_file()
    assert "rrarm==" not in workflow


@pytest.mark.slow
def test_the_class_line_counts_the_submissions_graded_apart_from_those_not(tmp_path):
    (tmp_path / "alice.py").write_text(SOURCE)
    (tmp_path / "empty").mkdir()
    (tmp_path / "grading.toml").write_text('seed = 7\narms = 2\nstates = 4\ncases = ["horizontal"]\n')
    result = rrarm_cli("grade", tmp_path, "--out", tmp_path / "grades", "--config", tmp_path / "grading.toml")
    assert result.returncode == 0, result.stderr
    assert "1 graded, 1 not graded (0 points)" in result.stdout
    summary = json.loads((tmp_path / "grades" / "class_summary.json").read_text())
    assert list(summary["not_graded"]) == ["empty"]


MASS_MATRIX = SOURCE[SOURCE.index("def mass_matrix"):SOURCE.index("def coriolis_matrix")]


def test_a_star_import_from_rrarm_is_named_where_a_part_is_missing(tmp_path):
    path = tmp_path / "submission.py"
    path.write_text("from rrarm.grading.reference import *  # noqa: F403\n" + SOURCE.replace(MASS_MATRIX, ""))
    tests = {t.name: t for t in grade_submission(path, QUICK).tests}
    output = tests["mass_matrix: values"].output
    assert "from rrarm.grading.reference import *" in output and "does not allow" in output, output
    assert "graded with rrarm's in its place" in output
    assert tests["control_torque: values"].passed  # graded with rrarm's B in place of the missing one


def test_a_part_imported_from_rrarm_costs_that_part_and_not_the_controller_that_calls_it(tmp_path):
    path = tmp_path / "submission.py"
    path.write_text("from rrarm.grading.reference import mass_matrix\n" + SOURCE.replace(MASS_MATRIX, ""))
    tests = {t.name: t for t in grade_submission(path, QUICK).tests}
    assert tests["mass_matrix: values"].score == 0
    controller = tests["control_torque: values"]
    assert controller.passed and "graded with rrarm's B(q) in place of yours" in controller.output, controller.output


def test_j_with_cos_and_sin_swapped_is_named_and_counted_in_the_class_summary(tmp_path):
    swapped = SOURCE.replace("s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])\n"
                             "    return np.array([[-l1 * s1",
                             "c1, s1, c12, s12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])\n"
                             "    return np.array([[-l1 * s1", 1)  # fmt: skip
    assert swapped != SOURCE
    (tmp_path / "dave.py").write_text(swapped)
    (tmp_path / "grading.toml").write_text('seed = 7\narms = 2\nstates = 4\ncases = ["horizontal"]\n')
    result = rrarm_cli("grade", tmp_path, "--out", tmp_path / "grades", "--config", tmp_path / "grading.toml")
    assert result.returncode == 0, result.stderr
    assert "cos and sin swapped" in (tmp_path / "grades" / "dave" / "feedback.md").read_text()
    summary = json.loads((tmp_path / "grades" / "class_summary.json").read_text())
    assert [m["name"] for m in summary["mistakes"]] == ["J cos and sin swapped"]


def _commit(folder: Path, when: str) -> None:
    import subprocess

    env = {**os.environ, "GIT_AUTHOR_DATE": when, "GIT_COMMITTER_DATE": when, "GIT_AUTHOR_NAME": "s",
           "GIT_AUTHOR_EMAIL": "s@example.org", "GIT_COMMITTER_NAME": "s", "GIT_COMMITTER_EMAIL": "s@example.org"}  # fmt: skip
    for command in (["init", "-q"], ["add", "."], ["commit", "-q", "-m", "hand in"]):
        subprocess.run(["git", "-C", str(folder), *command], check=True, env=env, capture_output=True)


@pytest.mark.slow
def test_a_deadline_adds_each_students_lateness_and_login_from_the_classroom_names(tmp_path):
    for login, when in (("alice", "2026-12-01T20:00:00+00:00"), ("bob", "2026-12-03T09:00:00+00:00")):
        folder = tmp_path / "class" / f"hw1-{login}"
        folder.mkdir(parents=True)
        (folder / "submission.py").write_text(SOURCE)
        _commit(folder, when)
    (tmp_path / "grading.toml").write_text(
        'seed = 7\narms = 2\nstates = 4\ncases = ["horizontal"]\ndeadline = "2026-12-01T23:59:00+00:00"\n'
        "late_penalty_per_day = 0.25\n"
    )
    result = rrarm_cli("grade", tmp_path / "class", "--out", tmp_path / "grades", "--config", tmp_path / "grading.toml")
    assert result.returncode == 0, result.stderr
    import csv

    with open(tmp_path / "grades" / "gradebook.csv", newline="") as f:
        rows = {r["submission"]: r for r in csv.DictReader(f)}
    assert rows["hw1-alice"]["login"] == "alice" and rows["hw1-bob"]["login"] == "bob"
    assert rows["hw1-alice"]["days_late"] == "0" and rows["hw1-alice"]["final_score"] == "46"
    assert rows["hw1-bob"]["handed_in_by"] == "last commit" and rows["hw1-bob"]["handed_in"] == "2026-12-03T09:00:00+00:00"
    assert rows["hw1-bob"]["days_late"] == "2" and rows["hw1-bob"]["final_score"] == "23"  # 46 less 2 x 25 %
    columns = {c["name"]: c for c in json.loads((tmp_path / "grades" / "gradebook.columns.json").read_text())["columns"]}
    assert columns["final_score"]["unit"] == "points" and not [c for c in columns.values() if c.get("described_by_suffix")]
    bad = tmp_path / "bad.toml"
    bad.write_text('deadline = "2026-12-01 23:59"\n')
    refused = rrarm_cli("grade", tmp_path / "class", "--out", tmp_path / "no", "--config", bad)
    assert refused.returncode == 2 and "has no time zone" in refused.stderr and not (tmp_path / "no").exists()


@pytest.mark.slow
def test_one_student_is_regraded_into_the_existing_gradebook_with_the_class_seed(tmp_path):
    for name in ("alice", "bob"):
        (tmp_path / "class" / name).mkdir(parents=True)
        (tmp_path / "class" / name / "submission.py").write_text(SOURCE)
    wrong = SOURCE.replace("beta = p[\"m2\"] * p[\"l1\"] * p[\"r2\"]", "beta = p[\"m2\"] * p[\"l2\"] * p[\"r2\"]")
    assert wrong != SOURCE
    (tmp_path / "class" / "bob" / "submission.py").write_text(wrong)
    (tmp_path / "grading.toml").write_text('arms = 2\nstates = 4\ncases = ["horizontal"]\n')  # no seed: one is drawn
    common = ("--out", tmp_path / "grades", "--config", tmp_path / "grading.toml")
    assert rrarm_cli("grade", tmp_path / "class", *common).returncode == 0
    before = (tmp_path / "grades" / "gradebook.csv").read_text().splitlines()
    seed = json.loads((tmp_path / "grades" / "class_summary.json").read_text())["seed"]
    (tmp_path / "class" / "bob" / "submission.py").write_text(SOURCE)  # bob's fix, after the deadline of a regrade
    again = rrarm_cli("grade", tmp_path / "class", *common, "--regrade", "bob")
    assert again.returncode == 0, again.stderr
    assert "grading 1 submission(s)" in again.stdout
    after = (tmp_path / "grades" / "gradebook.csv").read_text().splitlines()
    assert after[1] == before[1]  # alice's row as it was
    assert float(before[2].split(",")[1]) < 46 and after[2].split(",")[1] == "46"  # bob's, graded again
    assert json.loads((tmp_path / "grades" / "class_summary.json").read_text())["seed"] == seed
    refused = rrarm_cli("grade", tmp_path / "class", *common, "--regrade", "bobb")
    assert refused.returncode == 2 and "did you mean 'bob'" in refused.stderr
