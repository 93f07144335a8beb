"""A teacher's grading file: points, tolerances, which closed-loop cases run, and the sandbox's limits.

Every key is optional; the defaults are the dataclasses' below. ``rrarm grade --template DIR``
writes this file with every key and its default::

    seed = 12345            # omit for a new seed at every grading (it is reported, never sent to the code)
    arms = 4                # random physical arms the model parts are checked on
    states = 8              # random states per arm
    tolerance = 1e-6        # largest |yours - expected| / max(1, |expected|) that passes
    property_tolerance = 1e-5
    closed_loop_accuracy = 1e-6   # m: largest deviation from e'' + K_D e' + K_P e = 0
    cases = ["horizontal", "vertical", "hidden"]
    parts = ["mass_matrix", ..., "control_torque"]   # the functions graded (default: all seven)

    [points]                # per test; a test not listed keeps its default
    "mass_matrix: values" = 6
    ...

    [limits]
    cpu_seconds = 20
    wall_seconds = 20
    memory_mb = 1024
    output_kb = 256
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path

from ..kinds.keys import Key
from ..config.schema import schema_document
from ..config.toml import Table, keys_schema, read_toml
from .catalogue import PARTS
from .imports import DEFAULT_FORBIDDEN
from .sandbox import Limits
from ..config.scenario import ScenarioError

__all__ = [
    "grading_schema",
    "GradingConfig",
    "DEFAULT_POINTS",
    "CASES",
    "load_grading_config",
    "GRADING_KEYS",
    "POINTS_KEYS",
    "LIMITS_KEYS",
    "VISIBILITIES",
    "DEFAULT_VISIBILITY",
    "VISIBILITY_KEYS",
]

#: The closed-loop cases: the exercise's two and one on an arm, circle and gains drawn at grading time.
CASES = ("horizontal", "vertical", "hidden")

#: Points per test, in report order.
DEFAULT_POINTS = {
    "mass_matrix: values": 6,
    "mass_matrix: symmetric positive definite": 2,
    "coriolis_matrix: values": 6,
    "coriolis_matrix: B' - 2C skew-symmetric": 2,
    "gravity_torque: values": 5,
    "tip_position: values": 3,
    "jacobian: values": 3,
    "jacobian: J = dp/dq": 2,
    "jacobian_dot: values": 3,
    "jacobian_dot: J' = dJ/dt": 2,
    "control_torque: values": 6,
    "control_torque: closed loop, horizontal": 6,
    "control_torque: closed loop, vertical": 6,
    "control_torque: closed loop, hidden": 6,
}


#: Gradescope's visibilities of a test: shown at once, after the due date, once the grades are published, never.
VISIBILITIES = ("visible", "after_due_date", "after_published", "hidden")
#: Each test's default visibility: the hidden case's arm and result only once the grades are published.
DEFAULT_VISIBILITY = {
    name: "after_published" if name.endswith("closed loop, hidden") else "visible" for name in DEFAULT_POINTS
}


@dataclass(frozen=True)
class GradingConfig:
    """How a submission is graded; see the module docstring for the file."""

    seed: int | None = None
    arms: int = 4
    states: int = 8
    tolerance: float = 1e-6
    property_tolerance: float = 1e-5
    closed_loop_accuracy: float = 1e-6
    cases: tuple = CASES
    parts: tuple = PARTS
    points: dict = field(default_factory=lambda: dict(DEFAULT_POINTS))
    limits: Limits = Limits()
    visibility: dict = field(default_factory=lambda: dict(DEFAULT_VISIBILITY))
    show_seed: bool = False
    forbidden_imports: tuple = DEFAULT_FORBIDDEN
    deadline: str | None = None
    late_penalty_per_day: float = 0.1

    def __post_init__(self):
        for name, top in (("arms", 20), ("states", 50)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= top:
                raise ValueError(f"{name} must be a whole number from 1 to {top}, got {value!r}")
        for name in ("tolerance", "property_tolerance", "closed_loop_accuracy"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not (math.isfinite(value) and value > 0)
            ):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        unknown = [c for c in self.cases if c not in CASES]
        if unknown or len(set(self.cases)) != len(self.cases):
            raise ValueError(f"cases must be distinct names from {', '.join(CASES)}, got {list(self.cases)}")
        unknown = [p for p in self.parts if p not in PARTS]
        if unknown or len(set(self.parts)) != len(self.parts) or not self.parts:
            raise ValueError(f"parts must be distinct names from {', '.join(PARTS)}, got {list(self.parts)}")
        wrong = {k: v for k, v in self.visibility.items() if k not in DEFAULT_POINTS or v not in VISIBILITIES}
        if wrong:
            name, value = next(iter(wrong.items()))
            raise ValueError(
                f"visibility {name!r} = {value!r}: tests are {', '.join(DEFAULT_POINTS)}; "
                f"visibilities {', '.join(VISIBILITIES)}"
            )
        if self.seed is not None and (isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0):
            raise ValueError(f"seed must be a whole number >= 0, got {self.seed!r}")
        if self.deadline is not None:
            from .lateness import parse_deadline

            parse_deadline(self.deadline)  # refused here, naming the key, not when the class is written
        rate = self.late_penalty_per_day
        if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not 0.0 <= rate <= 1.0:
            raise ValueError(f"late_penalty_per_day must be a fraction from 0 to 1, got {rate!r}")


_G = {f.name: f.default for f in fields(GradingConfig)}
#: The grading file's keys, declared once (the reader, the template and ``rrarm schema grading`` use them).
GRADING_KEYS = (
    Key(
        "seed",
        "integer",
        "seed of the random arms and states (omit for a new seed at every grading)",
        what="a whole number >= 0",
    ),
    Key(
        "arms",
        "integer",
        "random physical arms the model parts are checked on, 1 to 20",
        default=_G["arms"],
        what="a whole number from 1 to 20",
    ),
    Key(
        "states", "integer", "random states per arm, 1 to 50", default=_G["states"], what="a whole number from 1 to 50"
    ),
    Key(
        "tolerance",
        "number",
        "largest |yours - expected| / max(1, |expected|) that passes",
        default=_G["tolerance"],
        what="a number > 0",
    ),
    Key(
        "property_tolerance",
        "number",
        "tolerance of the property tests (B symmetric, B' - 2C skew, J = dp/dq)",
        default=_G["property_tolerance"],
        what="a number > 0",
    ),
    Key(
        "closed_loop_accuracy",
        "number",
        "largest deviation from e'' + K_D e' + K_P e = 0 in the closed loops",
        "m",
        default=_G["closed_loop_accuracy"],
        what="m, > 0",
    ),
    Key("cases", "strings", "the closed-loop cases run", default=_G["cases"], choices=CASES, what="closed-loop cases"),
    Key("parts", "strings", "the functions graded", default=_G["parts"], choices=PARTS, what="functions graded"),
    Key(
        "forbidden_imports",
        "names",
        "packages a submission may not import (a part using one scores zero, named)",
        default=_G["forbidden_imports"],
        what="top-level package names",
    ),
    Key(
        "show_seed",
        "boolean",
        "show the seed to students (Gradescope's output, the feedback)",
        default=_G["show_seed"],
        what="true or false",
    ),
    Key(
        "deadline",
        "string",
        "hand-in deadline, ISO 8601 with its zone (2026-12-01T23:59:00+01:00): a class's gradebook adds each "
        "submission's lateness (its last commit, else its file's time) and its score after the penalty",
        what="a time such as 2026-12-01T23:59:00+01:00",
    ),
    Key(
        "late_penalty_per_day",
        "number",
        "fraction of the score lost per day begun after the deadline (down to zero)",
        default=_G["late_penalty_per_day"],
        what="a fraction from 0 to 1",
    ),
    Key("points", "table", "points per test; a test not listed keeps its default"),
    Key("limits", "table", "what one child process may use"),
    Key("visibility", "table", "Gradescope visibility per test; a test not listed keeps its default"),
)
#: [visibility]: one key per test.
VISIBILITY_KEYS = tuple(
    Key(
        name,
        "string",
        f"who sees the test {name!r}, and when",
        default=value,
        choices=VISIBILITIES,
        what="a visibility",
    )
    for name, value in DEFAULT_VISIBILITY.items()
)
#: [points]: one key per test.
POINTS_KEYS = tuple(
    Key(name, "number", f"points of the test {name!r}", default=value, what="points, >= 0")
    for name, value in DEFAULT_POINTS.items()
)
#: [limits]: the sandbox's limits.
LIMITS_KEYS = (
    Key("cpu_seconds", "number", "CPU time per child", "s", default=Limits().cpu_seconds, what="s, > 0"),
    Key("wall_seconds", "number", "longest wait for one reply", "s", default=Limits().wall_seconds, what="s, > 0"),
    Key(
        "memory_mb", "integer", "address space per child (at least 256)", "MiB", default=Limits().memory_mb, what="MiB"
    ),
    Key("output_kb", "integer", "largest stdout + stderr file", "KiB", default=Limits().output_kb, what="KiB"),
    Key(
        "submission_seconds",
        "number",
        "wall time of one submission's whole grading (every part and closed loop)",
        "s",
        default=Limits().submission_seconds,
        what="s, > 0",
    ),
    Key(
        "processes",
        "integer",
        "processes a submission may start (0: fork refused)",
        default=Limits().processes,
        what="a whole number >= 0",
    ),
    Key("disk_mb", "number", "most a submission's folder may hold", "MiB", default=Limits().disk_mb, what="MiB, > 0"),
)


def load_grading_config(path) -> GradingConfig:
    """Read a grading TOML file through :data:`GRADING_KEYS`.

    Raises
    ------
    ScenarioError
        One line naming the file and the key.
    """
    path = Path(path)
    data = read_toml(path, ScenarioError, what="a grading .toml file")
    table = Table(data, "", str(path), ScenarioError)
    table.allowed = tuple(k.name for k in GRADING_KEYS)
    options = table.read_keys(GRADING_KEYS)
    points = dict(DEFAULT_POINTS)
    if table.has("points"):
        sub = table.sub("points")
        sub.allowed = tuple(DEFAULT_POINTS)
        for name, value in sub.read_keys(POINTS_KEYS).items():
            if value < 0:
                sub.fail(repr(name), f"must be a number >= 0, got {value!r}")
            points[name] = value
        unknown = sorted(set(sub.data) - sub.used)
        if unknown:
            sub.fail(repr(unknown[0]), f"unknown test; tests: {', '.join(DEFAULT_POINTS)}")
    limits = Limits()
    if table.has("limits"):
        sub = table.sub("limits")
        sub.allowed = tuple(k.name for k in LIMITS_KEYS)
        params = sub.read_keys(LIMITS_KEYS)
        sub.finish()
        try:
            limits = Limits(**params)
        except ValueError as exc:
            raise ScenarioError(f"{path}: [limits]: {exc}") from None
    visibility = dict(DEFAULT_VISIBILITY)
    if table.has("visibility"):
        sub = table.sub("visibility")
        sub.allowed = tuple(DEFAULT_VISIBILITY)
        visibility.update(sub.read_keys(VISIBILITY_KEYS))
        unknown = sorted(set(sub.data) - sub.used)
        if unknown:
            sub.fail(repr(unknown[0]), f"unknown test; tests: {', '.join(DEFAULT_POINTS)}")
    table.finish()
    try:
        return GradingConfig(points=points, limits=limits, visibility=visibility, **options)
    except ValueError as exc:
        raise ScenarioError(f"{path}: {exc}") from None


def grading_schema() -> dict:
    """The grading file's schema."""
    points = keys_schema(POINTS_KEYS, doc="points per test")
    limits = keys_schema(LIMITS_KEYS, doc="what one child process may use")
    visibility = keys_schema(VISIBILITY_KEYS, doc="Gradescope visibility per test")
    body = keys_schema(
        tuple(k for k in GRADING_KEYS if k.type != "table"),
        subtables={"points": points, "limits": limits, "visibility": visibility},
    )
    return schema_document("rrarm grading", {"description": "A teacher's grading file for `rrarm grade`.", **body})
