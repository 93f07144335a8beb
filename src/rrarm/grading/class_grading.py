"""``rrarm grade PATH...`` for a whole class: find the submissions, grade them side by side, summarise.

A PATH is a submission file (``.py`` or ``.ipynb``) or a folder. A folder's own submission
files are one submission each; each of its subfolders is one student's (as GitHub Classroom
clones and Gradescope exports lay them out), whose submission is the file defining the most
of the exercise's functions. Every submission is graded exactly as ``rrarm grade FILE`` grades
it alone, with one seed for the class (the same random arms for everyone), in worker processes
or on a Dask cluster. A folder that holds no submission, or one that cannot be read, still gets
its row: score 0 and the reason.

The class summary counts the catalogued mistakes (:data:`rrarm.grading.catalogue.MISTAKES`)
over the class: what to teach again.
"""

from __future__ import annotations

import dataclasses
import re
import math
import secrets
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from .grade import GradeReport, SubmissionError, grade_submission, helper_modules, unread_report
from .catalogue import MISTAKES, PARTS
from .config import GradingConfig
from ..sim.measured_rates import rate_or, record_rate
from ..studies.parallel import run_each

__all__ = [
    "Submission",
    "find_submissions",
    "grade_class",
    "class_summary",
    "CONFIG_NAME",
    "CLASS_FILES",
    "SECONDS_PER_SUBMISSION",
    "grading_seconds",
]

#: The teacher's grading file, looked for beside a submission or in the class folder.
CONFIG_NAME = "grading.toml"
#: The class's own files beside the submissions' folders: no submission is named like one.
CLASS_FILES = ("gradebook.csv", "class_summary.json", "class_summary.png", "gradebook.columns.json", "provenance.json")
#: Wall time of one submission with the default grading per worker, for the up-front estimate of a machine that
#: has graded none [s] (benchmarks/bench_grade_class.py: 100 submissions in 225 s on two workers of the Zen 1
#: machine; benchmarks/bench_estimates.py, ten in 1.1 s each on the AVX-512 machine of 2026-12).
SECONDS_PER_SUBMISSION = 1.1
_SKIPPED = {"__pycache__", ".ipynb_checkpoints", ".git", ".github", "node_modules", ".venv"}


@dataclass(frozen=True)
class Submission:
    """One student's work.

    Attributes
    ----------
    name : str
        Its name in the gradebook and its output folder's (the file's stem, or the student's folder).
    path : Path or None
        The file graded; None when the student's folder holds none (``problem`` says why).
    problem : str
        Why it cannot be graded, or "".
    own_folder : bool
        It is the file of a student's own folder, whose other modules it imports are the student's
        (:func:`rrarm.grading.grade.helper_modules`); False for a file among other students' files.
    note : str
        How it was chosen among several candidates ("" where there was one), for the report.
    """

    name: str
    path: Path | None
    problem: str = ""
    own_folder: bool = False
    note: str = ""


def _is_submission_file(path: Path) -> bool:
    return path.is_file() and path.suffix in (".py", ".ipynb") and not path.name.startswith(".")


def _defined_parts(path: Path) -> int:
    """How many of the exercise's functions the file defines (a plain text search: the file may not parse)."""
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return 0
    return sum(bool(re.search(rf"def\s+{part}\s*\(", text)) for part in PARTS)


def _imported_helpers(path: Path) -> dict:
    """The helper modules ``path`` imports from its folder ({} for a file that cannot be read)."""
    try:
        return helper_modules(path)
    except SubmissionError:
        return {}


