"""Parameter sweeps: a base scenario, then a grid or seeded Monte Carlo draws, run in batches.

A sweep file (TOML)::

    name = "gains"
    base = "../vertical.toml"        # a scenario file, relative to this one
    step = 1e-3                      # RK4 step [s]; optional
    chunk_size = 2000                # runs per batch (and per Dask task); optional

    [grid]                           # every combination of the lists
    wn = [2.0, 4.0, 6.0]             # rad/s
    zeta = [0.5, 1.0]

    # or
    [monte_carlo]
    draws = 10000
    seed = 1
    noise_seed_per_draw = false      # true: draw i measures with noise seed (base seed + i)
    [monte_carlo.model_relative]     # the controller's model: uniform in [1 - x, 1 + x] times nominal
    m1 = 0.2
    [monte_carlo.plant_relative]     # the plant's parameters, the same way
    m2 = 0.1

Grid keys: every numeric key of the base's controller and reference kinds
(their rows declare them: ``wn``, ``zeta``, ``kd``, ``damping`` of the
exercise's law, ``sliding_gain`` and ``adaptation_gain`` of the adaptive
laws, ``radius`` and ``omega`` of a circle, ...; one value per run sets both
axes), ``torque_limit`` (N m, both joints), ``noise_q_std_deg``,
``noise_qd_std_deg_s`` and ``noise_seed`` (measurement noise; the base needs
a controller rate), and ``model_<p>`` or ``plant_<p>`` for a relative error
of arm parameter ``<p>``, friction included (e.g. ``model_m2 = [-0.2, 0.0,
0.2]``). Each value is checked as a scenario file giving it would be. The
base scenario may use only what the batch path runs
(:data:`rrarm.studies.paths.BATCH`: every kind, with any of the loop's
conditions, walls and the interaction laws); anything else is refused naming
its key. A base with walls (``[[environment.walls]]``) runs on the loop with
walls (:mod:`rrarm.compiled.contact_loop`, each onset and loss located inside
its step), records what a sweep of walls records of each run
(:func:`rrarm.studies.wall_sweeps.contact_metrics`) and may also vary its
one wall's ``wall_stiffness``, ``wall_damping`` and ``wall_friction``.

Runs are split into chunks of ``chunk_size``; each chunk is one
:func:`simulate_batch` call, locally or as a task on a Dask cluster. Every run
depends only on its own parameters, so the table is the same to the last bit
whichever way it is computed. A sweep too big to keep (its runs' error norms
over time) or to finish in hours is refused before it starts, with the
estimate.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..analysis.metrics import METRIC_COLUMNS, error_envelope, settled_by, steady_state_window
from ..analysis.verdict_table import CheckTally, verdict_columns
from ..control.references import reference_workspace_problem
from ..sim.limits import sample_count
from ..compiled.throughput import batch_seconds
from .batch_verdicts import judge_batch
from .batch_runs import DEFAULT_BATCH_STEP, batch_kernel, batch_spec, kind_variation_keys, vary_kinds
from ..kinds.keys import FieldError, did_you_mean
from ..config.toml import Table, read_toml
from .sweep_time import identified, judged
from .identification_sweep import IDENTIFY_KEYS, IdentifySettings, identification_spread, identify_runs
from ..config.sweep_format import (
    ARM_VARIATION_PARAMETERS,
    GRID_KEY_NAMES,
    GRID_KEYS,
    MONTE_CARLO_KEYS,
    RELATIVE_KEYS,
    SWEEP_KEYS,
    UNIFORM_KEYS,
    VARIATION_KEYS,
    WALL_VARIATION_KEYS,
)
from .paths import BATCH, require_path
from .wall_sweeps import check_points, wall_problem
from ..config.planar_scenario import PlanarScenario
from ..model.uncertainty import LINK_ERROR_PARAMETERS
from ..config.scenario import Scenario, ScenarioError, load_scenario
from .planar_sweep import PlanarSweep, load_planar_sweep

__all__ = [
    "Sweep",
    "SweepResult",
    "load_sweep",
    "sweep_parameters",
    "run_sweep",
    "MAX_SWEEP_RUNS",
    "MAX_KEPT_ERROR_SAMPLES",
    "SWEEP_METRICS",
    "fallback_notice",
]

#: Most runs one sweep may have (10 s runs at 1 ms take about 80 minutes on two cores at this many).
MAX_SWEEP_RUNS = 1_000_000
#: Most |e| samples a sweep keeps for its error envelope (8 bytes each: 2 GB).
MAX_KEPT_ERROR_SAMPLES = 250_000_000
#: The per-run metrics a sweep's table gives, as columns (:data:`rrarm.analysis.metrics.METRIC_COLUMNS`).
SWEEP_METRICS = {
    name: METRIC_COLUMNS[name]
    for name in (
        "settling_time_s",
        "final_error_m",
        "steady_state_rms_error_m",
        "max_error_m",
        "peak_torque1_n_m",
        "peak_torque2_n_m",
        "steady_peak_torque1_n_m",
        "steady_peak_torque2_n_m",
        "saturation1",
        "saturation2",
        "min_abs_det_j_m2",
        "min_singular_value_m",
        "damping_active_fraction",
    )
}


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: the base scenario and how runs vary from it."""

    name: str
    base: Scenario
    grid: dict = field(default_factory=dict)
    draws: int = 0
    seed: int = 0
    model_relative: dict = field(default_factory=dict)
    plant_relative: dict = field(default_factory=dict)
    noise_seed_per_draw: bool = False
    uniform: dict = field(default_factory=dict)
    step: float = DEFAULT_BATCH_STEP
    chunk_size: int = 2000
    source: str | None = None
    identify: IdentifySettings | None = None

    @property
    def kind(self) -> str:
        """ "grid" or "monte_carlo"."""
        return "grid" if self.grid else "monte_carlo"

    @property
    def kernel(self) -> str:
        """The compiled kernel its runs take ("vectorized", "rows" or "contact",
        :func:`rrarm.studies.batch_runs.batch_kernel`)."""
        return batch_kernel(self.base)

    @property
    def n_runs(self) -> int:
        """How many runs the sweep has."""
        return math.prod(len(v) for v in self.grid.values()) if self.grid else self.draws

    def unit_of(self, key: str) -> str:
        """The unit of a varied key, as its declaration states it ("" for none, or a relative error).

        Parameters
        ----------
        key : str
            A key of :attr:`grid` (or a Monte Carlo's uniform draw).
        """
        if key in WALL_VARIATION_KEYS or key in VARIATION_KEYS:
            unit = (WALL_VARIATION_KEYS.get(key) or VARIATION_KEYS[key])[1]
        elif key in (kinds := kind_variation_keys(self.base)):
            unit = kinds[key][1].unit
        else:
            unit = ""
        if key == "wall_damping":  # its unit is the wall's law's
            from ..model.environment import WALL_LAW_ROWS

            unit = WALL_LAW_ROWS[self.base.environment.walls[0].law].damping_unit
        return unit


