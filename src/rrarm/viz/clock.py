"""An animation's clock (time and error readout) composed from glyphs rendered once.

Rendering text is the costliest part of a blitted frame: FreeType lays out
and rasterizes every glyph of the string again each time (about 8 ms of a
14 ms frame on this machine for the two lines of digits). The clock's text
is monospace and changes one character at a time, so each (line, column,
character) is rendered once, by matplotlib itself, on the static background;
its coverage is kept as an alpha mask, and a frame blends the masks of its
characters into the canvas, in the text's colour, as Agg blends text.

The result matches matplotlib's own rendering of the whole string to within
a few levels of 255 (the masks are recovered from 8-bit pixels), which
``tests/test_animation.py`` checks frame by frame.
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import to_rgb

__all__ = ["GlyphClock"]


class GlyphClock:
    """Draws a monospace :class:`matplotlib.text.Text` by blending cached per-character masks.

    Parameters
    ----------
    canvas : FigureCanvasAgg
        The animation's canvas, already drawn once.
    text : matplotlib.text.Text
        An animated, monospace text artist; its position, font and colour are used to render the glyphs.
    background : object
        What ``canvas.copy_from_bbox(fig.bbox)`` returned for the static background: each glyph is
        rendered on it, so its mask holds exactly the text's coverage there.
    """

    def __init__(self, canvas, text, background):
        self.canvas = canvas
        self.text = text
        self.background = background
        self.ax = text.axes
        self.color = np.array(to_rgb(text.get_color())) * 255.0
        self._blank = np.array(canvas.buffer_rgba(), dtype=np.int16)  # the background as drawn, (H, W, 4)
        self._masks: dict[tuple[int, int, int, str], tuple[int, int, np.ndarray] | None] = {}

    def _mask(self, lines: int, line: int, column: int, char: str):
        """(row, column, alpha of shape (h, w, 1)) of ``char`` at (line, column) of a text of ``lines`` lines.

        None where the character covers nothing.
        """
        key = (lines, line, column, char)
        if key not in self._masks:
            # The whole block of lines, blank but for this character, so it lies where the full string puts
            # it (the block's height, and so with va="top" every line's place, depends on the number of lines).
            block = [" " * (column + 1)] * lines
            block[line] = " " * column + char
            self.canvas.restore_region(self.background)
            self.text.set_text("\n".join(block))
            self.ax.draw_artist(self.text)
            # Only the text's extent (and a margin for antialiasing) can have changed.
            box = self.text.get_window_extent(self.canvas.get_renderer())
            height, width = self._blank.shape[:2]
            top, left = max(0, int(height - box.y1) - 2), max(0, int(box.x0) - 2)
            bottom, right = min(height, int(height - box.y0) + 3), min(width, int(box.x1) + 3)
            drawn = np.asarray(self.canvas.buffer_rgba())[top:bottom, left:right, :3].astype(np.int16)
            blank = self._blank[top:bottom, left:right, :3]
            rows, cols = np.nonzero(np.abs(drawn - blank).max(axis=2))
            if rows.size == 0:
                self._masks[key] = None
            else:
                r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
                under = blank[r0:r1, c0:c1].astype(float)
                ink = self.color - under  # per channel; the channel furthest from the text colour is the most exact
                channel = np.argmax(np.abs(ink), axis=2)[..., None]
                moved = np.take_along_axis(drawn[r0:r1, c0:c1] - under, channel, axis=2)
                ink = np.take_along_axis(ink, channel, axis=2)
                # Where the background already has the text's colour, any coverage draws the same pixel.
                alpha = np.clip(np.divide(moved, ink, out=np.zeros_like(ink), where=np.abs(ink) >= 1.0), 0.0, 1.0)
                self._masks[key] = (int(top + r0), int(left + c0), alpha)
            self.canvas.restore_region(self.background)
        return self._masks[key]

    def prepare(self, strings) -> None:
        """Render ahead the glyphs of ``strings`` (call before a frame: it overwrites the canvas).

        The text artist keeps the string it had.
        """
        shown = self.text.get_text()
        for string in strings:
            lines = string.split("\n")
            for line, text in enumerate(lines):
                for column, char in enumerate(text):
                    if char != " ":
                        self._mask(len(lines), line, column, char)
        self.text.set_text(shown)

    def draw(self, string: str) -> None:
        """Blend ``string`` into the canvas as the text artist would draw it.

        Every glyph must have been rendered by :meth:`prepare` (rendering one here would wipe the
        frame drawn so far); a missing one is rendered through matplotlib instead, whole string.
        """
        pieces = []
        lines = string.split("\n")
        for line, text in enumerate(lines):
            for column, char in enumerate(text):
                if char != " ":
                    key = (len(lines), line, column, char)
                    if key not in self._masks:
                        self.text.set_text(string)
                        self.ax.draw_artist(self.text)
                        return
                    pieces.append(self._masks[key])
        pixels = np.asarray(self.canvas.buffer_rgba())
        for piece in pieces:
            if piece is None:
                continue
            r0, c0, alpha = piece
            region = pixels[r0 : r0 + alpha.shape[0], c0 : c0 + alpha.shape[1], :3]
            region[...] = np.rint(region + alpha * (self.color - region))