def _student_file(folder: Path) -> tuple[Path | None, str, str]:
    """The submission in one student's folder, or (None, why); and how it was chosen ("" for the only one)."""
    candidates = sorted(
        p
        for p in folder.rglob("*")
        if _is_submission_file(p) and not (set(p.relative_to(folder).parts[:-1]) & _SKIPPED)
    )
    if not candidates:
        return None, "no .py or .ipynb file in the folder", ""
    # A module another candidate imports is a helper of the solution, not a solution of its own.
    helpers = {c.parent / name for c in candidates for name in _imported_helpers(c)}
    candidates = [c for c in candidates if c not in helpers] or candidates
    if len(candidates) == 1:
        return candidates[0], "", ""
    counts = {p: _defined_parts(p) for p in candidates}
    best = max(counts.values())
    chosen = [p for p, n in counts.items() if n == best]
    if best == 0:
        return (
            None,
            f"none of its {len(candidates)} files defines the exercise's functions ({', '.join(PARTS[:2])}, ...)",
            "",
        )
    files = ", ".join(str(p.relative_to(folder)) for p in chosen)
    if len(chosen) > 1:
        named = [p for p in chosen if p.stem in ("submission", "solution")]
        if len(named) == 1:
            return (
                named[0],
                "",
                (
                    f"a tie: {files} each define {best} of the exercise's functions; graded {named[0].name} by its "
                    "name (keep one file, or name the one to grade submission.py)"
                ),
            )
        return None, f"several files define the exercise's functions ({files}): keep one", ""
    if len(candidates) > 1:
        others = ", ".join(str(p.relative_to(folder)) for p in candidates if p != chosen[0])
        return (
            chosen[0],
            "",
            f"graded {chosen[0].name}, the file defining most of the exercise's functions (also: {others})",
        )
    return chosen[0], "", ""


def _is_grading_output(folder: Path) -> bool:
    """An earlier grading's output (out/grade-x/ under the class folder, say): not a student's folder."""
    return (folder / CLASS_FILES[0]).exists() or any(folder.glob(f"*/{CLASS_FILES[0]}"))


def find_submissions(paths) -> list[Submission]:
    """The submissions under ``paths`` (files and folders), in a stable order, with unique names.

    Raises
    ------
    SubmissionError
        A path that does not exist, a file that is not .py/.ipynb, or nothing to grade at all.
    """
    found = []
    for given in map(Path, paths):
        if given.is_file():
            if given.suffix not in (".py", ".ipynb"):
                raise SubmissionError(f"{given}: a submission is a .py file or a .ipynb notebook")
            found.append(Submission(given.stem, given))
        elif given.is_dir():
            for entry in sorted(given.iterdir(), key=lambda p: p.name.lower()):
                if _is_submission_file(entry):
                    found.append(Submission(entry.stem, entry))
                elif (
                    entry.is_dir()
                    and entry.name not in _SKIPPED
                    and not entry.name.startswith(".")
                    and not _is_grading_output(entry)
                ):
                    path, problem, note = _student_file(entry)
                    found.append(Submission(entry.name, path, problem, own_folder=True, note=note))
        else:
            raise SubmissionError(f"{given}: no such file or folder")
    if not found:
        raise SubmissionError(f"no .py or .ipynb submission under {', '.join(map(str, paths))}")
    return _unique_names(found)


def _unique_names(submissions) -> list[Submission]:
    """Names that can be folder names and never collide: a repeated name gets its parent folder's in front."""
    counts = Counter(s.name for s in submissions)
    named, taken = [], set(CLASS_FILES)
    for s in submissions:
        name = s.name
        if counts[name] > 1 and s.path is not None:
            name = f"{s.path.parent.name}-{name}"
        name = re.sub(r"[^\w.\-]+", "_", name) or "submission"
        base, k = name, 2
        while name in taken:
            name, k = f"{base}-{k}", k + 1
        taken.add(name)
        named.append(dataclasses.replace(s, name=name))
    return named


def _grade_one(submission: Submission, config: GradingConfig) -> GradeReport:
    """The report of one submission; what cannot be read scores 0 with the reason (a row in the gradebook)."""
    if submission.path is None:
        return unread_report(submission.name, config.seed, config, submission.problem)
    try:
        report = grade_submission(submission.path, config, helpers=submission.own_folder)
        return dataclasses.replace(report, notes=(submission.note, *report.notes)) if submission.note else report
    except SubmissionError as exc:
        return unread_report(str(submission.path), config.seed, config, str(exc))
    except Exception as exc:  # noqa: BLE001 - a bug of the grader's on one submission costs that row, not the class
        text = str(exc).strip().splitlines()
        why = f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__
        return unread_report(
            str(submission.path),
            config.seed,
            config,
            f"not graded: the grader failed on this submission (a bug in rrarm, not your work: {why}); "
            "the teacher can report it",
        )


