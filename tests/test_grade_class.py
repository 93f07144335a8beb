"""rrarm grade for a class: folders in, a gradebook and a class summary out; credit that does not cascade.

Submissions are made from tests/grading/correct.py by textual changes, as in test_grade.py. A score in
the gradebook must equal the score of the same file graded alone with the same seed; a slip in a model
part must cost that part only; every recognised mistake must be named.
"""

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from helpers import rrarm_cli

from rrarm.grading.grade import grade_submission
from rrarm.grading.class_grading import find_submissions
from rrarm.grading.config import GradingConfig
from rrarm.grading.sandbox import Limits
from rrarm.grading.output import feedback_markdown, gradescope_json

CORRECT = Path(__file__).parent / "grading" / "correct.py"
SOURCE = CORRECT.read_text()
QUICK = GradingConfig(seed=7, arms=2, states=4, cases=(), limits=Limits(cpu_seconds=10, wall_seconds=5, memory_mb=768))

B11 = ("[[a + 2 * b * c2,", "[[a + b * c2,")
N_SIN = [('n2 = p["m2"] * p["r2"] * p["g"] * np.cos(q[0] + q[1])', 'n2 = p["m2"] * p["r2"] * p["g"] * np.sin(q[0] + q[1])'),
         ("* np.cos(q[0]) + n2", "* np.sin(q[0]) + n2")]  # fmt: skip
NO_FEEDFORWARD = ("y = pdd_d + kd", "y = kd")
NO_JDOT = (" - jacobian_dot(q, qd, params) @ qd", "")


def made(path: Path, *changes) -> Path:
    source = SOURCE
    for old, new in changes:
        assert old in source, old
        source = source.replace(old, new)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(source)
    return path


def notebook(path: Path, *cells) -> Path:
    code = [{"cell_type": "code", "source": [c], "metadata": {}, "outputs": [], "execution_count": None} for c in cells]
    path.write_text(json.dumps({"cells": [{"cell_type": "markdown", "source": ["# HW"], "metadata": {}}, *code],
                                "nbformat": 4, "nbformat_minor": 5, "metadata": {}}))  # fmt: skip
    return path


def by_name(report):
    return {t.name: t for t in report.tests}


@pytest.fixture(scope="module")
def graded_class(tmp_path_factory):
    """A class of six laid out as GitHub Classroom clones it, graded once with two workers."""
    root = tmp_path_factory.mktemp("class")
    made(root / "alice" / "submission.py")
    made(root / "bob" / "solution.py", B11)
    made(root / "carol" / "hw.py", NO_FEEDFORWARD, NO_JDOT)
    (root / "carol" / "plots.py").write_text("import numpy as np\n")  # a helper file: not the submission
    (root / "dave").mkdir()
    (root / "dave" / "README.md").write_text("forgot to push\n")
    notebook(root / "erin.ipynb", SOURCE, "plt.plot(t_undefined, y)\n")
    made(root / "frank.py", *N_SIN, NO_FEEDFORWARD)
    (root / "grading.toml").write_text('seed = 21\narms = 2\nstates = 4\ncases = ["vertical"]\n')
    out = root / "out"
    result = rrarm_cli("grade", str(root), "--out", str(out), "--workers", "2")
    return root, out, result


