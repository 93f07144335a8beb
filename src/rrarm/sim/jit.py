"""Numba's ``njit`` and its thread count when Numba is installed, plain Python stand-ins when not.

Numba is optional (``pip install 'rrarm[fast]'``): it buys speed, not
results. Without it the decorated functions run as written, correct and much
slower, which ``tests/test_batch.py`` checks.
"""

from __future__ import annotations

__all__ = ["njit", "num_threads", "NUMBA_AVAILABLE"]

try:
    from numba import get_num_threads as num_threads
    from numba import njit

    NUMBA_AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only without numba
    NUMBA_AVAILABLE = False

    def num_threads() -> int:
        """One: plain Python gains nothing from threads."""
        return 1

    def njit(*args, **kwargs):
        """Return the function unchanged (the decorator with or without options)."""
        if args and callable(args[0]):
            return args[0]
        return lambda function: function
