"""Where courses grade: Gradescope's autograder bundle and GitHub Classroom's workflow and results.

``rrarm grade --gradescope-bundle DIR`` writes the files Gradescope's "autograder" upload takes
(``setup.sh``, ``run_autograder``, the teacher's ``grading.toml``, and ``autograder.zip`` holding
them at its root): the image installs rrarm once; each submission is graded into
``/autograder/results/results.json``. ``rrarm grade --template`` adds
``.github/workflows/classroom.yml``, which grades each push with ``rrarm grade --classroom``
and reports through GitHub Classroom's autograding reporter, whose runner results it writes
(:func:`classroom_result`: version 1, a status, ``max_score`` and each test's ``score``).
"""

from __future__ import annotations

import base64
import json
import shlex
import zipfile
from pathlib import Path

from .grade import GradeReport
from ..io.atomic import atomic_directory

__all__ = [
    "classroom_result",
    "classroom_output_line",
    "write_gradescope_bundle",
    "classroom_workflow",
    "default_install_spec",
    "BUNDLE_FILES",
]

#: What --gradescope-bundle writes.
BUNDLE_FILES = ("setup.sh", "run_autograder", "grading.toml", "autograder.zip")


def default_install_spec() -> str:
    """What the course's machines install when no wheel travels with the files: this rrarm's version."""
    from ..io.documents import package_version

    return f"rrarm=={package_version()}"