def _fail(origin, key, message):
    raise ScenarioError(f"{origin}: {key}: {message}")


def _zero_parameter(base: Scenario, which: str, name: str) -> str | None:
    """Why a relative error of ``name`` of the base's plant or model means nothing (it is 0), else None."""
    arm = base.arm_hat if which == "model" else base.plant
    if getattr(arm, name) == 0.0:
        table = "[controller.model]" if which == "model" else "[arm]"
        return f"the base's {name} is 0, so a relative error of it is 0 too; give {table}.{name} a value in the base"
    return None


def _relative_table(table: Table, base: Scenario, which: str) -> dict:
    """A [monte_carlo.*_relative] table: parameter = half-width in [0, 1)."""
    two_link = {"com": "r1, r2", "mass": "m1, m2", "inertia": "iz1, iz2", "fv": "fv1, fv2", "fc": "fc1, fc2"}
    for key in table.data:
        if key in LINK_ERROR_PARAMETERS:  # an n-link base's link parameter, on a two-link one
            table.fail(
                key,
                f"is a link parameter of an arm of 3 or more links; on this two-link arm give {two_link[key]} "
                f"(its keys: {', '.join(ARM_VARIATION_PARAMETERS)})",
            )
    table.allowed = ARM_VARIATION_PARAMETERS
    out = table.read_keys(RELATIVE_KEYS)
    for key, value in out.items():
        if not 0.0 <= value < 1.0:
            table.fail(key, f"must be a number in [0, 1), got {table.data[key]!r}")
        problem = _zero_parameter(base, which, key)
        if problem:
            table.fail(key, problem)
    table.finish()
    return out