@pytest.mark.slow
def test_a_class_folder_becomes_a_gradebook_a_summary_and_a_folder_per_submission(graded_class):
    root, out, result = graded_class
    assert result.returncode == 0, result.stderr
    assert f"grading 6 submission(s) with {root / 'grading.toml'}" in result.stdout
    with open(out / "gradebook.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["submission"] for r in rows] == ["alice", "bob", "carol", "dave", "erin", "frank"]
    assert list(rows[0])[:4] == ["submission", "score", "max_score", "mass_matrix: values"]
    scores = {r["submission"]: float(r["score"]) for r in rows}
    assert scores["alice"] == scores["erin"] == float(rows[0]["max_score"]) == 46  # 58 less two closed loops
    assert scores["bob"] == 40  # B11 costs mass_matrix's values test (6 points), nothing else
    assert scores["dave"] == 0
    for name in scores:
        assert {p.name for p in (out / name).iterdir()} == {"result.json", "results.json", "feedback.md"}
    summary = json.loads((out / "class_summary.json").read_text())
    counts = {(m["part"], m["name"]): (m["count"], m["submissions"]) for m in summary["mistakes"]}
    assert counts[("control_torque", "no p_d'' feed-forward")] == (2, ["carol", "frank"])
    assert counts[("control_torque", "no J' q'")] == (1, ["carol"])
    assert counts[("mass_matrix", "B11 without the factor 2")] == (1, ["bob"])
    assert counts[("gravity_torque", "N with sin")] == (1, ["frank"])
    assert summary["not_graded"] == {"dave": "no .py or .ipynb file in the folder"}
    assert summary["full_marks"] == 2 and summary["seed"] == 21
    assert (out / "class_summary.png").stat().st_size > 10_000
    erin = json.loads((out / "erin" / "result.json").read_text())
    assert erin["score"] == 46


@pytest.mark.slow
def test_a_score_in_the_gradebook_is_the_score_graded_alone(graded_class):
    root, out, _ = graded_class
    config = GradingConfig(seed=21, arms=2, states=4, cases=("vertical",))
    for name, path in (("bob", root / "bob" / "solution.py"), ("frank", root / "frank.py")):
        alone = grade_submission(path, config)
        in_class = json.loads((out / name / "result.json").read_text())
        assert in_class["score"] == alone.score
        assert [t["output"] for t in in_class["tests"]] == [t.output for t in alone.tests]


def test_a_slip_in_the_model_is_charged_once_where_it_is_made(tmp_path):
    config = dataclasses.replace(QUICK, cases=("horizontal",))
    tests = by_name(grade_submission(made(tmp_path / "s.py", B11), config))
    lost = {name: t.max_score - t.score for name, t in tests.items() if not t.passed}
    assert lost == {"mass_matrix: values": 6}, lost  # was 32 points: C's property, the controller, its loops
    assert "B' from rrarm's B (yours failed its values test)" in tests["coriolis_matrix: B' - 2C skew-symmetric"].output
    values = tests["control_torque: values"].output
    assert values.startswith("graded with rrarm's B(q) in place of yours") and "With your own B(q): wrong" in values
    assert tests["control_torque: closed loop, horizontal"].output.startswith("graded with rrarm's B(q)")


def test_every_recognised_mistake_is_named_not_only_the_first(tmp_path):
    tests = by_name(grade_submission(made(tmp_path / "two.py", *N_SIN, NO_FEEDFORWARD), QUICK))
    assert tests["gravity_torque: values"].mistakes == ("N with sin",)
    assert tests["control_torque: values"].mistakes == ("no p_d'' feed-forward",)  # was "wrong: largest deviation"
    both = by_name(grade_submission(made(tmp_path / "both.py", NO_FEEDFORWARD, NO_JDOT), QUICK))["control_torque: values"]
    assert both.mistakes == ("no p_d'' feed-forward", "no J' q'")
    assert "leaves out the feed-forward p_d''; and your controller leaves out - J'(q, q') q'" in both.output


def test_an_unrecognised_controller_is_told_which_term_it_scales(tmp_path):
    half = by_name(grade_submission(made(tmp_path / "half.py", ("y = pdd_d + kd", "y = 0.5 * pdd_d + kd")), QUICK))
    assert "the feed-forward B J^-1 p_d'' times 0.5 " in half["control_torque: values"].output
    odd = by_name(grade_submission(made(tmp_path / "odd.py", ("y = pdd_d + kd", "y = pdd_d + np.sin(t) + kd")), QUICK))
    assert "It is not the law with some of its terms rescaled" in odd["control_torque: values"].output


def test_a_notebook_cell_that_raises_is_named_and_skipped(tmp_path):
    path = notebook(tmp_path / "hw.ipynb", SOURCE, "plt.plot(t_undefined, y)\n", "def broken(:\n    pass\n")
    report = grade_submission(path, QUICK)
    assert report.score == report.max_score == 40  # the functions of cell 2 are all graded
    assert report.notes == (
        "cell 3 ('plt.plot(t_undefined, y)') raised NameError: name 'plt' is not defined: skipped, the "
        "other cells still graded",
        "cell 4 ('def broken(:') raised SyntaxError: invalid syntax (line 1): skipped, the other cells still graded")


def test_a_grading_file_beside_the_submission_is_read_and_said(tmp_path):
    made(tmp_path / "submission.py")
    (tmp_path / "grading.toml").write_text("seed = 3\narms = 1\nstates = 2\nparts = ['mass_matrix']\n")
    result = rrarm_cli("grade", str(tmp_path / "submission.py"))
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f"grading with {tmp_path / 'grading.toml'}\n") and "8 / 8 points (seed 3)" in result.stdout


