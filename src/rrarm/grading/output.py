"""What ``rrarm grade`` writes: the terminal report, a JSON result, Gradescope's ``results.json``, and the templates.

Gradescope's autograder reads ``results.json`` with a total ``score`` and one entry per test
(``name``, ``score``, ``max_score``, ``output``); ``rrarm grade --gradescope
/autograder/results/results.json`` writes it.
"""

from __future__ import annotations

import json
from pathlib import Path

from .grade import GradeReport, GradeTest
from .catalogue import PARAMETER_KEYS
from .config import DEFAULT_POINTS, GRADING_KEYS, LIMITS_KEYS, VISIBILITIES, GradingConfig
from ..config.schema import schema_text
from .config import grading_schema
from ..io.atomic import write_text_atomically

__all__ = [
    "report_from_json",
    "report_text",
    "report_json",
    "gradescope_json",
    "feedback_markdown",
    "write_templates",
    "STARTER",
    "grading_toml",
]


def report_text(report: GradeReport) -> str:
    """The report for the terminal: score, then one line per test with what was found."""
    lines = [f"{report.submission}: {report.score:g} / {report.max_score:g} points (seed {report.seed})"]
    lines += [f"  note: {note}" for note in report.notes]
    part = None
    for test in report.tests:
        if test.part != part:
            part = test.part
            lines.append(f"{part}:")
        mark = "ok  " if test.passed else "FAIL"
        lines.append(f"  {mark} {test.score:g}/{test.max_score:g}  {test.name.split(': ', 1)[1]}: {test.output}")
    return "\n".join(lines) + "\n"


def report_json(report: GradeReport) -> dict:
    """The report as JSON data."""
    return {
        "submission": report.submission,
        "score": report.score,
        "max_score": report.max_score,
        "seed": report.seed,
        "notes": list(report.notes),
        "tests": [
            {
                "name": t.name,
                "part": t.part,
                "score": t.score,
                "max_score": t.max_score,
                "passed": t.passed,
                "output": t.output,
                "mistakes": list(t.mistakes),
            }
            for t in report.tests
        ],
    }


