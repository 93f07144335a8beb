"""Where a sweep's batches run: in this process, on a local Dask cluster, or on a running one.

The lifecycle of the cluster (start, connect, close) lives here, not in the
command line, so that a sweep always closes what it opened.
"""

from __future__ import annotations

from contextlib import contextmanager

__all__ = ["ClusterError", "dask_client", "require_dask", "DASK_MISSING"]

#: What a command that needs Dask says when it is not installed: the extra that installs it.
DASK_MISSING = "--dask and --workers need Dask, which is not installed: pip install 'rrarm[dask]'"


class ClusterError(ValueError):
    """A cluster that cannot be had (Dask missing, no scheduler at the address); one line naming the option."""


def require_dask(*, address: str | None = None, workers: int | None = None) -> None:
    """Refuse, before anything is printed or run, a request for a cluster where Dask is not installed.

    Parameters
    ----------
    address : str, optional
        The scheduler of ``--dask``.
    workers : int, optional
        The local cluster's size of ``--workers``.

    Raises
    ------
    ClusterError
        ``address`` or ``workers`` given and ``dask.distributed`` not importable.
    """
    if not address and not workers:
        return
    import importlib.util

    if importlib.util.find_spec("dask") is None or importlib.util.find_spec("dask.distributed") is None:
        raise ClusterError(DASK_MISSING)


@contextmanager
def dask_client(*, address: str | None = None, workers: int | None = None):
    """A Dask client for the sweep's chunks, or None to run them here; closed (with its cluster) on exit.

    Parameters
    ----------
    address : str, optional
        Scheduler address of a running cluster (``--dask``).
    workers : int, optional
        Worker processes of a local cluster to start (``--workers``).

    Yields
    ------
    dask.distributed.Client or None

    Raises
    ------
    ClusterError
        Dask is not installed, or no scheduler answers at ``address``.
    """
    if not address and not workers:
        yield None
        return
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ClusterError(DASK_MISSING) from None
    cluster = None
    if address:
        try:
            client = Client(address, timeout=10)
        except (OSError, ValueError, TypeError) as exc:
            raise ClusterError(
                f"--dask {address}: cannot reach a Dask scheduler there ({exc}); give the address it "
                "prints, e.g. tcp://host:8786"
            ) from None
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
