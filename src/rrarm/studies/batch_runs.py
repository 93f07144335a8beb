"""Scenarios on the batch path: a scenario, and variations of it, as a :class:`BatchSpec` for :func:`rrarm.simulate_batch`.

Every feature the batch path declares (:data:`rrarm.studies.paths.BATCH`) is
mapped here and nowhere else: the plant (with its payload and friction) and
the controller's model, the controller and reference kinds (through their
rows: the exercise's law on a circle or a fixed point without friction runs
on the vectorized kernel, every other kind on the loop assembled from the
rows), torque limits, sampled-data control and its measurement noise, the
initial state, the output rate and the verdict's tolerance and steady-state
window. A sweep varies some of them per run (``variations``): loop values,
relative errors of arm parameters, and any numeric key of the base's
controller or reference kind (:func:`kind_variation_keys`), applied to the
kind's settings so that each run is the scenario a file with that value
would describe; one scenario alone is the same call with none.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields

import numpy as np

from ..analysis.batch import BatchResult, simulate_batch
from ..analysis.metrics import DEFAULT_STEADY_STATE_WINDOW, DEFAULT_TOLERANCE
from ..control.controllers import DEFAULT_KD, DEFAULT_KP
from ..control.references import Circle
from ..model.arm import RIGID_BODY_PARAMETERS, RRArm
from ..compiled.batch import DEFAULT_BATCH_STEP, BatchWalls, KernelKinds
from ..sim.loop import DEFAULT_OUTPUT_RATE, DEFAULT_SINGULARITY_THRESHOLD
from ..kinds.keys import FieldError, Key
from .paths import BATCH, require_path
from ..kinds.references import reference_kind
from ..config.scenario import Scenario, ScenarioError
from ..config.sweep_format import ARM_VARIATION_PARAMETERS, WALL_VARIATION_KEYS, sweepable_keys

__all__ = [
    "BatchSpec",
    "batch_spec",
    "run_in_batch",
    "DEFAULT_BATCH_STEP",
    "kind_variation_keys",
    "vary_kinds",
    "batch_kernel",
    "kernel_compiled_here",
]


def kind_variation_keys(scenario: Scenario) -> dict[str, tuple[str, Key]]:
    """The keys of the scenario's controller and reference kinds a sweep may vary, by name.

    Every numeric key of the kinds' rows (a number, or one number for both axes or for every entry); a
    reference whose settings are not a dataclass of its own (the excitation, designed as a whole) has none.

    Returns
    -------
    dict of str to (str, Key)
        name -> ("controller" or "reference", its declaration).
    """
    kinds = (("controller", scenario.controller.kind), ("reference", reference_kind(scenario.reference)))
    return {key.name: (section, key) for section, kind in kinds for key in sweepable_keys(kind)}


def _change(key: Key, value) -> dict:
    return {key.field or key.name: float(value) * key.scale}


def vary_kinds(scenario: Scenario, values: dict) -> Scenario:
    """The scenario with some of its kinds' keys set, as a file giving those values would describe it.

    Parameters
    ----------
    scenario : Scenario
    values : dict of str to float
        Keys of :func:`kind_variation_keys`, in the key's unit (degrees for a ``*_deg`` key).

    Returns
    -------
    Scenario

    Raises
    ------
    FieldError
        A value the kind refuses, naming the key.
    """
    if not values:
        return scenario
    keys = kind_variation_keys(scenario)
    changes = {"controller": {}, "reference": {}}
    for name, value in values.items():
        section, key = keys[name]
        changes[section].update(_change(key, value))
    out = scenario
    try:
        if changes["controller"]:
            law = scenario.controller.kind.file.vary(scenario.controller.law, **changes["controller"])
            out = dataclasses.replace(out, controller=dataclasses.replace(scenario.controller, law=law))
        if changes["reference"]:
            out = dataclasses.replace(out, reference=dataclasses.replace(scenario.reference, **changes["reference"]))
    except ValueError as exc:
        if isinstance(exc, FieldError):  # the kind named the field already
            raise
        raise FieldError(next(iter(values)), str(exc)) from None  # a reference's own check: name the first key
    return out


@dataclass(frozen=True, eq=False)
class BatchSpec:
    """Everything one :func:`rrarm.simulate_batch` call needs, typed; values are scalars or per-run arrays.

    Built from a scenario (and a sweep's variations) by :func:`batch_spec`; :meth:`simulate` runs it. The
    fields are :func:`rrarm.simulate_batch`'s arguments, with their units.

    Attributes
    ----------
    arm : RRArm
        The nominal plant (with its payload); ``plant`` and ``model`` override its parameters per run.
    q0, qd0 : tuple of float, shape (2,)
        Initial state [rad], [rad/s].
    duration : float
        [s].
    n_runs : int
    plant, model : dict of str to float or ndarray, shape (n_runs,)
        Parameters of the plant and of the controller's model, by :data:`rrarm.model.arm.RIGID_BODY_PARAMETERS`.
    kp, kd : ndarray, shape (2,) or (n_runs, 2)
        [1/s^2], [1/s].
    center : tuple of float, shape (2,)
        [m].
    radius, omega, phase : float or ndarray, shape (n_runs,)
        [m], [rad/s] (negative: clockwise), [rad]; radius 0 is a fixed point.
    torque_limit : float or ndarray, shape (2,) or (n_runs, 2)
        [N m], inf for none.
    damping, damping_band : float or ndarray, shape (n_runs,)
        lambda_max and eps of the singularity policy [m].
    step : float
        RK4 step [s].
    control_rate : float or None
        [Hz].
    q_std, qd_std : ndarray, shape (2,) or (n_runs, 2)
        Noise standard deviations [rad], [rad/s].
    noise_seed : int or ndarray, shape (n_runs,)
    output_rate : float
        [Hz].
    singularity_threshold : float
        [m^2].
    tolerance, steady_state_window : float
        The verdict's error band [m] and window [s], which the metrics use.
    kinds : KernelKinds or None
        The controller and reference kinds on the loop assembled from the rows; None for the exercise's law on a
        circle or a fixed point (the vectorized kernel, from ``kp`` to ``damping_band``).
    walls : BatchWalls or None
        Each run's walls, on the loop with walls (:mod:`rrarm.compiled.contact_loop`); None for none.
    keep_samples : bool
        Keep q and q' (and a law's state) at the samples.
    """

    arm: RRArm
    q0: tuple
    qd0: tuple
    duration: float
    n_runs: int = 1
    plant: dict = field(default_factory=dict)
    model: dict = field(default_factory=dict)
    kp: object = DEFAULT_KP
    kd: object = DEFAULT_KD
    center: tuple = Circle().center
    radius: object = Circle().radius
    omega: object = Circle().omega
    phase: object = 0.0
    torque_limit: object = np.inf
    damping: object = 0.0
    damping_band: object = np.inf
    step: float = DEFAULT_BATCH_STEP
    control_rate: float | None = None
    q_std: object = 0.0
    qd_std: object = 0.0
    noise_seed: object = 0
    output_rate: float = DEFAULT_OUTPUT_RATE
    singularity_threshold: float = DEFAULT_SINGULARITY_THRESHOLD
    tolerance: float = DEFAULT_TOLERANCE
    steady_state_window: float = DEFAULT_STEADY_STATE_WINDOW
    kinds: KernelKinds | None = None
    walls: BatchWalls | None = None
    keep_samples: bool = False

    def simulate(self) -> BatchResult:
        """The batch's runs and their metrics."""
        options = {
            f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("arm", "q0", "qd0", "duration")
        }
        return simulate_batch(self.arm, self.q0, self.qd0, self.duration, **options)


