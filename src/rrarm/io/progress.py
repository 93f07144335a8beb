"""Progress on a terminal through tqdm: one bar for every case, and a closing line when all are done.

tqdm draws the bars (redrawn in place, with the rate and the time left) where standard error is a
terminal, and stays quiet in logs and pipes; the closing line is written either way.
"""

from __future__ import annotations

import os
import sys

__all__ = ["ProgressBoard", "SIMULATED_TIME"]

#: The size [characters, lines] taken for a terminal that reports 0 columns or 0 lines.
UNSIZED_TERMINAL = (80, 24)
#: A bar of simulated seconds: how far the run is, and the time left at the rate so far.
SIMULATED_TIME = "{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s simulated [{elapsed}<{remaining}]"


class ProgressBoard:
    """A progress bar per case (animation frames, a sweep's runs, a design's starts), by name.

    Parameters
    ----------
    names : sequence of str
        The cases, in display order (one bar each, in that order).
    stream : file, optional
        Where to write (standard error by default); the bars only where it is a terminal.
    doing, done : str
        What the bars say they are doing, and the line written once every case is done.
    unit : str
        What a step is ("frame", "run", "start", "s" of simulated time).
    first_line : int
        The terminal line of the first bar (another board's bars above it keep theirs).
    bar_format : str, optional
        tqdm's ``bar_format`` (:data:`SIMULATED_TIME` for seconds of simulated time); default tqdm's own.

    ``done`` None writes no closing line (a stage whose end the next stage's output shows).
    """

    def __init__(
        self,
        names,
        stream=None,
        *,
        doing="rendering",
        done="animations rendered",
        unit="frame",
        first_line=0,
        bar_format=None,
    ):
        self.doing, self.done, self.unit, self.first_line = doing, done, unit, first_line
        self.bar_format = bar_format
        self.stream = stream or sys.stderr
        self.names = list(names)
        self.state = {name: (0, 0) for name in self.names}
        self._bars: dict = {}
        self._closed = False

    def _bar(self, name: str, total: int):
        from tqdm import tqdm

        bar = self._bars.get(name)
        if bar is None:
            fixed = _unsized_terminal_size(self.stream)
            # disable=None: no bar when the stream is not a terminal (a log, a pipe, CI).
            bar = tqdm(
                total=total,
                desc=f"{self.doing} {name}",
                unit=self.unit,
                file=self.stream,
                position=self.first_line + self.names.index(name),
                leave=True,
                disable=None,
                dynamic_ncols=fixed is None,
                ncols=None if fixed is None else fixed[0],
                nrows=None if fixed is None else fixed[1],
                bar_format=self.bar_format,
            )
            self._bars[name] = bar
        elif total and bar.total != total:
            bar.total = total
        return bar

    def update(self, name: str, done: int, total: int):
        """Record ``done`` of ``total`` steps for case ``name`` and redraw its bar."""
        self.state[name] = (done, total)
        bar = self._bar(name, total)
        bar.update(done - bar.n)
        if not self._closed and all(d == t and t for d, t in self.state.values()):
            self._closed = True
            for bar in self._bars.values():
                bar.close()
            if self.done is not None:
                self.stream.write(f"  {self.done}\n")
                self.stream.flush()


def _unsized_terminal_size(stream) -> tuple[int, int] | None:
    """The size (columns, lines) to draw on where ``stream`` is a terminal that reports 0 columns or 0 lines, its
    own where it reports them and :data:`UNSIZED_TERMINAL`'s where not; None for any other stream (tqdm asks it).

    A pseudo-terminal nobody sized (``script`` run without one, some containers' consoles) says 0, and tqdm then
    draws no bar at all: 0 columns leave no room for one, and 0 lines put every bar below the screen's last.
    """
    try:
        if not stream.isatty():
            return None
        size = os.get_terminal_size(stream.fileno())
    except (AttributeError, OSError, ValueError):  # no file descriptor (a StringIO), or a closed one
        return None
    if size.columns > 0 and size.lines > 0:
        return None
    return size.columns or UNSIZED_TERMINAL[0], size.lines or UNSIZED_TERMINAL[1]
