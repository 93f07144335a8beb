"""Scenarios and sweeps: the TOML schemas, which execution path runs what, and running them.

Imports every layer below it; writes nothing.
"""

__all__: list[str] = []
