"""How far a run has got, for a progress bar: the integrators report the simulated time they reached.

The integrators call a :class:`SimulatedTime` after every step; it passes the time on to the caller's
``progress(t, duration)`` at most a few times a second of wall time, so that a bar costs nothing a run would
notice (a step of DOP853 on the exercise takes microseconds).
"""

from __future__ import annotations

import time

__all__ = ["SimulatedTime", "REPORT_INTERVAL_S"]

#: Wall time between two reports [s].
REPORT_INTERVAL_S = 0.2


class SimulatedTime:
    """``progress(t, duration)`` as a run advances, at most every :data:`REPORT_INTERVAL_S` of wall time.

    Parameters
    ----------
    progress : callable
        ``progress(t, duration)``: ``t`` the simulated time reached [s].
    duration : float
        The run's length [s].
    """

    def __init__(self, progress, duration: float):
        self.progress, self.duration = progress, float(duration)
        self._next = time.monotonic() + REPORT_INTERVAL_S

    def __call__(self, t: float) -> None:
        """Report ``t`` [s] if the last report is long enough ago."""
        now = time.monotonic()
        if now >= self._next:
            self._next = now + REPORT_INTERVAL_S
            self.progress(min(float(t), self.duration), self.duration)

    def finish(self) -> None:
        """Report the run's end (whether it reached its duration or stopped: the bar is done either way)."""
        self.progress(self.duration, self.duration)
