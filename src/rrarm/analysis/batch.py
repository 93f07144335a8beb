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
from ..sim.assembly import assembled_result, reference_at
from ..sim.contact import ContactEvent, ContactLog
from ..sim.loop import stop_message
from ..sim.result import BATCH_SIMULATOR, RunSettings, SimulationResult
from ..sim.trajectory import Trajectory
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

    def run_result(
        self,
        i: int,
        *,
        arm: RRArm,
        controller,
        reference,
        limit=None,
        noise=None,
        singularity_threshold: float,
        every: int = 1,
        kinematics: tuple | None = None,
        environment=None,
    ) -> SimulationResult:
        """Run ``i`` of the batch as the record :func:`rrarm.simulate` makes, for :func:`rrarm.verify` to judge.

        The batch must have been simulated with ``keep_samples``. The arrays derived from the states (tip,
        reference, det J, the torque after saturation) are computed as a single run's are
        (:func:`rrarm.sim.assembly.assembled_result`); the settings say the compiled batch made it
        (``simulated_by``), so a check whose premise is what only :func:`rrarm.simulate` integrates beside the
        motion (a mismatched model's forced error equation) says it is not evaluated in the batch.

        Parameters
        ----------
        i : int
            The run.
        arm : RRArm
            Run i's plant.
        controller : callable
            Run i's control law, as :func:`rrarm.simulate` would be given it (its ``design``, ``policy`` and
            ``arm_hat`` complete the settings).
        reference : callable
            Run i's reference.
        limit : array_like, shape (2,), or None
            Run i's saturation [N m].
        noise : MeasurementNoise or None
            Run i's measurement noise.
        singularity_threshold : float
            |det J| at which the runs stopped [m^2].
        every : int
            Keep every ``every``-th sample (and the last): the run at a lower output rate than the batch's.
        kinematics : tuple of ndarray, optional
            Run i's row of :meth:`kinematics` (computed for many runs at once); default: computed here.
        environment : Environment, optional
            Run i's walls, for a batch that ran against walls: the result's contact log is theirs, from the
            batch's events (:meth:`rrarm.sim.contact.ContactLog.at_samples`, as a single run's).

        Returns
        -------
        SimulationResult

        Raises
        ------
        ValueError
            If the batch kept no states.
        """
        s = self.samples
        if s.q is None:
            raise ValueError("the batch kept no states: simulate it with keep_samples=True to read a run back")
        k = int(np.sum(np.isfinite(s.t[i])))
        # A slice where it ends on the last sample (views, no copies), else the indices with the last appended.
        kept = slice(0, k, every) if (k - 1) % every == 0 else np.append(np.arange(0, k, every), k - 1)
        states = [s.q[i, kept], s.qd[i, kept]]
        names = ()
        if s.controller_state is not None:
            states.append(s.controller_state[i, kept])
            names = tuple(getattr(controller, "state_names", ()))
        y = np.concatenate(states, axis=1)
        status = str(s.status[i])
        duration = s.settings["duration"]
        if status == "completed":
            message = f"reached t = {duration:g} s"
        elif status == "integrator failure":  # only against walls: the loop with walls says why
            t_end = float(s.t_stop[i])
            message = f"stopped at t = {t_end:.6g} s: {s.contact.failure[i]}"
        else:
            t_end = float(s.t_stop[i]) if np.isfinite(s.t_stop[i]) else float(s.t[i, k - 1])
            message = stop_message(status, t_end, y[-1], singularity_threshold)
        rate = s.settings["control_rate"]
        settings = RunSettings(
            duration_s=float(duration),
            output_rate_hz=float(s.settings["output_rate"]) / every,
            singularity_threshold_m2=float(singularity_threshold),
            method="RK4" if rate is None else "zero-order hold + RK4",
            step_s=float(s.settings["step"]),
            torque_limit_n_m=None if limit is None else tuple(float(v) for v in np.broadcast_to(limit, (2,))),
            control_rate_hz=None if rate is None else float(rate),
            noise=noise,
            design=getattr(controller, "design", None),
            singularity_policy=getattr(controller, "policy", None),
            model=getattr(controller, "arm_hat", None),
            simulated_by=BATCH_SIMULATOR,
            plant_dynamics="RRArm.forward_dynamics"
            if s.contact is None
            else "RRArm.forward_dynamics with the walls' force",
        )
        t = s.t[i, kept]
        if kinematics is not None:
            kinematics = tuple(a[kept] for a in kinematics)
        contact = None
        if s.contact is not None:
            if environment is None:
                raise ValueError("the batch ran against walls: pass the run's environment to read it back")
            q, qd = y[:, :2], y[:, 2:4]
            p, pd = (
                (kinematics[0], kinematics[1])
                if kinematics is not None
                else (arm.tip_position(q), arm.tip_velocity(q, qd))
            )
            events = tuple(ContactEvent(*event) for event in s.contact.events(i))
            contact = ContactLog.at_samples(environment, tuple(s.contact.initial[i]), events, t, p, pd)
        return assembled_result(
            arm,
            Trajectory(t, y, status, message),
            settings,
            given=controller,
            reference=reference,
            tau_demand=np.ascontiguousarray(s.tau_demand[:, i, kept].T),
            limit=None if limit is None else np.broadcast_to(np.asarray(limit, dtype=float), (2,)),
            state_names=names,
            n_loop=y.shape[1],
            contact=contact,
            kinematics=kinematics,
        )

    def kinematics(self, runs, arm: RRArm, reference) -> tuple:
        """The tip and the reference at the samples of several runs of one plant and reference, at once.

        Parameters
        ----------
        runs : array_like of int, shape (G,)
        arm : RRArm
            Their plant.
        reference : callable
            Their reference.

        Returns
        -------
        tuple of ndarray
            (p, p', det J, p_ref, p_ref', p_ref''), shapes (G, K, 2) and (G, K) for det J [m], [m/s], [m^2],
            [m/s^2]; what :func:`rrarm.sim.assembly.assembled_result` computes for one run, for :meth:`run_result`.
        """
        s = self.samples
        q, qd = s.q[runs], s.qd[runs]
        # A run's columns after its last sample are NaN; any time will do there (they are never read).
        t = np.nan_to_num(s.t[runs], nan=0.0)
        if np.all(t == t[:1]):  # the runs share their samples (none stopped early): the reference once for all
            path = tuple(np.broadcast_to(a, q.shape) for a in reference_at(reference, t[0]))
        else:
            path = reference_at(reference, t)
        return (arm.tip_position(q), arm.tip_velocity(q, qd), arm.jacobian_det(q), *path)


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
        ``rrarm sweep`` builds from a scenario with :func:`rrarm.studies.batch_runs.batch_spec`); ``walls`` (a
        :class:`rrarm.compiled.batch.BatchWalls`, with ``kinds``: each run's walls, every contact onset and loss
        located inside its step).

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
