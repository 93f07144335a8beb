"""When a submission was handed in, against the grading file's deadline: its lateness and the score after it.

A student's folder that is a git checkout (a GitHub Classroom repository, cloned) was handed in at its last
commit; anything else at its file's modification time, which the gradebook says it used. A submission after the
deadline loses ``late_penalty_per_day`` of its score per day begun, down to zero.
"""

from __future__ import annotations

import math
import subprocess
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

__all__ = ["HandIn", "hand_in", "parse_deadline", "late_score", "logins"]


@dataclass(frozen=True)
class HandIn:
    """When a submission was handed in, and what says so.

    Attributes
    ----------
    time : datetime
        UTC.
    source : str
        "last commit" or "file time".
    """

    time: datetime
    source: str


def parse_deadline(text: str) -> datetime:
    """An ISO 8601 time with its zone (``2026-12-01T23:59:00+01:00``, ``...Z``), as UTC.

    Raises
    ------
    ValueError
        Not such a time, or no zone (a deadline without one means different instants on different machines).
    """
    try:
        value = datetime.fromisoformat(str(text).replace("Z", "+00:00"))
    except ValueError:
        raise ValueError(f"deadline must be an ISO 8601 time such as 2026-12-01T23:59:00+01:00, got {text!r}") from None
    if value.tzinfo is None:
        raise ValueError(f"deadline {text!r} has no time zone: write it as 2026-12-01T23:59:00+01:00 (or Z for UTC)")
    return value.astimezone(timezone.utc)


def hand_in(path) -> HandIn | None:
    """When ``path`` (a student's folder or file) was handed in: its last commit, else its modification time.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    HandIn or None
        None for a path that does not exist.
    """
    path = Path(path)
    if not path.exists():
        return None
    folder = path if path.is_dir() else path.parent
    try:
        done = subprocess.run(
            ["git", "-C", str(folder), "log", "-1", "--format=%cI", "--", str(path)],
            capture_output=True,
            text=True,
            timeout=10,
        )
        if done.returncode == 0 and done.stdout.strip():
            return HandIn(datetime.fromisoformat(done.stdout.strip()).astimezone(timezone.utc), "last commit")
    except (OSError, subprocess.SubprocessError, ValueError):
        pass
    return HandIn(datetime.fromtimestamp(path.stat().st_mtime, timezone.utc), "file time")


def late_score(score: float, handed_in: datetime, deadline: datetime, per_day: float) -> tuple[int, float]:
    """Days late (each begun day counts) and the score after the penalty.

    Parameters
    ----------
    score : float
    handed_in, deadline : datetime
    per_day : float
        Fraction of the score lost per day late, in [0, 1].

    Returns
    -------
    days : int
    final : float
    """
    late = (handed_in - deadline).total_seconds()
    days = math.ceil(late / 86400.0) if late > 0 else 0
    return days, score * max(0.0, 1.0 - per_day * days)


def logins(names) -> list[str]:
    """Each submission's login: its name less the prefix every name shares up to a '-' (GitHub Classroom names
    the repositories ``ASSIGNMENT-LOGIN``); the names themselves where they share none.

    Parameters
    ----------
    names : sequence of str

    Returns
    -------
    list of str
    """
    names = list(names)
    if len(names) < 2:
        return names
    prefix = names[0]
    for name in names[1:]:
        while not name.startswith(prefix):
            prefix = prefix[:-1]
    cut = prefix.rfind("-") + 1
    return [name[cut:] or name for name in names]