def _per_run_scenarios(scenario: Scenario, variations: dict, n: int) -> tuple[list[Scenario], np.ndarray]:
    """The distinct scenarios the kinds' variations make, and which one each run is: (scenarios, index (n,))."""
    keys = kind_variation_keys(scenario)
    varied = [k for k in variations if k in keys]
    if not varied:
        return [scenario], np.zeros(n, dtype=int)
    values = np.column_stack([np.broadcast_to(np.asarray(variations[k], dtype=float), (n,)) for k in varied])
    unique, index = np.unique(values, axis=0, return_inverse=True)
    try:
        scenarios = [vary_kinds(scenario, dict(zip(varied, row))) for row in unique]
    except FieldError as exc:
        # load_sweep checks every value as it reads the file; this is for a caller of batch_spec
        raise ScenarioError(f"{scenario.source or scenario.name}: {exc.field or varied[0]}: {exc.message}") from None
    return scenarios, index.reshape(-1)


def _stack(rows, index) -> np.ndarray:
    """One row of floats per distinct scenario, spread over the runs: shape (n, width)."""
    return np.asarray([np.asarray(r, dtype=float) for r in rows])[index]


def _vectorized_arguments(scenarios, index) -> dict:
    """The vectorized kernel's gains, circle and singularity policy per run, from each distinct scenario's kinds."""
    built = [
        (
            s.controller.kind.backends.vectorized(s.controller),
            reference_kind(s.reference).backends.vectorized(s.reference),
        )
        for s in scenarios
    ]
    law = {k: _stack([np.atleast_1d(b[0][k]) for b in built], index) for k in built[0][0]}
    path = {k: _stack([np.atleast_1d(b[1][k]) for b in built], index) for k in built[0][1]}
    return {
        "kp": law["kp"],
        "kd": law["kd"],
        "damping": law["damping"][:, 0],
        "damping_band": law["damping_band"][:, 0],
        "center": path["center"],
        "radius": path["radius"][:, 0],
        "omega": path["omega"][:, 0],
        "phase": path["phase"][:, 0],
    }


