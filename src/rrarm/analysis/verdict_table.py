"""Many runs' verdicts as a table: one row of columns per run, and how many runs each check passed.

A sweep judges each of its runs with :func:`rrarm.verify` (through the kinds' :func:`rrarm.kinds.verdicts.judge`),
as ``rrarm run`` judges its point; this module turns each :class:`Verdict` into what its table
and its summary keep of it, so a sweep writes the same columns with the same names as a run's
``metrics.json``:

- :func:`verdict_row`: ``verdict`` (PASS or FAIL), ``failed_checks`` (space-separated) and ``check_<name>``, the
  figure each check measured (NaN where it was not evaluated), for ``runs.csv``;
- :func:`check_outcomes` and :class:`CheckTally`: per check, its unit and how many runs it passed, failed or
  could not judge, with each reason it gave for the last, for ``summary.json``.

Only these small records travel back from a worker process or a Dask task, never the runs themselves.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from .verdict import Verdict

__all__ = ["verdict_row", "check_outcomes", "CheckTally", "CHECK_STATUSES", "verdict_columns", "reason_kind"]

#: A check's statuses, in the order the summary counts them.
CHECK_STATUSES = ("PASS", "FAIL", "not evaluated")


def verdict_row(verdict: Verdict) -> dict:
    """One run's verdict as table columns.

    Parameters
    ----------
    verdict : Verdict

    Returns
    -------
    dict
        ``verdict`` (str), ``failed_checks`` (str, space-separated names) and ``check_<name>`` (float, in the
        check's unit; NaN where it was not evaluated) for each of the verdict's checks, in its order.
    """
    row = {"verdict": verdict.label, "failed_checks": " ".join(verdict.failed_checks)}
    for check in verdict.checks:
        measured = check.measured if check.passed is not None and check.measured is not None else math.nan
        row[f"check_{check.name}"] = float(measured)
    return row


def check_outcomes(verdict: Verdict) -> dict:
    """Each check's (status, unit, reason) on one run, by name: what a :class:`CheckTally` counts."""
    return {check.name: (check.status, check.unit, check.reason) for check in verdict.checks}


@dataclass
class CheckTally:
    """How many runs each check passed, failed or did not evaluate, and why not.

    Attributes
    ----------
    runs : int
        Runs counted.
    verdicts : dict of str to int
        Runs per verdict label.
    counts : dict of str to dict
        Per check, in the order first met: ``{"unit": str, "PASS": n, "FAIL": n, "not evaluated": n,
        "not_evaluated_because": {reason: n}}``, each reason as :func:`reason_kind` groups it.
    """

    runs: int = 0
    verdicts: dict = field(default_factory=dict)
    counts: dict = field(default_factory=dict)

    def add(self, label: str, outcomes: dict) -> None:
        """Count one run: its verdict ``label`` and its :func:`check_outcomes`."""
        self.runs += 1
        self.verdicts[label] = self.verdicts.get(label, 0) + 1
        for name, (status, unit, reason) in outcomes.items():
            count = self.counts.setdefault(name, self._empty(unit))
            count[status] += 1
            if status == "not evaluated":
                because, reason = count["not_evaluated_because"], reason_kind(reason)
                because[reason] = because.get(reason, 0) + 1

    def merge(self, other: "CheckTally") -> "CheckTally":
        """This tally with ``other``'s runs counted in (for a sweep's chunks)."""
        self.runs += other.runs
        for label, n in other.verdicts.items():
            self.verdicts[label] = self.verdicts.get(label, 0) + n
        for name, theirs in other.counts.items():
            mine = self.counts.setdefault(name, self._empty(theirs["unit"]))
            for status in CHECK_STATUSES:
                mine[status] += theirs[status]
            for reason, n in theirs["not_evaluated_because"].items():
                mine["not_evaluated_because"][reason] = mine["not_evaluated_because"].get(reason, 0) + n
        return self

    @property
    def units(self) -> dict:
        """Each check's unit, by name (the ``check_<name>`` columns' units)."""
        return {name: count["unit"] for name, count in self.counts.items()}

    def summary(self) -> dict:
        """JSON-ready: ``verdicts`` and ``checks`` (each check's counts; a check a run did not have is "absent")."""
        checks = {}
        for name, count in self.counts.items():
            absent = self.runs - sum(count[s] for s in CHECK_STATUSES)
            checks[name] = {**count, **({"absent": absent} if absent else {})}
        return {"verdicts": dict(sorted(self.verdicts.items())), "checks": checks}

    @staticmethod
    def _empty(unit: str) -> dict:
        return {"unit": unit, **{s: 0 for s in CHECK_STATUSES}, "not_evaluated_because": {}}


_NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[+-]?\d+)?(?![\w.])")


def reason_kind(reason: str) -> str:
    """A not-evaluated reason with its run's own figures as "#", so that runs stopped at different times count as
    one reason ("stopped at t = # s (singularity)").

    Examples
    --------
    >>> reason_kind("stopped at t = 1.164 s (singularity)")
    'stopped at t = # s (singularity)'
    >>> reason_kind("the tip touched wall 1 at t = 0.25 s: the law's theory is free motion's")
    "the tip touched wall # at t = # s: the law's theory is free motion's"
    """
    return _NUMBER.sub("#", reason)


def verdict_columns(rows: list[dict]) -> dict[str, np.ndarray]:
    """The table columns of many runs' :func:`verdict_row`\\ s: ``verdict``, ``failed_checks``, then every
    ``check_<name>`` any run has, in the order first met (NaN for a run without it).

    Parameters
    ----------
    rows : list of dict

    Returns
    -------
    dict of str to ndarray, shape (N,)
    """
    names = list(dict.fromkeys(name for row in rows for name in row))
    out = {}
    for name in names:
        if name in ("verdict", "failed_checks"):
            out[name] = np.asarray([row[name] for row in rows], dtype=object)
        else:
            out[name] = np.asarray([row.get(name, math.nan) for row in rows], dtype=float)
    return out