def test_gradescope_gets_each_tests_visibility_and_no_seed_by_default():
    report = grade_submission(CORRECT, dataclasses.replace(QUICK, parts=("control_torque",), cases=("hidden",)))
    results = gradescope_json(report, QUICK)
    visibility = {t["name"]: t["visibility"] for t in results["tests"]}
    assert visibility == {"control_torque: values": "visible", "control_torque: closed loop, hidden": "after_published"}
    assert "seed" not in results["output"] and "seed" in gradescope_json(report, dataclasses.replace(QUICK, show_seed=True))["output"]
    feedback = feedback_markdown(report, QUICK)
    assert "closed loop, hidden" not in feedback and "1 more test(s) (6 points) count in your score" in feedback


def test_the_grader_model_in_the_students_convention_is_rrarms():
    from rrarm.grading import reference as reference
    from rrarm.grading.catalogue import correct_value, params_of, random_arm

    rng = np.random.default_rng(4)
    for _ in range(5):
        arm = random_arm(rng)
        q, qd = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2)
        for part in ("mass_matrix", "gravity_torque", "tip_position", "jacobian"):
            np.testing.assert_allclose(getattr(reference, part)(q, params_of(arm)), correct_value(part, arm, (q,)),
                                       rtol=1e-14, atol=1e-14)  # fmt: skip
        for part in ("coriolis_matrix", "jacobian_dot"):
            np.testing.assert_allclose(getattr(reference, part)(q, qd, params_of(arm)),
                                       correct_value(part, arm, (q, qd)), rtol=1e-14, atol=1e-14)  # fmt: skip


def test_finding_submissions_names_what_it_cannot_choose(tmp_path):
    made(tmp_path / "a" / "one.py")
    made(tmp_path / "a" / "two.py")
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "x.py").write_text("print('hi')\n")
    (tmp_path / "b" / "y.py").write_text("print('ho')\n")
    made(tmp_path / "c" / "gradebook.py")
    made(tmp_path / "c" / "deep" / ".ipynb_checkpoints" / "old.py")
    found = {s.name: s for s in find_submissions([tmp_path])}
    assert "several files define the exercise's functions (one.py, two.py): keep one" == found["a"].problem
    assert found["b"].problem.startswith("none of its 2 files defines the exercise's functions")
    assert found["c"].path.name == "gradebook.py"  # the checkpoint copy is not a candidate
    refused = rrarm_cli("grade", str(tmp_path / "missing"), "--out", str(tmp_path / "o"))
    assert refused.returncode == 2 and "missing: no such file or folder" in refused.stderr
    assert not (tmp_path / "o").exists()


def test_a_forbidden_import_zeroes_the_parts_using_it_by_reading_and_at_import_time(tmp_path):
    read = made(tmp_path / "read.py", ("import numpy as np\n", "import numpy as np\nfrom rrarm import RRArm\n"),
                ("def mass_matrix(q, params):\n", "def mass_matrix(q, params):\n    return RRArm(**params).mass_matrix(q)\n"))
    tests = by_name(grade_submission(read, QUICK))
    assert tests["mass_matrix: values"].output == ("mass_matrix imports rrarm, which this assignment does not allow: "
                                                   "it scores zero; the parts after it that use it are graded with "
                                                   "rrarm's in its place")  # fmt: skip
    assert tests["mass_matrix: symmetric positive definite"].score == 0
    assert tests["coriolis_matrix: B' - 2C skew-symmetric"].passed  # with rrarm's B: charged once
    assert tests["control_torque: values"].passed and "in place of yours" in tests["control_torque: values"].output
    hidden = made(tmp_path / "hidden.py", ("def gravity_torque(q, params):\n", "def gravity_torque(q, params):\n"
                  "    import importlib\n    return importlib.import_module('rr' + 'arm').RRArm(**params).gravity_torque(q)\n"))
    tests = by_name(grade_submission(hidden, QUICK))
    assert "it raised ImportError: imports rrarm, which this assignment does not allow" in tests["gravity_torque: values"].output
    assert tests["mass_matrix: values"].passed
    allowed = by_name(grade_submission(read, dataclasses.replace(QUICK, forbidden_imports=())))
    assert allowed["mass_matrix: values"].passed  # the teacher's list: empty allows rrarm


