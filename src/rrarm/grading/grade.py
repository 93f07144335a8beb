"""``rrarm grade``: a student's model and controller against rrarm's, part by part, with the mistake named.

The submission runs in a sandbox (:mod:`rrarm.grading.sandbox`) that serves the parts
in turn; a part that hangs, crashes or breaks a limit costs that part alone (the next part
gets a fresh child), and each closed-loop case runs in a fresh child of its own. Its values are compared with rrarm's at random states of random physical
arms, drawn from a seed chosen at grading time (reported, never sent to the submission);
its properties are checked on the submission's own functions (B symmetric positive
definite, B' - 2C skew-symmetric, J against finite differences of p, J' against finite
differences of J along q'). A wrong part is compared with every catalogued wrong answer
(:data:`rrarm.grading.catalogue.MISTAKES`); an unrecognised one is reported by its
largest deviation and where it occurred. The controller then runs in closed loop on
rrarm's plant, in the exercise's two cases and a hidden third one, and is judged by
rrarm's verdict against e'' + K_D e' + K_P e = 0.

Credit does not cascade: a model part that fails its values test is replaced by rrarm's where a
later part is graded (the property tests' finite differences, and the controller, graded again
with :mod:`rrarm.grading.reference` bound in the child in place of the failed functions).
A notebook runs cell by cell (a cell that raises is skipped and named); a part that uses a
forbidden package (:mod:`rrarm.grading.imports`) scores zero, named.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import secrets
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..control.controllers import gains_from_natural_frequency
from ..control.references import Circle
from ..model.arm import RRArm
from ..sim.simulate import simulate
from ..analysis.verdict import verify
from .catalogue import (
    LAW_TERMS,
    MISTAKES,
    PART,
    PARTS,
    SYMBOLS,
    combined_mistakes,
    correct_value,
    law_terms,
    params_of,
    random_arm,
)
from .config import GradingConfig
from .imports import forbidden_message, forbidden_uses, star_imports
from .sandbox import LoadError, Sandbox, SandboxError
from ..config.scenario import load_scenario
from ..config.shipped import exercise_scenario_path

__all__ = [
    "GradeTest",
    "GradeReport",
    "grade_submission",
    "read_submission",
    "helper_modules",
    "SubmissionError",
    "unread_report",
]

#: Finite-difference step of the property checks [rad or s].
_H = 1e-6


def _closed_loop_tolerances(accuracy: float) -> tuple:
    """(rtol, atol) of the closed loops for a closed_loop_accuracy [m]: atol 1e-4 of it, rtol 10 atol.

    At the default accuracy of 1e-6 m (atol 1e-10, rtol 1e-9) a correct controller follows the designed
    error dynamics to about 5e-10 m, 2,000 times inside it, with fewer controller calls (each a round trip
    to the submission's process) than at rrarm's default 1e-11; a tighter accuracy tightens both, down to
    rrarm's defaults.
    """
    atol = min(1e-10, max(1e-12, 1e-4 * accuracy))
    return 10.0 * atol, atol


class SubmissionError(Exception):
    """The submission cannot be read at all (missing, not text, not a notebook); exit status 2."""


@dataclass(frozen=True)
class GradeTest:
    """One graded test: its points and what the student is told.

    Attributes
    ----------
    mistakes : tuple of str
        The catalogued mistakes it found (:data:`rrarm.grading.catalogue.MISTAKES` names), for the class summary.
    """

    name: str
    part: str
    score: float
    max_score: float
    output: str
    mistakes: tuple = ()

    @property
    def passed(self) -> bool:
        return self.score == self.max_score


@dataclass(frozen=True)
class GradeReport:
    """A graded submission."""

    submission: str
    seed: int
    tests: tuple
    notes: tuple = ()

    @property
    def score(self) -> float:
        return float(sum(t.score for t in self.tests))

    @property
    def max_score(self) -> float:
        return float(sum(t.max_score for t in self.tests))


def read_cells(path) -> list[tuple[int, str]]:
    """The code to run: ``[(0, text)]`` for a ``.py`` file; a notebook's code cells as (cell number, source).

    Cell numbers count every cell from 1, as the notebook shows them; magics and shell lines are dropped.

    Raises
    ------
    SubmissionError
        Missing, unreadable, not UTF-8, not a notebook, or neither .py nor .ipynb.
    """
    path = Path(path)
    if path.suffix not in (".py", ".ipynb"):
        raise SubmissionError(f"{path}: a submission is a .py file or a .ipynb notebook")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SubmissionError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SubmissionError(f"{path}: cannot be read as UTF-8 text ({exc})") from None
    if path.suffix == ".py":
        return [(0, text)]
    try:
        cells = json.loads(text)["cells"]
        sources = [
            (k, "".join(c["source"]) if isinstance(c["source"], list) else c["source"])
            for k, c in enumerate(cells, 1)
            if c.get("cell_type") == "code"
        ]
    except (ValueError, KeyError, TypeError):
        raise SubmissionError(f"{path}: not a Jupyter notebook (no cells)") from None
    return [
        (k, "\n".join(line for line in s.splitlines() if not line.lstrip().startswith(("%", "!"))) + "\n")
        for k, s in sources
    ]


#: Most helper modules a submission brings, and the largest one [bytes].
MAX_HELPERS, MAX_HELPER_BYTES = 20, 256 * 1024


def helper_modules(path) -> dict[str, str]:
    """The modules of a student's own that the submission imports from its folder: ``{file name: source}``.

    A submission split into ``submission.py`` and ``helpers.py`` is graded with its helpers wherever it is
    graded (alone, in a class, on Gradescope): each module the file (or a helper, in turn) imports by a plain
    ``import name`` or ``from name import ...`` whose ``name.py`` lies beside it travels into the child's folder.
    Nothing else of the folder does: a class's flat folder holds other students' files.

    Parameters
    ----------
    path : str or Path
        The submission (a ``.py`` file or a notebook).

    Returns
    -------
    dict of str to str
    """
    import ast

    path = Path(path)
    folder, found, pending = path.parent, {}, [s for _, s in read_cells(path)]
    while pending and len(found) < MAX_HELPERS:
        try:
            tree = ast.parse(pending.pop())
        except SyntaxError:
            continue
        for node in ast.walk(tree):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            for name in names:
                file = folder / f"{name.split('.')[0]}.py"
                if file.name in found or file == path or not file.is_file() or file.stat().st_size > MAX_HELPER_BYTES:
                    continue
                try:
                    found[file.name] = file.read_text(encoding="utf-8")
                except (OSError, UnicodeDecodeError):
                    continue
                pending.append(found[file.name])
    return found


def read_submission(path) -> str:
    """The Python source of a ``.py`` file, or of a notebook's code cells joined (see :func:`read_cells`)."""
    return "".join(source for _, source in read_cells(path))


# ----------------------------------------------------------------------------------------------------------
# Checking answers
# ----------------------------------------------------------------------------------------------------------


class _Wrong(Exception):
    """An answer that is not a number array of the right shape; the message says what it was."""


def _as_array(answer: dict, part: str) -> np.ndarray:
    if "error" in answer:
        if answer.get("refused"):  # an act the sandbox refused, in words
            raise _Wrong(answer["error"])
        if "File too large" in answer["error"]:
            raise _Wrong("it printed more than the output limit allows")
        if "MemoryError" in answer["error"]:
            raise _Wrong("it ran out of memory (MemoryError: the grader limits each part's memory)")
        raise _Wrong(
            f"it raised {answer['error']}"
            if not answer["error"].startswith("called")
            else answer["error"].replace("called", "it called", 1)
        )
    if "not_numeric" in answer:
        raise _Wrong(f"it returned a {answer['not_numeric']} ({answer['repr']}), not numbers")
    if "not_finite" in answer:
        raise _Wrong(f"it returned NaN or infinity ({answer['not_finite']})")
    value = np.asarray(answer["value"], dtype=float)
    shape = PART[part].shape
    if value.shape != shape and not (len(shape) == 1 and value.size == 2):
        raise _Wrong(f"it returned shape {tuple(value.shape)}, not {shape}")
    return value.reshape(shape)


def _deviation(a, b) -> float:
    """max |a - b| / max(1, max |b|)."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(1.0, float(np.max(np.abs(b)))))


def _fmt(x) -> str:
    return np.array2string(np.asarray(x, dtype=float), precision=4, suppress_small=True).replace("\n", "")


@dataclass
class _Case:
    """One input of a part: the arm and the submission's arguments (params excluded)."""

    arm: RRArm
    args: tuple

    def where(self) -> str:
        names = ("t", "q", "q'") if len(self.args) > 3 else ("q", "q'")
        shown = [
            f"{n} = {_fmt(v) if np.ndim(v) else f'{v:.4g}'}"
            for n, v in zip(names, self.args)
            if not isinstance(v, dict)
        ]
        a = self.arm
        return (
            ", ".join(shown) + f" (arm l1 = {a.l1:.3g}, l2 = {a.l2:.3g}, m1 = {a.m1:.3g}, m2 = {a.m2:.3g}, "
            f"g = {a.g:.3g})"
        )


def _values_test(name, part, points, values, cases, tolerance, *, pattern=True) -> GradeTest:
    """Compare the submission's values with rrarm's; on failure, name the catalogued mistakes or the worst state.

    An unrecognised controller is also told which of the law's terms its deviation looks like (``pattern``).
    """
    expected = [correct_value(part, c.arm, c.args) for c in cases]
    worst = max(range(len(cases)), key=lambda k: _deviation(values[k], expected[k]))
    deviation = _deviation(values[worst], expected[worst])
    if deviation <= tolerance:
        return GradeTest(
            name,
            part,
            points,
            points,
            f"correct at all {len(cases)} states of {_arms(cases)} random arms "
            f"(largest relative deviation {deviation:.1e})",
        )

    def matches(value):
        return all(_deviation(v, value(c.arm, *c.args)) <= tolerance for v, c in zip(values, cases))

    singles = (((m,), m.value) for m in MISTAKES if m.part == part)
    for group, value in (*singles, *combined_mistakes(part)):  # one mistake first, then two or three together
        if matches(value):
            found = "; and ".join(m.found for m in group)
            shows = "; ".join(m.shows for m in group)
            return GradeTest(
                name, part, 0.0, points, f"{found}. In the closed loop: {shows}.", tuple(m.name for m in group)
            )
    output = (
        f"wrong: largest deviation {deviation:.3g} (relative) at {cases[worst].where()}: yours "
        f"{_fmt(values[worst])}, expected {_fmt(expected[worst])}"
    )
    if part == "control_torque" and pattern:
        output += ". " + _law_pattern(values, expected, cases)
    return GradeTest(name, part, 0.0, points, output)


def _law_pattern(values, expected, cases) -> str:
    """Which of the law's terms an unrecognised controller scales wrongly (a least-squares fit of its deviation)."""
    columns = np.vstack([law_terms(c.arm, *c.args) for c in cases])  # (2 N, 6) [N m]
    deviation = np.concatenate([np.ravel(v) - e for v, e in zip(values, expected)])
    scale = np.repeat([1.0 / max(1.0, float(np.max(np.abs(e)))) for e in expected], 2)  # as _deviation weighs
    factors, *_ = np.linalg.lstsq(columns * scale[:, None], deviation * scale, rcond=None)
    unexplained = float(np.max(np.abs((columns @ factors - deviation) * scale)))
    if unexplained > 1e-3 * float(np.max(np.abs(deviation * scale))):
        return (
            f"It is not the law with some of its terms rescaled ({', '.join(LAW_TERMS)}): check the law's "
            "structure, term by term"
        )
    off = [f"{term} times {1.0 + f:.3g}" for term, f in zip(LAW_TERMS, factors) if abs(f) > 1e-3]
    return "It looks like the law with " + ", ".join(off) + " (each should appear once, times 1)"


def _arms(cases) -> int:
    return len({id(c.arm) for c in cases})


def _call_part(sandbox: Sandbox, part: str, cases) -> list:
    """The submission's answers for ``cases``, as arrays; raises _Wrong naming the first bad one."""
    calls = [[_json(a) for a in _with_params(c)] for c in cases]
    return _arrays(sandbox.call(part, calls), cases, part)


def _arrays(answers, cases, part) -> list:
    """The answers as arrays of the part's shape; raises _Wrong naming the first bad one and its state."""
    values = []
    for answer, case in zip(answers, cases):
        try:
            values.append(_as_array(answer, part))
        except _Wrong as exc:
            raise _Wrong(f"{exc} at {case.where()}") from None
    return values


def _with_params(case: _Case) -> tuple:
    return (*case.args, params_of(case.arm)) if len(case.args) < 3 else case.args


def _json(a):
    if isinstance(a, np.ndarray):
        return a.tolist()
    if isinstance(a, (np.floating, float)):
        return float(a)
    return a


# ----------------------------------------------------------------------------------------------------------
# The grader
# ----------------------------------------------------------------------------------------------------------
def _states(rng, arms, n, *, with_rate):
    cases = []
    for arm in arms:
        for _ in range(n):
            q = np.array([rng.uniform(-math.pi, math.pi), rng.choice([-1, 1]) * rng.uniform(0.3, math.pi - 0.3)])
            args = (q, rng.uniform(-2.0, 2.0, 2)) if with_rate else (q,)
            cases.append(_Case(arm, args))
    return cases


def _zero_tests(part, config, why) -> list:
    return [
        GradeTest(name, part, 0.0, points, why)
        for name, points in config.points.items()
        if name.startswith(part + ":") and (", " not in name or name.rsplit(", ", 1)[1] in config.cases)
    ]


def unread_report(name: str, seed, config: GradingConfig, why: str) -> GradeReport:
    """The report of a submission that could not be run at all: every test 0 points, ``why`` as each output and note."""
    tests = tuple(t for part in PARTS if part in config.parts for t in _zero_tests(part, config, why))
    return GradeReport(name, seed, tests, (why,))


def grade_submission(path, config: GradingConfig = GradingConfig(), *, helpers: bool = True) -> GradeReport:
    """Grade a submission file; see the module docstring.

    Parameters
    ----------
    path : str or Path
        A ``.py`` file or a ``.ipynb`` notebook.
    config : GradingConfig
    helpers : bool
        Bring the student's own modules it imports from its folder (:func:`helper_modules`); False for a file in
        a folder shared with other students.

    Returns
    -------
    GradeReport

    Raises
    ------
    SubmissionError
        When the file cannot be read at all.
    """
    cells = read_cells(path)
    # A .py file runs whole; a notebook cell by cell, as its author ran it (one that fails is skipped, named).
    source = cells[0][1] if cells[:1] and cells[0][0] == 0 else cells
    seed = config.seed if config.seed is not None else secrets.randbelow(2**31)
    rng = np.random.default_rng(seed)
    arms = [random_arm(rng) for _ in range(config.arms)]
    tests, notes = [], []
    # Parts that use a forbidden package score zero, named, before they run (the child blocks what reading misses).
    sources = [c for _, c in cells]
    own = {
        "forbidden": forbidden_uses(sources, PARTS, config.forbidden_imports),
        "star": star_imports(sources, config.forbidden_imports),
    }
    if isinstance(source, str):
        try:
            compile(source, str(path), "exec")
        except SyntaxError as exc:
            return unread_report(str(path), seed, config, f"your file does not compile: {exc.msg} (line {exc.lineno})")
    states = _states(rng, arms, config.states, with_rate=True)
    parts = [p for p in PARTS if p in config.parts]
    # Every child of this submission (one per part that crashes, one per closed loop) shares one time budget.
    deadline = time.monotonic() + config.limits.submission_seconds
    modules = helper_modules(path) if helpers else {}
    open_sandbox = functools.partial(
        Sandbox, source, config.limits, config.forbidden_imports, deadline=deadline, modules=modules
    )
    # One child serves the parts in turn while they answer; one that hangs, dies or breaks a limit is
    # replaced by a fresh child for the next part, so it costs its own part alone.
    sandbox = None
    try:
        for k, part in enumerate(parts):
            try:
                if sandbox is None:
                    sandbox = open_sandbox()
                    if not notes:
                        notes += [_skipped_cell(cell) for cell in sandbox.skipped_cells]
                        notes += [f"the sandbox: {why}; graded anyway" for why in sandbox.unconfined]
                own["replaced"] = _replaced_parts(tests)
                tests += _grade_part(part, sandbox, open_sandbox, states, own, rng, config)
            except LoadError as exc:  # the file itself fails: every part left fails the same way, at once
                left = tuple(t for p in parts[k:] for t in _zero_tests(p, config, str(exc)))
                return GradeReport(str(path), seed, tuple(tests) + left, (*notes, str(exc)))
            except SandboxError as exc:
                tests += _zero_tests(part, config, str(exc))
                sandbox.close()
                sandbox = None
    finally:
        if sandbox is not None:
            sandbox.close()
    return GradeReport(str(path), seed, tuple(tests), tuple(notes))


def _skipped_cell(cell: dict) -> str:
    return f"cell {cell['cell']} ({cell['first_line']!r}) raised {cell['error']}: skipped, the other cells still graded"


def _grade_part(part, sandbox, open_sandbox, states, own, rng, config) -> list:
    points, tol = config.points, config.tolerance
    instead = (
        "; the parts after it that use it are graded with rrarm's in its place" if part != "control_torque" else ""
    )
    if part in own["forbidden"]:
        return _zero_tests(part, config, f"{part} {forbidden_message(own['forbidden'][part])}: it scores zero{instead}")
    if part not in sandbox.names:
        star = own.get("star")
        if star:  # the names a forbidden star import would bring are not there: say which import
            why = (
                f"{part} is not defined in your file: it comes from `from {star[0]} import *`, which this assignment "
                f"does not allow, so it scores zero{instead}"
            )
        else:
            why = f"{part} is not defined in your file: it scores zero{instead}"
        return _zero_tests(part, config, why)
    try:
        if part == "control_torque":
            return _grade_controller(sandbox, open_sandbox, states, rng, config, own.get("replaced", []))
        cases = _part_cases(part, states)
        values = _call_part(sandbox, part, cases)
        tests = [_values_test(f"{part}: values", part, points[f"{part}: values"], values, cases, tol)]
        tests += _property_tests(part, sandbox, states, values, own, config, tests[0].passed)
        return tests
    except _Wrong as exc:
        return _zero_tests(part, config, f"{part}: {exc}")


def _replaced_parts(tests) -> list:
    """The model parts whose values test failed: the controller is graded again with rrarm's in their place."""
    failed = {t.part for t in tests if t.name == f"{t.part}: values" and not t.passed}
    return [part for part in PARTS if part in failed and part != "control_torque"]


@functools.cache
def _reference_source() -> str:
    """The source the child runs for rrarm's model in the students' convention (read once per process)."""
    return Path(__file__).with_name("reference.py").read_text(encoding="utf-8")


def _part_cases(part, states):
    if part in ("coriolis_matrix", "jacobian_dot"):
        return states
    return [_Case(c.arm, (c.args[0],)) for c in states]


def _shifted_values(sandbox, part, shifted, correct, symbol) -> tuple:
    """The part's values at shifted states, for a later part's property test, and whose they are (in words).

    The submission's own when its values test passed; rrarm's when it failed, so that a wrong B is not
    charged again in C's property (and a wrong p in J's, a wrong J in J''s).
    """
    if correct:
        return _call_part(sandbox, part, shifted), f"your {symbol}"
    return [correct_value(part, c.arm, c.args) for c in shifted], f"rrarm's {symbol} (yours failed its values test)"


def _shifted_cases(part, states) -> list:
    """The states a part is evaluated at for a later part's property: q -+ h q' (B, J), q -+ h e_i (p)."""
    h = _H
    if part == "tip_position":
        return [_Case(c.arm, (c.args[0] + s * h * e,)) for c in states for e in np.eye(2) for s in (1.0, -1.0)]
    return [_Case(c.arm, (c.args[0] + s * h * c.args[1],)) for c in states for s in (1.0, -1.0)]


def _stand_in(own, symbol, part, states) -> None:
    """rrarm's shifted values of ``part`` when the submission's could not be had (missing, forbidden, not graded)."""
    if f"{symbol}_shifted" not in own:
        own[f"{symbol}_shifted"] = [correct_value(part, c.arm, c.args) for c in _shifted_cases(part, states)]
        own[f"{symbol}_whose"] = f"rrarm's {symbol} (yours could not be graded)"


def _property_tests(part, sandbox, states, values, own, config, values_passed) -> list:
    """B SPD; B' - 2C skew (with the submission's B); J = dp/dq (its p); J' = dJ/dt (its J).

    Where the earlier part failed its values test, rrarm's stands in for it (:func:`_shifted_values`).
    """
    points, tol = config.points, config.property_tolerance
    h = _H
    if part == "mass_matrix":
        # B at q -+ h q', kept for the C property.
        own["B_shifted"], own["B_whose"] = _shifted_values(
            sandbox, part, _shifted_cases(part, states), values_passed, "B"
        )
        name = "mass_matrix: symmetric positive definite"
        for b, c in zip(values, states):
            if (
                np.max(np.abs(b - b.T)) > tol * max(1.0, np.max(np.abs(b)))
                or np.min(np.linalg.eigvalsh(0.5 * (b + b.T))) <= 0
            ):
                return [
                    GradeTest(
                        name,
                        part,
                        0.0,
                        points[name],
                        f"your B is not symmetric positive definite at {c.where()}: {_fmt(b)}",
                    )
                ]
        return [GradeTest(name, part, points[name], points[name], "symmetric positive definite at every state")]
    if part == "coriolis_matrix":
        name = "coriolis_matrix: B' - 2C skew-symmetric"
        _stand_in(own, "B", "mass_matrix", states)
        for k, (cm, c) in enumerate(zip(values, states)):
            b_dot = (own["B_shifted"][2 * k] - own["B_shifted"][2 * k + 1]) / (2 * h)
            n = b_dot - 2.0 * cm
            if np.max(np.abs(n + n.T)) > 1e3 * tol * max(
                1.0, np.max(np.abs(b_dot))
            ):  # a difference quotient's accuracy
                return [
                    GradeTest(
                        name,
                        part,
                        0.0,
                        points[name],
                        f"with {own['B_whose']}, B' - 2C is not skew-symmetric at {c.where()}: B' - 2C = {_fmt(n)}",
                    )
                ]
        return [
            GradeTest(
                name,
                part,
                points[name],
                points[name],
                f"B' - 2C (B' from {own['B_whose']}) is skew-symmetric at every state",
            )
        ]
    if part == "tip_position":
        own["p_shifted"], own["p_whose"] = _shifted_values(
            sandbox, part, _shifted_cases(part, states), values_passed, "p"
        )
        return []
    if part == "jacobian":
        name = "jacobian: J = dp/dq"
        own["J_shifted"], own["J_whose"] = _shifted_values(
            sandbox, part, _shifted_cases(part, states), values_passed, "J"
        )
        _stand_in(own, "p", "tip_position", states)
        for k, (jac, c) in enumerate(zip(values, states)):
            p = own["p_shifted"][4 * k : 4 * k + 4]
            fd = np.column_stack([(p[0] - p[1]) / (2 * h), (p[2] - p[3]) / (2 * h)])
            if _deviation(jac, fd) > 1e3 * tol:
                return [
                    GradeTest(
                        name,
                        part,
                        0.0,
                        points[name],
                        f"your J is not the derivative of {own['p_whose']} at "
                        f"{_Case(c.arm, c.args[:1]).where()}: J {_fmt(jac)}, dp/dq {_fmt(fd)}",  # J(q) has no rate
                    )
                ]
        return [
            GradeTest(name, part, points[name], points[name], f"J equals the finite differences of {own['p_whose']}")
        ]
    if part == "jacobian_dot":
        name = "jacobian_dot: J' = dJ/dt"
        _stand_in(own, "J", "jacobian", states)
        for k, (jd, c) in enumerate(zip(values, states)):
            fd = (own["J_shifted"][2 * k] - own["J_shifted"][2 * k + 1]) / (2 * h)
            if _deviation(jd, fd) > 1e3 * tol:
                return [
                    GradeTest(
                        name,
                        part,
                        0.0,
                        points[name],
                        f"your J' is not dJ/dt of {own['J_whose']} along q' at "
                        f"{c.where()}: J' {_fmt(jd)}, dJ/dt {_fmt(fd)}",
                    )
                ]
        return [
            GradeTest(
                name, part, points[name], points[name], f"J' equals the finite differences of {own['J_whose']} along q'"
            )
        ]
    return []


# ----------------------------------------------------------------------------------------------------------
# The controller
# ----------------------------------------------------------------------------------------------------------
def _spec(circle: Circle) -> dict:
    return {"center": list(circle.center), "radius": circle.radius, "omega": circle.signed_omega, "phase": circle.phase}


def _hidden_case(rng):
    """An arm, circle, gains and start drawn at grading time: tracking must not depend on the exercise's numbers."""
    while True:
        arm = random_arm(rng)
        inner, outer = arm.reach
        radius = rng.uniform(0.1, 0.25) * (outer - inner)
        distance = rng.uniform(inner + radius + 0.15 * (outer - inner), outer - radius - 0.15 * (outer - inner))
        if distance > 0:
            break
    angle = rng.uniform(-math.pi, math.pi)
    circle = Circle(
        center=(distance * math.cos(angle), distance * math.sin(angle)),
        radius=radius,
        omega=rng.uniform(0.5, 1.5),
        phase=rng.uniform(-math.pi, math.pi),
    )
    start = circle(0.0)[0] + rng.uniform(-0.3, 0.3, 2) * radius
    q0 = arm.inverse_kinematics(start)
    kp, kd = gains_from_natural_frequency(rng.uniform(3.0, 8.0), rng.uniform(0.7, 1.3))
    return arm, circle, q0, kp, kd


def _exercise_case(name):
    s = load_scenario(exercise_scenario_path(name))
    return s.arm, s.reference, np.asarray(s.q0), s.controller.kp, s.controller.kd


class _Proxy:
    """controller(t, q, qd) that asks the submission, one call per evaluation (over the sandbox's binary channel)."""

    def __init__(self, sandbox, arm, circle, kp, kd):
        self.channel = sandbox.closed_loop(params_of(arm), _spec(circle), kp, kd)

    def __call__(self, t, q, qd):
        try:
            return _as_array(self.channel(t, q, qd), "control_torque")
        except _Wrong as exc:
            raise _Wrong(f"{exc} at t = {t:.4g} s, q = {_fmt(q)}, q' = {_fmt(qd)}") from None


def _grade_controller(sandbox, open_sandbox, states, rng, config, replaced=()) -> list:
    """The controller's values at random states, then its closed loops.

    When its values are wrong and some model parts failed their own tests (``replaced``), it is graded
    again with rrarm's model in their place (:mod:`rrarm.grading.reference`), and credited by that
    grading, the closed loops included: a slip in B(q) costs B(q)'s points once, not the controller's.
    The message then says so and still reports the result with the student's own parts.
    """
    points, tol = config.points, config.tolerance
    cases = []
    for c in states:
        # The law at one state: a circle near the tip (reachable or not, the formula is the same) and random gains.
        circle = Circle(
            center=tuple(c.arm.tip_position(c.args[0]) + 0.1), radius=0.2, omega=float(rng.uniform(0.5, 2.0))
        )
        kp, kd = gains_from_natural_frequency(float(rng.uniform(3.0, 8.0)), float(rng.uniform(0.7, 1.3)))
        cases.append(
            _Case(c.arm, (float(rng.uniform(0.0, 5.0)), c.args[0], c.args[1], _spec(circle), list(kp), list(kd)))
        )
    name = "control_torque: values"
    # With the student's own failed parts in it, the law's terms (rrarm's) cannot explain the deviation: no pattern.
    try:
        own = _controller_values_test(sandbox, cases, points[name], tol, pattern=not replaced)
    except SandboxError as exc:
        if not replaced:  # the controller's own crash or hang: its values test, the closed loops still run
            own = GradeTest(name, "control_torque", 0.0, points[name], f"control_torque: {exc}")
        else:  # it crashed in a part already charged: graded with rrarm's parts, as for an exception
            own = GradeTest(name, "control_torque", 0.0, points[name], str(exc))
        sandbox.close()
        sandbox = None
    substituted = list(replaced) if not own.passed else []
    values = own
    if substituted:
        # A child that crashed is replaced by a fresh one (closed here: the caller's is the one that crashed).
        fresh = open_sandbox() if sandbox is None else None
        try:
            box = fresh or sandbox
            box.substitute(_reference_source(), substituted)
            ours = _controller_values_test(box, cases, points[name], tol)
        finally:
            if fresh is not None:
                fresh.close()
        values = dataclasses.replace(
            ours,
            output=f"{_with_ours(substituted)}: {ours.output.rstrip('.')}. With your own "
            f"{', '.join(SYMBOLS[p] for p in substituted)}: {own.output}",
        )
    tests = [values]
    for case_name in config.cases:  # each case in a fresh child: its own CPU budget, and a crash costs that case alone
        case = _hidden_case(rng) if case_name == "hidden" else _exercise_case(case_name)
        test = f"control_torque: closed loop, {case_name}"
        try:
            with open_sandbox() as fresh:
                if substituted:
                    fresh.substitute(_reference_source(), substituted)
                graded = _closed_loop_test(fresh, case_name, case, config)
            if substituted:
                graded = dataclasses.replace(graded, output=f"{_with_ours(substituted)}: {graded.output}")
            tests.append(graded)
        except SandboxError as exc:
            tests.append(GradeTest(test, "control_torque", 0.0, config.points[test], str(exc)))
    return tests


def _with_ours(parts) -> str:
    symbols = ", ".join(SYMBOLS[p] for p in parts)
    lost = "they lost their points" if len(parts) > 1 else "it lost its points"
    return f"graded with rrarm's {symbols} in place of yours ({lost} above)"


def _controller_values_test(sandbox, cases, points, tolerance, *, pattern=True) -> GradeTest:
    """The values test of control_torque at ``cases`` (one reference per call: each state has its own circle)."""
    name = "control_torque: values"
    answers = []
    for case in cases:
        t, q, qd, spec, kp, kd = case.args
        answers += sandbox.call(
            "control_torque", [[t, q.tolist(), qd.tolist(), params_of(case.arm), kp, kd]], reference=spec
        )
    try:
        values = _arrays(answers, cases, "control_torque")
    except _Wrong as exc:
        return GradeTest(name, "control_torque", 0.0, points, f"control_torque: {exc}")
    return _values_test(name, "control_torque", points, values, cases, tolerance, pattern=pattern)


def _closed_loop_test(sandbox, name, case, config) -> GradeTest:
    test = f"control_torque: closed loop, {name}"
    points = config.points[test]
    arm, circle, q0, kp, kd = case
    # The exercise's case names its own arm (the values test's states are on random arms); the hidden one does not.
    where = (
        "an arm, circle and gains you have not seen"
        if name == "hidden"
        else f"the exercise's {name} case (arm l1 = {arm.l1:.3g}, l2 = {arm.l2:.3g}, m1 = {arm.m1:.3g}, "
        f"m2 = {arm.m2:.3g}, g = {arm.g:.3g})"
    )
    rtol, atol = _closed_loop_tolerances(config.closed_loop_accuracy)
    try:
        # 50 Hz samples: the verdict's deviation is checked on them, and each is one more call of the submission.
        result = simulate(
            arm,
            _Proxy(sandbox, arm, circle, kp, kd),
            q0,
            [0.0, 0.0],
            10.0,
            reference=circle,
            output_rate=50.0,
            rtol=rtol,
            atol=atol,
        )
    except _Wrong as exc:
        return GradeTest(test, "control_torque", 0.0, points, f"on {where} your controller failed: {exc}")
    verdict = verify(result, kp, kd)
    deviation = verdict.design.max_deviation_from_closed_form_m
    if result.success and deviation <= config.closed_loop_accuracy:
        return GradeTest(
            test,
            "control_torque",
            points,
            points,
            f"on {where} the tip error follows e'' + K_D e' + K_P e = 0 to {deviation:.1e} m "
            f"(settled below 1 mm at {verdict.loop.settling_time_s:.3f} s)",
        )
    why = result.message if not result.success else f"the error departs from the designed dynamics by {deviation:.3g} m"
    return GradeTest(
        test,
        "control_torque",
        0.0,
        points,
        f"on {where}: {why}; final |e| {verdict.loop.final_error_m:.3g} m (the controller's values test "
        "names the mistake)",
    )
