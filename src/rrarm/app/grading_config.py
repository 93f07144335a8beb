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
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .grading_catalogue import PARTS
from .grading_sandbox import Limits
from .scenario import ScenarioError

__all__ = ["GradingConfig", "DEFAULT_POINTS", "CASES", "load_grading_config"]

#: The closed-loop cases: the exercise's two and one on an arm, circle and gains drawn at grading time.
CASES = ("horizontal", "vertical", "hidden")

#: Points per test, in report order.
DEFAULT_POINTS = {
    "mass_matrix: values": 6, "mass_matrix: symmetric positive definite": 2,
    "coriolis_matrix: values": 6, "coriolis_matrix: B' - 2C skew-symmetric": 2,
    "gravity_torque: values": 5,
    "tip_position: values": 3,
    "jacobian: values": 3, "jacobian: J = dp/dq": 2,
    "jacobian_dot: values": 3, "jacobian_dot: J' = dJ/dt": 2,
    "control_torque: values": 6,
    "control_torque: closed loop, horizontal": 6, "control_torque: closed loop, vertical": 6,
    "control_torque: closed loop, hidden": 6,
}  # fmt: skip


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

    def __post_init__(self):
        for name, top in (("arms", 20), ("states", 50)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= top:
                raise ValueError(f"{name} must be a whole number from 1 to {top}, got {value!r}")
        for name in ("tolerance", "property_tolerance", "closed_loop_accuracy"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        unknown = [c for c in self.cases if c not in CASES]
        if unknown or len(set(self.cases)) != len(self.cases):
            raise ValueError(f"cases must be distinct names from {', '.join(CASES)}, got {list(self.cases)}")
        unknown = [p for p in self.parts if p not in PARTS]
        if unknown or len(set(self.parts)) != len(self.parts) or not self.parts:
            raise ValueError(f"parts must be distinct names from {', '.join(PARTS)}, got {list(self.parts)}")
        if self.seed is not None and (isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0):
            raise ValueError(f"seed must be a whole number >= 0, got {self.seed!r}")


def load_grading_config(path) -> GradingConfig:
    """Read a grading TOML file.

    Raises
    ------
    ScenarioError
        One line naming the file and the key.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot be read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    allowed = {"seed", "arms", "states", "tolerance", "property_tolerance", "closed_loop_accuracy", "cases", "parts",
               "points", "limits"}  # fmt: skip
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ScenarioError(f"{path}: {unknown[0]}: unknown key; allowed keys: {', '.join(sorted(allowed))}")
    options = {k: v for k, v in data.items() if k not in ("points", "limits", "cases", "parts")}
    for key in ("cases", "parts"):
        if key in data:
            options[key] = tuple(data[key]) if isinstance(data[key], list) else data[key]
    points = dict(DEFAULT_POINTS)
    for name, value in data.get("points", {}).items():
        if name not in DEFAULT_POINTS:
            raise ScenarioError(f"{path}: [points].{name!r}: unknown test; tests: {', '.join(DEFAULT_POINTS)}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0:
            raise ScenarioError(f"{path}: [points].{name!r}: must be a number >= 0, got {value!r}")
        points[name] = value
    try:
        limits = Limits(**data.get("limits", {}))
        return GradingConfig(points=points, limits=limits, **options)
    except TypeError as exc:
        raise ScenarioError(f"{path}: [limits]: {exc}".replace("__init__() got an ", "")) from None
    except ValueError as exc:
        raise ScenarioError(f"{path}: {exc}") from None