@pytest.mark.slow
def test_grading_on_a_dask_cluster_gives_the_local_reports(tmp_path):
    from dask.distributed import Client, LocalCluster

    from rrarm.grading.class_grading import grade_class

    submissions = find_submissions([made(tmp_path / "a.py"), made(tmp_path / "b.py", B11, NO_JDOT)])
    local = grade_class(submissions, QUICK)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:  # fmt: skip
        distributed = grade_class(submissions, QUICK, client=client)
    assert [r.tests for r in distributed] == [r.tests for r in local]
    assert [r.score for r in local] == [40, 28]  # B's 6 values points and the controller's 6 (no J' q'): once each


def test_the_gradescope_bundle_grades_a_submission_as_gradescope_runs_it(tmp_path):
    import os
    import shutil
    import stat
    import subprocess
    import sys
    import zipfile

    config = tmp_path / "grading.toml"
    config.write_text("seed = 5\narms = 1\nstates = 2\nparts = ['mass_matrix', 'tip_position']\n")
    made_ = rrarm_cli("grade", "--gradescope-bundle", str(tmp_path / "bundle"), "--config", str(config),
                      "--install", "rrarm @ git+https://example.org/rrarm")  # fmt: skip
    assert made_.returncode == 0, made_.stderr
    bundle = tmp_path / "bundle"
    with zipfile.ZipFile(bundle / "autograder.zip") as z:
        assert sorted(z.namelist()) == ["grading.toml", "run_autograder", "setup.sh"]
        assert stat.S_IMODE(z.getinfo("run_autograder").external_attr >> 16) == 0o755
    assert "pip install 'rrarm @ git+https://example.org/rrarm'" in (bundle / "setup.sh").read_text()
    for script in ("setup.sh", "run_autograder"):
        assert subprocess.run(["bash", "-n", str(bundle / script)]).returncode == 0
    # /autograder as Gradescope lays it out, in a temporary folder; rrarm from this environment.
    root = tmp_path / "autograder"
    (root / "source").mkdir(parents=True)
    (root / "submission").mkdir()
    shutil.copy(bundle / "grading.toml", root / "source")
    env = {**os.environ, "AUTOGRADER_ROOT": str(root), "RRARM": str(Path(sys.executable).with_name("rrarm"))}

    def run():
        done = subprocess.run(["bash", str(bundle / "run_autograder")], env=env, capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        return json.loads((root / "results" / "results.json").read_text())

    assert run() == {"score": 0, "output": "no submission.py or .ipynb was uploaded"}
    made(root / "submission" / "submission.py", B11)
    results = run()
    assert results["score"] == 5 and [t["score"] for t in results["tests"]] == [0, 2, 3]
    refused = rrarm_cli("grade", "--gradescope-bundle", str(root))
    assert refused.returncode == 2 and "holds files other than a bundle's" in refused.stderr


def test_the_classroom_workflow_and_its_runner_result(tmp_path):
    import base64

    yaml = pytest.importorskip("yaml")
    assert rrarm_cli("grade", "--template", str(tmp_path / "course")).returncode == 0
    workflow = yaml.safe_load((tmp_path / "course" / ".github" / "workflows" / "classroom.yml").read_text())
    steps = workflow["jobs"]["grade"]["steps"]
    grade = next(s for s in steps if s.get("id") == "rrarm")
    reporter = next(s for s in steps if "autograding-grading-reporter" in s.get("uses", ""))
    assert grade["run"] == 'rrarm grade submission.py --classroom "$GITHUB_OUTPUT"'
    assert reporter["with"]["runners"] == "rrarm" and "steps.rrarm.outputs.result" in reporter["env"]["RRARM_RESULTS"]
    (tmp_path / "course" / "grading.toml").write_text("seed = 5\narms = 1\nstates = 2\nparts = ['tip_position']\n")
    output = tmp_path / "github_output"
    output.write_text("earlier=1\n")
    made(tmp_path / "course" / "submission.py")
    done = rrarm_cli("grade", str(tmp_path / "course" / "submission.py"), "--classroom", str(output))
    assert done.returncode == 0, done.stderr
    earlier, line = output.read_text().splitlines()
    assert earlier == "earlier=1" and line.startswith("result=")
    result = json.loads(base64.b64decode(line.removeprefix("result=")))
    assert result == {"version": 1, "status": "pass", "max_score": 3.0, "tests": [
        {"name": "tip_position: values", "status": "pass", "score": 3.0, "max_score": 3.0, "line_no": 0,
         "execution_time": "0s", "message": result["tests"][0]["message"]}]}  # fmt: skip