def _kernel_kinds(scenarios, index, controllers=None) -> KernelKinds:
    """The controller and reference kinds for the loop assembled from the rows, their rows of parameters per run.

    ``controllers``: each distinct scenario's built controller (default: built here, without walls).
    """
    from .experiment import build_controller

    first = scenarios[0]
    law_kind, reference = first.controller.kind, reference_kind(first.reference)
    controllers = [build_controller(s) for s in scenarios] if controllers is None else controllers
    policies = [s.controller.policy for s in scenarios]
    law_rows = _stack([law_kind.backends.rows.parameters(c) for c in controllers], index)
    return KernelKinds(
        law=law_kind.backends.rows.function_for(law_rows),
        reference=reference.backends.rows.function,
        law_parameters=law_rows,
        reference_parameters=_stack([reference.backends.rows.parameters(s.reference) for s in scenarios], index),
        states=law_kind.backends.rows.states,
        elbow=law_kind.backends.rows.elbow,
        reads_coulomb_velocity=law_kind.backends.rows.reads_coulomb_velocity,
        initial_state=law_kind.backends.rows.initial_state,
        damping=_stack([[p.damping] for p in policies], index)[:, 0],
        damping_band=_stack([[p.band] for p in policies], index)[:, 0],
    )


def _with_walls(scenario: Scenario, variations: dict, scenarios: list, index: np.ndarray, n: int):
    """The batch's walls and its kinds for a scenario with ``[[environment.walls]]``: (BatchWalls, KernelKinds).

    Each run's walls are the base's with the wall keys of ``variations`` (a base with one wall), its controller
    bound to them as :func:`rrarm.simulate` binds it (its model of the walls, for hybrid control). A law whose
    row models the walls is built once per distinct (kinds, walls) pair; any other once per distinct kinds.
    """
    from ..compiled.kernel_walls import WALL_ROW, wall_rows
    from .experiment import build_controller

    rows = np.tile(wall_rows(scenario.environment), (n, 1))
    for key, (_, _, name) in WALL_VARIATION_KEYS.items():
        if key in variations:
            rows[:, WALL_ROW.index(name)] = np.broadcast_to(np.asarray(variations[key], dtype=float), (n,))
    form = scenario.controller.kind.backends.rows
    if form.models_walls:
        # One build per distinct (kinds, walls): the scenario of each, as a file with those values reads.
        keys = np.column_stack([index, rows])
        unique, index = np.unique(keys, axis=0, return_inverse=True)
        index = index.reshape(-1)
        scenarios = [_walls_at(scenarios[int(row[0])], row[1:]) for row in unique]
    controllers = [build_controller(s).with_environment(s.environment) for s in scenarios]
    kinds = _kernel_kinds(scenarios, index, controllers)
    switches = phases = None
    if form.switches is not None:
        pieces = [form.switches(c, s.simulation.duration) for c, s in zip(controllers, scenarios)]
        width = max(1, max(times.size for times, _ in pieces))
        switches = np.full((len(pieces), width), np.inf)
        phases = np.zeros((len(pieces), width + 1))
        for j, (times, segment_phases) in enumerate(pieces):
            switches[j, : times.size] = times
            phases[j, : segment_phases.size] = segment_phases
            phases[j, segment_phases.size :] = segment_phases[-1]
        switches, phases = switches[index], phases[index]
    noise = scenario.noise
    force_std = np.zeros(2) if noise is None else np.asarray(noise.force_std, dtype=float)
    return BatchWalls(rows=rows, switches=switches, phases=phases, force_std=force_std), kinds


