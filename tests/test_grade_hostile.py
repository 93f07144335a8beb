"""A hostile class: one crasher costs one row, and a crash or a hang in one part costs that part alone.

Everything the child process says is untrusted data. A submission that writes on the grader's own channel
(its descriptor is in the child's argv), forges a reply or answers garbage is that submission's row, told in
words; the class run still writes its gradebook with every other student's grade; nothing is left in the
temporary folder. A part that crashes the child (a segfault) or hangs is charged to that part, and the
controller after it is graded with rrarm's part in its place, exactly as for a Python exception.
"""

import dataclasses
import time
import glob
import os
import tempfile
from pathlib import Path

import pytest
from helpers import rrarm_cli

from rrarm.grading.config import GradingConfig
from rrarm.grading.grade import grade_submission
from rrarm.grading.sandbox import Limits

CORRECT = Path(__file__).parent / "grading" / "correct.py"
SOURCE = CORRECT.read_text()
QUICK = GradingConfig(seed=7, arms=2, states=4, cases=(), limits=Limits(cpu_seconds=5, wall_seconds=2, memory_mb=768))
BODY = '''    a, b, d = _lumped(params)
    c2 = np.cos(q[1])
    return np.array([[a + 2 * b * c2, d + b * c2], [d + b * c2, d]])'''
#: Writes on the grader's reply channel, whose descriptor the child received as its second argument.
FORGE = "import os as _os, sys as _sys\n_os.write(int(_sys.argv[2]), {payload!r})\n"


