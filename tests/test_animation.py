"""The animation's frames: the clock composed from cached glyphs is the clock matplotlib draws."""

from __future__ import annotations

import numpy as np
import pytest

import rrarm
from rrarm.viz.animation import ArmAnimator


@pytest.fixture(scope="module")
def short_run():
    arm = rrarm.RRArm(g=9.81)
    controller = rrarm.OperationalSpaceController(arm, rrarm.Circle())
    return arm, rrarm.simulate(arm, controller, [-np.pi / 3, 2 * np.pi / 3], [0.0, 0.0], 2.0)


def _drawn_by_matplotlib(animator, t):
    """The frame at ``t`` with every artist, the clock's text included, drawn by matplotlib."""
    animator.canvas.restore_region(animator.background)
    for artist in animator.update_artists(t):
        animator.ax.draw_artist(artist)
    return np.array(animator.canvas.buffer_rgba())


@pytest.mark.parametrize("size", [(640, 640), (480, 360)])
def test_frames_with_the_glyph_clock_are_those_matplotlib_draws(short_run, size):
    arm, result = short_run
    animator = ArmAnimator(result, arm, rrarm.Circle(), width_px=size[0], height_px=size[1], title="a; title")
    for t in (0.0, 0.04, 0.52, 1.0, 1.96, 0.52):  # the last one again: from the glyphs cached by the first
        composed = np.array(animator.frame(t)).astype(int)
        drawn = _drawn_by_matplotlib(animator, t).astype(int)
        assert np.abs(composed - drawn).max() <= 2, f"the clock at t = {t} differs from matplotlib's"
    # The clock's digits changed between the frames, so the comparison saw them.
    assert len(animator._clock_glyphs._masks) > 10


def test_a_clock_string_with_glyphs_not_rendered_ahead_is_drawn_by_matplotlib(short_run):
    arm, result = short_run
    animator = ArmAnimator(result, arm, rrarm.Circle(), width_px=320, height_px=320)
    animator.canvas.restore_region(animator.background)
    animator._clock_glyphs.draw("      nan\n      inf")  # never prepared: the whole string through matplotlib
    fallback = np.array(animator.canvas.buffer_rgba())
    animator.canvas.restore_region(animator.background)
    animator.clock.set_text("      nan\n      inf")
    animator.ax.draw_artist(animator.clock)
    assert np.array_equal(fallback, np.array(animator.canvas.buffer_rgba()))
    assert not np.array_equal(fallback, np.array(animator._clock_glyphs._blank, dtype=np.uint8))