def _walls_at(scenario: Scenario, row: np.ndarray) -> Scenario:
    """``scenario`` with its walls' numbers set from a batch's row of them (:func:`rrarm.compiled.kernel_walls.wall_rows`)."""
    from ..compiled.kernel_walls import WALL_ROW, WALL_WIDTH

    walls = []
    for i, wall in enumerate(scenario.environment.walls):
        values = dict(zip(WALL_ROW, row[i * WALL_WIDTH : (i + 1) * WALL_WIDTH]))
        walls.append(
            dataclasses.replace(
                wall,
                stiffness=float(values["stiffness"]),
                damping=float(values["damping"]),
                friction=float(values["friction"]),
            )
        )
    return dataclasses.replace(scenario, environment=dataclasses.replace(scenario.environment, walls=tuple(walls)))


def kernel_compiled_here(scenario: Scenario) -> bool | None:
    """Whether the compiled kernel the scenario's batch takes is already in this machine's cache on disk.

    None when it cannot be told (:func:`rrarm.compiled.throughput.compiled_on_disk`) or Numba does not load.
    """
    from ..sim.jit import NUMBA_AVAILABLE

    if not NUMBA_AVAILABLE:
        return None
    from ..compiled.throughput import compiled_on_disk

    if batch_kernel(scenario) == "vectorized":
        from ..compiled import kernel

        return compiled_on_disk(kernel._blocks_exact if scenario.controller.policy.stops else kernel._blocks_damped)
    loop = rows_loop(scenario)
    if loop is None:
        return None
    return compiled_on_disk(loop.run_blocks)


def rows_loop(scenario: Scenario):
    """The loop of every kind assembled for ``scenario``'s combination of kinds (as its batch assembles it), or
    None where a kind has no compiled form."""
    from ..compiled.row_kernel import LoopKinds, assemble
    from .experiment import build_controller

    law, reference = scenario.controller.kind, reference_kind(scenario.reference)
    if law.backends.rows is None or reference.backends.rows is None:  # not a batch's kinds: nothing to compile
        return None
    rows, path = law.backends.rows, reference.backends.rows
    law_row = np.array([rows.parameters(build_controller(scenario))], dtype=float)
    widths = law_row.shape[1], len(path.parameters(scenario.reference))
    plant_coulomb = scenario.plant.fc1 != 0 or scenario.plant.fc2 != 0
    model_coulomb = rows.reads_coulomb_velocity or scenario.arm_hat.fc1 != 0 or scenario.arm_hat.fc2 != 0
    walls = 0 if scenario.environment is None else len(scenario.environment.walls)
    kinds = LoopKinds(
        rows.function_for(law_row), path.function, rows.states, rows.elbow, *widths, plant_coulomb, model_coulomb, walls
    )
    return assemble(kinds, "rows" if walls == 0 else "contact")


def batch_kernel(scenario: Scenario) -> str:
    """Which compiled kernel runs the scenario: "vectorized" (the exercise's law on a circle or a fixed point,
    no friction: both kinds' rows have ``batch``), "rows" (the loop assembled from the rows, every kind) or
    "contact" (the same against walls, :mod:`rrarm.compiled.contact_loop`)."""
    if scenario.environment is not None:
        return "contact"
    vectorized = (
        scenario.environment is None
        and scenario.controller.kind.backends.vectorized is not None
        and reference_kind(scenario.reference).backends.vectorized is not None
        and not scenario.plant.has_friction
        and not scenario.arm_hat.has_friction
    )
    return "vectorized" if vectorized else "rows"