def _uniform_table(table: Table, base: Scenario, origin) -> dict:
    """A [monte_carlo.uniform] table: key = [low, high], each end a value the base can take."""
    own = (*VARIATION_KEYS, *kind_variation_keys(base), *(WALL_VARIATION_KEYS if base.environment is not None else ()))
    table.allowed = tuple(k for k in own if k != "noise_seed")
    for key in table.data:
        if key not in table.allowed:
            table.fail(
                key,
                f"not a key of the base's kinds or the loop{did_you_mean(key, table.allowed)}; this base's keys: "
                f"{', '.join(table.allowed)}",
            )
    out = table.read_keys(tuple(k for k in UNIFORM_KEYS if k.name in table.allowed))
    table.finish()
    for key, (low, high) in out.items():
        if not low < high:
            table.fail(key, f"must be [low, high] with low < high, got {[low, high]}")
        for value in (low, high):
            try:
                _check_grid_value(origin, base, key, value)
            except ScenarioError as exc:
                table.fail(key, str(exc).split(": ", 2)[-1])
    return out


def _check_kind_value(origin, base: Scenario, key: str, value: float):
    """Fail, naming the key, where a value of a kind's key makes a scenario its kind refuses or cannot track."""
    where = f"[grid].{key}"
    try:
        varied = vary_kinds(base, {key: value})
    except FieldError as exc:  # the kind's own message, with the value where it does not quote it
        _fail(origin, where, exc.message if "got" in exc.message else f"{value!r}: {exc.message}")
    if varied.reference is not base.reference:
        problem = reference_workspace_problem(
            base.plant, varied.reference, base.simulation.duration, base.singularity_threshold
        )
        if problem:
            _fail(origin, where, f"{value!r}: {problem}")


def _check_grid_value(origin, base: Scenario, key: str, value: float):
    """Fail, naming the key, where one grid value would make an invalid run of ``base``."""
    where = f"[grid].{key}"
    if key in kind_variation_keys(base):
        _check_kind_value(origin, base, key, value)
        return
    if key in WALL_VARIATION_KEYS:
        problem = wall_problem(base, key, value)
        if problem:
            _fail(origin, where, problem)
        return
    if key == "torque_limit" and not value > 0.0:
        _fail(origin, where, f"every value must be > 0 (N m), got {value!r}")
    if key in ("noise_q_std_deg", "noise_qd_std_deg_s", "noise_seed") and not value >= 0.0:
        _fail(origin, where, f"every value must be >= 0, got {value!r}")
    if key == "noise_seed" and value != int(value):
        _fail(origin, where, f"every value must be a whole number, got {value!r}")
    if key.startswith("noise_") and base.controller.rate is None:
        _fail(origin, where, "measurement noise needs sampled-data control: set [controller].rate in the base")
    if key.startswith(("model_", "plant_")):
        which, name = key.split("_", 1)
        arm = base.arm_hat if which == "model" else base.plant
        problem = _zero_parameter(base, which, name)
        if problem:
            _fail(origin, where, problem)
        try:
            dataclasses.replace(arm, **{name: getattr(arm, name) * (1.0 + value)})
        except ValueError as exc:
            _fail(origin, where, f"a relative error of {value!r} gives an invalid arm: {exc}")


def _check_size(origin, sweep_key, base: Scenario, n_runs: int, step: float):
    """Refuse, with the estimate, a sweep too big to keep or to run."""
    samples = sample_count(base.simulation.duration, base.simulation.output_rate)
    steps = base.simulation.duration / step
    if n_runs > MAX_SWEEP_RUNS:
        _fail(
            origin,
            sweep_key,
            f"{n_runs:.3g} runs (about {batch_seconds(n_runs, steps, kernel=batch_kernel(base))} "
            "on two cores); a sweep has "
            f"at most {MAX_SWEEP_RUNS:,}: fewer values or draws",
        )
    if float(n_runs) * samples > MAX_KEPT_ERROR_SAMPLES:
        _fail(
            origin,
            sweep_key,
            f"{n_runs:,} runs x {samples:,} samples of |e| would keep "
            f"{8.0 * n_runs * samples / 1e9:.3g} GB for the error envelope; at most "
            f"{8 * MAX_KEPT_ERROR_SAMPLES / 1e9:g} GB: fewer runs, or a lower output_rate or "
            "a shorter duration in the base",
        )


