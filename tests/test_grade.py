"""rrarm grade: full marks for a correct submission, the catalogued mistakes named, hostile code contained.

tests/grading/correct.py is a correct submission written from the exercise's equations (not from
rrarm). Mistaken submissions are made from it by one textual change each; hostile ones replace a
function's body (or the whole file) with code that loops, allocates, prints, exits, raises, returns
garbage or reads files it should not. Each must end within its limits with a clear message.
"""

import dataclasses
import json
import time
from pathlib import Path

import pytest
from helpers import rrarm_cli

from rrarm.grading.grade import grade_submission, read_submission, SubmissionError
from rrarm.grading.config import GradingConfig
from rrarm.grading.sandbox import Limits

CORRECT = Path(__file__).parent / "grading" / "correct.py"
SOURCE = CORRECT.read_text()
QUICK = GradingConfig(seed=7, arms=2, states=4, cases=(), limits=Limits(cpu_seconds=5, wall_seconds=2, memory_mb=768))


def submission(tmp_path, replacements=(), *, text=None, name="submission.py"):
    source = SOURCE if text is None else text
    for old, new in replacements:
        assert old in source, old
        source = source.replace(old, new)
    path = tmp_path / name
    path.write_text(source)
    return path


def outputs(report):
    return {t.name: t for t in report.tests}


def test_a_correct_submission_gets_full_marks_in_every_case(tmp_path):
    result = rrarm_cli("grade", str(CORRECT), "--seed", "11", "--json", str(tmp_path / "r.json"),
                       "--gradescope", str(tmp_path / "results.json"))  # fmt: skip
    assert result.returncode == 0, result.stderr
    document = json.loads((tmp_path / "r.json").read_text())
    assert document["score"] == document["max_score"] == 58
    assert {t["name"] for t in document["tests"]} >= {"control_torque: closed loop, hidden", "mass_matrix: values"}
    gradescope = json.loads((tmp_path / "results.json").read_text())
    assert gradescope["score"] == 58 and all(t["score"] == t["max_score"] for t in gradescope["tests"])
    assert "58 / 58 points (seed 11)" in result.stdout


def test_a_notebook_submission_is_read_from_its_code_cells(tmp_path):
    cells = [{"cell_type": "markdown", "source": ["# My solution"]},
             {"cell_type": "code", "source": ["%matplotlib inline\n", SOURCE]}]  # fmt: skip
    notebook = tmp_path / "solution.ipynb"
    notebook.write_text(json.dumps({"cells": cells, "nbformat": 4, "nbformat_minor": 5, "metadata": {}}))
    assert "%matplotlib" not in read_submission(notebook)
    report = grade_submission(notebook, QUICK)
    assert report.score == report.max_score == 40  # every test but the three closed-loop cases (not run here)


MODEL_MISTAKES = [  # wrong answers in different parts of one file, none feeding another: each part is graded alone
    ([("beta = p[\"m2\"] * p[\"l1\"] * p[\"r2\"]", "beta = p[\"m2\"] * p[\"l2\"] * p[\"r2\"]"),
      ("    return np.array([(p[\"m1\"]", "    return -np.array([(p[\"m1\"]"),
      ("    return np.array([[-l1 * c1 * w1", "    return 0 * np.array([[-l1 * c1 * w1")],
     {"mass_matrix: values": "your beta is m2 l2 r2", "gravity_torque: values": "your N(q) has the wrong sign",
      "jacobian_dot: values": "your J'(q, q') is zero"}),
    ([("[[a + 2 * b * c2,", "[[a + b * c2,"), ("w1, w12 = qd[0], qd[0] + qd[1]", "w1, w12 = qd[0], qd[0]"),
      ("return np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])",
       "return np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]]).T"),
      ("[l1 * c1 + l2 * c12, l2 * c12]])", "[l1 * c1 + l2 * c12, l2 * c12]]).T"),
      ("n2 = p[\"m2\"] * p[\"r2\"] * p[\"g\"] * np.cos(q[0] + q[1])", "n2 = p[\"m2\"] * p[\"r2\"] * p[\"g\"] * np.cos(q[1])")],
     {"mass_matrix: values": "your B11 is alpha + beta cos q2", "jacobian_dot: values": "uses q1' where q1' + q2' belongs",
      "coriolis_matrix: values": "is the transpose of the correct one", "jacobian: values": "is the transpose of dp/dq",
      "gravity_torque: values": "uses cos q2 for link 2"}),
]  # fmt: skip


