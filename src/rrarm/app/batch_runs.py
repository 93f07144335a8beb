"""Scenarios on the batch path: a scenario, and variations of it, as a :class:`BatchSpec` for :func:`rrarm.simulate_batch`.

Every feature the batch path declares (:data:`rrarm.app.paths.BATCH`) is
mapped here and nowhere else: the plant (with its payload) and the
controller's model, both gain diagonals, the circle or fixed point, torque
limits, the singularity policy, sampled-data control and its measurement
noise, the initial state, the output rate and the verdict's tolerance and
steady-state window. A sweep varies some of them per run (``variations``);
one scenario alone is the same call with none.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from ..analysis.batch import BatchResult, simulate_batch
from ..analysis.metrics import DEFAULT_STEADY_STATE_WINDOW, DEFAULT_TOLERANCE
from ..control.controllers import DEFAULT_KD, DEFAULT_KP
from ..control.references import Circle
from ..control.singularity import DEFAULT_DAMPING_BAND
from ..model.arm import RIGID_BODY_PARAMETERS, RRArm
from ..sim.batch import DEFAULT_BATCH_STEP
from ..sim.loop import DEFAULT_OUTPUT_RATE, DEFAULT_SINGULARITY_THRESHOLD
from .paths import BATCH, require_path
from .reference_kinds import reference_kind
from .scenario import Scenario

__all__ = ["BatchSpec", "batch_spec", "run_in_batch", "DEFAULT_BATCH_STEP"]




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

    def simulate(self) -> BatchResult:
        """The batch's runs and their metrics."""
        options = {f.name: getattr(self, f.name) for f in fields(self)
                   if f.name not in ("arm", "q0", "qd0", "duration")}  # fmt: skip
        return simulate_batch(self.arm, self.q0, self.qd0, self.duration, **options)


def _gain_arguments(scenario, variations, n):
    kp, kd = np.asarray(scenario.kp, dtype=float), np.asarray(scenario.kd, dtype=float)
    if "wn" not in variations and "zeta" not in variations:
        return {"kp": kp, "kd": kd}
    # A varied wn or zeta sets both axes; what is not varied keeps each axis's own value.
    wn = np.sqrt(kp)[None, :] * np.ones((n, 1))
    zeta = (kd / (2.0 * np.sqrt(kp)))[None, :] * np.ones((n, 1))
    if "wn" in variations:
        wn = np.asarray(variations["wn"], dtype=float)[:, None] * np.ones((1, 2))
    if "zeta" in variations:
        zeta = np.asarray(variations["zeta"], dtype=float)[:, None] * np.ones((1, 2))
    return {"kp": wn**2, "kd": 2.0 * zeta * wn}


def batch_spec(scenario: Scenario, variations: dict | None = None, n: int = 1, *,
               step: float = DEFAULT_BATCH_STEP) -> BatchSpec:  # fmt: skip
    """The batch of ``n`` runs of ``scenario``, some values varied per run.

    Parameters
    ----------
    scenario : Scenario
        Must use only features the batch path runs (:func:`rrarm.app.paths.require_path`).
    variations : dict of str to ndarray, shape (n,), optional
        Per-run values: keys of :data:`rrarm.app.sweep_format.VARIATION_KEYS` (noise standard deviations in degrees, as in a
        scenario file), or ``model_<p>`` / ``plant_<p>`` relative errors of an arm parameter.
    n : int
        Number of runs.
    step : float
        RK4 step [s].

    Returns
    -------
    BatchSpec
    """
    require_path(scenario, BATCH)
    variations = variations or {}
    plant_nominal, model_nominal = scenario.plant, scenario.arm_hat
    plant = {p: getattr(plant_nominal, p) * (1.0 + variations[f"plant_{p}"]) for p in RIGID_BODY_PARAMETERS
             if f"plant_{p}" in variations}  # fmt: skip
    # Parameters not varied in the model follow the controller's nominal model, not the varied plant.
    model = {p: getattr(model_nominal, p) * (1.0 + variations[f"model_{p}"]) if f"model_{p}" in variations
             else getattr(model_nominal, p) for p in RIGID_BODY_PARAMETERS}  # fmt: skip
    c = scenario.controller
    policy = c.policy
    limit = np.inf if c.torque_limit is None else np.asarray(c.torque_limit, dtype=float)
    noise = scenario.noise
    q_std = np.zeros(2) if noise is None else np.asarray(noise.q_std)
    qd_std = np.zeros(2) if noise is None else np.asarray(noise.qd_std)
    arguments = {
        "arm": plant_nominal,
        "q0": scenario.q0,
        "qd0": scenario.qd0,
        "duration": scenario.simulation.duration,
        "n_runs": n,
        "plant": plant,
        "model": model,
        **_gain_arguments(scenario, variations, n),
        # The kind's row says how the kernel takes it (require_path has refused the kinds it does not run).
        **reference_kind(scenario.reference).batch(scenario.reference, variations),
        "torque_limit": variations.get("torque_limit", limit),
        "damping": variations.get("damping", policy.damping),
        "damping_band": variations.get("damping_band", policy.band),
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
    if "damping" in variations and policy.stops:
        # A sweep over damping on a "stop" base means the damped policy, with its default band.
        arguments["damping_band"] = variations.get("damping_band", DEFAULT_DAMPING_BAND)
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
