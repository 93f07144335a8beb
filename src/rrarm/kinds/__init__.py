"""Every kind as a whole object: its settings, keys, builder, paths and checks, one module per family.

The registries (:data:`~rrarm.kinds.controllers.CONTROLLERS`, :data:`~rrarm.kinds.references.REFERENCES`,
:data:`~rrarm.kinds.walls.WALLS`) gather the rows of the family modules; :mod:`rrarm.kinds.verdicts` judges a
run by its kinds' rows, from its own record.
"""

__all__ = []
