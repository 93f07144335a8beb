"""Grid sweeps of a scenario of 3 to 7 links: every point a whole scenario, run and judged as ``rrarm run`` does.

A sweep file whose ``base`` is an n-link scenario (:class:`rrarm.PlanarScenario`) varies, in ``[grid]``, the
numeric keys of the base's controller kind (``wn``, ``kp``, ``sliding_gain``, ...), of its
``[controller.redundancy]`` (``k0``, ``null_damping``, ``clik_gain``, ``clik_damping``) and of its reference kind
(``radius``, ``omega``, ...), and the controller model's link errors ``model_<p>`` (``model_mass = [0.0, 0.2]``:
every link's mass that much wrong, for p in com, mass, inertia, fv, fc). Each point is the base's document with its values laid over it and read as a
scenario file giving them would be (so a value the file would refuse is refused up front, naming the point and
the key), then run (:mod:`rrarm.studies.planar_points`): the redundant task law's and sliding mode's points in the compiled n-link
batch, many at once, every other kind's by :func:`rrarm.studies.planar_experiment.run_planar_scenario` in worker
processes, one point a call. Each run's verdict is :func:`rrarm.verify_planar`'s, the function ``rrarm run``
calls, and ``runs.csv`` has ``verdict`` and one ``check_<name>`` column per check, ``summary.json`` how many runs
each check passed.

Or ``[monte_carlo]``: ``draws`` seeded runs (``seed``), each link's model error drawn on its own uniformly within
``[monte_carlo.model_relative]``'s half-widths (mass, inertia, com, fv, fc) and the keys above uniformly within
``[monte_carlo.uniform]``'s ``[low, high]``; each draw is read and run as a grid's point is.

What the two-link batch varies beside the kinds' keys (its ``model_<p>`` of m1 .. fc2, ``plant_<p>``, noise,
torque limits, walls, ``plant_relative``, ``noise_seed_per_draw``) is refused naming the key: an n-link run has
none of them yet.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from datetime import datetime, timezone

import numpy as np

from ..analysis.metrics import error_envelope
from ..analysis.verdict_table import CheckTally
from ..config.planar_scenario import PlanarScenario
from ..config.scenario import ScenarioError, parse_scenario
from ..config.sweep_format import sweepable_keys
from ..config.toml import Table, merged
from ..kinds.keys import did_you_mean
from ..kinds.redundancy import REDUNDANCY_KEYS
from ..kinds.references import reference_kind
from ..model.uncertainty import LINK_ERROR_PARAMETERS
from ..sim.limits import duration_text
from ..config.run_time import run_seconds
from .planar_points import (
    BATCH_START_SECONDS,
    ERROR_NORM_RATE,
    batch_runs_seconds,
    batch_seconds,
    run_points,
    runs_in_batch,
)
from .sweep_time import fixed_part_seconds, record_fixed_part

__all__ = [
    "PlanarSweep",
    "PlanarSweepResult",
    "load_planar_sweep",
    "run_planar_sweep",
    "planar_grid_keys",
    "MAX_PLANAR_SWEEP_SECONDS",
    "ERROR_NORM_RATE",
]

#: The longest n-link sweep taken [s of this machine's time, on its cores]; a longer one is refused up front.
MAX_PLANAR_SWEEP_SECONDS = 4 * 3600.0
#: Seconds a spawned worker takes before its first point: a fresh interpreter importing rrarm, NumPy and SciPy's
#: spline, and its first run's first calls (a 4-point grid of 0.5 s runs on 2 workers: 1.5 s over its runs).
WORKER_START_SECONDS = 1.5
#: Seconds the sweep's folder takes: runs.csv and its data dictionary, summary.json and three figures (the
#: 12-point redundancy_joint_range grid: 1.2 s).
PLANAR_SWEEP_WRITE_SECONDS = 1.2
#: The sweep file's keys an n-link sweep reads (the others are the two-link batch's).
_OWN_KEYS = ("name", "base", "grid", "monte_carlo")
#: [monte_carlo]'s keys on an n-link base.
_MONTE_CARLO_KEYS = ("draws", "seed", "model_relative", "uniform")
#: The most draws an n-link Monte Carlo takes (each is a whole scenario read and run).
MAX_PLANAR_DRAWS = 100_000
_REDUNDANCY_NUMBERS = tuple(k for k in REDUNDANCY_KEYS if k.type == "number")


def planar_grid_keys(base: PlanarScenario) -> dict:
    """The keys a grid may vary on ``base``, each with the table its value is laid into.

    Parameters
    ----------
    base : PlanarScenario

    Returns
    -------
    dict of str to str
        ``key -> table`` ("controller", "controller.redundancy", "reference", or
        "controller.model.relative_error" for ``model_<p>``: the model's link parameter p wrong by that relative
        error on every link).
    """
    keys = {key.name: "controller" for key in sweepable_keys(base.controller.kind)}
    keys |= {key.name: "controller.redundancy" for key in _REDUNDANCY_NUMBERS}
    keys |= {key.name: "reference" for key in sweepable_keys(reference_kind(base.reference))}
    keys |= {f"model_{name}": "controller.model.relative_error" for name in LINK_ERROR_PARAMETERS}
    return keys


@dataclass(frozen=True, eq=False)
class PlanarSweep:
    """A validated grid or Monte Carlo over an n-link base: every point read as its own scenario.

    Attributes
    ----------
    name : str
    base : PlanarScenario
    grid : dict of str to tuple of float
        Each varied key's values, in the file's order (empty for a Monte Carlo).
    points : tuple of PlanarScenario
        Every combination, the last key varying fastest, or every draw in order.
    source : str or None
        The sweep file.
    draws : dict of str to tuple of float, or None
        A Monte Carlo's drawn values per run, by column (:meth:`columns`).
    seed : int or None
        A Monte Carlo's seed.
    """

    name: str
    base: PlanarScenario
    grid: dict
    points: tuple
    source: str | None = None
    draws: dict | None = None
    seed: int | None = None

    @property
    def kind(self) -> str:
        """ "grid", or "monte_carlo" for seeded draws."""
        return "grid" if self.draws is None else "monte_carlo"

    def columns(self) -> dict:
        """Each run's varied values, by column: a grid's keys over every combination (the last varying fastest),
        or a Monte Carlo's draws (``model_<p>_<link>`` per link and each uniform key), shape (N,) each."""
        if self.draws is not None:
            return {key: np.asarray(values, dtype=float) for key, values in self.draws.items()}
        values = list(itertools.product(*self.grid.values()))
        return {key: np.asarray([v[i] for v in values], dtype=float) for i, key in enumerate(self.grid)}

    @property
    def n_runs(self) -> int:
        """How many runs the sweep has."""
        return len(self.points)

    def unit_of(self, key: str) -> str:
        """The unit of a varied key, as its declaration states it ("" for none, or a relative error).

        Parameters
        ----------
        key : str
            A key of :attr:`grid`.
        """
        kinds = (self.base.controller.kind, reference_kind(self.base.reference))
        declared = [*(k for kind in kinds for k in kind.keys), *_REDUNDANCY_NUMBERS]
        return next((k.unit for k in declared if k.name == key), "")

    def seconds(self, workers: int) -> float:
        """About how long the sweep takes here on ``workers`` processes [s].

        Parameters
        ----------
        workers : int
        """
        if runs_in_batch(self.base):  # the compiled batch's loop and each run's verdict (a compile apart)
            return batch_runs_seconds(self.points[0], self.n_runs) + batch_fixed_seconds(self)
        # Each point as `rrarm run` runs it, at the rate this machine's runs of the kind on this many links reached.
        each = run_seconds(self.base)
        start = WORKER_START_SECONDS if workers > 1 else 0.0
        return start + each * math.ceil(self.n_runs / max(workers, 1)) + PLANAR_SWEEP_WRITE_SECONDS


