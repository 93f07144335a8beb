"""Run cases and write their folders, side by side in worker processes when the machine has the cores.

``rrarm run``, ``demo`` and ``compare`` run whole scenarios; each case is
independent, so on two cores two cases take the time of one. The command
line calls these and prints; the progress of the animations comes back from
the workers through a queue to one callback.
"""

from __future__ import annotations

import os

from ..app.experiment import ScenarioRun, run_scenario
from .folders import ANIMATION_FORMATS, write_run

__all__ = ["run_and_write", "run_and_write_all", "run_all"]


def run_and_write(scenario, out_dir, formats, progress, command: str = "") -> tuple[ScenarioRun, str | None]:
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
    """
    run = run_scenario(scenario)
    try:
        write_run(run, out_dir, animation_formats=ANIMATION_FORMATS[formats] if formats else (), progress=progress,
                  command=command)  # fmt: skip
    except (OSError, RuntimeError) as exc:
        return run, f"writing {out_dir} failed, earlier results there are untouched: {exc}"
    return run, None


_worker_queue = None


def _init_worker(queue):
    global _worker_queue
    _worker_queue = queue


def _worker_job(scenario, out_dir, formats, command):
    def progress(done, total):
        if done == total or done % 5 == 0:
            _worker_queue.put((scenario.name, done, total))

    return run_and_write(scenario, out_dir, formats, progress, command)


def _workers(n_jobs: int) -> int:
    return min(n_jobs, os.cpu_count() or 1)


def run_and_write_all(jobs, formats, progress, command: str = "") -> list[tuple[ScenarioRun, str | None]]:
    """:func:`run_and_write` for every (scenario, folder) job, in worker processes when there are several cores.

    Parameters
    ----------
    jobs : list of (Scenario, Path)
    formats : str or None
    progress : callable
        ``progress(case_name, frames_done, frames_total)``, called in this process.
    command : str

    Returns
    -------
    list of (ScenarioRun, str or None)
        In the order of ``jobs``.
    """
    workers = _workers(len(jobs))
    if workers <= 1:
        return [run_and_write(s, d, formats, lambda done, total, n=s.name: progress(n, done, total), command)
                for s, d in jobs]  # fmt: skip
    import multiprocessing
    import threading
    from concurrent.futures import ProcessPoolExecutor

    queue = multiprocessing.Queue()

    def drain():
        while (item := queue.get()) is not None:
            progress(*item)

    drainer = threading.Thread(target=drain, daemon=True)
    drainer.start()
    try:
        with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker, initargs=(queue,)) as pool:
            futures = [pool.submit(_worker_job, s, d, formats, command) for s, d in jobs]
            outcomes = [f.result() for f in futures]
    finally:
        queue.put(None)
        drainer.join(timeout=5)
    return outcomes


def run_all(scenarios) -> list[ScenarioRun]:
    """Run every scenario (no folders), in worker processes when there are several cores; in their order."""
    workers = _workers(len(scenarios))
    if workers <= 1:
        return [run_scenario(s) for s in scenarios]
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(run_scenario, scenarios))
