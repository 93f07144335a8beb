"""Independent jobs side by side: here, in worker processes, or on a Dask cluster, results in the jobs' order.

The one process-pool helper of rrarm: a class's submissions (:mod:`rrarm.grading.class_grading`), the cases of
``rrarm demo`` and ``rrarm compare``
(:mod:`rrarm.io.cases`) and the conformance matrix's runs are each one call of a picklable function on one item.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

__all__ = ["run_each", "START_METHODS"]

#: How worker processes start: "spawn", a fresh interpreter each (no copy of this one's threads, open files and
#: BLAS state; about 1 s to import rrarm and Matplotlib), or "fork", a copy of this process (at once; what the
#: demo's two cases use, whose parent holds nothing a copy could trip on).
START_METHODS = ("spawn", "fork")

_send = None  # in a worker process: the sender of its messages (set by _keep_sender)


def _keep_sender(queue) -> None:
    global _send
    _send = queue.put


def _call_with_sender(function: Callable, item, keywords: dict):
    return function(item, send=_send, **keywords)


def _drop(message) -> None:
    """A ``send`` that delivers nothing (a Dask task's messages are not relayed)."""


def run_each(
    function: Callable,
    items: Sequence,
    *,
    workers: int = 1,
    client=None,
    progress=None,
    finished=None,
    messages=None,
    start: str = "spawn",
    **keywords,
) -> list:
    """``[function(item, **keywords) for item in items]``, side by side.

    Parameters
    ----------
    function : callable
        Module-level (picklable), one item a call.
    items : sequence
    workers : int
        Worker processes when there is no client (1: here, one after another).
    client : dask.distributed.Client, optional
        Run the calls as tasks on this cluster (its workers need rrarm installed).
    progress : callable, optional
        ``progress(done, total)`` as calls finish, in this process.
    finished : callable, optional
        ``finished(index)`` as the call on ``items[index]`` finishes, in this process.
    messages : callable, optional
        ``messages(message)`` in this process for what the calls send while they run (an animation's frames
        done): each call is then given a keyword ``send``, ``send(message)`` with a picklable message. On a Dask
        cluster the messages are dropped.
    start : str
        How worker processes start, one of :data:`START_METHODS` (default "spawn").
    **keywords
        Passed to every call.

    Returns
    -------
    list
        The results, in the order of ``items``.
    """
    if start not in START_METHODS:
        raise ValueError(f"start must be one of {START_METHODS}, got {start!r}")
    total = len(items)
    progress = progress or (lambda done, total: None)
    finished = finished or (lambda index: None)
    if client is not None:
        from dask.distributed import as_completed

        extra = {"send": _drop} if messages is not None else {}
        futures = client.map(function, items, pure=False, **extra, **keywords)
        index = {future.key: i for i, future in enumerate(futures)}
        for done, future in enumerate(as_completed(futures), 1):
            finished(index[future.key])
            progress(done, total)
        return client.gather(futures)
    if workers <= 1 or total <= 1:
        extra = {"send": messages} if messages is not None else {}
        results = []
        for i, item in enumerate(items):
            results.append(function(item, **extra, **keywords))
            finished(i)
            progress(len(results), total)
        return results
    return _in_processes(function, items, min(workers, total), progress, finished, messages, start, keywords)


def _in_processes(function, items, workers, progress, finished, messages, start, keywords) -> list:
    import multiprocessing
    import threading
    from concurrent.futures import ProcessPoolExecutor, as_completed

    context = multiprocessing.get_context(start)
    queue = drainer = None
    pool_options = {"max_workers": workers, "mp_context": context}
    if messages is not None:
        queue = context.Queue()  # handed to the workers as they start: a queue cannot travel with a task

        def drain():
            while (message := queue.get()) is not None:
                messages(message)

        drainer = threading.Thread(target=drain, daemon=True)
        drainer.start()
        pool_options.update(initializer=_keep_sender, initargs=(queue,))
    try:
        with ProcessPoolExecutor(**pool_options) as pool:
            if messages is not None:
                futures = [pool.submit(_call_with_sender, function, item, keywords) for item in items]
            else:
                futures = [pool.submit(function, item, **keywords) for item in items]
            index = {future: i for i, future in enumerate(futures)}
            for done, future in enumerate(as_completed(futures), 1):
                finished(index[future])
                progress(done, len(items))
            return [f.result() for f in futures]
    finally:
        if queue is not None:
            queue.put(None)
            drainer.join(timeout=5)