def batch_fixed_key(sweep: PlanarSweep) -> str:
    """The key (:mod:`rrarm.sim.measured_rates`) under which this machine records what an n-link batch sweep takes
    beyond its runs: alike for sweeps of the same controller kind on as many links."""
    return f"planar sweep fixed/{sweep.base.controller.kind.name}/{sweep.base.arm.n} links"


def batch_fixed_seconds(sweep: PlanarSweep) -> float:
    """What an n-link batch sweep takes here beyond its runs [s]: the batch's start and the folder written, as this
    machine's sweeps of its sort took them (:func:`record_batch_fixed`), else the project machine's."""
    return fixed_part_seconds(batch_fixed_key(sweep), BATCH_START_SECONDS + PLANAR_SWEEP_WRITE_SECONDS)


def record_batch_fixed(sweep: PlanarSweep, seconds: float) -> None:
    """Record that n-link batch ``sweep`` took ``seconds`` from its quote to its folder written, for the next quote
    of a sweep of its sort: what is left beyond its runs as quoted (as :func:`rrarm.studies.sweep_time.record_fixed`
    records the two-link batch's). Its loop already compiled."""
    runs = batch_runs_seconds(sweep.points[0], sweep.n_runs)
    record_fixed_part(batch_fixed_key(sweep), seconds - runs, runs)


