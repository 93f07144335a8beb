"""What ``rrarm grade PATH...`` writes for a class, all at once or not at all.

``DIR/gradebook.csv`` (``submission, score, max_score``, then one column per test), ``DIR/<submission>/``
(``result.json`` for the teacher, ``results.json`` for Gradescope, ``feedback.md`` for the student),
``DIR/class_summary.json`` and ``DIR/class_summary.png``.
"""

from __future__ import annotations

import csv
import json

from .class_grading import CLASS_FILES, class_summary
from .config import DEFAULT_POINTS, GradingConfig
from ..io.atomic import atomic_directory
from ..io.columns import write_columns
from ..io.provenance import write_provenance
from .lateness import hand_in, late_score, logins, parse_deadline
from .output import feedback_markdown, gradescope_json, report_json

__all__ = ["write_class", "GRADEBOOK", "SUMMARY_FILES", "SUBMISSION_FILES"]

GRADEBOOK, *_summary = CLASS_FILES
SUMMARY_FILES = tuple(_summary)
#: One submission's folder.
SUBMISSION_FILES = ("result.json", "results.json", "feedback.md")


def write_class(submissions, reports, out_dir, config: GradingConfig, *, provenance: dict | None = None) -> dict:
    """Write the class's files into ``out_dir`` (replacing an earlier grading there only when all are written).

    Parameters
    ----------
    submissions : sequence of Submission
    reports : sequence of GradeReport
        One per submission, in the same order.
    out_dir : str or Path
    config : GradingConfig
    provenance : dict, optional
        The folder's ``provenance.json`` (:func:`rrarm.io.provenance.provenance_document`); None writes none.

    Returns
    -------
    dict
        The class summary (as written to class_summary.json).
    """
    from .figures import plot_class_summary

    summary = class_summary(submissions, reports)
    names = [n for n in DEFAULT_POINTS if any(t.name == n for r in reports for t in r.tests)]
    late = _lateness(submissions, reports, config)
    header = ["submission", "score", "max_score", *names, "login", *(LATE_COLUMNS if late else ())]
    rows = zip(submissions, reports, logins([s.name for s in submissions]))
    with atomic_directory(out_dir) as folder:
        with open(folder / GRADEBOOK, "w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f)
            writer.writerow(header)
            for k, (submission, report, login) in enumerate(rows):
                scores = {t.name: t.score for t in report.tests}
                writer.writerow(
                    [
                        submission.name,
                        f"{report.score:g}",
                        f"{report.max_score:g}",
                        *(f"{scores[n]:g}" if n in scores else "" for n in names),
                        login,
                        *(late[k] if late else ()),
                    ]
                )
        for submission, report in zip(submissions, reports):
            own = folder / submission.name
            own.mkdir()
            document = report_json(report)
            document["file"] = str(submission.path) if submission.path else None
            (own / "result.json").write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")
            (own / "results.json").write_text(
                json.dumps(gradescope_json(report, config), indent=2) + "\n", encoding="utf-8"
            )
            (own / "feedback.md").write_text(feedback_markdown(report, config), encoding="utf-8")
        (folder / "class_summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        figure = plot_class_summary(summary)
        figure.savefig(folder / "class_summary.png", dpi=110)
        write_columns(folder, GRADEBOOK, header, descriptions=_test_columns(config))
        if provenance is not None:
            write_provenance(folder, provenance)
    return summary


def _test_columns(config: GradingConfig) -> dict:
    """The gradebook's test columns and its own: name -> (unit, meaning)."""
    per_day = f"{100 * config.late_penalty_per_day:g} %"
    return {
        **{
            name: ("points", f"points scored on the test {name!r}, of {config.points.get(name, points):g}")
            for name, points in DEFAULT_POINTS.items()
        },
        "login": ("", "the student's login: the submission's name less the prefix all share (ASSIGNMENT-LOGIN)"),
        "handed_in": ("", "when it was handed in (ISO 8601, UTC)"),
        "handed_in_by": ("", "what says so: its last commit, or its file's time"),
        "days_late": ("1", f"days begun after the deadline {config.deadline}"),
        "final_score": ("points", f"score less {per_day} of it per day late"),
    }


#: The gradebook's columns of a grading with a deadline.
LATE_COLUMNS = ("handed_in", "handed_in_by", "days_late", "final_score")


def _lateness(submissions, reports, config: GradingConfig) -> list | None:
    """Each row's LATE_COLUMNS under the grading's deadline, or None without one."""
    if config.deadline is None:
        return None
    deadline = parse_deadline(config.deadline)
    rows = []
    for submission, report in zip(submissions, reports):
        # A student's own folder was handed in as a whole (its repository's last commit); a lone file as itself.
        where = submission.path.parent if submission.own_folder and submission.path else submission.path
        handed = hand_in(where) if where is not None else None
        if handed is None:
            rows.append(("", "", "", f"{report.score:g}"))
            continue
        days, final = late_score(report.score, handed.time, deadline, config.late_penalty_per_day)
        rows.append((handed.time.isoformat(timespec="seconds"), handed.source, str(days), f"{final:g}"))
    return rows