def rrarm_wheel(folder) -> Path:
    """Write a wheel of the rrarm that is running into ``folder``: the course's machines install exactly it.

    Assembled from the installed package itself (every file of its folder but bytecode) and its metadata, so it
    needs no build tool and no network, and works for an editable install as for one from an index; the wheel's
    name and version are this rrarm's.

    Parameters
    ----------
    folder : str or Path

    Returns
    -------
    Path
        ``folder/rrarm-VERSION-py3-none-any.whl``.
    """
    import hashlib
    from importlib.metadata import distribution

    from ..io.documents import package_version

    version = package_version()
    dist_info = f"rrarm-{version}.dist-info"
    package = Path(__file__).resolve().parents[1]
    entries = {}
    for path in sorted(package.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts and path.suffix not in (".pyc", ".pyo"):
            entries[f"rrarm/{path.relative_to(package).as_posix()}"] = path.read_bytes()
    installed = distribution("rrarm")
    entries[f"{dist_info}/METADATA"] = (
        installed.read_text("METADATA") or f"Name: rrarm\nVersion: {version}\n"
    ).encode()
    entries[f"{dist_info}/entry_points.txt"] = (installed.read_text("entry_points.txt") or "").encode()
    entries[f"{dist_info}/WHEEL"] = (
        b"Wheel-Version: 1.0\nGenerator: rrarm grade\nRoot-Is-Purelib: true\nTag: py3-none-any\n"
    )

    def digest(data: bytes) -> str:
        return "sha256=" + base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()

    record = "".join(f"{name},{digest(data)},{len(data)}\n" for name, data in entries.items())
    record += f"{dist_info}/RECORD,,\n"
    wheel = Path(folder) / f"rrarm-{version}-py3-none-any.whl"
    with zipfile.ZipFile(wheel, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in entries.items():
            archive.writestr(name, data)
        archive.writestr(f"{dist_info}/RECORD", record)
    return wheel


def classroom_result(report: GradeReport) -> dict:
    """The runner result GitHub Classroom's autograding reporter reads (its ``<RUNNER>_RESULTS``, decoded)."""
    return {
        "version": 1,
        "status": "pass" if report.score == report.max_score else "fail",
        "max_score": report.max_score,
        "tests": [
            {
                "name": t.name,
                "status": "pass" if t.passed else "fail",
                "score": t.score,
                "max_score": t.max_score,
                "message": t.output,
                "line_no": 0,
                "execution_time": "0s",
            }
            for t in report.tests
        ],
    }


def classroom_output_line(report: GradeReport) -> str:
    """``result=<base64 JSON>``: the step output line appended to ``$GITHUB_OUTPUT``."""
    return "result=" + base64.b64encode(json.dumps(classroom_result(report)).encode()).decode() + "\n"


def classroom_workflow(install: str) -> str:
    """``.github/workflows/classroom.yml`` for the template repository a course hands out."""
    return f"""# GitHub Classroom: grade every push of a student's repository with rrarm (each test's points in the
# assignment's grade). The grading.toml beside submission.py is the teacher's; rrarm grade reads it.
name: Autograding
on: [push, workflow_dispatch]
permissions:
  checks: write
  actions: read
  contents: read
jobs:
  grade:
    runs-on: ubuntu-latest
    if: github.actor != 'github-classroom[bot]'
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - run: pip install {shlex.quote(install)}
      - id: rrarm
        run: rrarm grade submission.py --classroom "$GITHUB_OUTPUT"
      - uses: classroom-resources/autograding-grading-reporter@v1
        env:
          RRARM_RESULTS: "${{{{ steps.rrarm.outputs.result }}}}"
        with:
          runners: rrarm
"""


_SETUP = """#!/usr/bin/env bash
# Gradescope runs this once, when it builds the autograder's image (choose its Ubuntu 24.04 base image:
# Python 3.12; on 22.04 this installs python3.11).
set -euo pipefail
python=$(command -v python3.13 || command -v python3.12 || command -v python3.11 || true)
if [ -z "$python" ]; then
  apt-get update && apt-get install -y python3.11 python3.11-venv
  python=$(command -v python3.11)
fi
"$python" -m venv /autograder/rrarm-venv
/autograder/rrarm-venv/bin/pip install --upgrade pip
/autograder/rrarm-venv/bin/pip install {install}
"""

_RUN = """#!/usr/bin/env bash
# Gradescope runs this for each submission: grade it, write results.json (a row even when nothing can be read).
set -uo pipefail
root="${AUTOGRADER_ROOT:-/autograder}"
rrarm="${RRARM:-$root/rrarm-venv/bin/rrarm}"
results="$root/results/results.json"
mkdir -p "$root/results"
submission=""
for candidate in "$root/submission/submission.py" "$root"/submission/*.ipynb "$root"/submission/*.py; do
  if [ -f "$candidate" ]; then submission="$candidate"; break; fi
done
fail() {  # one line for the student, as Gradescope's results.json
  "$(dirname "$rrarm")/python" -c 'import json, sys; print(json.dumps({"score": 0, "output": sys.argv[1]}))' "$1" > "$results"
}
if [ -z "$submission" ]; then
  fail "no submission.py or .ipynb was uploaded"
  exit 0
fi
cd "$root/source"
if ! message=$("$rrarm" grade "$submission" --config grading.toml --gradescope "$results" 2>&1 >/dev/null); then
  fail "${message#rrarm: error: }"
fi
exit 0
"""


def write_gradescope_bundle(folder, grading_toml_text: str, install: str | None = None) -> list[Path]:
    """Write Gradescope's autograder files into ``folder`` (all of them, or none).

    Parameters
    ----------
    folder : path
    grading_toml_text : str
        The teacher's grading file, copied into the bundle.
    install : str, optional
        What ``setup.sh`` installs with pip (``rrarm==VERSION``, a git URL, a wheel's path). Default: a wheel of
        the running rrarm (:func:`rrarm_wheel`) in the bundle, so the image installs the rrarm that made it.

    Returns
    -------
    list of Path
    """
    folder = Path(folder)
    if folder.is_dir() and {p.name for p in folder.iterdir() if not p.name.endswith(".whl")} - set(BUNDLE_FILES):
        raise FileExistsError(
            f"{folder} holds files other than a bundle's; --gradescope-bundle replaces the folder "
            "it writes, so choose a new one"
        )
    with atomic_directory(folder) as tmp:
        wheel = rrarm_wheel(tmp) if install is None else None
        # Gradescope unzips the bundle into setup.sh's folder: the wheel is installed from beside it.
        spec = f'"$(dirname "$0")/{wheel.name}"' if wheel is not None else shlex.quote(install)
        texts = {
            "setup.sh": _SETUP.format(install=spec),
            "run_autograder": _RUN,
            "grading.toml": grading_toml_text,
        }
        for name, text in texts.items():
            (tmp / name).write_text(text, encoding="utf-8")
            if name != "grading.toml":
                (tmp / name).chmod(0o755)
        with zipfile.ZipFile(tmp / "autograder.zip", "w", zipfile.ZIP_DEFLATED) as bundle:
            for name, text in texts.items():
                info = zipfile.ZipInfo(name)
                info.external_attr = (0o100755 if name != "grading.toml" else 0o100644) << 16
                info.compress_type = zipfile.ZIP_DEFLATED
                bundle.writestr(info, text)
            if wheel is not None:
                bundle.write(wheel, wheel.name)
    return [folder / name for name in BUNDLE_FILES] + ([folder / wheel.name] if wheel is not None else [])