def _table_path(dotted: str) -> tuple[dict, dict]:
    """A fresh nesting for a dotted table name (``{"controller": {"redundancy": {}}}``), and its innermost table."""
    out: dict = {}
    inner = out
    for part in dotted.split("."):
        inner = inner.setdefault(part, {})
    return out, inner


def load_planar_sweep(path, top: Table, base: PlanarScenario, name: str) -> PlanarSweep:
    """The grid or Monte Carlo of a sweep file whose base has 3 to 7 links, every point read and checked as a
    scenario.

    Parameters
    ----------
    path : str or Path
        The sweep file.
    top : Table
        Its top level, ``base`` and ``name`` already read.
    base : PlanarScenario
    name : str

    Returns
    -------
    PlanarSweep

    Raises
    ------
    ScenarioError
        One line naming the key: a key of the two-link batch, both or neither of ``[grid]`` and ``[monte_carlo]``,
        a key the base's kinds do not take, a point its scenario would refuse (naming the point or draw), a sweep
        too long to take.
    """
    origin = str(path)
    for key in top.data:
        if key not in _OWN_KEYS:
            top.fail(
                key,
                f"is the two-link batch's; a sweep of an arm of {base.arm.n} links is a [grid] or [monte_carlo] of "
                "whole runs, each judged as `rrarm run` judges it: remove it",
            )
    if top.has("grid") == top.has("monte_carlo"):
        top.fail(
            None,
            "give [grid] (key = [values]) or [monte_carlo] (seeded draws), one of the two: a sweep of an arm of 3 "
            "or more links is one or the other",
        )
    if top.has("monte_carlo"):
        return _load_planar_monte_carlo(path, top.sub("monte_carlo"), base, name)
    table = top.sub("grid")
    allowed = planar_grid_keys(base)
    table.allowed = tuple(allowed)
    if not table.data:
        table.fail(None, "must be a table of key = [values]")
    grid = {}
    for key in list(table.data):
        if key not in allowed:
            table.fail(
                key,
                f"not a key this base's {base.controller.type} controller, [controller.redundancy] or "
                f"{reference_kind(base.reference).name} reference takes{did_you_mean(key, allowed)}; "
                f"this base's keys: {', '.join(allowed)}",
            )
        grid[key] = table.number_list(key, "values")
    table.finish()
    _refuse_too_long(table, base, math.prod(len(v) for v in grid.values()), "fewer values")
    assignments = [dict(zip(grid, values)) for values in itertools.product(*grid.values())]
    points = _points(origin, "[grid] point", base, allowed, assignments)
    return PlanarSweep(name=name, base=base, grid=grid, points=points, source=origin)


def _refuse_too_long(table: Table, base: PlanarScenario, n_runs: int, fewer: str) -> None:
    """Refuse, up front and with the estimate, a sweep longer than ``MAX_PLANAR_SWEEP_SECONDS``."""
    batched = runs_in_batch(base)
    seconds = batch_seconds(base, n_runs) if batched else n_runs * run_seconds(base)
    if seconds > MAX_PLANAR_SWEEP_SECONDS:
        how = "in the compiled n-link batch" if batched else "on one core here (each as `rrarm run` runs it)"
        table.fail(
            None,
            f"{n_runs:,} runs of {base.simulation.duration:g} s on {base.arm.n} links would take about "
            f"{duration_text(seconds)} {how}; at most {duration_text(MAX_PLANAR_SWEEP_SECONDS)}: {fewer}, or a "
            "shorter base",
        )


def _points(origin: str, what: str, base: PlanarScenario, allowed: dict, assignments) -> tuple:
    """Each assignment laid over the base's document and read as a scenario (refused naming the point)."""
    points = []
    for assignment in assignments:
        document = base.document
        for key, value in assignment.items():
            layer, inner = _table_path(allowed[key])
            inner[key.removeprefix("model_")] = list(value) if isinstance(value, tuple) else value
            document = merged(document, layer)
        said = ", ".join(
            f"{k} = {v:g}" if isinstance(v, float) else f"{k} = [{', '.join(f'{x:.4g}' for x in v)}]"
            for k, v in assignment.items()
        )
        where = f"{origin} {what} {len(points) + 1} ({said})"
        try:
            points.append(parse_scenario(document, origin=where, default_name=base.name))
        except ScenarioError as exc:
            raise ScenarioError(str(exc)) from None
    return tuple(points)


