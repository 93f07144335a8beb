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
    [monte_carlo.model_relative]     # the controller's model: uniform in [1 - x, 1 + x] times nominal
    m1 = 0.2
    [monte_carlo.plant_relative]     # the plant's parameters, the same way
    m2 = 0.1

Grid keys: ``wn``, ``zeta``, ``radius``, ``omega``, and ``model_<p>`` or
``plant_<p>`` for a relative error of parameter ``<p>`` (e.g. ``model_m2 =
[-0.2, 0.0, 0.2]``). The base scenario must use the operational-space
controller on a circle (what :func:`rrarm.simulate_batch` runs).

Runs are split into chunks of ``chunk_size``; each chunk is one
:func:`simulate_batch` call, locally or as a task on a Dask cluster. Every run
depends only on its own parameters, so the table is the same to the last bit
whichever way it is computed.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..control.references import Circle, circle_workspace_problem
from .scenario import Scenario, ScenarioError, load_scenario
from ..model.uncertainty import ARM_PARAMETERS

__all__ = ["Sweep", "SweepResult", "load_sweep", "sweep_parameters", "run_sweep"]

_GRID_KEYS = ("wn", "zeta", "radius", "omega") + tuple(f"{w}_{p}" for w in ("model", "plant") for p in ARM_PARAMETERS)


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
    step: float = 1e-3
    chunk_size: int = 2000
    source: str | None = None

    @property
    def kind(self) -> str:
        """"grid" or "monte_carlo"."""
        return "grid" if self.grid else "monte_carlo"


def _fail(origin, key, message):
    raise ScenarioError(f"{origin}: {key}: {message}")