def load_sweep(path) -> Sweep | PlanarSweep:
    """Read and validate a sweep file through :data:`SWEEP_KEYS`; see the module docstring (a base of 3 to 7
    links: :func:`rrarm.studies.planar_sweep.load_planar_sweep`).

    Raises
    ------
    ScenarioError
        One line naming the key, as for scenario files.
    """
    path = Path(path)
    origin = str(path)
    top = Table(read_toml(path, ScenarioError, what="a sweep .toml file"), "", origin, ScenarioError)
    top.allowed = tuple(k.name for k in SWEEP_KEYS)
    options = top.read_keys(SWEEP_KEYS)
    if "base" not in options:
        top.fail("base", "missing value: the path of the base scenario file (relative to this file)")
    base = load_scenario(path.parent / options["base"])
    name = options.get("name", path.stem)
    if not name or not all(ch.isalnum() or ch in "-_." for ch in name):
        top.fail("name", f"must be letters, digits, '-', '_' or '.', got {name!r}")
    if isinstance(base, PlanarScenario):  # a grid of whole runs, each as rrarm run runs it
        return load_planar_sweep(path, top, base, name)
    require_path(base, BATCH)
    step = options.get("step", DEFAULT_BATCH_STEP)
    if not step > 0:
        top.fail("step", f"must be a number > 0 s, got {step!r}")
    for what, period in (
        ("the base's duration", base.simulation.duration),
        ("the base's output period 1/output_rate", 1.0 / base.simulation.output_rate),
        *((("the base's control period 1/rate", 1.0 / base.controller.rate),) if base.controller.rate else ()),
    ):
        count = round(period / step)
        if count < 1 or abs(count * step - period) > 1e-9 * max(1.0, period):
            top.fail("step", f"{what} ({period:g} s) must be a whole number of steps of {step:g} s")
    chunk = options.get("chunk_size", 2000)
    if chunk < 1:
        top.fail("chunk_size", f"must be a whole number >= 1, got {chunk!r}")
    if top.has("grid") == top.has("monte_carlo"):
        _fail(origin, "[grid] or [monte_carlo]", "give exactly one of the two")
    grid, draws, seed, model_rel, plant_rel, per_draw, uniform = {}, 0, 0, {}, {}, False, {}
    if top.has("grid"):
        table = top.sub("grid")
        own = kind_variation_keys(base)
        walls = tuple(WALL_VARIATION_KEYS) if base.environment is not None else ()
        table.allowed = (*VARIATION_KEYS, *own, *walls, "model_<p>", "plant_<p>")
        if not table.data:
            table.fail(None, "must be a table of key = [values]")
        for key in table.data:
            if key in WALL_VARIATION_KEYS and base.environment is None:
                table.fail(key, "the base has no [[environment.walls]]: wall_* keys vary a base's wall")
            if (
                key in GRID_KEY_NAMES
                and not key.startswith(("model_", "plant_"))
                and key not in VARIATION_KEYS
                and key not in own
                and key not in walls
            ):
                kinds = f"the base's {base.controller.type} controller and {type(base.reference).__name__} reference"
                table.fail(
                    key,
                    f"not a key of {kinds}{did_you_mean(key, table.allowed)}; this base's keys: "
                    f"{', '.join(table.allowed)}",
                )
            if key not in GRID_KEY_NAMES:
                table.fail(
                    key, f"unknown key{did_you_mean(key, table.allowed)}; allowed keys: {', '.join(table.allowed)}"
                )
            if key.startswith(("model_", "plant_")) and key.partition("_")[2] not in ARM_VARIATION_PARAMETERS:
                table.fail(  # model_mass and the like: the link errors of an arm of 3 or more links
                    key,
                    f"varies a link parameter of an arm of 3 or more links; this two-link base's model_<p> and "
                    f"plant_<p> take p in {', '.join(ARM_VARIATION_PARAMETERS)}",
                )
        values = table.read_keys(GRID_KEYS)
        _check_size(origin, "[grid]", base, math.prod(len(v) for v in values.values()), step)
        for key in table.data:  # the file's order: the last key varies fastest
            grid[key] = list(values[key])
            for value in grid[key]:
                _check_grid_value(origin, base, key, value)
    else:
        mc = top.sub("monte_carlo")
        mc.allowed = tuple(k.name for k in MONTE_CARLO_KEYS)
        params = mc.read_keys(MONTE_CARLO_KEYS)
        draws, seed = params.get("draws"), params.get("seed", 0)
        if draws is None or draws < 1:
            mc.fail("draws", f"missing value or not a whole number >= 1: {draws!r}")
        _check_size(origin, "[monte_carlo].draws", base, draws, step)
        if seed < 0:
            mc.fail("seed", f"must be a whole number >= 0, got {seed!r}")
        per_draw = params.get("noise_seed_per_draw", False)
        if per_draw and base.noise is None:
            mc.fail("noise_seed_per_draw", "the base scenario has no [noise] to seed")
        model_rel = _relative_table(mc.sub("model_relative"), base, "model") if mc.has("model_relative") else {}
        plant_rel = _relative_table(mc.sub("plant_relative"), base, "plant") if mc.has("plant_relative") else {}
        uniform = _uniform_table(mc.sub("uniform"), base, origin) if mc.has("uniform") else {}
        mc.finish()
        if not model_rel and not plant_rel and not per_draw and not uniform:
            mc.fail(
                None, "missing value: model_relative, plant_relative, uniform or noise_seed_per_draw says what to draw"
            )
    identify = None
    if top.has("identify") and base.environment is not None:
        top.fail(
            "identify",
            "identification's model has no term for the walls' force on the tip: drop [identify] or the walls",
        )
    if top.has("identify"):
        table = top.sub("identify")
        table.allowed = tuple(k.name for k in IDENTIFY_KEYS)
        settings = table.read_keys(IDENTIFY_KEYS)
        table.finish()
        if base.controller.rate is None:
            table.fail(None, "identification reads each run's controller log: set [controller].rate in the base")
        if not settings.get("cutoff_hz", 1.0) > 0:
            table.fail("cutoff_hz", f"must be > 0 Hz, got {settings['cutoff_hz']!r}")
        identify = IdentifySettings(**settings)
    top.finish()
    sweep = Sweep(
        name=name,
        base=base,
        grid=grid,
        draws=draws,
        seed=seed,
        model_relative=model_rel,
        plant_relative=plant_rel,
        noise_seed_per_draw=per_draw,
        uniform=uniform,
        step=float(step),
        chunk_size=chunk,
        source=origin,
        identify=identify,
    )
    if base.environment is not None:  # every combination's scenario, as its kind reads it (a Routh-Hurwitz limit)
        check_points(origin, base, _points(sweep_parameters(sweep)), "[grid]" if grid else "[monte_carlo]")
    return sweep


