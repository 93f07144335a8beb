"""Independent jobs side by side: here, in worker processes, or on a Dask cluster, results in the jobs' order.

A class's submissions (:mod:`rrarm.grading.class_grading`) and a wall sweep's points
(:mod:`rrarm.studies.reference_sweep`) are each one call of a picklable function on one item.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

__all__ = ["run_each"]


def run_each(function: Callable, items: Sequence, *, workers: int = 1, client=None, progress=None, **keywords) -> list:
    """``[function(item, **keywords) for item in items]``, side by side.

    Parameters
    ----------
    function : callable
        Module-level (picklable), one item a call.
    items : sequence
    workers : int
        Worker processes when there is no client (1: here, one after another). Started by spawn: a fresh
        interpreter each, not a fork of this one (its threads, open files and BLAS state).
    client : dask.distributed.Client, optional
        Run the calls as tasks on this cluster (its workers need rrarm installed).
    progress : callable, optional
        ``progress(done, total)`` as calls finish, in this process.
    **keywords
        Passed to every call.

    Returns
    -------
    list
        The results, in the order of ``items``.
    """
    total = len(items)
    progress = progress or (lambda done, total: None)
    if client is not None:
        from dask.distributed import as_completed

        futures = client.map(function, items, pure=False, **keywords)
        for done, _ in enumerate(as_completed(futures), 1):
            progress(done, total)
        return client.gather(futures)
    if workers <= 1 or total <= 1:
        results = []
        for item in items:
            results.append(function(item, **keywords))
            progress(len(results), total)
        return results
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=min(workers, total), mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(function, item, **keywords) for item in items]
        for done, _ in enumerate(as_completed(futures), 1):
            progress(done, total)
        return [f.result() for f in futures]
