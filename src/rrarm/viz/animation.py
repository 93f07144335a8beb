"""Animation of a run, rendered by blitting and streamed to ffmpeg.

matplotlib's ``Animation.save`` redraws the whole figure for every frame.
Here the static parts (workspace, reference circle, base, axes, labels) are
drawn once; each frame restores that background, draws only the moving
artists and hands the raw RGBA pixels to one ffmpeg process per output format
(imageio-ffmpeg's bundled binary, so no system ffmpeg is needed). The MP4 is
H.264 (yuv420p, plays in browsers); the GIF goes through ffmpeg's palettegen
and paletteuse for clean colours at a small size.
"""

from __future__ import annotations

import math
import subprocess
import tempfile
import textwrap
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse, Rectangle

from ..model.arm import RRArm
from .clock import GlyphClock
from .figures import draw_plane, draw_walls
from ..sim.result import SimulationResult

__all__ = [
    "frame_times",
    "frame_count",
    "ArmAnimator",
    "render_animation",
    "encode_frames",
    "ffmpeg_command",
    "finish_background",
    "moving_artists",
]

_PAGE_WIDTH_IN = 6.4


def frame_times(result: SimulationResult, *, fps: int, speed: float) -> np.ndarray:
    """Simulated times shown by the frames of a video at ``fps`` and ``speed``.

    Frame k shows t = k speed / fps and stays on screen for 1 / fps, so the
    video lasts exactly the simulated time divided by ``speed`` (10 s of
    simulation at speed 1 is a 10 s video).

    Parameters
    ----------
    result : SimulationResult
    fps : int
        Video frames per second.
    speed : float
        Simulated seconds per video second (1 is real time).

    Returns
    -------
    ndarray, shape (F,)
        Times [s] from 0, step ``speed / fps``, the last one step before the end.
    """
    return np.arange(frame_count(float(result.t[-1]), fps=fps, speed=speed)) * (speed / fps)


def frame_count(duration: float, *, fps: int, speed: float) -> int:
    """Frames of a video of ``duration`` simulated seconds at ``fps`` and ``speed`` (see :func:`frame_times`).

    Examples
    --------
    >>> frame_count(10.0, fps=25, speed=1.0)
    250
    """
    return max(1, int(math.floor(duration / (speed / fps) + 1e-9)))


def moving_artists(ax, *, links_label: str, target_label: str, joint_size: float = 8.0, joint_edge: float = 1.6):
    """The artists every frame moves: the tip's trace, the links, the joints, the target and the tip.

    animated=True keeps them out of the background render. The target is an open ring, so the tip stays visible
    inside it once tracking.

    Parameters
    ----------
    ax : matplotlib Axes
    links_label, target_label : str
        Their legend labels.
    joint_size, joint_edge : float
        The joints' marker size and edge width [points] (smaller for many joints).

    Returns
    -------
    trace, links, joints, target, tip : matplotlib Line2D
    """
    (trace,) = ax.plot([], [], color="tab:blue", linewidth=1.5, alpha=0.8, label="tip trace", animated=True)
    (links,) = ax.plot([], [], color="0.25", linewidth=5, solid_capstyle="round", animated=True, label=links_label)
    (joints,) = ax.plot(
        [],
        [],
        "o",
        color="white",
        markeredgecolor="0.1",
        markersize=joint_size,
        markeredgewidth=joint_edge,
        animated=True,
    )
    (target,) = ax.plot(
        [],
        [],
        "o",
        markersize=15,
        markerfacecolor="none",
        markeredgecolor="tab:red",
        markeredgewidth=2.4,
        animated=True,
        label=target_label,
    )
    (tip,) = ax.plot([], [], "o", color="tab:blue", markersize=7, animated=True, label="tip p(t)")
    return trace, links, joints, target, tip