def _points(params: dict) -> list[dict]:
    """The per-run values of a sweep's parameters, one dict per run."""
    n = len(next(iter(params.values())))
    return [{k: float(v[i]) for k, v in params.items()} for i in range(n)]


def sweep_parameters(sweep: Sweep) -> dict[str, np.ndarray]:
    """The varied parameters of every run, one array of length N per name.

    Grid: the Cartesian product in the file's key order (the last key varies
    fastest). Monte Carlo: ``model_<p>``/``plant_<p>`` relative errors drawn
    uniformly from the seeded generator, in sorted key order, then the
    ``[monte_carlo.uniform]`` keys in [low, high], in sorted key order; with
    ``noise_seed_per_draw``, ``noise_seed`` = the base's seed + the draw's index.
    """
    if sweep.grid:
        keys = list(sweep.grid)
        combos = np.array(list(itertools.product(*(sweep.grid[k] for k in keys))), dtype=float)
        params = {k: combos[:, j] for j, k in enumerate(keys)}
        if "noise_seed" in params:
            params["noise_seed"] = params["noise_seed"].astype(np.int64)
        return params
    rng = np.random.default_rng(sweep.seed)
    params = {}
    for prefix, table in (("model", sweep.model_relative), ("plant", sweep.plant_relative)):
        for key in sorted(table):
            params[f"{prefix}_{key}"] = rng.uniform(-table[key], table[key], sweep.draws)
    # After the relative errors, so that adding a uniform draw leaves theirs as they were.
    for key in sorted(sweep.uniform):
        low, high = sweep.uniform[key]
        params[key] = rng.uniform(low, high, sweep.draws)
    if sweep.noise_seed_per_draw:
        params["noise_seed"] = sweep.base.noise.seed + np.arange(sweep.draws, dtype=np.int64)
    return params


