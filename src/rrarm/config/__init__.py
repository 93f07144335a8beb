"""The files rrarm reads: TOML tables read through declared keys (:mod:`.toml`), the scenario and sweep formats,
the shipped scenarios."""

__all__ = []
