"""The sweep file's format, declared once: its keys, the grid's and the Monte Carlo draws'.

No simulation is imported, so ``rrarm sweep --help`` and ``rrarm schema sweep``
read the same declarations as :func:`rrarm.studies.sweep.load_sweep` without
loading the compiled batch. The grid's keys are the loop's own
(:data:`VARIATION_KEYS`), relative errors of the arm's parameters, and every
numeric key of the kinds' rows (:func:`kind_grid_keys`): a sweep varies the
keys of its base's controller and reference kinds.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..analysis.identification import DEFAULT_CUTOFF_HZ, FRICTION_MODELS
from ..model.arm import ARM_PARAMETERS
from ..sim.loop import DEFAULT_FIXED_STEP as DEFAULT_BATCH_STEP
from ..kinds.keys import Key
from ..kinds.controllers import CONTROLLERS
from ..kinds.redundancy import REDUNDANCY_KEYS
from ..model.uncertainty import LINK_ERROR_PARAMETERS
from ..kinds.references import REFERENCES

__all__ = [
    "IDENTIFY_KEYS",
    "IdentifySettings",
    "IDENTIFY_FRICTION",
    "VARIATION_KEYS",
    "WALL_VARIATION_KEYS",
    "GRID_KEYS",
    "GRID_KEY_NAMES",
    "SWEEP_KEYS",
    "MONTE_CARLO_KEYS",
    "RELATIVE_KEYS",
    "LINK_RELATIVE_KEYS",
    "UNIFORM_KEYS",
    "ARM_VARIATION_PARAMETERS",
    "GRIDDABLE_TYPES",
    "kind_grid_keys",
    "sweepable_keys",
]

#: What a sweep may vary per run of the loop itself, with its doc and unit (the kinds' keys and ``model_<p>``,
#: ``plant_<p>`` beside them).
VARIATION_KEYS = {
    "torque_limit": ("saturation of both joints", "N m"),
    "noise_q_std_deg": ("standard deviation of the measured angles (the base needs a rate)", "deg"),
    "noise_qd_std_deg_s": ("standard deviation of the measured rates", "deg/s"),
    "noise_seed": ("seed of the measurement noise", ""),
}
#: What a sweep may vary of the base's wall (a base with one [[environment.walls]]): key -> (doc, unit, Wall field).
#: Such a base runs on the compiled batch's loop with walls (:mod:`rrarm.compiled.contact_loop`).
WALL_VARIATION_KEYS = {
    "wall_stiffness": ("the wall's stiffness k (a base with one wall)", "N/m", "stiffness"),
    "wall_damping": ("the wall's damping c (a base with one wall)", "N s/m", "damping"),
    "wall_friction": ("the wall's friction coefficient mu (a base with one wall)", "", "friction"),
}
#: The arm parameters a sweep may vary by a relative error (``model_<p>``, ``plant_<p>``): all, friction included.
ARM_VARIATION_PARAMETERS = ARM_PARAMETERS
#: The key types of a kind whose value a sweep may vary, one number per run.
GRIDDABLE_TYPES = ("number", "pair_or_number", "numbers_or_number")


def sweepable_keys(kind) -> tuple[Key, ...]:
    """The keys of a kind's row a sweep may vary, one number per run: its numeric keys, none of a kind whose
    settings are not a dataclass of their own (the excitation, designed as a whole)."""
    if not dataclasses.is_dataclass(kind.file.settings):
        return ()
    return tuple(key for key in kind.keys if key.type in GRIDDABLE_TYPES)


def kind_grid_keys() -> tuple[Key, ...]:
    """Every numeric key of every kind's row, once, as a grid key naming the kinds that take it."""
    owners: dict[str, list] = {}
    for registry in (CONTROLLERS, REFERENCES):
        for kind in registry:
            for key in sweepable_keys(kind):
                owners.setdefault(key.name, []).append((key, f"{kind.name} {registry.section}"))
    out = []
    for name, declared in owners.items():
        key = declared[0][0]
        both = (
            " (one value for both axes)"
            if key.type == "pair_or_number"
            else (" (one value for every entry)" if key.type == "numbers_or_number" else "")
        )
        units = {k.unit for k, _ in declared}
        unit = key.unit if len(units) == 1 else ""  # e.g. kp: 1/s^2 for a linearizing law, N/m for a PD
        where = ", ".join(f"{owner}{f' [{k.unit}]' if not unit and k.unit else ''}" for k, owner in declared)
        out.append(Key(name, "list_of_numbers", f"{key.doc}{both}; a key of the {where}", unit, what="values"))
    return tuple(out)