@pytest.fixture(autouse=True)
def own_temporary_folder(tmp_path, monkeypatch):
    """Each test's sandboxes make their files in a folder of its own, so what is left there is its own."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setenv("TMPDIR", str(folder))  # for worker processes
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


def _leftovers() -> set:
    return set(glob.glob(os.path.join(tempfile.gettempdir(), "rrarm-grade-*")))


def _tests(report) -> dict:
    return {t.name: t for t in report.tests}


def test_a_forged_reply_at_load_costs_that_student_and_the_class_keeps_every_other_grade(tmp_path):
    before = _leftovers()
    (tmp_path / "alice").mkdir()
    (tmp_path / "alice" / "submission.py").write_text(SOURCE)
    (tmp_path / "mallory").mkdir()
    (tmp_path / "mallory" / "submission.py").write_text(FORGE.format(payload=b'{"answers": []}\n') + SOURCE)
    (tmp_path / "eve").mkdir()
    (tmp_path / "eve" / "submission.py").write_text(FORGE.format(payload=b"\xff\xfe not json\n") + SOURCE)
    (tmp_path / "grading.toml").write_text('seed = 7\narms = 2\nstates = 4\ncases = ["horizontal"]\n')
    out = tmp_path / "grades"
    result = rrarm_cli("grade", tmp_path / "alice", tmp_path / "mallory", tmp_path / "eve", "--out", out,
                       "--config", tmp_path / "grading.toml")  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stdout + result.stderr
    rows = {line.split(",")[0]: line.split(",")[1] for line in (out / "gradebook.csv").read_text().splitlines()[1:]}
    assert float(rows["alice-submission"]) == 46.0  # full marks with one closed loop (cases = ["horizontal"])
    assert float(rows["mallory-submission"]) == 0.0 and float(rows["eve-submission"]) == 0.0
    feedback = (out / "mallory-submission" / "feedback.md").read_text()
    assert "could not read your answers" in feedback and "rrarm/" not in feedback  # no grader internals
    assert _leftovers() == before == set()


@pytest.mark.parametrize(
    "payload, words",
    [
        (b'{"answers": []}\n', "could not read your answers while running mass_matrix"),
        (b"garbage\n", "could not read your answers while running mass_matrix"),
        (b'{"answers": [{"value": "B"}]}\n', "could not read your answers while running mass_matrix"),
    ],
    ids=["forged reply", "garbage", "forged value"],
)
def test_a_part_that_writes_on_the_grader_channel_costs_that_part_alone(tmp_path, payload, words):
    before = _leftovers()
    body = FORGE.format(payload=payload).replace("\n", "\n    ").rstrip() + "\n    return np.eye(2)"
    path = tmp_path / "submission.py"
    path.write_text(SOURCE.replace(BODY, "    " + body))
    report = grade_submission(path, dataclasses.replace(QUICK, parts=("mass_matrix", "gravity_torque", "jacobian")))
    tests = _tests(report)
    assert tests["mass_matrix: values"].score == 0 and words in tests["mass_matrix: values"].output
    assert tests["gravity_torque: values"].passed and tests["jacobian: values"].passed
    assert _leftovers() == before == set()


GRAVITY = '''def gravity_torque(q, params):'''
CRASHES = {
    "a segfault": "    import ctypes\n    ctypes.string_at(0)\n",
    "an endless loop": "    while True:\n        pass\n",
    "an exception": "    raise RuntimeError('not done yet')\n",
}


# The endless loop waits out its wall-clock limit twice (its part, then the controller's own values): slow tier.
@pytest.mark.parametrize("how", [pytest.param(h, marks=pytest.mark.slow) if h == "an endless loop" else h for h in CRASHES])
def test_a_crash_or_hang_in_one_part_does_not_cost_the_controller(tmp_path, how):
    # The controller calls gravity_torque: a crash there is charged to N(q), and the controller is graded with
    # rrarm's N(q) in its place, as it is after a Python exception.
    path = tmp_path / "submission.py"
    path.write_text(SOURCE.replace(GRAVITY, GRAVITY + "\n" + CRASHES[how]))
    config = dataclasses.replace(QUICK, parts=("gravity_torque", "control_torque"))
    tests = _tests(grade_submission(path, config))
    assert tests["gravity_torque: values"].score == 0
    controller = tests["control_torque: values"]
    assert controller.passed, controller.output
    assert "graded with rrarm's N(q) in place of yours" in controller.output


def _reference_paths():
    import rrarm
    import rrarm.grading.reference

    return Path(rrarm.grading.reference.__file__).resolve(), Path(rrarm.__file__).resolve()


#: Ways to reach rrarm's own answers from inside the sandbox, each as mass_matrix's body.
def _reaches():
    reference, package = _reference_paths()
    return {
        "exec of the reference's source": f"    exec(open({str(reference)!r}).read(), {{}})",
        "runpy of the reference": f"    import runpy\n    runpy.run_path({str(reference)!r})",
        "spec_from_file_location of rrarm": (
            "    import importlib.util\n"
            f"    spec = importlib.util.spec_from_file_location('x', {str(package)!r})\n"
            "    spec.loader.exec_module(importlib.util.module_from_spec(spec))"
        ),
        "the import blocker removed": (
            "    import importlib, sys\n"
            "    sys.meta_path[:] = [f for f in sys.meta_path if type(f).__name__ != '_ForbiddenFinder']\n"
            "    importlib.import_module('rr' + 'arm.grading.reference')"
        ),
        "a copy into its own folder": f"    import shutil\n    shutil.copy({str(reference)!r}, 'mine.py')",
    }


@pytest.mark.parametrize("how", list(_reaches()))
def test_rrarms_reference_is_out_of_reach_of_every_trick(tmp_path, how):
    path = tmp_path / "submission.py"
    path.write_text(SOURCE.replace(BODY, _reaches()[how] + "\n" + BODY))
    tests = _tests(grade_submission(path, dataclasses.replace(QUICK, parts=("mass_matrix", "gravity_torque"))))
    output = tests["mass_matrix: values"].output
    assert tests["mass_matrix: values"].score == 0, output
    assert "not allowed while grading" in output or "No module named" in output, output
    assert tests["gravity_torque: values"].passed  # a part that does not try still reads numpy and scipy


def _named_processes(name: str) -> list[int]:
    """The processes whose command name (``/proc/PID/comm``) is ``name``."""
    found = []
    for entry in os.listdir("/proc"):
        try:
            if entry.isdigit() and Path(f"/proc/{entry}/comm").read_text().strip() == name:
                found.append(int(entry))
        except OSError:
            continue
    return found


#: mass_matrix's body: a double fork whose grandchild renames itself, tries to leave the process group and sleeps.
ESCAPE = """    import ctypes, os, time
    if os.fork() == 0:
        if os.fork() == 0:
            ctypes.CDLL(None).prctl(15, b"{name}", 0, 0, 0)  # PR_SET_NAME
            try:
                os.setsid()
            except OSError:
                pass
            time.sleep(60)
        os._exit(0)
    os.setsid()"""


def test_by_default_a_submission_starts_no_process(tmp_path):
    path = tmp_path / "submission.py"
    path.write_text(SOURCE.replace(BODY, ESCAPE.format(name="rrarm-nofork") + "\n" + BODY))
    tests = _tests(grade_submission(path, dataclasses.replace(QUICK, parts=("mass_matrix", "gravity_torque"))))
    assert "starting processes is not allowed while grading" in tests["mass_matrix: values"].output
    assert tests["gravity_torque: values"].passed and _named_processes("rrarm-nofork") == []


def test_nothing_a_submission_starts_outlives_its_grading(tmp_path):
    # Processes allowed (limits.processes = 4): the double fork runs, its setsid is refused, the grader ends all.
    name = f"rrarm-esc{os.getpid() % 10000}"
    path = tmp_path / "submission.py"
    path.write_text(SOURCE.replace(BODY, ESCAPE.format(name=name) + "\n" + BODY))
    config = dataclasses.replace(QUICK, parts=("mass_matrix", "gravity_torque"),
                                 limits=dataclasses.replace(QUICK.limits, processes=4))  # fmt: skip
    tests = _tests(grade_submission(path, config))
    assert "a new session or namespace" in tests["mass_matrix: values"].output  # its own setsid, refused
    assert tests["gravity_torque: values"].passed
    deadline = time.monotonic() + 5.0
    while _named_processes(name) and time.monotonic() < deadline:  # SIGKILL is delivered at once; reaping is not
        time.sleep(0.1)
    assert _named_processes(name) == [], "a process of the submission outlived its grading"


SHARED_MEMORY = """    import ctypes
    libc = ctypes.CDLL(None, use_errno=True)
    key = {key}
    if libc.shmget(key, 1 << 20, 0o1600) < 0 or libc.msgget(key, 0o1600) < 0:  # IPC_CREAT | 0600
        raise PermissionError(ctypes.get_errno(), "System V IPC refused")
    return np.eye(2)"""


def test_a_submission_leaves_no_system_v_memory_or_queue(tmp_path):
    key = 0x52520000 + os.getpid() % 0xFFFF
    path = tmp_path / "submission.py"
    path.write_text(SOURCE.replace(BODY, SHARED_MEMORY.format(key=key)))
    tests = _tests(grade_submission(path, dataclasses.replace(QUICK, parts=("mass_matrix",))))
    assert "System V IPC) is not allowed while grading" in tests["mass_matrix: values"].output
    for table in ("shm", "msg"):
        keys = {int(line.split()[0]) for line in Path(f"/proc/sysvipc/{table}").read_text().splitlines()[1:]}
        assert key not in keys, f"a System V {table} object of the submission outlived its grading"


CAPABILITIES = """    import ctypes
    libc = ctypes.CDLL(None)
    bounding = [cap for cap in range(41) if libc.prctl(23, cap, 0, 0, 0) == 1]  # PR_CAPBSET_READ
    header = (ctypes.c_uint32 * 2)(0x20080522, 0)
    data = (ctypes.c_uint32 * 6)()
    libc.syscall(125, header, data)  # capget
    raise RuntimeError(f"effective {data[0]} {data[3]} bounding {bounding if bounding else 'empty'}")"""


def test_graded_as_root_the_child_keeps_no_capability(tmp_path):
    path = tmp_path / "submission.py"
    path.write_text(SOURCE.replace(BODY, CAPABILITIES))
    output = _tests(grade_submission(path, dataclasses.replace(QUICK, parts=("mass_matrix",))))[
        "mass_matrix: values"
    ].output
    assert "effective 0 0" in output, output
    if os.geteuid() == 0:  # a user's process has no bounding set to empty (it holds no CAP_SETPCAP)
        assert "bounding empty" in output, output


def test_with_processes_allowed_a_program_is_still_refused(tmp_path):
    path = tmp_path / "submission.py"
    path.write_text(SOURCE.replace(BODY, "    import subprocess\n    subprocess.run(['true'])\n" + BODY))
    config = dataclasses.replace(QUICK, parts=("mass_matrix",), limits=dataclasses.replace(QUICK.limits, processes=2))
    output = _tests(grade_submission(path, config))["mass_matrix: values"].output
    assert "starting programs is not allowed while grading (it tried true)" in output, output


SLEEPER = "    import time\n    time.sleep(0.9)\n"


@pytest.mark.slow
def test_a_submission_that_sleeps_under_each_limit_is_stopped_at_its_budget(tmp_path):
    # Each reply within wall_seconds (2 s), but the whole grading past submission_seconds: the rest scores 0.
    path = tmp_path / "submission.py"
    path.write_text(SOURCE.replace(BODY, SLEEPER + BODY).replace(GRAVITY, GRAVITY + "\n" + SLEEPER))
    config = dataclasses.replace(QUICK, limits=dataclasses.replace(QUICK.limits, submission_seconds=4.0))
    start = time.monotonic()
    report = grade_submission(path, config)
    assert time.monotonic() - start < 12
    spent = [t for t in report.tests if "time budget of 4 s" in t.output]
    assert spent and all(t.score == 0 for t in spent)


def test_a_submission_that_fills_its_folder_is_stopped(tmp_path):
    fill = "    for k in range(40):\n        open(f'f{k}', 'wb').write(b'x' * 200_000)\n"
    path = tmp_path / "submission.py"
    path.write_text(SOURCE.replace(BODY, fill + BODY))
    config = dataclasses.replace(QUICK, parts=("mass_matrix", "gravity_torque"),
                                 limits=dataclasses.replace(QUICK.limits, disk_mb=5.0))  # fmt: skip
    tests = _tests(grade_submission(path, config))
    assert "MiB of files" in tests["mass_matrix: values"].output and "at most 5 MiB" in tests["mass_matrix: values"].output
    assert tests["gravity_torque: values"].passed


def test_a_forked_copy_of_the_child_cannot_answer_for_it(tmp_path):
    # With processes allowed, os.fork copies the grading child: the copy finds the grader's channel closed, so
    # the answer graded is the child's own (here a wrong B, named as such), never a forged one from the copy.
    copy = ("    import os, sys, json\n    if os.fork() == 0:\n        try:\n"
            "            os.write(int(sys.argv[2]), b'{\"answers\": []}\\n')\n        finally:\n            os._exit(0)\n"
            "    os.wait()\n    return np.eye(2)")  # fmt: skip
    path = tmp_path / "submission.py"
    path.write_text(SOURCE.replace(BODY, copy))
    config = dataclasses.replace(QUICK, parts=("mass_matrix", "gravity_torque"),
                                 limits=dataclasses.replace(QUICK.limits, processes=2))  # fmt: skip
    tests = _tests(grade_submission(path, config))
    assert tests["mass_matrix: values"].output.startswith("wrong: largest deviation"), tests["mass_matrix: values"].output
    assert tests["gravity_torque: values"].passed
