"""Figures, animations and notebook display of results; each function returns what it drew.

Imports the layers below it (model, control, sim, analysis); only the
command line and the writers decide to save.
"""

__all__: list[str] = []