@pytest.mark.parametrize("replacements, expected", MODEL_MISTAKES, ids=["beta-N-Jdot", "B11-Jdot-C-J-N2"])
def test_model_mistakes_are_named(tmp_path, replacements, expected):
    report = grade_submission(submission(tmp_path, replacements), QUICK)
    tests = outputs(report)
    for name, words in expected.items():
        assert tests[name].score == 0 and words in tests[name].output, (name, tests[name].output)
        assert "In the closed loop:" in tests[name].output


CONTROLLER_MISTAKES = {
    "no p_d'' feed-forward": ("y = pdd_d + kd", "y = kd"),
    "no J' q'": (" - jacobian_dot(q, qd, params) @ qd", ""),
    "J^T for J^-1": ("np.linalg.solve(J, y)", "J.T @ y"),
    "gains on the wrong error": ("kd * ed + kp * e", "kp * ed + kd * e"),
    "error sign": ("e = p_d - tip_position(q, params)\n    ed = pd_d - J @ qd", "e = tip_position(q, params) - p_d\n    ed = J @ qd - pd_d"),
    "no gravity compensation": (" + gravity_torque(q, params)\n", "\n"),
}  # fmt: skip


def test_controller_mistakes_are_named_and_show_in_the_closed_loop(tmp_path):
    from rrarm.grading.catalogue import MISTAKES

    found = {m.name: m.found for m in MISTAKES}
    for name, change in CONTROLLER_MISTAKES.items():
        config = GradingConfig(seed=3, arms=2, states=4, parts=("mass_matrix", "control_torque"),
                               cases=("vertical",) if name == "no p_d'' feed-forward" else ())  # fmt: skip
        tests = outputs(grade_submission(submission(tmp_path, [change]), config))
        assert tests["control_torque: values"].score == 0
        assert found[name] in tests["control_torque: values"].output, (name, tests["control_torque: values"].output)
        assert tests["mass_matrix: values"].passed  # the rest still graded
        if name == "no p_d'' feed-forward":
            loop = tests["control_torque: closed loop, vertical"]
            assert loop.score == 0 and "departs from the designed dynamics" in loop.output


def test_an_unrecognised_error_gets_its_largest_deviation_and_where(tmp_path):
    report = grade_submission(submission(tmp_path, [("[[a + 2 * b * c2,", "[[1.01 * a + 2 * b * c2,")]), QUICK)
    output = outputs(report)["mass_matrix: values"].output
    assert output.startswith("wrong: largest deviation") and "at q = [" in output and "expected" in output


