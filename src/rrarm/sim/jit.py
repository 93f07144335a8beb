"""Numba's ``njit`` and its thread count when Numba loads, plain Python stand-ins when not.

Numba is in the default install: it buys speed, not results. Where it cannot
be imported (a platform without its wheels, a broken install) the decorated
functions run as written, correct and about 2,000 times slower, which
``tests/test_batch.py`` checks; :data:`NUMBA_PROBLEM` says why, and the
commands that run the batch say so in one line with their estimated time.
"""

from __future__ import annotations

__all__ = ["njit", "num_threads", "NUMBA_AVAILABLE", "NUMBA_PROBLEM", "COMPILING"]

#: Why Numba could not be loaded ("" when it was).
NUMBA_PROBLEM = ""

try:
    from numba import config as _numba_config
    from numba import get_num_threads as num_threads
    from numba import njit

    NUMBA_AVAILABLE = True
    #: Whether njit compiles: Numba loaded and not switched off (NUMBA_DISABLE_JIT=1 runs the code as Python).
    COMPILING = not _numba_config.DISABLE_JIT
except ImportError as exc:  # pragma: no cover - exercised only without numba
    NUMBA_AVAILABLE = False
    COMPILING = False
    NUMBA_PROBLEM = f"{type(exc).__name__}: {exc}"

    def num_threads() -> int:
        """One: plain Python gains nothing from threads."""
        return 1

    def njit(*args, **kwargs):
        """Return the function unchanged (the decorator with or without options)."""
        if args and callable(args[0]):
            return args[0]
        return lambda function: function