def finish_background(animator, ax, width_px: int, height_px: int) -> None:
    """Add the clock and the legend, draw the static background once and keep it on ``animator``.

    The clock's box and its labels are static, drawn once with the background; per frame only the digits are
    drawn (``animator.clock`` through ``animator._clock_glyphs``), since glyph rendering is the costliest part of a
    frame. A monospace font keeps the columns aligned. Sets ``clock``, ``background``, ``_clock_glyphs``,
    ``width_px`` and ``height_px`` on ``animator`` (which has ``fig`` and ``canvas``).

    Raises
    ------
    RuntimeError
        A canvas of another size than asked (float rounding of figsize * dpi).
    """
    ax.add_patch(
        Rectangle(
            (0.015, 0.885), 0.36, 0.10, transform=ax.transAxes, facecolor="white", edgecolor="0.75", alpha=0.9, zorder=4
        )
    )
    clock_style = dict(transform=ax.transAxes, ha="left", va="top", fontsize=11, family="monospace", zorder=5)
    ax.text(0.03, 0.975, "t   =        s\n|e| =         m", **clock_style)
    animator.clock = ax.text(0.03, 0.975, "", animated=True, **clock_style)
    ax.legend(loc="lower left", fontsize=8, framealpha=0.9)
    animator.canvas.draw()
    animator.background = animator.canvas.copy_from_bbox(animator.fig.bbox)
    animator._clock_glyphs = GlyphClock(animator.canvas, animator.clock, animator.background)
    animator.width_px, animator.height_px = animator.canvas.get_width_height()
    if (animator.width_px, animator.height_px) != (width_px, height_px):
        raise RuntimeError(f"canvas is {animator.width_px}x{animator.height_px} px, asked for {width_px}x{height_px}")


