"""Running what the files describe: one scenario (:mod:`.experiment`), batches and sweeps, the path table, and the
helpers that spread runs over processes or a Dask cluster."""

__all__ = []
