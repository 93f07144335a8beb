"""The sweep file's format, declared once: its keys, the grid's and the Monte Carlo draws'.

A light module (no simulation imported), so ``rrarm sweep --help`` and
``rrarm schema sweep`` read the same declarations as :func:`rrarm.app.sweep.load_sweep`
without loading the compiled batch.
"""

from __future__ import annotations

from ..model.arm import RIGID_BODY_PARAMETERS
from ..sim.loop import DEFAULT_FIXED_STEP as DEFAULT_BATCH_STEP
from .config import Key

__all__ = ["VARIATION_KEYS", "GRID_KEYS", "GRID_KEY_NAMES", "SWEEP_KEYS", "MONTE_CARLO_KEYS", "RELATIVE_KEYS"]

#: What a sweep may vary per run, with its doc and unit, beside ``model_<p>`` and ``plant_<p>`` (relative errors
#: of arm parameters).
VARIATION_KEYS = {
    "wn": ("natural frequency of both error axes", "rad/s"),
    "zeta": ("damping ratio of both error axes", ""),
    "radius": ("radius of the circle", "m"),
    "omega": ("angular speed of the circle", "rad/s"),
    "torque_limit": ("saturation of both joints", "N m"),
    "damping": ("lambda_max of the damped singularity policy", "m"),
    "damping_band": ("band of the damped singularity policy", "m"),
    "noise_q_std_deg": ("standard deviation of the measured angles (the base needs a rate)", "deg"),
    "noise_qd_std_deg_s": ("standard deviation of the measured rates", "deg/s"),
    "noise_seed": ("seed of the measurement noise", ""),
}

#: [grid]: every key a sweep may vary, each a list of values.
GRID_KEYS = (*(Key(name, "list_of_numbers", doc, unit, what="values") for name, (doc, unit) in VARIATION_KEYS.items()),
             *(Key(f"{w}_{p}", "list_of_numbers", f"relative error of the {'controller model' if w == 'model' else 'plant'}"
                   f"'s {p} (0.2 = 20 % more)", what="values") for w in ("model", "plant")
               for p in RIGID_BODY_PARAMETERS))  # fmt: skip
GRID_KEY_NAMES = tuple(k.name for k in GRID_KEYS)
#: The sweep file's own keys.
SWEEP_KEYS = (
    Key("name", "string", "names the output folder (default: the file's stem)", what="letters, digits, - _ ."),
    Key("base", "string", "the base scenario file, relative to this one", what="a path"),
    Key("step", "number", "RK4 step of the batch", "s", default=DEFAULT_BATCH_STEP, what="s, > 0"),
    Key("chunk_size", "integer", "runs per batch (and per Dask task)", default=2000, what="a whole number >= 1"),
    Key("grid", "table", "[grid]: every combination of the lists"),
    Key("monte_carlo", "table", "[monte_carlo]: seeded random draws"),
)  # fmt: skip
#: [monte_carlo].
MONTE_CARLO_KEYS = (
    Key("draws", "integer", "number of runs", what="a whole number >= 1"),
    Key("seed", "integer", "seed of the draws", default=0, what="a whole number >= 0"),
    Key("model_relative", "table", "[monte_carlo.model_relative]: p = x draws the model's p uniformly in "
                                   "[1 - x, 1 + x] times nominal"),
    Key("plant_relative", "table", "[monte_carlo.plant_relative]: the plant's parameters, the same way"),
    Key("noise_seed_per_draw", "boolean", "draw i measures with noise seed (base seed + i)", default=False,
        what="true or false"),
)  # fmt: skip
#: [monte_carlo.model_relative] and [monte_carlo.plant_relative].
RELATIVE_KEYS = tuple(Key(p, "number", f"half-width of the relative draw of {p}", what="a number in [0, 1)")
                      for p in RIGID_BODY_PARAMETERS)  # fmt: skip