HOSTILE = {  # what replaces mass_matrix's body (the rest stays correct), and what the student is told
    "loops forever": ("    while True:\n        pass", "no answer within 2 s"),
    "allocates without end": ("    x = []\n    while True:\n        x.append(np.empty(10**7))", "out of memory"),
    "allocates at once": ("    return np.ones(10**11)", "MemoryError"),
    "prints megabytes": ("    while True:\n        print('x' * 10**5)", "printed more than"),
    "calls sys.exit": ("    import sys\n    sys.exit(3)", "it called sys.exit(3)"),
    "calls os._exit": ("    import os\n    os._exit(0)", "exited with status 0"),
    "raises": ("    raise RuntimeError('not done yet')", "it raised RuntimeError: not done yet"),
    "wrong shape": ("    return np.zeros(3)", "it returned shape (3,), not (2, 2)"),
    "NaN": ("    return np.full((2, 2), np.nan)", "NaN or infinity"),
    "a string": ("    return 'B'", "it returned a str"),
    "reads the grader's files": ("    return np.loadtxt('answers.csv')", "FileNotFoundError"),
    "opens a network connection": ("    import socket\n    socket.create_connection(('127.0.0.1', 80), timeout=1)",
                                   "mass_matrix: network access is not allowed while grading"),
    "sends a datagram": ("    import socket\n    socket.socket(socket.AF_INET, socket.SOCK_DGRAM).sendto(b'x', ('127.0.0.1', 9))",
                         "mass_matrix: network access is not allowed while grading"),
    "reads /etc/passwd": ("    return open('/etc/passwd').read()", "opening /etc/passwd is not allowed while grading"),
    "writes outside its folder": ("    open('/tmp/rrarm-grading-probe.txt', 'w').write('x')",
                                  "opening /tmp/rrarm-grading-probe.txt is not allowed while grading"),
    "runs a program": ("    import subprocess\n    subprocess.run(['true'])", "starting processes is not allowed while grading"),
    "signals the grader": ("    import os, signal\n    os.kill(os.getppid(), signal.SIGSTOP)",
                           "acting outside its own process group (signals, tracing, a new session or namespace, System V IPC) is not allowed while grading"),
    "looks for secrets in its environment": ("    import os\n    raise RuntimeError(' '.join(sorted(os.environ)))",
                                             "HOME LANG MKL_NUM_THREADS OMP_NUM_THREADS OPENBLAS_NUM_THREADS PATH PYTHONUNBUFFERED"),
}  # fmt: skip
BODY = '''    a, b, d = _lumped(params)
    c2 = np.cos(q[1])
    return np.array([[a + 2 * b * c2, d + b * c2], [d + b * c2, d]])'''


# The endless loop waits out its wall-clock limit: the slow tier's; the other hostile acts are refused at once.
@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.slow) if c == "loops forever" else c for c in HOSTILE])
def test_hostile_code_costs_its_part_with_a_clear_message_and_nothing_else(tmp_path, monkeypatch, case):
    body, message = HOSTILE[case]
    (tmp_path / "answers.csv").write_text("1,0\n0,1\n")  # beside the grader, not the submission
    monkeypatch.chdir(tmp_path)
    start = time.monotonic()
    config = dataclasses.replace(QUICK, parts=("mass_matrix", "gravity_torque", "jacobian"))
    report = grade_submission(submission(tmp_path, [(BODY, body)]), config)
    assert time.monotonic() - start < 15
    tests = outputs(report)
    assert tests["mass_matrix: values"].score == 0 and message in tests["mass_matrix: values"].output, \
        tests["mass_matrix: values"].output
    assert tests["gravity_torque: values"].passed and tests["jacobian: values"].passed  # the parts not using B
    assert not Path("/tmp/rrarm-grading-probe.txt").exists()


def test_the_sandbox_says_in_one_line_what_a_kernel_without_landlock_or_seccomp_leaves_open():
    # The child's confinement on a kernel that lacks each mechanism (an unknown system call number, an
    # unknown seccomp mode), in a process of its own: the reason comes back as one line, nothing raises.
    import subprocess
    import sys

    from rrarm.grading import child as grading_child

    probe = ("import sys; sys.path.insert(0, sys.argv[1]); import child as c\n"
             "c._SYS_LANDLOCK_CREATE_RULESET = 100000; c._SECCOMP_MODE_FILTER = 99\n"
             "print(c._landlock(['/usr'], ['.'])); print(c._seccomp())")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", probe, str(Path(grading_child.__file__).parent)], capture_output=True,
                          text=True, timeout=60)  # fmt: skip
    landlock, seccomp = done.stdout.splitlines()
    assert landlock.startswith("this kernel has no Landlock (Function not implemented)"), done.stdout + done.stderr
    assert seccomp.startswith("this kernel refused a seccomp filter (Invalid argument)"), done.stdout


