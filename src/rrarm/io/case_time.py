"""How long writing one run's folder takes (figures, report, time series, animation), for the quoted times.

With :func:`rrarm.config.run_time.run_seconds` (the run itself), what ``rrarm run``, ``demo`` and ``compare``
quote before they start. The rates are this machine's own (:mod:`rrarm.sim.measured_rates`: every folder and
animation written records its time), else the project machine's constants below.
"""

from __future__ import annotations

from ..config.run_time import START_SECONDS, run_seconds
from ..sim.measured_rates import rate_or, record_rate
from ..viz.animation import frame_count

__all__ = [
    "folder_seconds",
    "case_seconds",
    "command_seconds",
    "record_folder",
    "record_animation",
    "FOLDER_SECONDS",
    "ANIMATION_FRAMES_PER_SECOND",
]

#: Wall seconds of one run's folder without its animation: seven figures, the report, the time series (the
#: vertical exercise: 0.81 s).
FOLDER_SECONDS = 0.85
#: Frames per second an animation renders at, by the formats written (the vertical exercise's 250 frames).
ANIMATION_FRAMES_PER_SECOND = {"mp4": 250.0, "gif": 170.0, "gif+mp4": 190.0}


def _animation_key(formats) -> str:
    return "+".join(sorted(formats))


def folder_seconds(scenario, animation_formats=()) -> float:
    """About how long writing ``scenario``'s run folder takes [s], with the animation in ``animation_formats``.

    Parameters
    ----------
    scenario : Scenario
    animation_formats : sequence of str
        The animation's formats ("mp4", "gif"); none for a folder without one.

    Returns
    -------
    float
    """
    seconds = 1.0 / rate_or("folder", 1.0 / FOLDER_SECONDS)
    if animation_formats:
        a = scenario.animation
        frames = frame_count(scenario.simulation.duration, fps=a.fps, speed=a.speed)
        key = _animation_key(animation_formats)
        fallback = ANIMATION_FRAMES_PER_SECOND.get(key, min(ANIMATION_FRAMES_PER_SECOND.values()))
        seconds += frames / rate_or(f"animation/{key}", fallback)
    return seconds


def case_seconds(scenario, animation_formats=()) -> float:
    """:func:`run_seconds` and :func:`folder_seconds`: one scenario's run and folder [s]."""
    return run_seconds(scenario) + folder_seconds(scenario, animation_formats)


def command_seconds(scenarios, animation_formats, workers: int) -> float:
    """About how long ``rrarm run`` or ``demo`` of ``scenarios`` takes in all [s]: a fresh process's start, then
    each scenario's run and folder, longest first, to the worker free soonest."""
    loads = [0.0] * max(1, workers)
    for seconds in sorted((case_seconds(s, animation_formats) for s in scenarios), reverse=True):
        loads[loads.index(min(loads))] += seconds
    return START_SECONDS + max(loads)


def record_folder(seconds: float) -> None:
    """Record that one run's folder, without its animation, took ``seconds`` to write."""
    record_rate("folder", 1.0, seconds)


def record_animation(formats, frames: int, seconds: float) -> None:
    """Record that an animation of ``frames`` frames in ``formats`` took ``seconds`` to render."""
    record_rate(f"animation/{_animation_key(formats)}", float(frames), seconds)
