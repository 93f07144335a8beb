"""The command line's outcomes: which exception ends a command with which exit status.

0 every case PASS; 1 a case ran but FAILed its verdict, or writing failed; 2 bad input (arguments or scenario),
with nothing written; 3 an internal error (a bug in rrarm). A handler raises; :func:`rrarm.cli.main` maps each
exception to its status in one place (:data:`EXIT_STATUSES`).
"""

from __future__ import annotations

from ..config.scenario import ScenarioError
from ..studies.cluster import ClusterError

__all__ = [
    "EXIT_PASS",
    "EXIT_FAIL",
    "EXIT_BAD_INPUT",
    "EXIT_INTERNAL_ERROR",
    "BadInput",
    "WriteFailed",
    "EXIT_STATUSES",
]

EXIT_PASS, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_INTERNAL_ERROR = 0, 1, 2, 3


class BadInput(Exception):
    """Input a command cannot use: exit status 2, the message in one line, nothing written."""


class WriteFailed(Exception):
    """A result that could not be written: exit status 1; earlier results there are untouched."""


#: Which exception ends a command with which exit status, and the only place that prints it.
EXIT_STATUSES = (
    (BadInput, EXIT_BAD_INPUT),
    (ScenarioError, EXIT_BAD_INPUT),
    (ClusterError, EXIT_BAD_INPUT),
    (WriteFailed, EXIT_FAIL),
)