def report_from_json(document: dict) -> GradeReport:
    """A report as :func:`report_json` wrote it (a class's ``NAME/result.json``), for a regrade of others.

    Parameters
    ----------
    document : dict

    Returns
    -------
    GradeReport

    Raises
    ------
    ValueError
        Not such a document (one written before it kept the notes and the mistakes included).
    """
    try:
        tests = tuple(
            GradeTest(t["name"], t["part"], float(t["score"]), float(t["max_score"]), t["output"], tuple(t["mistakes"]))
            for t in document["tests"]
        )
        return GradeReport(document["submission"], document["seed"], tests, tuple(document["notes"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"not a result.json of this rrarm ({type(exc).__name__}: {exc})") from None


def gradescope_json(report: GradeReport, config: GradingConfig = GradingConfig()) -> dict:
    """Gradescope's autograder ``results.json``: each test with its visibility; the seed only if ``show_seed``."""
    output = f"graded by rrarm (seed {report.seed})" if config.show_seed else "graded by rrarm"
    output += "".join(f"\n{note}" for note in report.notes)
    return {
        "score": report.score,
        "output": output,
        "tests": [
            {
                "name": t.name,
                "score": t.score,
                "max_score": t.max_score,
                "output": t.output,
                "visibility": config.visibility.get(t.name, "visible"),
            }
            for t in report.tests
        ],
    }


#: Characters with a meaning in Markdown or HTML, written as HTML entities in what a student's code said.
_MARKDOWN_ENTITIES = {
    "&": "&amp;",
    "<": "&lt;",
    ">": "&gt;",
    "|": "&#124;",
    "`": "&#96;",
    "*": "&#42;",
    "[": "&#91;",
    "]": "&#93;",
    "#": "&#35;",
    "\\": "&#92;",
}


def markdown_text(text: str) -> str:
    """``text`` as it reads, in one line of a Markdown table: nothing in it is markup (|e| stays |e|).

    Every character Markdown or HTML gives a meaning is written as its HTML entity, so a student's exception
    message can neither break the table, nor format, link or run anything (``<script>`` is text). Underscores
    stay: inside a word (``mass_matrix``) GitHub's Markdown gives them none.

    Parameters
    ----------
    text : str

    Returns
    -------
    str
    """
    one_line = " ".join(str(text).split())
    return "".join(_MARKDOWN_ENTITIES.get(ch, ch) for ch in one_line)


def feedback_markdown(report: GradeReport, config: GradingConfig = GradingConfig()) -> str:
    """What the student reads: the tests visible now, with the points of the others counted but not shown."""
    shown = [t for t in report.tests if config.visibility.get(t.name, "visible") == "visible"]
    held = [t for t in report.tests if t not in shown]
    seed = f" (seed {report.seed})" if config.show_seed else ""
    lines = [
        f"# {markdown_text(Path(report.submission).name)}: {sum(t.score for t in shown):g} / {sum(t.max_score for t in shown):g} "
        f"points in the tests shown{seed}",
        "",
    ]
    lines += [f"> {markdown_text(note)}" for note in report.notes] + ([""] if report.notes else [])
    lines += ["| test | points | what was found |", "|---|---|---|"]
    lines += [
        f"| {'ok' if t.passed else '**FAIL**'} {markdown_text(t.name)} | {t.score:g} / {t.max_score:g} | "
        f"{markdown_text(t.output)} |"
        for t in shown
    ]
    if held:
        lines += [
            "",
            f"{len(held)} more test(s) ({sum(t.max_score for t in held):g} points) count in your score; your "
            "teacher shows them later.",
        ]
    return "\n".join(lines) + "\n"


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    return repr(value) if isinstance(value, float) else str(value)


def grading_toml(config: GradingConfig = GradingConfig()) -> str:
    """A grading file with every key at its value in ``config`` (the defaults), each with its declared doc."""
    lines = [
        "#:schema grading.schema.json",
        "# rrarm grade --config grading.toml SUBMISSION: every key is optional (these are the defaults).",
        "# seed = 12345          # fix the random arms and states (omit: a new seed each time; it is reported)",
    ]
    lines.append(
        '# deadline = "2026-12-01T23:59:00+01:00"    # ' + next(k.doc for k in GRADING_KEYS if k.name == "deadline")
    )
    for key in GRADING_KEYS:
        if key.type == "table" or key.name in ("seed", "deadline"):
            continue
        unit = f" [{key.unit}]" if key.unit else ""
        lines.append(f"{key.name} = {_toml_value(getattr(config, key.name))}    # {key.doc}{unit}")
    lines += ["", "[points]                # " + next(k.doc for k in GRADING_KEYS if k.name == "points")]
    lines += [f"{json.dumps(name)} = {_toml_value(config.points[name])}" for name in DEFAULT_POINTS]
    lines += ["", "[limits]                # each part runs in its own process; the budgets hold per submission"]
    lines += [
        f"{k.name} = {_toml_value(getattr(config.limits, k.name))}    # {k.doc}{f' [{k.unit}]' if k.unit else ''}"
        for k in LIMITS_KEYS
    ]
    lines += ["", f"[visibility]            # per test, in Gradescope: {', '.join(VISIBILITIES)}"]
    lines += [f"{json.dumps(name)} = {json.dumps(config.visibility[name])}" for name in DEFAULT_POINTS]
    return "\n".join(lines) + "\n"


STARTER = f'''"""The planar RR arm of Siciliano et al.: model and operational-space controller.

Fill in each function; `rrarm grade THIS_FILE` grades it (each part on its own). Parameters arrive as a
mapping ``params`` with the keys {", ".join(PARAMETER_KEYS)} (SI units; gravity g acts along -y);
angles in radians; return NumPy arrays (or nested lists).
"""

import numpy as np


def mass_matrix(q, params):
    """B(q), the 2 x 2 inertia matrix [kg m^2]."""
    raise NotImplementedError


def coriolis_matrix(q, qd, params):
    """C(q, q'), 2 x 2, from the Christoffel symbols of B [kg m^2/s]."""
    raise NotImplementedError


def gravity_torque(q, params):
    """N(q) = dU/dq, length 2 [N m]."""
    raise NotImplementedError


def tip_position(q, params):
    """p(q), the tip's (x, y) [m]."""
    raise NotImplementedError


def jacobian(q, params):
    """J(q) = dp/dq, 2 x 2: rows x, y; columns q1, q2 [m/rad]."""
    raise NotImplementedError


def jacobian_dot(q, qd, params):
    """J'(q, q') = dJ/dt, 2 x 2 [m/(rad s)]."""
    raise NotImplementedError


def control_torque(t, q, qd, params, reference, kp, kd):
    """The operational-space feedback-linearizing law: joint torques u, length 2 [N m].

    reference(t) returns (p_d, p_d', p_d''); kp and kd are the diagonals of K_P [1/s^2] and K_D [1/s].
    With a perfect model the task error e = p_d - p must obey e'' + K_D e' + K_P e = 0.
    """
    raise NotImplementedError
'''


def write_templates(folder) -> list[Path]:
    """Write ``submission.py`` (the starter), ``grading.toml`` (every key at its default), its schema,
    ``.github/workflows/classroom.yml`` (GitHub Classroom's autograding) and the wheel of this rrarm the workflow
    installs into ``folder``.

    Raises
    ------
    FileExistsError
        If either file is there already (nothing is overwritten).
    """
    from .platforms import classroom_workflow, rrarm_wheel

    folder = Path(folder)
    workflow = folder / ".github" / "workflows" / "classroom.yml"
    targets = [folder / "submission.py", folder / "grading.toml", folder / "grading.schema.json", workflow]
    targets += [p for p in folder.glob("rrarm-*.whl")]
    for target in targets:
        if target.exists():
            raise FileExistsError(f"{target} exists; rrarm grade --template does not overwrite, choose another folder")
    workflow.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomically(targets[0], STARTER)
    write_text_atomically(targets[1], grading_toml())
    # The schema the file's first line names, so an editor completes and checks the teacher's keys.
    write_text_atomically(targets[2], schema_text(grading_schema()))
    # GitHub Classroom: a template repository with this file grades every push of every student's copy, with
    # the rrarm that wrote it (a wheel committed beside it: a version number may not be on the package index).
    folder.mkdir(parents=True, exist_ok=True)
    wheel = rrarm_wheel(folder)
    write_text_atomically(workflow, classroom_workflow(f"./{wheel.name}"))
    return [*targets, wheel]


def mistakes_markdown(config: GradingConfig = GradingConfig()) -> str:
    """Every catalogued mistake, what the student reads and what it costs by the grading's rules, as Markdown.

    A model part's mistake costs that part's values test (the parts after it are graded with rrarm's in its
    place, so it costs nothing more); a controller mistake costs the controller's values test and every
    closed-loop case in which it shows (its "in the closed loop" column says where).

    Parameters
    ----------
    config : GradingConfig
        Its points (the defaults: the template's).

    Returns
    -------
    str
    """
    from .catalogue import MISTAKES

    loops = [name for name in config.points if name.startswith("control_torque: closed loop")]
    total = sum(config.points.values())
    lines = ["| part | mistake | the student reads | costs | in the closed loop |", "|---|---|---|---|---|"]
    for m in MISTAKES:
        values = config.points[f"{m.part}: values"]
        if m.part == "control_torque":
            most = values + sum(config.points[name] for name in loops)
            cost = f"{values:g}, up to {most:g} of {total:g} (each case it shows in)"
        else:
            cost = f"{values:g} of {total:g}"
        lines.append(f"| `{m.part}` | {m.name} | {markdown_text(m.found)} | {cost} | {markdown_text(m.shows)} |")
    return "\n".join(lines) + "\n"