#: [grid]: every key a sweep may vary, each a list of values.
GRID_KEYS = (
    *(Key(name, "list_of_numbers", doc, unit, what="values") for name, (doc, unit) in VARIATION_KEYS.items()),
    *(Key(name, "list_of_numbers", doc, unit, what="values") for name, (doc, unit, _) in WALL_VARIATION_KEYS.items()),
    *kind_grid_keys(),
    *(
        Key(
            k.name,
            "list_of_numbers",
            f"{k.doc}; a key of [controller.redundancy] (3 to 7 links)",
            k.unit,
            what="values",
        )
        for k in REDUNDANCY_KEYS
        if k.type == "number"
    ),
    *(
        Key(
            f"{w}_{p}",
            "list_of_numbers",
            f"relative error of the {'controller model' if w == 'model' else 'plant'}'s {p} (0.2 = 20 % more)",
            what="values",
        )
        for w in ("model", "plant")
        for p in ARM_VARIATION_PARAMETERS
    ),
    *(
        Key(
            f"model_{p}",
            "list_of_numbers",
            f"an arm of 3 or more links: relative error of the controller model's link {p}, every link (0.2 = 20 % more)",
            what="values",
        )
        for p in LINK_ERROR_PARAMETERS
    ),
)
GRID_KEY_NAMES = tuple(k.name for k in GRID_KEYS)
#: The sweep file's own keys.
SWEEP_KEYS = (
    Key("name", "string", "names the output folder (default: the file's stem)", what="letters, digits, - _ ."),
    Key("base", "string", "the base scenario file, relative to this one", what="a path"),
    Key("step", "number", "RK4 step of the batch", "s", default=DEFAULT_BATCH_STEP, what="s, > 0"),
    Key("chunk_size", "integer", "runs per batch (and per Dask task)", default=2000, what="a whole number >= 1"),
    Key("grid", "table", "[grid]: every combination of the lists"),
    Key("monte_carlo", "table", "[monte_carlo]: seeded random draws"),
    Key(
        "identify",
        "table",
        "[identify]: identify the base parameters from each run's controller log (the base "
        "needs a controller rate): estimates, standard errors and z-scores per run",
    ),
)
#: [monte_carlo].
MONTE_CARLO_KEYS = (
    Key("draws", "integer", "number of runs", what="a whole number >= 1"),
    Key("seed", "integer", "seed of the draws", default=0, what="a whole number >= 0"),
    Key(
        "model_relative",
        "table",
        "[monte_carlo.model_relative]: p = x draws the model's p uniformly in [1 - x, 1 + x] times nominal",
    ),
    Key("plant_relative", "table", "[monte_carlo.plant_relative]: the plant's parameters, the same way"),
    Key(
        "noise_seed_per_draw",
        "boolean",
        "draw i measures with noise seed (base seed + i)",
        default=False,
        what="true or false",
    ),
    Key(
        "uniform",
        "table",
        "[monte_carlo.uniform]: key = [low, high] draws a key of the base's kinds (or "
        "torque_limit, a noise deviation) uniformly in [low, high]",
    ),
)
#: [monte_carlo.uniform]: the grid's keys but the relative errors, each as [low, high].
UNIFORM_KEYS = tuple(
    Key(k.name, "pair", f"[low, high] of: {k.doc}", k.unit, what="[low, high]")
    for k in GRID_KEYS
    if not k.name.startswith(("model_", "plant_")) and k.name != "noise_seed"
)
#: [monte_carlo.model_relative] and [monte_carlo.plant_relative].
RELATIVE_KEYS = tuple(
    Key(p, "number", f"half-width of the relative draw of {p}", what="a number in [0, 1)")
    for p in ARM_VARIATION_PARAMETERS
)
#: [monte_carlo.model_relative] over a base of 3 to 7 links: each link's parameter drawn on its own.
LINK_RELATIVE_KEYS = tuple(
    Key(p, "number", f"half-width of the relative draw of each link's {p} (an arm of 3 to 7 links)", what="[0, 1)")
    for p in LINK_ERROR_PARAMETERS
)


# ---------------------------------------------------------------- [identify]: each run identified from its log

#: What ``[identify].friction`` may say: "auto" chooses by the data (smallest BIC), as ``rrarm identify``.
IDENTIFY_FRICTION = ("auto", *FRICTION_MODELS)
#: The keys of ``[identify]``.
IDENTIFY_KEYS = (
    Key(
        "friction",
        "string",
        "the friction model to fit (auto: the one the data support)",
        default="auto",
        choices=IDENTIFY_FRICTION,
        what="the friction model",
    ),
    Key("cutoff_hz", "number", "the low-pass filter's cut-off", "Hz", default=DEFAULT_CUTOFF_HZ, what="Hz, > 0"),
)


@dataclass(frozen=True)
class IdentifySettings:
    """How each run is identified: the friction model ("auto" or one of them) and the filter's cut-off [Hz]."""

    friction: str = "auto"
    cutoff_hz: float = DEFAULT_CUTOFF_HZ