def _relative_table(origin, where, table):
    if not isinstance(table, dict):
        _fail(origin, f"[{where}]", "must be a table of parameter = half-width (0.2 is +-20 %)")
    out = {}
    for key, value in table.items():
        if key not in ARM_PARAMETERS:
            _fail(origin, f"[{where}].{key}", f"unknown key; allowed keys: {', '.join(ARM_PARAMETERS)}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value < 1.0:
            _fail(origin, f"[{where}].{key}", f"must be a number in [0, 1), got {value!r}")
        out[key] = float(value)
    return out


def _check_grid_value(origin, base: Scenario, key: str, value: float):
    """Fail, naming the key, where one grid value would make an invalid run of ``base``."""
    where = f"[grid].{key}"
    if key in ("wn", "zeta") and not value > 0.0:
        _fail(origin, where, f"every value must be > 0 ({'rad/s' if key == 'wn' else 'a damping ratio'}), got {value!r}")
    if key in ("radius", "omega"):
        try:
            circle = dataclasses.replace(base.reference, **{key: value})
        except ValueError as exc:
            _fail(origin, where, f"{value!r}: {exc}")
        problem = circle_workspace_problem(base.plant, circle, base.singularity_threshold)
        if problem:
            _fail(origin, where, f"{value!r}: {problem}")
    if key.startswith(("model_", "plant_")):
        which, name = key.split("_", 1)
        arm = base.arm_hat if which == "model" else base.plant
        try:
            dataclasses.replace(arm, **{name: getattr(arm, name) * (1.0 + value)})
        except ValueError as exc:
            _fail(origin, where, f"a relative error of {value!r} gives an invalid arm: {exc}")


def load_sweep(path) -> Sweep:
    """Read and validate a sweep file; see the module docstring.

    Raises
    ------
    ScenarioError
        One line naming the key, as for scenario files.
    """
    path = Path(path)
    origin = str(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such file; give the path of a sweep .toml file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read it: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    allowed = ("name", "base", "step", "chunk_size", "grid", "monte_carlo")
    for key in data:
        if key not in allowed:
            _fail(origin, key, f"unknown key; allowed keys: {', '.join(allowed)}")
    if "base" not in data or not isinstance(data["base"], str):
        _fail(origin, "base", "missing value: the path of the base scenario file (relative to this file)")
    base = load_scenario(path.parent / data["base"])
    if base.controller.type != "operational_space" or not isinstance(base.reference, Circle):
        _fail(origin, "base", "the base scenario must use the operational_space controller on a circle")
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name or not all(ch.isalnum() or ch in "-_." for ch in name):
        _fail(origin, "name", f"must be letters, digits, '-', '_' or '.', got {name!r}")
    step = data.get("step", 1e-3)
    if isinstance(step, bool) or not isinstance(step, (int, float)) or not step > 0:
        _fail(origin, "step", f"must be a number > 0 s, got {step!r}")
    chunk = data.get("chunk_size", 2000)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        _fail(origin, "chunk_size", f"must be a whole number >= 1, got {chunk!r}")
    if ("grid" in data) == ("monte_carlo" in data):
        _fail(origin, "[grid] or [monte_carlo]", "give exactly one of the two")
    grid, draws, seed, model_rel, plant_rel = {}, 0, 0, {}, {}
    if "grid" in data:
        if not isinstance(data["grid"], dict) or not data["grid"]:
            _fail(origin, "[grid]", "must be a table of key = [values]")
        for key, values in data["grid"].items():
            if key not in _GRID_KEYS:
                _fail(origin, f"[grid].{key}", "unknown key; allowed keys: wn, zeta, radius, omega, model_<p>, plant_<p>")
            ok = isinstance(values, list) and values and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values)
            if not ok:
                _fail(origin, f"[grid].{key}", f"must be a non-empty list of numbers, got {values!r}")
            grid[key] = [float(v) for v in values]
            for value in grid[key]:
                _check_grid_value(origin, base, key, value)
    else:
        mc = data["monte_carlo"]
        if not isinstance(mc, dict):
            _fail(origin, "[monte_carlo]", "must be a table")
        for key in mc:
            if key not in ("draws", "seed", "model_relative", "plant_relative"):
                _fail(origin, f"[monte_carlo].{key}", "unknown key; allowed keys: draws, seed, model_relative, plant_relative")
        draws, seed = mc.get("draws"), mc.get("seed", 0)
        if isinstance(draws, bool) or not isinstance(draws, int) or draws < 1:
            _fail(origin, "[monte_carlo].draws", f"missing value or not a whole number >= 1: {draws!r}")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            _fail(origin, "[monte_carlo].seed", f"must be a whole number >= 0, got {seed!r}")
        model_rel = _relative_table(origin, "monte_carlo.model_relative", mc.get("model_relative", {}))
        plant_rel = _relative_table(origin, "monte_carlo.plant_relative", mc.get("plant_relative", {}))
        if not model_rel and not plant_rel:
            _fail(origin, "[monte_carlo]", "missing value: model_relative or plant_relative says what to draw")
    return Sweep(name=name, base=base, grid=grid, draws=draws, seed=seed, model_relative=model_rel,
                 plant_relative=plant_rel, step=float(step), chunk_size=chunk, source=origin)  # fmt: skip


def sweep_parameters(sweep: Sweep) -> dict[str, np.ndarray]:
    """The varied parameters of every run, one array of length N per name.

    Grid: the Cartesian product in the file's key order (the last key varies
    fastest). Monte Carlo: ``model_<p>``/``plant_<p>`` relative errors drawn
    uniformly from the seeded generator, in sorted key order.
    """
    if sweep.grid:
        keys = list(sweep.grid)
        combos = np.array(list(itertools.product(*(sweep.grid[k] for k in keys))), dtype=float)
        return {k: combos[:, j] for j, k in enumerate(keys)}
    rng = np.random.default_rng(sweep.seed)
    params = {}
    for prefix, table in (("model", sweep.model_relative), ("plant", sweep.plant_relative)):
        for key in sorted(table):
            params[f"{prefix}_{key}"] = rng.uniform(-table[key], table[key], sweep.draws)
    return params


def _batch_arguments(base: Scenario, params: dict, n: int) -> dict:
    """simulate_batch keyword arguments for N runs varying ``params`` around ``base``."""
    wn = math.sqrt(base.kp[0])
    zeta = base.kd[0] / (2.0 * wn)
    wn_runs = np.asarray(params.get("wn", np.full(n, wn)))
    zeta_runs = np.asarray(params.get("zeta", np.full(n, zeta)))
    ref = base.reference
    plant = {p: getattr(base.plant, p) * (1.0 + params[f"plant_{p}"]) for p in ARM_PARAMETERS if f"plant_{p}" in params}
    model = {p: getattr(base.arm_hat, p) * (1.0 + params[f"model_{p}"]) for p in ARM_PARAMETERS if f"model_{p}" in params}
    # Parameters not varied in the model follow the nominal model, not the varied plant.
    model = {**{p: getattr(base.arm_hat, p) for p in ARM_PARAMETERS}, **model}
    omega = np.asarray(params.get("omega", np.full(n, ref.omega)))
    return {
        "plant": plant,
        "model": model,
        "kp": wn_runs**2,
        "kd": 2.0 * zeta_runs * wn_runs,
        "center": ref.center,
        "radius": params.get("radius", ref.radius),
        "omega": -omega if ref.clockwise else omega,
        "phase": ref.phase,
        "torque_limit": np.inf if base.controller.torque_limit is None else base.controller.torque_limit,
        "control_rate": base.controller.rate,
        "output_rate": base.simulation.output_rate,
        "tolerance": base.verification.tolerance,
        "singularity_threshold": base.singularity_threshold,
    }


def _run_chunk(base: Scenario, params: dict, step: float):
    """One chunk of runs; returns (metrics dict of arrays, error norms (n, K), t)."""
    from ..sim.batch import simulate_batch

    n = len(next(iter(params.values())))
    batch = simulate_batch(base.plant, base.q0, base.qd0, base.simulation.duration, n_runs=n, step=step,
                           **_batch_arguments(base, params, n))  # fmt: skip
    metrics = {
        "success": batch.success,
        "status": batch.status,
        "settling_time_s": batch.settling_time,
        "final_error_m": batch.final_error,
        "steady_state_rms_error_m": batch.steady_state_rms_error,
        "peak_torque1_n_m": batch.peak_torque[:, 0],
        "peak_torque2_n_m": batch.peak_torque[:, 1],
    }
    return metrics, batch.error_norm, batch.t


@dataclass(frozen=True, eq=False)
class SweepResult:
    """Every run's varied parameters and metrics, and the error norms over time."""

    sweep: Sweep
    parameters: dict
    metrics: dict
    t: np.ndarray
    error_norm: np.ndarray

    @property
    def n_runs(self) -> int:
        """N."""
        return len(self.metrics["success"])

    def table(self) -> tuple[list[str], list[list]]:
        """Header and rows of the per-run table: run index, parameters, metrics."""
        header = ["run", *self.parameters, *self.metrics]
        rows = [[i, *(float(v[i]) for v in self.parameters.values()),
                 *(m[i].item() if hasattr(m[i], "item") else m[i] for m in self.metrics.values())]
                for i in range(self.n_runs)]  # fmt: skip
        return header, rows

    def summary(self) -> dict:
        """Counts and quantiles of each metric (finite values), JSON-ready."""
        out = {"name": self.sweep.name, "kind": self.sweep.kind, "runs": self.n_runs,
               "succeeded": int(np.sum(self.metrics["success"])), "parameters": list(self.parameters)}  # fmt: skip
        for key, values in self.metrics.items():
            if key in ("success", "status"):
                continue
            finite = np.asarray(values, dtype=float)
            finite = finite[np.isfinite(finite)]
            out[key] = None if finite.size == 0 else {
                q: float(np.quantile(finite, p)) for q, p in (("min", 0), ("p05", 0.05), ("median", 0.5),
                                                               ("p95", 0.95), ("max", 1))}  # fmt: skip
            if key == "settling_time_s":
                out["never_settled"] = int(np.sum(~np.isfinite(np.asarray(values, dtype=float))))
        return out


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
    params = sweep_parameters(sweep)
    n = len(next(iter(params.values())))
    bounds = [(a, min(a + sweep.chunk_size, n)) for a in range(0, n, sweep.chunk_size)]
    chunks = [{k: v[a:b] for k, v in params.items()} for a, b in bounds]
    outcomes = []
    if client is None:
        for (a, b), chunk in zip(bounds, chunks):
            outcomes.append(_run_chunk(sweep.base, chunk, sweep.step))
            if progress is not None:
                progress(b, n)
    else:
        from dask.distributed import as_completed

        futures = [client.submit(_run_chunk, sweep.base, chunk, sweep.step, pure=False) for chunk in chunks]
        index = {f.key: i for i, f in enumerate(futures)}
        results, done = [None] * len(futures), 0
        for future in as_completed(futures):
            i = index[future.key]
            results[i] = future.result()
            done += bounds[i][1] - bounds[i][0]
            if progress is not None:
                progress(done, n)
        outcomes = results
    metrics = {k: np.concatenate([o[0][k] for o in outcomes]) for k in outcomes[0][0]}
    errors = np.concatenate([o[1] for o in outcomes])
    return SweepResult(sweep=sweep, parameters=params, metrics=metrics, t=outcomes[0][2], error_norm=errors)