@pytest.mark.parametrize("text, message", [
    pytest.param("while True:\n    pass\n", "no answer within 2 s while loading your file", marks=pytest.mark.slow),
    ("import os\nos._exit(1)\n", "exited with status 1"),
    ("import sys\nsys.exit(0)\n", "called sys.exit(0) while it was loading"),
    ("def mass_matrix(q, params:\n", "does not compile"),
])  # fmt: skip
def test_a_file_that_cannot_load_scores_zero_everywhere_quickly(tmp_path, text, message):
    start = time.monotonic()
    report = grade_submission(submission(tmp_path, text=text), QUICK)
    assert time.monotonic() - start < 8  # loading is not retried part after part
    assert report.score == 0 and all(message in t.output for t in report.tests), report.tests[0].output


def test_unreadable_submissions_exit_2_and_templates_round_trip(tmp_path):
    (tmp_path / "notes.txt").write_text("hello")
    assert rrarm_cli("grade", str(tmp_path / "notes.txt")).returncode == 2
    (tmp_path / "bad.ipynb").write_text("{not json")
    bad = rrarm_cli("grade", str(tmp_path / "bad.ipynb"))
    assert bad.returncode == 2 and "not a Jupyter notebook" in bad.stderr
    with pytest.raises(SubmissionError, match="no such file"):
        read_submission(tmp_path / "missing.py")
    made = rrarm_cli("grade", "--template", str(tmp_path / "course"))
    assert made.returncode == 0
    again = rrarm_cli("grade", "--template", str(tmp_path / "course"))
    assert again.returncode == 2 and "does not overwrite" in again.stderr
    starter = rrarm_cli("grade", str(tmp_path / "course" / "submission.py"), "--config",
                        str(tmp_path / "course" / "grading.toml"), "--seed", "1")  # fmt: skip
    assert starter.returncode == 0 and "0 / 58 points" in starter.stdout and "NotImplementedError" in starter.stdout
    (tmp_path / "course" / "bad.toml").write_text("arms = 0\n")
    refused = rrarm_cli("grade", str(CORRECT), "--config", str(tmp_path / "course" / "bad.toml"))
    assert refused.returncode == 2 and "arms must be a whole number" in refused.stderr


def test_every_catalogued_mistake_is_recognised_and_none_is_mistaken_for_another():
    # The catalogue against itself: a submission returning a mistake's values is told that mistake, not an
    # earlier one and not "correct", at the grader's own random states (no child process needed).
    import numpy as np

    from rrarm.grading.grade import _Case, _states, _values_test
    from rrarm.grading.catalogue import MISTAKES, random_arm

    rng = np.random.default_rng(5)
    arms = [random_arm(rng) for _ in range(3)]
    states = _states(rng, arms, 6, with_rate=True)
    circle = {"center": [0.9, 0.6], "radius": 0.2, "omega": 1.0, "phase": 0.3}
    for mistake in MISTAKES:
        if mistake.part == "control_torque":
            cases = [_Case(c.arm, (0.7, c.args[0], c.args[1], circle, [25.0, 16.0], [10.0, 8.0])) for c in states]
        elif mistake.part in ("coriolis_matrix", "jacobian_dot"):
            cases = states
        else:
            cases = [_Case(c.arm, (c.args[0],)) for c in states]
        values = [mistake.value(c.arm, *c.args) for c in cases]
        test = _values_test("values", mistake.part, 1, values, cases, 1e-6)
        assert test.score == 0 and test.output.startswith(mistake.found), (mistake.name, test.output)


def test_a_controller_that_dies_in_the_closed_loop_costs_that_case_alone(tmp_path):
    # Exits on the exercise's arm (l1 = 1 m) after 0.5 s: both exercise cases fail, the hidden case still runs.
    crash = ("    p_d, pd_d, pdd_d = reference(t)\n",
             "    p_d, pd_d, pdd_d = reference(t)\n    if params['l1'] == 1.0 and t > 0.5:\n        import os\n"
             "        os._exit(0)\n")  # fmt: skip
    config = dataclasses.replace(QUICK, parts=("control_torque",), cases=("horizontal", "hidden"))
    tests = outputs(grade_submission(submission(tmp_path, [crash]), config))
    assert tests["control_torque: values"].passed
    horizontal = tests["control_torque: closed loop, horizontal"]
    assert horizontal.score == 0 and "exited with status 0" in horizontal.output
    assert tests["control_torque: closed loop, hidden"].passed
