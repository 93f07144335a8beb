"""Progress on a terminal: one status line for every case, redrawn in place; a line when all are done."""

from __future__ import annotations

import sys

__all__ = ["ProgressBoard"]


class ProgressBoard:
    """One status line of progress for every case (animation frames, a sweep's runs), redrawn in place.

    Parameters
    ----------
    names : sequence of str
        The cases, in display order.
    stream : file, optional
        Where to write (standard error by default); off a terminal only the closing line is written.
    doing, done : str
        What the line says while working and once every case is done.
    """

    def __init__(self, names, stream=None, *, doing="rendering", done="animations rendered"):
        self.doing, self.done = doing, done
        self.stream = stream or sys.stderr
        self.interactive = self.stream.isatty()
        self.state = {name: (0, 0) for name in names}

    def update(self, name: str, done: int, total: int):
        """Record ``done`` of ``total`` for case ``name`` and redraw."""
        self.state[name] = (done, total)
        if self.interactive:
            parts = []
            for case, (d, t) in self.state.items():
                filled = int(16 * d / t) if t else 0
                parts.append(f"{case} [{'#' * filled}{'.' * (16 - filled)}] {d}/{t or '?'}")
            self.stream.write(f"\r  {self.doing} " + "  ".join(parts))
            self.stream.flush()
        if done == total and all(d == t and t for d, t in self.state.values()):
            self.stream.write(("\n" if self.interactive else "") + f"  {self.done}\n")
            self.stream.flush()