class ChunkOutcome(NamedTuple):
    """One chunk of a batch sweep: its table columns, its runs' verdicts and |e| over time."""

    metrics: dict
    verdicts: list
    tally: CheckTally
    error_norm: np.ndarray
    t: np.ndarray


class SimulatedChunk(NamedTuple):
    """A chunk's runs as the compiled batch left them, before they are measured and judged."""

    batch: object
    spec: object
    every: int


def _simulate_chunk(base: Scenario, params: dict, step: float, identify: IdentifySettings | None) -> SimulatedChunk:
    """One chunk of runs simulated in one batch, its states kept for the verdicts (freed with the chunk)."""
    n = len(next(iter(params.values())))
    spec = dataclasses.replace(batch_spec(base, params, n, step=step), keep_samples=True)
    every = 1
    if identify is not None:  # one sample per tick: each run's controller log
        spec = dataclasses.replace(spec, output_rate=base.controller.rate)
        every = max(1, round(base.controller.rate / base.simulation.output_rate))
    return SimulatedChunk(spec.simulate(), spec, every)


def _judge_chunk(base: Scenario, params: dict, simulated: SimulatedChunk, identify: IdentifySettings | None):
    """A simulated chunk's table columns, each run identified (an [identify] sweep) and judged as ``rrarm run``
    judges its point."""
    batch, every = simulated.batch, simulated.every
    metrics = {"success": batch.success, "status": batch.status}
    if base.environment is None:  # against walls the verdict's rows bring the contact's instead (as rrarm run's)
        for name, column in SWEEP_METRICS.items():
            metrics[name] = column.of(batch.metrics)
        # The larger joint's: what a torque budget is set by, one number per run for the maps.
        metrics["peak_torque_n_m"] = np.fmax(metrics["peak_torque1_n_m"], metrics["peak_torque2_n_m"])
    n_runs = len(batch.success)
    if identify is not None:
        with identified(base, n_runs):  # timed, for the next sweep's quote
            metrics.update(identify_runs(batch, simulated.spec, base, identify))
    # Judged at the base's own output rate (an identification sweep samples each tick), as rrarm run samples it.
    with judged(base, n_runs):
        verdicts, tally = judge_batch(base, params, batch, every=every)
    return ChunkOutcome(metrics, verdicts, tally, batch.error_norm[:, ::every], batch.t[::every])


def _run_chunk(base: Scenario, params: dict, step: float, identify: IdentifySettings | None = None) -> ChunkOutcome:
    """One chunk of runs: simulated in one batch, measured, and each judged (a Dask task)."""
    return _judge_chunk(base, params, _simulate_chunk(base, params, step, identify), identify)


def _run_chunks_here(sweep: Sweep, chunks: list, bounds: list, progress) -> list:
    """Every chunk in this process, the next one simulated while the last is judged.

    The compiled loop runs on its own threads without the GIL while this thread judges the chunk before it in
    Python: the two overlap, where one after the other the verdicts would add their time to the simulation's.
    """
    from concurrent.futures import ThreadPoolExecutor

    base, n, outcomes = sweep.base, bounds[-1][1], []
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="rrarm-sweep") as simulator:
        pending = simulator.submit(_simulate_chunk, base, chunks[0], sweep.step, sweep.identify)
        for k, ((_, b), chunk) in enumerate(zip(bounds, chunks)):
            simulated = pending.result()
            if k + 1 < len(chunks):
                pending = simulator.submit(_simulate_chunk, base, chunks[k + 1], sweep.step, sweep.identify)
            outcomes.append(_judge_chunk(base, chunk, simulated, sweep.identify))
            del simulated  # its states: at most two chunks' are held at once
            if progress is not None:
                progress(b, n)
    return outcomes


