"""Animation of a planar n-link arm's run (:class:`rrarm.PlanarRun`): every link drawn, by blitting.

As the two-link arm's (:mod:`.animation`): the static parts (the reach, the reference's path, the base, the
labels, the clock's box) are drawn once; each frame restores them and draws only the links, the joints, the tip,
its trace, the target and the clock's digits, streamed to one ffmpeg encoder per format.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..analysis.planar_verdicts import tip_reference_of
from .animation import encode_frames, finish_background, frame_count, moving_artists
from .figures import reference_path

__all__ = ["PlanarArmAnimator", "render_planar_animation", "planar_frame_times"]

_PAGE_WIDTH_IN = 6.4


def planar_frame_times(run, *, fps: int, speed: float) -> np.ndarray:
    """Simulated times of the frames of a video of ``run`` at ``fps`` and ``speed`` (as the two-link arm's).

    Parameters
    ----------
    run : rrarm.PlanarRun
    fps : int
        Video frames per second.
    speed : float
        Simulated seconds per video second.

    Returns
    -------
    ndarray, shape (F,)
        [s] from 0, step ``speed / fps``.
    """
    return np.arange(frame_count(float(run.t[-1]), fps=fps, speed=speed)) * (speed / fps)


class PlanarArmAnimator:
    """Draws frames of an n-link arm following its target, one frame at a time, by blitting.

    Parameters
    ----------
    run : rrarm.PlanarRun
        The target drawn is the tip path its law is judged against
        (:func:`rrarm.analysis.planar_verdicts.tip_reference_of`); none for a law of one's own.
    width_px, height_px : int
        Frame size [pixels].
    title : str
        Shown above the plot.
    trace : bool
        Draw the path the tip has travelled.
    """

    def __init__(self, run, *, width_px: int = 640, height_px: int = 640, title: str = "", trace: bool = True):
        self.run = run
        self._draws_trace = trace
        arm, reference = run.arm, tip_reference_of(run)
        self._tips = run.tip
        # Without a tip path (a law of one's own) no target is drawn and the clock's error reads NaN.
        targets = np.full_like(self._tips, np.nan) if reference is None else reference(run.t)[0]
        self._targets = np.asarray(targets, dtype=float).reshape(-1, 2)
        self._errors = np.linalg.norm(self._targets - self._tips, axis=-1)
        dpi = width_px / _PAGE_WIDTH_IN
        self.fig = Figure(figsize=(_PAGE_WIDTH_IN, height_px / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        ax = self.ax = self.fig.add_axes((0.11, 0.08, 0.85, 0.80))
        reach = arm.reach
        circle = np.linspace(0.0, 2.0 * math.pi, 361)
        ax.fill(reach * np.cos(circle), reach * np.sin(circle), color="0.95", zorder=0)
        ax.plot(reach * np.cos(circle), reach * np.sin(circle), color="0.7", linewidth=0.8, label=f"reach {reach:g} m")
        if reference is not None:
            points, label = reference_path(reference, float(run.t[-1]))
            ax.plot(points[:, 0], points[:, 1], color="tab:red", linestyle=(0, (4, 3)), linewidth=1.3, label=label)
        ax.plot(0.0, 0.0, "k^", markersize=11, label="base", zorder=5)
        ax.set_xlim(-1.08 * reach, 1.08 * reach)
        ax.set_ylim(-1.08 * reach, 1.08 * reach)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.grid(True, alpha=0.3)
        if title:
            self.fig.suptitle(title, fontsize=10, y=0.985, va="top")
        if arm.g > 0.0:
            ax.text(0.97, 0.95, f"g = {arm.g:g} m/s$^2$ (down)", transform=ax.transAxes, ha="right", fontsize=9)
        self.trace, self.links, self.joints, self.target, self.tip = moving_artists(
            ax, links_label=f"{arm.n} links", target_label="target p_d(t)", joint_size=7.0, joint_edge=1.4
        )
        finish_background(self, ax, width_px, height_px)

    def frame(self, t: float):
        """Render the frame showing simulated time ``t`` [s].

        Parameters
        ----------
        t : float
            [s], within the run.

        Returns
        -------
        memoryview, shape (height_px, width_px, 4), uint8
            RGBA pixels of the canvas (valid until the next frame).
        """
        run = self.run
        q = np.array([np.interp(t, run.t, run.q[:, j]) for j in range(run.arm.n)])
        points = run.arm.joint_positions(q)
        if self._draws_trace:
            shown = run.t <= t
            self.trace.set_data(
                np.append(self._tips[shown, 0], points[-1, 0]), np.append(self._tips[shown, 1], points[-1, 1])
            )
        self.links.set_data(points[:, 0], points[:, 1])
        self.joints.set_data(points[:-1, 0], points[:-1, 1])
        self.tip.set_data([points[-1, 0]], [points[-1, 1]])
        self.target.set_data([np.interp(t, run.t, self._targets[:, 0])], [np.interp(t, run.t, self._targets[:, 1])])
        self.clock.set_text(f"      {t:6.2f}\n      {float(np.interp(t, run.t, self._errors)):7.1e}")
        self._clock_glyphs.prepare([self.clock.get_text()])
        self.canvas.restore_region(self.background)
        for artist in (self.trace, self.links, self.joints, self.target, self.tip):
            self.ax.draw_artist(artist)
        self._clock_glyphs.draw(self.clock.get_text())
        return self.canvas.buffer_rgba()


def render_planar_animation(
    run,
    outputs: Sequence[tuple[str, Path]],
    *,
    fps: int = 25,
    speed: float = 1.0,
    width_px: int = 640,
    height_px: int = 640,
    title: str = "",
    trace: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> int:
    """Render an n-link run once and encode it to every requested file at the same time.

    Parameters
    ----------
    run : rrarm.PlanarRun
    outputs : sequence of (format, path)
        Each format "mp4" or "gif".
    fps, speed : int, float
        Video frames per second; simulated seconds per video second.
    width_px, height_px : int
        Frame size [pixels].
    title : str
        Shown above the plot.
    trace : bool
        Draw the path the tip has travelled.
    progress : callable, optional
        Called as ``progress(frames_done, frames_total)`` after each frame.

    Returns
    -------
    int
        The number of frames written.

    Raises
    ------
    RuntimeError
        If an encoder fails; its error output is in the message.
    """
    animator = PlanarArmAnimator(run, width_px=width_px, height_px=height_px, title=title, trace=trace)
    times = planar_frame_times(run, fps=fps, speed=speed)
    return encode_frames(animator, times, outputs, fps=fps, progress=progress)
