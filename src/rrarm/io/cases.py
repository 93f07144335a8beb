"""Run cases and write their folders, side by side in worker processes when the machine has the cores.

``rrarm run``, ``demo`` and ``compare`` run whole scenarios; each case is
independent, so on two cores two cases take the time of one. The command
line calls these and prints; the progress of the animations comes back from
the workers as messages to one callback (:func:`rrarm.studies.parallel.run_each`,
the one process-pool helper).
"""

from __future__ import annotations

import os
from pathlib import Path

from ..sim.measured_rates import rate_or, timed
from ..studies.experiment import ScenarioRun, run_scenario
from ..studies.parallel import run_each
from ..studies.planar_experiment import PlanarScenarioRun
from .planar_comparison import write_planar_comparison_files
from .planar_folder import write_planar_run
from .atomic import atomic_directory
from .case_time import command_seconds
from .folders import ANIMATION_FORMATS, COMPARISON_FIGURES, write_comparison_files, write_index, write_run

__all__ = [
    "run_and_write",
    "run_and_write_all",
    "compare_and_write",
    "compare_seconds",
    "worker_count",
    "COMPARISON_FILES",
]


def run_and_write(
    scenario, out_dir, formats, progress, command: str = "", *, simulating=None
) -> tuple[ScenarioRun, str | None]:
    """Run one scenario and write its folder; returns (run, the write error's message or None).

    Parameters
    ----------
    scenario : Scenario
    out_dir : Path
    formats : str or None
        "mp4", "gif", "both", or None for no animation.
    progress : callable
        ``progress(frames_done, frames_total)`` while the animation renders.
    command : str
        The command line the folder records.
    simulating : callable, optional
        ``simulating(t, duration)`` while the run is simulated [s].
    """
    run = run_scenario(scenario, progress=simulating)
    write = write_planar_run if isinstance(run, PlanarScenarioRun) else write_run
    try:
        write(
            run,
            out_dir,
            animation_formats=ANIMATION_FORMATS[formats] if formats else (),
            progress=progress,
            command=command,
        )
    except (OSError, RuntimeError) as exc:
        return run, f"writing {out_dir} failed, earlier results there are untouched: {exc}"
    return run, None


def _case_job(job, *, send, formats, command) -> tuple[ScenarioRun, str | None]:
    """:func:`run_and_write` of one (scenario, folder) job, its progress sent as (stage, name, done, total): the
    simulated time ("simulating", a few times a second) and the animation's frames ("rendering")."""
    scenario, out_dir = job

    def progress(done, total):
        if done == total or done % 5 == 0:
            send(("rendering", scenario.name, done, total))

    def simulating(t, duration):
        send(("simulating", scenario.name, t, duration))

    return run_and_write(scenario, out_dir, formats, progress, command, simulating=simulating)


def worker_count(n_jobs: int, workers: int | None = None) -> int:
    """Processes to run ``n_jobs`` cases in: ``workers`` (default one per core), at most one per case."""
    return min(n_jobs, workers if workers is not None else (os.cpu_count() or 1))


def run_and_write_all(
    jobs, formats, progress, command: str = "", *, workers: int | None = None, finished=None, simulating=None
) -> list[tuple[ScenarioRun, str | None]]:
    """:func:`run_and_write` for every (scenario, folder) job, in worker processes when there are several cores.

    Parameters
    ----------
    jobs : list of (Scenario, Path)
    formats : str or None
    progress : callable
        ``progress(case_name, frames_done, frames_total)``, called in this process.
    command : str
    workers : int, optional
        Worker processes (default: one per core, at most one per job); 1 runs them here, one after another.
    finished : callable, optional
        ``finished(case_name)`` when a case's run and folder are done, in this process.
    simulating : callable, optional
        ``simulating(case_name, t, duration)`` while a case is simulated [s], in this process.

    Returns
    -------
    list of (ScenarioRun, str or None)
        In the order of ``jobs``.
    """
    finished = finished or (lambda name: None)
    simulating = simulating or (lambda name, t, duration: None)

    def message(stage_and_figures):
        stage, *figures = stage_and_figures
        (simulating if stage == "simulating" else progress)(*figures)

    return run_each(
        _case_job,
        list(jobs),
        workers=worker_count(len(jobs), workers),
        finished=lambda index: finished(jobs[index][0].name),
        messages=message,
        # A copy of this process starts at once, where a fresh one imports rrarm and Matplotlib first (about 1 s
        # of the demo's 7); the parent's one other thread only reads the progress messages, which a copy writes.
        start="fork",
        formats=formats,
        command=command,
    )


#: What a comparison's folder holds beside one folder per scenario (no scenario may take one of these names).
COMPARISON_FILES = (
    "metrics.csv",
    "metrics.md",
    "runs.json",
    "index.html",
    "metrics.columns.json",
    "provenance.json",
    *(f"{stem}.png" for stem in COMPARISON_FIGURES),
)


#: Seconds a comparison's own files take on the project machine, for a machine that has written none (the
#: overlaid figures and the tables; studies/robust_control.toml's four runs: 1.4 s).
COMPARISON_SECONDS = 1.5


def compare_seconds(scenarios, workers: int) -> float:
    """About how long :func:`compare_and_write` takes in a fresh process [s]: each scenario's run and folder,
    longest first, to the worker free soonest (:func:`rrarm.io.case_time.command_seconds`); then the comparison's
    own files.

    Each part at the rate this machine's last ones reached, where it recorded any (a run's by its controller kind,
    integrator and walls), else the project machine's (:mod:`rrarm.io.case_time`).

    Parameters
    ----------
    scenarios : list of Scenario
    workers : int
        Worker processes (:func:`worker_count`).

    Returns
    -------
    float
    """
    return command_seconds(scenarios, (), workers) + 1.0 / rate_or("comparison", 1.0 / COMPARISON_SECONDS)


def compare_and_write(
    scenarios, out_dir, *, workers: int | None = None, command: str = "", finished=None, simulating=None
) -> list[ScenarioRun]:
    """Run the scenarios of a comparison and write it, all or nothing, into ``out_dir``.

    ``out_dir`` holds the overlaid figures and the tables (:func:`rrarm.io.folders.write_comparison_files`),
    one folder per scenario with its own figures, data and report (no animation), and ``index.html``
    linking them. The scenarios run side by side in ``workers`` processes, each writing its own folder;
    ``finished(name)`` is called as each is done, ``simulating(name, t, duration)`` as each is simulated.

    Returns
    -------
    list of ScenarioRun
        In the order of ``scenarios``.

    Raises
    ------
    OSError
        A folder could not be written; the earlier ``out_dir`` is untouched.
    """
    out_dir = Path(out_dir)
    with atomic_directory(out_dir) as tmp:
        outcomes = run_and_write_all(
            [(s, tmp / s.name) for s in scenarios],
            None,
            lambda *_: None,
            command,
            workers=workers,
            finished=finished,
            simulating=simulating,
        )
        errors = [error for _, error in outcomes if error is not None]
        if errors:
            raise OSError(errors[0])
        runs = [run for run, _ in outcomes]
        planar = all(isinstance(run, PlanarScenarioRun) for run in runs)
        with timed("comparison", 1.0):
            (write_planar_comparison_files if planar else write_comparison_files)(runs, tmp)
        write_index(tmp, runs, title=f"rrarm compare: {', '.join(s.name for s in scenarios)}")
    return runs