def batch_spec(
    scenario: Scenario, variations: dict | None = None, n: int = 1, *, step: float = DEFAULT_BATCH_STEP
) -> BatchSpec:
    """The batch of ``n`` runs of ``scenario``, some values varied per run.

    Parameters
    ----------
    scenario : Scenario
        Must use only features the batch path runs (:func:`rrarm.studies.paths.require_path`).
    variations : dict of str to ndarray, shape (n,), optional
        Per-run values: keys of :data:`rrarm.config.sweep_format.VARIATION_KEYS` (noise standard deviations in
        degrees, as in a scenario file), ``model_<p>`` / ``plant_<p>`` relative errors of an arm parameter, or
        keys of the scenario's kinds (:func:`kind_variation_keys`), in their units.
    n : int
        Number of runs.
    step : float
        RK4 step [s].

    Returns
    -------
    BatchSpec

    Raises
    ------
    ScenarioError
        A feature the batch does not run, or a varied value a kind refuses (naming the key).
    """
    require_path(scenario, BATCH)
    variations = variations or {}
    plant_nominal, model_nominal = scenario.plant, scenario.arm_hat
    plant = {
        p: getattr(plant_nominal, p) * (1.0 + variations[f"plant_{p}"])
        for p in ARM_VARIATION_PARAMETERS
        if f"plant_{p}" in variations
    }
    # Parameters not varied in the model follow the controller's nominal model, not the varied plant.
    model = {
        p: getattr(model_nominal, p) * (1.0 + variations[f"model_{p}"])
        if f"model_{p}" in variations
        else getattr(model_nominal, p)
        for p in ARM_VARIATION_PARAMETERS
    }
    c = scenario.controller
    limit = np.inf if c.torque_limit is None else np.asarray(c.torque_limit, dtype=float)
    noise = scenario.noise
    q_std = np.zeros(2) if noise is None else np.asarray(noise.q_std)
    qd_std = np.zeros(2) if noise is None else np.asarray(noise.qd_std)
    scenarios, index = _per_run_scenarios(scenario, variations, n)
    if batch_kernel(scenario) == "vectorized":
        kinds = _vectorized_arguments(scenarios, index)
        model = {p: v for p, v in model.items() if p in RIGID_BODY_PARAMETERS}
    elif scenario.environment is not None:
        walls, kernel_kinds = _with_walls(scenario, variations, scenarios, index, n)
        kinds = {"kinds": kernel_kinds, "walls": walls}
    else:
        kinds = {"kinds": _kernel_kinds(scenarios, index)}
    arguments = {
        "arm": plant_nominal,
        "q0": scenario.q0,
        "qd0": scenario.qd0,
        "duration": scenario.simulation.duration,
        "n_runs": n,
        "plant": plant,
        "model": model,
        **kinds,
        "torque_limit": variations.get("torque_limit", limit),
        "step": step,
        "control_rate": c.rate,
        "q_std": np.radians(variations["noise_q_std_deg"]) if "noise_q_std_deg" in variations else q_std,
        "qd_std": np.radians(variations["noise_qd_std_deg_s"]) if "noise_qd_std_deg_s" in variations else qd_std,
        "noise_seed": variations.get("noise_seed", 0 if noise is None else noise.seed),
        "output_rate": scenario.simulation.output_rate,
        "singularity_threshold": scenario.singularity_threshold,
        "tolerance": scenario.verification.tolerance,
        "steady_state_window": scenario.verification.steady_state_window,
    }
    if "torque_limit" in variations:
        arguments["torque_limit"] = np.asarray(variations["torque_limit"], dtype=float)[:, None] * np.ones((1, 2))
    return BatchSpec(**arguments)


def run_in_batch(scenario: Scenario, *, step: float = DEFAULT_BATCH_STEP) -> BatchResult:
    """One scenario through the batch path: a batch of one run.

    Parameters
    ----------
    scenario : Scenario
    step : float
        RK4 step [s].

    Returns
    -------
    BatchResult
    """
    return batch_spec(scenario, step=step).simulate()
