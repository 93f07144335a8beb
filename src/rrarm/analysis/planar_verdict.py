"""The verdict of a planar n-link arm's run (:class:`rrarm.PlanarRun`): :func:`rrarm.analysis.verdict.verify`'s
common rows on the tip's error, with the rows every n-link run can have whatever its law: the plant's energy
balance and the joint limits.

* ``plant_energy_balance``: T + U - (T + U)(0) = int q'^T tau dt - int q'^T F(q') dt along the run, relative to
  int |q'^T tau| dt: the plant's B, C and N agree (B' - 2C skew-symmetric, N = dU/dq) and the integrator is
  accurate (measured 1e-10 of the work at 1 ms; the error grows as step^4);
* ``within_joint_limits``: every joint stays inside the arm's limits (not evaluated without limits).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sim.result import RunSettings
from .metrics import LoopMetrics, sample_metrics
from .verdict import Check, VerificationSettings, Verdict, not_evaluated, verify

__all__ = ["verify_planar_run", "plant_energy_row", "joint_limits_row", "limit_margin", "energy_residual"]

# The energy balance's bound, relative to the work: RK4's error at the steps a run uses (1 ms: 1e-10).
_ENERGY_BOUND = 1e-6


@dataclass(frozen=True)
class _TaskRun:
    """The part of a run :func:`verify` reads: its samples' tip error and how it ended."""

    t: np.ndarray
    e: np.ndarray
    ed: np.ndarray
    success: bool
    status: str
    message: str
    settings: RunSettings


def energy_residual(run) -> np.ndarray:
    """T + U - (T + U)(0) - (int q'^T tau dt - int q'^T F(q') dt) along ``run`` [J], shape (K,): zero but for the
    integrator's error when the plant's B, C and N agree.

    Parameters
    ----------
    run : rrarm.PlanarRun
    """
    energy = run.energy
    return energy - energy[0] - (run.work - run.friction_work)


def plant_energy_row(run) -> Check:
    """``plant_energy_balance``: T + U - (T + U)(0) against the work on the joints less friction's, along ``run``.

    Parameters
    ----------
    run : rrarm.PlanarRun

    Returns
    -------
    Check
    """
    energy = run.energy
    residual = np.max(np.abs(energy_residual(run)))
    scale = max(float(run.absolute_work[-1]), float(np.max(np.abs(energy - energy[0]))), 1e-300)
    relative = float(residual) / scale
    return Check(
        "plant_energy_balance",
        "largest |T + U - (T + U)(0) - int q'^T (tau - F) dt| relative to int |q'^T tau| dt",
        relative,
        _ENERGY_BOUND,
        "",
        relative <= _ENERGY_BOUND,
    )


def joint_limits_row(run) -> Check:
    """``within_joint_limits``: the joints' smallest distance from their limits along ``run``.

    Parameters
    ----------
    run : rrarm.PlanarRun

    Returns
    -------
    Check
        Not evaluated on an arm without joint limits.
    """
    description = "smallest distance of any joint from its nearest limit along the run"
    if run.arm.joint_limits is None:
        return not_evaluated("within_joint_limits", description, "the arm has no joint limits", "rad")
    margin = float(np.min(limit_margin(run.arm, run.q)))
    return Check("within_joint_limits", description, margin, 0.0, "rad", margin >= 0.0)


def limit_margin(arm, q) -> np.ndarray:
    """The smallest distance of any joint from its nearest limit [rad], shape (...); NaN without limits.

    Parameters
    ----------
    arm : rrarm.PlanarArm
    q : ndarray, shape (..., n)
        Joint angles [rad].
    """
    if arm.joint_limits is None:
        return np.full(np.shape(q)[:-1], np.nan)
    low, high = np.asarray(arm.joint_limits).T
    return np.min(np.minimum(q - low, high - q), axis=-1)


def _loop_metrics(run, error, settings: VerificationSettings) -> LoopMetrics:
    """The common metrics of an n-link run: :func:`sample_metrics`, with the closest approach measured here."""
    sigma_min = np.linalg.svd(run.arm.jacobian(run.q), compute_uv=False)[:, -1]
    metrics = sample_metrics(
        run.t[None, :],
        np.linalg.norm(error, axis=-1)[None, :],
        run.tau.T[:, None, :],
        None,
        None,
        plant_lengths=np.array([[link.length for link in run.arm.links]]),
        duration=run.duration,
        tolerance=settings.tolerance,
        window=settings.steady_state_window,
        closest_approach=(np.array([np.min(run.arm.manipulability(run.q))]), np.array([np.min(sigma_min)])),
    )
    return metrics.run(0)


def verify_planar_run(
    run,
    error,
    error_rate,
    *,
    kp=None,
    kd=None,
    design_reason: str = "",
    extra_checks=(),
    settings: VerificationSettings = VerificationSettings(),
) -> Verdict:
    """:func:`rrarm.analysis.verdict.verify` on an n-link run's tip error: the one verdict every run gets.

    Parameters
    ----------
    run : rrarm.PlanarRun
    error, error_rate : ndarray, shape (K, 2)
        The tip's error p_d - p [m] and its rate [m/s] at the run's samples.
    kp, kd : array_like, shape (2,), optional
        The task-space error dynamics the law imposes, where it does (with the exact model); None otherwise.
    design_reason : str
        Why the closed form does not apply, when ``kp`` is None for a reason (the row then reads it).
    extra_checks : sequence of Check
        The rows of the law's own theory.
    settings : VerificationSettings
        Thresholds of the common rows.

    Returns
    -------
    Verdict
    """
    task_run = _TaskRun(
        t=run.t,
        e=error,
        ed=error_rate,
        success=run.completed,
        status=run.status,
        message=run.message,
        settings=RunSettings(
            duration_s=run.duration,
            output_rate_hz=1.0 / run.step,
            singularity_threshold_m2=run.singularity_threshold,
            method="RK4",
            step_s=run.step,
        ),
    )
    return verify(
        task_run,
        kp,
        kd,
        settings,
        extra_checks=list(extra_checks),
        design_reason=design_reason,
        metrics=_loop_metrics(run, error, settings),
    )