def grade_class(
    submissions, config: GradingConfig, *, workers: int = 1, client=None, progress=None
) -> list[GradeReport]:
    """Grade every submission with one seed; reports in the order of ``submissions``.

    Parameters
    ----------
    submissions : list of Submission
    config : GradingConfig
        Its seed, or a new one drawn here for the whole class (each report carries it).
    workers : int
        Local worker processes (each submission's parts still run in their own limited children).
    client : dask.distributed.Client, optional
        Grade on this cluster instead (its workers need rrarm installed).
    progress : callable, optional
        ``progress(done, total)`` as submissions finish, in this process.
    """
    if config.seed is None:
        config = dataclasses.replace(config, seed=secrets.randbelow(2**31))
    clock = time.perf_counter()
    reports = run_each(_grade_one, submissions, workers=workers, client=client, progress=progress, config=config)
    if client is None and submissions:  # a cluster's rate is not this machine's
        per_worker = len(submissions) / max(1, min(workers, len(submissions)))
        record_rate(_grading_key(config), per_worker, time.perf_counter() - clock)  # for the next quote
    return reports


def _grading_key(config: GradingConfig) -> str:
    return f"grade submission/{len(config.cases)} closed loops"


def grading_seconds(n_submissions: int, config: GradingConfig, workers: int) -> float:
    """About how long :func:`grade_class` of ``n_submissions`` takes on ``workers`` local processes [s].

    At this machine's last rate for a grading of as many closed loops, else the project machine's
    (:data:`SECONDS_PER_SUBMISSION` for the default grading's three; each loop is about a fifth of it).
    """
    fallback = SECONDS_PER_SUBMISSION * (0.4 + 0.2 * len(config.cases))
    rounds = math.ceil(n_submissions / max(1, workers))
    return rounds / rate_or(_grading_key(config), 1.0 / fallback)


def class_summary(submissions, reports) -> dict:
    """What the class got wrong and how the scores fall: the data of class_summary.json.

    Returns
    -------
    dict
        ``mistakes``: ``[{"name", "part", "description", "count", "submissions"}]``, most frequent first;
        ``scores``: every submission's score; ``max_score``, ``mean``, ``median``, ``full_marks``;
        ``tests``: per test, how many passed; ``not_graded``: the submissions scored 0 unread, with why.
    """
    import numpy as np

    described = {(m.part, m.name): m.found for m in MISTAKES}
    seen: dict = {}
    for submission, report in zip(submissions, reports):
        for test in report.tests:
            for mistake in test.mistakes:
                seen.setdefault((test.part, mistake), []).append(submission.name)
    mistakes = [
        {
            "name": name,
            "part": part,
            "description": described.get((part, name), name),
            "count": len(names),
            "submissions": names,
        }
        for (part, name), names in seen.items()
    ]
    mistakes.sort(key=lambda m: (-m["count"], m["part"], m["name"]))
    scores = [r.score for r in reports]
    tests: dict = {}
    for report in reports:
        for test in report.tests:
            passed, graded = tests.get(test.name, (0, 0))
            tests[test.name] = (passed + test.passed, graded + 1)
    max_score = max((r.max_score for r in reports), default=0.0)
    return {
        "submissions": len(reports),
        "max_score": max_score,
        "scores": dict(zip((s.name for s in submissions), scores)),
        "mean": float(np.mean(scores)) if scores else 0.0,
        "median": float(np.median(scores)) if scores else 0.0,
        "full_marks": sum(r.score == r.max_score for r in reports),
        "tests": {name: {"passed": p, "graded": g} for name, (p, g) in tests.items()},
        "mistakes": mistakes,
        "not_graded": {s.name: r.notes[-1] for s, r in zip(submissions, reports) if _unread(r)},
        "seed": reports[0].seed if reports else None,
    }


def _unread(report: GradeReport) -> bool:
    """True for a report of :func:`rrarm.grading.grade.unread_report`: nothing of the file could be run."""
    return bool(report.notes) and all(t.output == report.notes[-1] for t in report.tests)