def _load_planar_monte_carlo(path, table: Table, base: PlanarScenario, name: str) -> PlanarSweep:
    """``[monte_carlo]`` over an n-link base: ``draws`` seeded runs, the model's link errors drawn per link
    (``[monte_carlo.model_relative]``) and the base's numeric keys drawn uniformly (``[monte_carlo.uniform]``)."""
    origin = str(path)
    for key in list(table.data):
        if key not in _MONTE_CARLO_KEYS:
            why = {
                "plant_relative": "an n-link plant is the file's [[arm.links]]; draw the model's errors "
                "([monte_carlo.model_relative]) or sweep the links' values in files of their own",
                "noise_seed_per_draw": "an arm of 3 or more links runs without measurement noise",
            }.get(
                key, f"not a key of [monte_carlo] on an arm of {base.arm.n} links{did_you_mean(key, _MONTE_CARLO_KEYS)}"
            )
            table.fail(key, f"{why}; it takes {', '.join(_MONTE_CARLO_KEYS)}")
    if not table.has("draws"):
        table.fail(None, "missing value: draws (how many seeded runs)")
    draws = table.integer("draws", "a whole number >= 1")
    if not 1 <= draws <= MAX_PLANAR_DRAWS:
        table.fail("draws", f"must be a whole number from 1 to {MAX_PLANAR_DRAWS:,}, got {draws!r}")
    seed = table.integer("seed", "a whole number >= 0") if table.has("seed") else 0
    if seed < 0:
        table.fail("seed", f"must be a whole number >= 0, got {seed!r}")
    relative = table.sub("model_relative") if table.has("model_relative") else None
    uniform = table.sub("uniform") if table.has("uniform") else None
    if relative is None and uniform is None:
        table.fail(None, "missing value: [monte_carlo.model_relative] or [monte_carlo.uniform] says what to draw")
    rng = np.random.default_rng(seed)
    n, columns, values = base.arm.n, {}, {}
    if relative is not None:
        given = base.document.get("controller", {}).get("model", {}).get("relative_error", {})
        for key in list(relative.data):
            if key not in LINK_ERROR_PARAMETERS:
                relative.fail(key, f"not a link parameter: give one of {', '.join(LINK_ERROR_PARAMETERS)}")
            half = relative.number(key, "a number in [0, 1)")
            if not 0.0 <= half < 1.0:
                relative.fail(key, f"must be a number in [0, 1): the half-width of the relative error, got {half!r}")
            if key in given:
                relative.fail(key, f"the base already sets [controller.model.relative_error].{key}; remove one")
            drawn = rng.uniform(-half, half, size=(draws, n))  # every link's error on its own
            values[f"model_{key}"] = drawn
            columns |= {f"model_{key}_{a + 1}": drawn[:, a] for a in range(n)}
    allowed = planar_grid_keys(base)
    if uniform is not None:
        for key in list(uniform.data):
            if key not in allowed or key.startswith("model_"):
                choices = [k for k in allowed if not k.startswith("model_")]
                uniform.fail(
                    key, f"not a number this base's kinds take{did_you_mean(key, choices)}: {', '.join(choices)}"
                )
            low, high = uniform.pair(key, "[low, high]")
            if not low <= high:
                uniform.fail(key, f"must be [low, high] with low <= high, got [{low:g}, {high:g}]")
            values[key] = columns[key] = rng.uniform(low, high, size=draws)
    _refuse_too_long(table, base, draws, "fewer draws")
    assignments = [
        {
            key: (tuple(float(v) for v in drawn[k]) if drawn.ndim == 2 else float(drawn[k]))
            for key, drawn in values.items()
        }
        for k in range(draws)
    ]
    points = _points(origin, "[monte_carlo] draw", base, allowed, assignments)
    draws_out = {key: tuple(float(v) for v in column) for key, column in columns.items()}
    return PlanarSweep(name=name, base=base, grid={}, points=points, source=origin, draws=draws_out, seed=seed)