#: The columns of a sweep's table that are not figures (the summary gives no quantiles of them).
_TEXT_COLUMNS = (
    "success",
    "status",
    "verdict",
    "failed_checks",
    "identified",
    "friction_model",
    "identification_problem",
)


@dataclass(frozen=True, eq=False)
class SweepResult:
    """Every run's varied parameters and metrics, and the error norms over time.

    Attributes
    ----------
    sweep : Sweep
    parameters : dict of str to ndarray, shape (N,)
    metrics : dict of str to ndarray, shape (N,)
    t : ndarray, shape (K,)
        The samples of ``error_norm`` [s].
    error_norm : ndarray, shape (N, K)
        |e| of each run at each sample [m]; NaN after a run stopped.
    started, finished : datetime or None
        When the runs started and finished (UTC), for the folder's provenance.
    check_units : dict
        Each check's unit (its ``check_<name>`` column's), for the data dictionary.
    checks : dict
        How many runs each verdict and each check gave (:meth:`rrarm.analysis.verdict_table.CheckTally.summary`).
    """

    sweep: Sweep
    parameters: dict
    metrics: dict
    t: np.ndarray
    error_norm: np.ndarray
    started: datetime | None = None
    finished: datetime | None = None
    check_units: dict = field(default_factory=dict)
    checks: dict = field(default_factory=dict)

    def error_envelope(self) -> dict[str, np.ndarray]:
        """The error norm's quantiles over the runs at each sample: what the envelope figure draws.

        Returns
        -------
        dict of str to ndarray, shape (K,)
            As :func:`rrarm.analysis.metrics.error_envelope`.
        """
        return error_envelope(self.t, self.error_norm)

    @property
    def kernel(self) -> str:
        """The compiled kernel its runs took: "vectorized", "rows" or "contact" (:attr:`Sweep.kernel`)."""
        return self.sweep.kernel

    @property
    def n_runs(self) -> int:
        """N."""
        return len(self.metrics["success"])

    def table(self) -> tuple[list[str], list[list]]:
        """Header and rows of the per-run table: run index, parameters, metrics."""
        header = ["run", *self.parameters, *self.metrics]
        columns = [v.tolist() for v in self.parameters.values()] + [
            np.asarray(m).tolist() for m in self.metrics.values()
        ]
        rows = [[i, *(column[i] for column in columns)] for i in range(self.n_runs)]
        return header, rows

    @property
    def settled_by(self) -> float:
        """The latest settling time [s] that counts as settled (:func:`rrarm.analysis.metrics.settled_by`)."""
        base = self.sweep.base
        duration = base.simulation.duration
        return float(settled_by(duration, steady_state_window(duration, base.verification.steady_state_window)))

    def settled(self) -> np.ndarray:
        """Which runs settled as a single run's verdict counts it (:attr:`LoopMetrics.settled`), shape (N,)."""
        if "settling_time_s" not in self.metrics:
            return np.zeros(self.n_runs, dtype=bool)
        completed = np.asarray(self.metrics["success"], dtype=bool)
        return completed & (np.asarray(self.metrics["settling_time_s"], dtype=float) <= self.settled_by)

    def summary(self) -> dict:
        """Counts and quantiles of each metric (finite values), JSON-ready."""
        out = {
            "name": self.sweep.name,
            "kind": self.sweep.kind,
            "runs": self.n_runs,
            "succeeded": int(np.sum(self.metrics["success"])),
            "parameters": list(self.parameters),
            # Read with the data dictionary (runs.columns.json): model_m1 = 0.2 is a model 20 % heavy, not 0.2 kg.
            "relative_error_parameters": [k for k in self.parameters if k.startswith(("model_", "plant_"))],
            "base": self.sweep.base.name,
            "base_source": self.sweep.base.source,
            "step_s": self.sweep.step,
            "seed": self.sweep.seed if self.sweep.kind == "monte_carlo" else None,
            "provenance": "provenance.json",
        }
        out["kernel"] = self.kernel
        # How many runs passed, and how many each check passed, failed or could not judge (and why).
        out.update(self.checks)
        if self.sweep.identify is not None:
            from ..model.regressor import base_parameters

            constant = not any(k.startswith("plant_") for k in self.parameters)
            out["identification"] = identification_spread(
                self.metrics, base_parameters(self.sweep.base.plant) if constant else None
            )
        for key, values in self.metrics.items():
            if key in _TEXT_COLUMNS:
                continue
            finite = np.asarray(values, dtype=float)
            finite = finite[np.isfinite(finite)]
            out[key] = (
                None
                if finite.size == 0
                else {
                    q: float(np.quantile(finite, p))
                    for q, p in (("min", 0), ("p05", 0.05), ("median", 0.5), ("p95", 0.95), ("max", 1))
                }
            )
            if key == "settling_time_s":
                out["never_settled"] = int(np.sum(~np.isfinite(np.asarray(values, dtype=float))))
                settled = self.settled()
                out["settled"] = int(np.sum(settled))
                out["settled_rule"] = f"|e| within the tolerance from at most {self.settled_by:g} s to the end"
                times = np.asarray(values, dtype=float)[settled]
                out["settled_settling_time_s"] = (
                    {"median": float(np.median(times)), "p95": float(np.quantile(times, 0.95))} if times.size else None
                )
        return out


