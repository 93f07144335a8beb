"""Benchmark: wall time of `rrarm demo`, and blitted rendering against a plain Animation.save.

Run:  .venv/bin/python benchmarks/bench_demo.py [--repeat 3]

Prints, from one run on this machine:
  * the median wall time of the whole `rrarm demo` (both cases, every figure,
    MP4 and GIF), as a fresh process, as a user runs it;
  * for the vertical case's 251 frames: the median time of rrarm's renderer
    (blitting, frames streamed to both encoders at once) and of a plain
    matplotlib `FuncAnimation(...).save` of the very same frames to MP4 and
    to GIF (full redraw of every frame, one save per format), and their ratio;
  * the naive script of both cases (benchmarks/naive_exercise.py: the model and
    law by hand, solve_ivp, four figures and Animation.save to MP4 and GIF per
    case), timed as a fresh process in the same run (--naive-repeat times; it
    takes minutes), and `rrarm demo`'s wall time as a fraction of it.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import imageio_ffmpeg
import matplotlib
from matplotlib.animation import FFMpegWriter, FuncAnimation

import rrarm
from rrarm.viz.animation import ArmAnimator, frame_times, render_animation
from rrarm.config.shipped import exercise_scenario_path


def time_demo(out: Path) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "rrarm", "demo", "--out", str(out)], check=True, capture_output=True)
    return time.perf_counter() - start


def time_naive(out: Path) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, str(Path(__file__).with_name("naive_exercise.py")), str(out)], check=True,
                   capture_output=True)  # fmt: skip
    return time.perf_counter() - start


def time_rrarm_render(run, out: Path) -> float:
    s = run.scenario
    start = time.perf_counter()
    render_animation(run.result, s.arm, s.reference, [("mp4", out / "a.mp4"), ("gif", out / "a.gif")],
                     fps=s.animation.fps, speed=s.animation.speed)  # fmt: skip
    return time.perf_counter() - start


def time_plain_save(run, out: Path) -> float:
    """The same frames through matplotlib's Animation.save, once per format, redrawing everything."""
    s = run.scenario
    matplotlib.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
    times = frame_times(run.result, fps=s.animation.fps, speed=s.animation.speed)
    start = time.perf_counter()
    for fmt in ("mp4", "gif"):
        animator = ArmAnimator(run.result, s.arm, s.reference)
        for artist in animator.update_artists(0.0):
            artist.set_animated(False)  # a plain save draws every artist in full
        anim = FuncAnimation(animator.fig, lambda k, a=animator: a.update_artists(float(times[k])), frames=len(times),
                             blit=False, repeat=False)  # fmt: skip
        codec = ["-vcodec", "libx264", "-pix_fmt", "yuv420p"] if fmt == "mp4" else []
        anim.save(out / f"plain.{fmt}", writer=FFMpegWriter(fps=s.animation.fps, extra_args=codec))
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=3, help="runs of each measurement (median reported)")
    parser.add_argument("--naive-repeat", type=int, default=1, help="runs of the naive script (0: leave it out)")
    args = parser.parse_args()
    run = rrarm.run_scenario(rrarm.load_scenario(exercise_scenario_path("vertical")))
    n_frames = len(frame_times(run.result, fps=run.scenario.animation.fps, speed=run.scenario.animation.speed))
    demo, ours, plain = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        naive = []
        for k in range(args.repeat):
            demo.append(time_demo(tmp / "demo"))
            if k < args.naive_repeat:  # interleaved with the demo's runs
                naive.append(time_naive(tmp / "naive"))
            ours.append(time_rrarm_render(run, tmp))
            plain.append(time_plain_save(run, tmp))
    med = statistics.median
    print(f"rrarm {rrarm.__version__}, matplotlib {matplotlib.__version__}, {args.repeat} runs each, medians:")
    print(f"  rrarm demo (both cases, 7 figures + MP4 + GIF + report each, and the index): {med(demo):6.2f} s wall")
    print(f"  one case's animation, {n_frames} frames to MP4 and GIF:")
    print(f"    rrarm blitting, streamed to both encoders : {med(ours):6.2f} s")
    print(f"    plain Animation.save, once per format     : {med(plain):6.2f} s")
    print(f"    ratio plain / rrarm                       : {med(plain) / med(ours):6.1f} x")
    if naive:
        print(f"  the naive script of both cases (benchmarks/naive_exercise.py): {med(naive):6.1f} s wall; "
              f"rrarm demo / naive = {med(demo) / med(naive):.3f} (target <= 0.05)")  # fmt: skip


if __name__ == "__main__":
    main()
