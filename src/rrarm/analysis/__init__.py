"""What a run measured and whether it met its specification: metrics and the verdict.

Imports the layers below it (model, control, sim); never draws or writes.
"""

__all__: list[str] = []