def fallback_notice(sweep: Sweep, *, compiled: bool | None = None) -> str | None:
    """One line for a sweep about to run without the compiled batch: why, and how long it will take; else None.

    Parameters
    ----------
    sweep : Sweep
    compiled : bool, optional
        Whether the compiled kernel loads (default: :data:`rrarm.sim.jit.NUMBA_AVAILABLE`).
    """
    from ..sim.jit import NUMBA_AVAILABLE, NUMBA_PROBLEM

    if NUMBA_AVAILABLE if compiled is None else compiled:
        return None
    steps = sweep.base.simulation.duration / sweep.step
    slow, fast = (batch_seconds(sweep.n_runs, steps, compiled=c, kernel=sweep.kernel) for c in (False, True))
    return (
        f"the compiled batch is not available ({NUMBA_PROBLEM or 'numba could not be loaded'}); its plain-Python "
        f"fallback runs these {sweep.n_runs:,} runs in about {slow} (compiled: about {fast}): install numba "
        "(pip install numba) to run at full speed"
    )


def run_sweep(sweep: Sweep, *, progress=None, client=None) -> SweepResult:
    """Run every run of a sweep, in chunks, locally or on a Dask cluster.

    Parameters
    ----------
    sweep : Sweep
    progress : callable, optional
        ``progress(runs_done, runs_total)`` after each chunk.
    client : dask.distributed.Client, optional
        Run the chunks as tasks on this cluster; the result is identical.

    Returns
    -------
    SweepResult
    """
    started = datetime.now(timezone.utc)
    params = sweep_parameters(sweep)
    n = len(next(iter(params.values())))
    bounds = [(a, min(a + sweep.chunk_size, n)) for a in range(0, n, sweep.chunk_size)]
    chunks = [{k: v[a:b] for k, v in params.items()} for a, b in bounds]
    if client is None:
        outcomes = _run_chunks_here(sweep, chunks, bounds, progress)
    else:
        from dask.distributed import as_completed

        futures = [
            client.submit(_run_chunk, sweep.base, chunk, sweep.step, sweep.identify, pure=False) for chunk in chunks
        ]
        index = {f.key: i for i, f in enumerate(futures)}
        results, done = [None] * len(futures), 0
        for future in as_completed(futures):
            i = index[future.key]
            results[i] = future.result()
            done += bounds[i][1] - bounds[i][0]
            if progress is not None:
                progress(done, n)
        outcomes = results
    metrics = {k: np.concatenate([o.metrics[k] for o in outcomes]) for k in outcomes[0].metrics}
    metrics.update(verdict_columns([row for o in outcomes for row in o.verdicts]))
    tally = CheckTally()
    for o in outcomes:
        tally.merge(o.tally)
    return SweepResult(
        sweep=sweep,
        parameters=params,
        metrics=metrics,
        t=outcomes[0].t,
        error_norm=np.concatenate([o.error_norm for o in outcomes]),
        started=started,
        finished=datetime.now(timezone.utc),
        check_units=tally.units,
        checks=tally.summary(),
    )