class ArmAnimator:
    """Draws frames of the arm following the target, one frame at a time, by blitting.

    Parameters
    ----------
    result : SimulationResult
    arm : RRArm
        The arm's geometry (links drawn from the base through the elbow).
    reference : callable
        The reference whose path is drawn in the background.
    width_px, height_px : int
        Frame size [pixels].
    trace : bool
        Draw the path the tip has travelled so far.
    ellipses : bool
        Draw the velocity manipulability ellipse {J q' : |q'| = 1} and the dual force ellipse {f : |J^T f| = 1}
        at the tip, each scaled to a fixed share of the reach (their shapes and axes, not their sizes, compare).
    title : str
        Shown above the plot.
    """

    def __init__(
        self,
        result: SimulationResult,
        arm: RRArm,
        reference,
        *,
        width_px=640,
        height_px=640,
        trace=True,
        ellipses=False,
        title="",
    ):
        self.result = result
        self.arm = arm
        self.trace = trace
        self.ellipses = ellipses
        # Lay out on a fixed 6.4-inch-wide page and set the dpi from the pixel
        # width, so fonts, markers and margins scale with the frame size.
        dpi = width_px / _PAGE_WIDTH_IN
        self.fig = Figure(figsize=(_PAGE_WIDTH_IN, height_px / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        ax = self.fig.add_axes((0.11, 0.08, 0.85, 0.80))
        self.ax = ax
        draw_plane(ax, arm, reference, duration=float(result.t[-1]), base_size=11)
        contact = result.contact
        if contact is not None:
            draw_walls(ax, contact.environment, arm.reach[1] * 1.08)
        if title:
            # A "; " in the title starts a second line.
            # A line longer than the frame wraps (about 8 px per character at this size), never clips.
            width = max(20, int(width_px / 8.4))
            lines = [textwrap.fill(line, width) for line in title.split("; ")]
            self.fig.suptitle("\n".join(lines), fontsize=10 if len(lines) <= 2 else 8.5, y=0.985, va="top")
        self.trace_line, self.links, self.joints, self.target, self.tip = moving_artists(
            ax, links_label="links", target_label="target p_ref(t)"
        )
        if ellipses:
            # Scaled so the run's largest semi-axis of each is 15 % of the reach.
            velocity, _ = arm.velocity_ellipse(result.q)
            self._velocity_scale = 0.15 * arm.reach[1] / float(np.max(velocity))
            force = 1.0 / velocity[velocity[:, 1] > 0.0]
            self._force_scale = 0.15 * arm.reach[1] / float(np.max(force)) if force.size else 0.0
            self.velocity_ellipse = Ellipse(
                (0.0, 0.0),
                0.0,
                0.0,
                fill=False,
                color="tab:green",
                linewidth=1.6,
                animated=True,
                zorder=6,
                label="velocity ellipse (scaled)",
            )
            self.force_ellipse = Ellipse(
                (0.0, 0.0),
                0.0,
                0.0,
                fill=False,
                color="tab:brown",
                linewidth=1.6,
                linestyle="--",
                animated=True,
                zorder=6,
                label="force ellipse (scaled)",
            )
            ax.add_patch(self.velocity_ellipse)
            ax.add_patch(self.force_ellipse)
        # The walls' force on the tip, an arrow of FORCE_ARROW_M per newton of the run's largest force (30 % of
        # the reach at its peak).
        self.force_arrow = None
        if contact is not None and float(np.max(np.hypot(*contact.exerted_force.T))) > 0.0:
            self.force_scale = 0.3 * arm.reach[1] / float(np.max(np.hypot(*contact.exerted_force.T)))
            self.force_arrow = ax.quiver(
                [0.0],
                [0.0],
                [0.0],
                [0.0],
                angles="xy",
                scale_units="xy",
                scale=1.0,
                color="tab:purple",
                width=0.008,
                zorder=6,
                animated=True,
                label=f"wall's force on the tip (peak {0.3 * arm.reach[1] / self.force_scale:.3g} N)",
            )
        if arm.g > 0.0:
            ax.annotate(
                "",
                xy=(0.93, 0.80),
                xytext=(0.93, 0.95),
                xycoords="axes fraction",
                arrowprops=dict(arrowstyle="-|>", color="0.2", linewidth=1.6),
            )
            # With walls, on a white ground: a wall's hatching may lie under it.
            ground = dict(facecolor="white", edgecolor="none", alpha=0.85, pad=1.5) if contact is not None else None
            ax.text(
                0.905,
                0.875,
                f"g = {arm.g:g} m/s$^2$",
                transform=ax.transAxes,
                ha="right",
                va="center",
                fontsize=9,
                bbox=ground,
            )
        finish_background(self, ax, width_px, height_px)

    def _state_at(self, t):
        r = self.result
        q = np.array([np.interp(t, r.t, r.q[:, 0]), np.interp(t, r.t, r.q[:, 1])])
        target = np.array([np.interp(t, r.t, r.p_ref[:, 0]), np.interp(t, r.t, r.p_ref[:, 1])])
        error = float(np.interp(t, r.t, r.error_norm))
        return q, target, error

    def update_artists(self, t: float) -> list:
        """Move the moving artists to simulated time ``t``; return them in drawing order."""
        q, target, error = self._state_at(t)
        elbow = self.arm.elbow_position(q)
        tip = self.arm.tip_position(q)
        artists = []
        if self.trace:
            shown = self.result.t <= t
            self.trace_line.set_data(
                np.append(self.result.p[shown, 0], tip[0]), np.append(self.result.p[shown, 1], tip[1])
            )
            artists.append(self.trace_line)
        self.links.set_data([0.0, elbow[0], tip[0]], [0.0, elbow[1], tip[1]])
        self.joints.set_data([0.0, elbow[0]], [0.0, elbow[1]])
        self.tip.set_data([tip[0]], [tip[1]])
        self.target.set_data([target[0]], [target[1]])
        self.clock.set_text(_clock_text(t, error))
        moving = [self.links, self.joints, self.target, self.tip, self.clock]
        if self.ellipses:
            semi, angle = self.arm.velocity_ellipse(q)
            for patch, axes, scale in (
                (self.velocity_ellipse, semi, self._velocity_scale),
                (self.force_ellipse, 1.0 / semi if semi[1] > 0 else semi * 0, self._force_scale),
            ):
                patch.set_center(tip)
                patch.width, patch.height = 2.0 * scale * axes[0], 2.0 * scale * axes[1]
                patch.angle = float(np.degrees(angle))
                moving.append(patch)
        if self.force_arrow is not None:
            r = self.result
            force = -np.array([np.interp(t, r.t, r.contact.exerted_force[:, i]) for i in range(2)])
            self.force_arrow.set_offsets([tip])
            self.force_arrow.set_UVC([force[0] * self.force_scale], [force[1] * self.force_scale])
            moving.append(self.force_arrow)
        return artists + moving

    def frame(self, t: float):
        """Render the frame showing simulated time ``t``.

        Returns
        -------
        memoryview, shape (height_px, width_px, 4), uint8
            RGBA pixels of the canvas (valid until the next frame).
        """
        artists = self.update_artists(t)
        # Glyphs the clock has not shown yet are rendered (on the background) before the frame is begun.
        self._clock_glyphs.prepare([self.clock.get_text()])
        self.canvas.restore_region(self.background)
        for artist in artists:
            if artist is self.clock:
                self._clock_glyphs.draw(self.clock.get_text())
            else:
                self.ax.draw_artist(artist)
        return self.canvas.buffer_rgba()


def _clock_text(t: float, error: float) -> str:
    """The clock's digits at time ``t`` [s] with tracking error ``error`` [m] (the labels are in the background)."""
    return f"      {t:6.2f}\n      {error:7.1e}"


def ffmpeg_command(fmt: str, path, *, width_px: int, height_px: int, fps: int) -> list[str]:
    """The ffmpeg command line that encodes raw RGBA frames from stdin to ``path``.

    Parameters
    ----------
    fmt : {"mp4", "gif"}
    path : str or Path
    width_px, height_px, fps : int

    Returns
    -------
    list of str
    """
    import imageio_ffmpeg

    head = [
        imageio_ffmpeg.get_ffmpeg_exe(),
        "-hide_banner",
        "-loglevel",
        "error",
        "-y",
        "-f",
        "rawvideo",
        "-pix_fmt",
        "rgba",
        "-s",
        f"{width_px}x{height_px}",
        "-r",
        str(fps),
        "-i",
        "-",
    ]
    if fmt == "mp4":
        return head + [
            "-c:v",
            "libx264",
            "-preset",
            "veryfast",
            "-crf",
            "23",
            "-pix_fmt",
            "yuv420p",
            "-movflags",
            "+faststart",
            "-f",
            "mp4",
            str(path),
        ]
    if fmt == "gif":
        palette = "split[a][b];[a]palettegen=max_colors=64:stats_mode=diff[p];[b][p]paletteuse=dither=bayer:bayer_scale=4:diff_mode=rectangle"
        return head + ["-vf", palette, "-loop", "0", "-f", "gif", str(path)]
    raise ValueError(f"format must be 'mp4' or 'gif', got {fmt!r}")


def render_animation(
    result: SimulationResult,
    arm: RRArm,
    reference,
    outputs: Sequence[tuple[str, Path]],
    *,
    fps: int = 25,
    speed: float = 1.0,
    width_px: int = 640,
    height_px: int = 640,
    trace: bool = True,
    ellipses: bool = False,
    title: str = "",
    progress: Callable[[int, int], None] | None = None,
) -> int:
    """Render the run once and encode it to every requested file at the same time.

    Parameters
    ----------
    result : SimulationResult
    arm : RRArm
    reference : callable
    outputs : sequence of (format, path)
        Each format "mp4" or "gif".
    fps, speed, width_px, height_px, trace, ellipses, title
        As in :class:`ArmAnimator` and :func:`frame_times`.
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
    animator = ArmAnimator(
        result, arm, reference, width_px=width_px, height_px=height_px, trace=trace, ellipses=ellipses, title=title
    )
    return encode_frames(animator, frame_times(result, fps=fps, speed=speed), outputs, fps=fps, progress=progress)


def encode_frames(animator, times, outputs: Sequence[tuple[str, Path]], *, fps: int, progress=None) -> int:
    """Render ``animator``'s frame at each of ``times`` and stream it to one ffmpeg encoder per output at once.

    Parameters
    ----------
    animator : object
        With ``frame(t) -> RGBA pixels`` and its ``width_px``, ``height_px`` (:class:`ArmAnimator` or the
        n-link arm's).
    times : ndarray, shape (F,)
        The simulated time of each frame [s].
    outputs : sequence of (format, path)
        Each format "mp4" or "gif".
    fps : int
        Video frames per second.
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
    encoders = []
    try:
        for fmt, path in outputs:
            log = tempfile.TemporaryFile()
            cmd = ffmpeg_command(fmt, path, width_px=animator.width_px, height_px=animator.height_px, fps=fps)
            encoders.append(
                (fmt, subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=log), log)
            )
        for k, t in enumerate(times):
            pixels = animator.frame(float(t))
            for fmt, proc, log in encoders:
                try:
                    proc.stdin.write(pixels)
                except BrokenPipeError:
                    raise RuntimeError(f"the {fmt} encoder stopped early: {_read_log(log)}") from None
            if progress is not None:
                progress(k + 1, len(times))
    finally:
        failures = []
        for fmt, proc, log in encoders:
            try:
                proc.stdin.close()
            except BrokenPipeError:
                pass
            if proc.wait() != 0:
                failures.append(f"{fmt} encoder exited with {proc.returncode}: {_read_log(log)}")
            log.close()
    if failures:
        raise RuntimeError("; ".join(failures))
    return len(times)


def _read_log(log) -> str:
    log.seek(0)
    return log.read().decode(errors="replace").strip()[-500:] or "no message"
