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
from .output import feedback_markdown, gradescope_json, report_json

__all__ = ["write_class", "GRADEBOOK", "SUMMARY_FILES", "SUBMISSION_FILES"]

GRADEBOOK, *_summary = CLASS_FILES
SUMMARY_FILES = tuple(_summary)
#: One submission's folder.
SUBMISSION_FILES = ("result.json", "results.json", "feedback.md")


def write_class(submissions, reports, out_dir, config: GradingConfig) -> dict:
    """Write the class's files into ``out_dir`` (replacing an earlier grading there only when all are written).

    Returns
    -------
    dict
        The class summary (as written to class_summary.json).
    """
    from .figures import plot_class_summary

    summary = class_summary(submissions, reports)
    names = [n for n in DEFAULT_POINTS if any(t.name == n for r in reports for t in r.tests)]
    with atomic_directory(out_dir) as folder:
        with open(folder / GRADEBOOK, "w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f)
            writer.writerow(["submission", "score", "max_score", *names])
            for submission, report in zip(submissions, reports):
                scores = {t.name: t.score for t in report.tests}
                writer.writerow(
                    [
                        submission.name,
                        f"{report.score:g}",
                        f"{report.max_score:g}",
                        *(f"{scores[n]:g}" if n in scores else "" for n in names),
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
    return summary
