"""``simulate_batch``: the batch path's runs (:mod:`rrarm.compiled.batch`) measured by the one metrics module.

The compiled kernel records every run's output samples; :func:`sample_metrics`
turns them into the same metrics a single run gets from
:func:`rrarm.loop_metrics`, so a run measured here and the same run simulated
alone agree wherever their samples do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..compiled.batch import BatchSamples, run_batch
from ..model.arm import RRArm
from .metrics import DEFAULT_STEADY_STATE_WINDOW, DEFAULT_TOLERANCE, BatchMetrics, sample_metrics

__all__ = ["simulate_batch", "BatchResult", "measure_batch"]


@dataclass(frozen=True, eq=False)
class BatchResult:
    """N runs: their samples, outcomes and metrics.

    Attributes
    ----------
    samples : BatchSamples
        The output samples (``samples.t`` per run, NaN-padded), states and per-run parameters.
    metrics : BatchMetrics
        Every metric per run (``metrics.run(i)`` for run i's as a LoopMetrics).
    """

    samples: BatchSamples
    metrics: BatchMetrics

    @property
    def t(self) -> np.ndarray:
        """The output grid, shape (K,) [s] (a run that stopped at a singularity has one more sample, at ``samples.t_stop``)."""
        return self.samples.grid

    @property
    def error_norm(self) -> np.ndarray:
        """|e| on the output grid, shape (N, K) [m]; NaN after a run stopped."""
        return self._on_grid(self.samples.error_norm[..., None])[..., 0]

    def _on_grid(self, values):
        k = self.samples.grid.size
        on_grid = self.samples.t[:, :k] == self.samples.grid[None, :]
        return np.where(on_grid[..., None], values[:, :k], np.nan)

    @property
    def q(self) -> np.ndarray | None:
        """Joint angles on the output grid, shape (N, K, 2) [rad], when ``keep_samples`` was set."""
        return None if self.samples.q is None else self._on_grid(self.samples.q)

    @property
    def qd(self) -> np.ndarray | None:
        """Joint rates on the output grid, shape (N, K, 2) [rad/s], when ``keep_samples`` was set."""
        return None if self.samples.qd is None else self._on_grid(self.samples.qd)

    @property
    def q_final(self) -> np.ndarray:
        """Where each run ended, shape (N, 2) [rad]."""
        return self.samples.q_final

    @property
    def qd_final(self) -> np.ndarray:
        """Joint rates where each run ended, shape (N, 2) [rad/s]."""
        return self.samples.qd_final

    @property
    def status(self) -> np.ndarray:
        """ "completed", "singularity" or "diverged", shape (N,)."""
        return self.samples.status

    @property
    def success(self) -> np.ndarray:
        """True for the runs that completed, shape (N,)."""
        return self.samples.status == "completed"

    @property
    def final_error(self) -> np.ndarray:
        """|e| at each run's last sample, shape (N,) [m]."""
        return self.metrics.final_error_m

    @property
    def steady_state_rms_error(self) -> np.ndarray:
        """RMS of |e| over the steady-state window, shape (N,) [m]."""
        return self.metrics.steady_state_rms_error_m

    @property
    def settling_time(self) -> np.ndarray:
        """Settling time to the tolerance, shape (N,) [s]; inf if never."""
        return self.metrics.settling_time_s

    @property
    def peak_torque(self) -> np.ndarray:
        """Largest |tau| applied per joint at the samples, shape (N, 2) [N m]."""
        return self.metrics.peak_torque_n_m

    @property
    def settings(self) -> dict:
        """The batch's step, duration, rates, and whether the kernel was compiled."""
        return self.samples.settings


def measure_batch(
    samples: BatchSamples,
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    steady_state_window: float = DEFAULT_STEADY_STATE_WINDOW,
) -> BatchMetrics:
    """The metrics of a batch's runs from their samples (:func:`rrarm.analysis.metrics.sample_metrics`).

    Parameters
    ----------
    samples : BatchSamples
    tolerance : float
        Error band [m].
    steady_state_window : float
        Longest steady-state window [s].

    Returns
    -------
    BatchMetrics
    """
    damped = samples.damping > 0.0
    return sample_metrics(
        samples.t,
        samples.error_norm,
        samples.tau_demand,
        *samples.trig_q2,
        plant_lengths=samples.plant_lengths,
        duration=samples.settings["duration"],
        torque_limit=samples.torque_limit,
        model_lengths=samples.model_lengths,
        damping=np.where(damped, samples.damping, 0.0) if np.any(damped) else None,
        damping_band=samples.damping_band if np.any(damped) else None,
        tolerance=tolerance,
        window=steady_state_window,
    )


def simulate_batch(
    arm: RRArm,
    q0,
    qd0,
    duration: float,
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    steady_state_window: float = DEFAULT_STEADY_STATE_WINDOW,
    **options,
) -> BatchResult:
    """Simulate N runs of the operational-space loop, each with its own parameters, and measure them.

    Parameters
    ----------
    arm : RRArm
        Nominal arm: the plant's and the controller's parameters not overridden.
    q0, qd0 : array_like, shape (2,) or (N, 2)
        Initial joint angles [rad] and rates [rad/s].
    duration : float
        Length of each run [s], a whole number of steps.
    tolerance : float
        Band for the settling, final and steady-state error [m].
    steady_state_window : float
        Longest steady-state window [s] (at most half the run).
    **options
        Keyword options of the batch, each a scalar or per run:

        ``n_runs`` (N, when no argument already has length N);
        ``plant``, ``model`` (dicts of arm parameters, shape (N,) each; the
        controller's model defaults to the nominal ``arm``, not to the
        overridden plant); ``kp``, ``kd`` (gain diagonals [1/s^2], [1/s],
        shape (N,) or (N, 2)); ``center`` (m, shape (2,) or (N, 2)),
        ``radius`` (m; 0 is a fixed point at ``center``), ``omega`` (signed,
        > 0 counterclockwise, rad/s), ``phase`` (rad); ``torque_limit`` (N m
        per joint, inf for none); ``damping`` (lambda_max [m], 0: the exact
        inverse) and ``damping_band`` (eps [m], inf: constant damping);
        ``step`` (RK4 step [s], default 1 ms); ``control_rate`` (zero-order
        hold [Hz], its period a whole number of steps); ``q_std``,
        ``qd_std`` (measurement noise per joint [rad], [rad/s], needs
        ``control_rate``) and ``noise_seed`` (per run); ``output_rate``
        [Hz]; ``singularity_threshold`` [m^2]; ``keep_samples`` (also keep q');
        ``kinds`` (a :class:`rrarm.compiled.batch.KernelKinds`: any controller and reference kind on the loop
        assembled from the kinds' rows, joint friction allowed in ``plant`` and ``model``; what
        ``rrarm sweep`` builds from a scenario with :func:`rrarm.studies.batch_runs.batch_spec`).

    Returns
    -------
    BatchResult

    Raises
    ------
    ValueError
        Naming the argument that is wrong, or with the memory a batch too
        big would need.

    Examples
    --------
    >>> import numpy as np, rrarm
    >>> kp = np.array([[16.0, 16.0], [25.0, 25.0]])  # (N, 2): two runs, each with its two axes
    >>> batch = rrarm.simulate_batch(rrarm.RRArm(g=9.81), [-np.pi / 3, 2 * np.pi / 3], [0.0, 0.0], 3.0, kp=kp)
    >>> batch.success.tolist(), bool(batch.settling_time[1] < batch.settling_time[0])
    ([True, True], True)
    """
    samples = run_batch(arm, q0, qd0, duration, **options)
    return BatchResult(samples, measure_batch(samples, tolerance=tolerance, steady_state_window=steady_state_window))
