"""The wall kinds of ``[[environment.walls]]``: one row per normal force law, in :data:`WALLS`.

Each ``[[environment.walls]]`` table is one wall (:class:`rrarm.model.environment.Wall`): a point on its
surface, its outward normal, its stiffness, damping and friction; its ``type`` picks the law its normal force
follows. The reader (:mod:`rrarm.config.scenario`), ``--help``, the manual's table of keys and the JSON Schema
come from these rows, as for the controllers and references.
"""

from __future__ import annotations

from ..model.environment import DEFAULT_FRICTION_VELOCITY, WALL_LAW_ROWS, Wall
from .keys import Key
from .registry import BATCH_COMMAND, RUN_COMMAND, Backends, Builder, FileForm, Kind, Registry

__all__ = ["WALLS", "WALL_TYPE_KEY", "wall_keys"]

#: The wall kinds, by ``[[environment.walls]].type``; a wall without ``type`` is Kelvin-Voigt.
WALLS = Registry("environment.walls", default="kelvin_voigt")
#: The key that picks a wall's kind.
WALL_TYPE_KEY = Key("type", "string", "the wall's normal force law", default=WALLS.default, what="the force law")


def wall_keys(damping_unit: str) -> tuple[Key, ...]:
    """A wall's keys; the damping's unit is its law's."""
    return (
        Key("point", "pair", "a point of the wall's surface (x, y)", "m", what="(x, y) in m"),
        Key(
            "normal",
            "pair",
            "the wall's outward normal, pointing into free space (normalized)",
            "",
            what="a direction (x, y)",
        ),
        Key("stiffness", "number", "k, the wall's stiffness", "N/m", what="N/m, > 0"),
        Key("damping", "number", "c, the wall's damping", damping_unit, default=0.0, what=f"{damping_unit}, >= 0"),
        Key(
            "friction",
            "number",
            "mu, Coulomb friction along the wall, mu f_n tanh(v_t / v_s)",
            "",
            default=0.0,
            what="a number >= 0",
        ),
        Key(
            "friction_velocity",
            "number",
            "v_s, the smoothing speed of the friction",
            "m/s",
            default=DEFAULT_FRICTION_VELOCITY,
            what="m/s, > 0",
        ),
    )


def _wall_kind(name: str, title: str, doc: str) -> Kind:
    """A wall kind's row: the keys every wall takes (its damping in its law's unit), built into a Wall of its law."""
    return Kind(
        name=name,
        title=title,
        doc=doc,
        noun=f"a {title}",
        file=FileForm(
            settings=dict,
            keys=wall_keys(WALL_LAW_ROWS[name].damping_unit),
            required=("point", "normal", "stiffness"),
            required_hint="(the wall's surface, its normal and k)",
        ),
        builder=Builder(build=lambda params, **_: Wall(**params, law=name)),
        # Run by `rrarm run` (its adaptive integrator stopping at each onset and loss) and by the compiled batch
        # (the loop with walls, each onset and loss located inside its fixed step: rrarm.compiled.contact_loop).
        backends=Backends(paths=frozenset({RUN_COMMAND, BATCH_COMMAND})),
    )


WALLS.add(
    _wall_kind(
        "kelvin_voigt",
        "Kelvin-Voigt wall",
        "A spring and damper in parallel: f_n = max(0, k delta + c delta'), never pulling; contact ends where f_n "
        "reaches 0.",
    )
)
WALLS.add(
    _wall_kind(
        "hunt_crossley",
        "Hunt-Crossley wall",
        "Damping that grows with the penetration, f_n = max(0, k delta + c delta delta'): no force jump at impact, and "
        "no pull at release.",
    )
)