@dataclass(frozen=True, eq=False)
class PlanarSweepResult:
    """Every point's varied values, verdict and metrics, and |e| over time.

    Attributes
    ----------
    sweep : PlanarSweep
    parameters : dict of str to ndarray, shape (N,)
    metrics : dict of str to ndarray, shape (N,)
        ``verdict``, ``failed_checks``, each ``check_<name>``, then the tracking metrics.
    t : ndarray, shape (K,)
        The samples of ``error_norm`` [s].
    error_norm : ndarray, shape (N, K)
        |e| of each run [m]; NaN after a run stopped.
    tally : CheckTally
        How many runs each verdict and each check gave.
    started, finished : datetime or None
    """

    sweep: PlanarSweep
    parameters: dict
    metrics: dict
    t: np.ndarray
    error_norm: np.ndarray
    tally: CheckTally = field(default_factory=CheckTally)
    started: datetime | None = None
    finished: datetime | None = None

    @property
    def n_runs(self) -> int:
        """N."""
        return self.error_norm.shape[0]

    def table(self) -> tuple[list[str], list[list]]:
        """Header and rows of ``runs.csv``: run index, varied values, verdict, checks, metrics."""
        header = ["run", *self.parameters, *self.metrics]
        columns = [np.asarray(v).tolist() for v in (*self.parameters.values(), *self.metrics.values())]
        return header, [[i, *(column[i] for column in columns)] for i in range(self.n_runs)]

    def error_envelope(self) -> dict:
        """The error norm's quantiles over the runs at each sample (the envelope figure's curves).

        Returns
        -------
        dict of str to ndarray, shape (K,)
            As :func:`rrarm.analysis.metrics.error_envelope`.
        """
        return error_envelope(self.t, self.error_norm)

    def summary(self) -> dict:
        """``summary.json``: the sweep, how many runs passed each check, and the metrics' quantiles."""
        base = self.sweep.base
        out = {
            "name": self.sweep.name,
            "kind": self.sweep.kind,
            "runs": self.n_runs,
            "succeeded": int(np.sum(self.metrics["success"])),
            "parameters": list(self.parameters),
            "base": base.name,
            "base_source": base.source,
            "links": base.arm.n,
            "step_s": base.step,
            "provenance": "provenance.json",
            **({} if self.sweep.draws is None else {"seed": self.sweep.seed}),
            **self.tally.summary(),
        }
        for key, values in self.metrics.items():
            if key in ("verdict", "failed_checks", "status", "success") or key.startswith("check_"):
                continue
            finite = np.asarray(values, dtype=float)
            finite = finite[np.isfinite(finite)]
            out[key] = (
                None
                if finite.size == 0
                else {q: float(np.quantile(finite, p)) for q, p in (("min", 0), ("median", 0.5), ("max", 1))}
            )
        return out


def run_planar_sweep(sweep: PlanarSweep, *, workers: int = 1, progress=None) -> PlanarSweepResult:
    """Run every point of an n-link sweep: in the compiled n-link batch, or side by side in worker processes.

    Parameters
    ----------
    sweep : PlanarSweep
    workers : int
        Processes (1: here, one after another).
    progress : callable, optional
        ``progress(runs_done, runs_total)`` as points finish.

    Returns
    -------
    PlanarSweepResult
        The same to the last bit whatever ``workers`` is: every point depends on its own values only.
    """
    started = datetime.now(timezone.utc)
    records = run_points(sweep.points, workers=workers, progress=progress)
    tally = CheckTally()
    for record in records:
        tally.add(record["verdict"]["verdict"], record["outcomes"])
    names = list(dict.fromkeys(name for record in records for name in record["verdict"]))
    metrics = {
        name: np.asarray(
            [record["verdict"].get(name, math.nan) for record in records],
            dtype=object if name in ("verdict", "failed_checks") else float,
        )
        for name in names
    }
    for name in records[0]["metrics"]:
        values = [record["metrics"][name] for record in records]
        metrics[name] = np.asarray(values, dtype=object if name == "status" else None)
    t = max((record["t"] for record in records), key=len)
    error_norm = np.full((len(records), t.size), np.nan)
    for k, record in enumerate(records):
        error_norm[k, : record["error_norm"].size] = record["error_norm"]
    parameters = sweep.columns()
    return PlanarSweepResult(
        sweep=sweep,
        parameters=parameters,
        metrics=metrics,
        t=t,
        error_norm=error_norm,
        tally=tally,
        started=started,
        finished=datetime.now(timezone.utc),
    )
