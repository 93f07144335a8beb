"""The specification verdict: does the run meet e'' + K_D e' + K_P e = 0?

The specification (spec file, "Controller") is that with a perfect model the
task error follows the designed linear dynamics, so e -> 0 with the transient
fixed by K_P and K_D. A run passes when every check below holds:

============================  ==================================================
check                         passes when
============================  ==================================================
``completed``                 the run reached its duration (no singular stop,
                              no integrator failure)
``matches_error_dynamics``    max_t |e_sim(t) - e_pred(t)| <= ``accuracy``,
                              e_pred the closed-form solution from e(0), e'(0)
``settles``                   |e| enters the ``tolerance`` band for good, no
                              later than the predicted settling time plus
                              ``settling_margin``
``final_error``               |e(T)| <= ``tolerance``
``steady_state_rms``          RMS of |e| over the last ``steady_state_window``
                              seconds (at most the second half of the run)
                              <= ``tolerance``
``clear_of_singularity``      min_t |det J| > the simulation's singularity
                              threshold
============================  ==================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..control.error_dynamics import predicted_error, predicted_settling_time, settling_time
from ..sim.result import SimulationResult

__all__ = ["VerificationSettings", "Check", "Verdict", "verify", "loop_metrics", "singularity_metrics"]


@dataclass(frozen=True)
class VerificationSettings:
    """Thresholds of the verdict.

    Parameters
    ----------
    tolerance : float
        Error band for settling, final and steady-state error [m].
    accuracy : float
        Largest allowed deviation of the simulated error from the closed form [m].
    settling_margin : float
        Allowed lateness of the measured settling time over the prediction [s].
    steady_state_window : float
        Length of the final stretch over which the steady-state RMS is taken [s].
    """

    tolerance: float = 1e-3
    accuracy: float = 1e-8
    settling_margin: float = 0.05
    steady_state_window: float = 5.0

    def __post_init__(self):
        for name, unit in (("tolerance", "m"), ("accuracy", "m"), ("steady_state_window", "s")):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0 {unit}, got {value!r}")
        if not (math.isfinite(self.settling_margin) and self.settling_margin >= 0):
            raise ValueError(f"settling_margin must be a finite number >= 0 s, got {self.settling_margin!r}")


@dataclass(frozen=True)
class Check:
    """One line of the verdict: ``measured`` compared with ``threshold``."""

    name: str
    description: str
    measured: float | None
    threshold: float | None
    unit: str
    passed: bool

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "name": self.name,
            "description": self.description,
            "measured": _json_number(self.measured),
            "threshold": _json_number(self.threshold),
            "unit": self.unit,
            "passed": self.passed,
        }


@dataclass(frozen=True, eq=False)
class Verdict:
    """The outcome of :func:`verify`.

    Attributes
    ----------
    passed : bool
        True only if every check passed.
    checks : tuple of Check
        Each check with its measurement and threshold.
    metrics : dict
        The figures behind the checks (gains and what they imply, settling
        times, errors, torques, |det J|).
    e_pred, ed_pred : ndarray, shape (N, 2)
        The closed-form error and rate on the result's time grid [m], [m/s].
    settings : VerificationSettings
    """

    passed: bool
    checks: tuple[Check, ...]
    metrics: dict
    e_pred: np.ndarray = field(repr=False)
    ed_pred: np.ndarray = field(repr=False)
    settings: VerificationSettings = VerificationSettings()

    @property
    def failed_checks(self) -> list[str]:
        """Names of the checks that failed."""
        return [c.name for c in self.checks if not c.passed]

    def to_dict(self) -> dict:
        """JSON-ready form: verdict, failed checks, each check, metrics, thresholds."""
        return {
            "verdict": "PASS" if self.passed else "FAIL",
            "failed_checks": self.failed_checks,
            "checks": [c.to_dict() for c in self.checks],
            "metrics": {k: _json_number(v) for k, v in self.metrics.items()},
            "thresholds": {
                "tolerance_m": self.settings.tolerance,
                "accuracy_m": self.settings.accuracy,
                "settling_margin_s": self.settings.settling_margin,
                "steady_state_window_s": self.settings.steady_state_window,
            },
        }


def _json_number(value):
    """Map floats (and tuples of them) to JSON-safe values; inf and nan become None."""
    if isinstance(value, (tuple, list, np.ndarray)):
        return [_json_number(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def loop_metrics(result: SimulationResult) -> dict:
    """What the loop's non-ideal parts did: saturation and the controller's rate.

    Saturation is counted on the controller's grid under sampled-data control
    (the held torques), else on the output grid.

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    dict
        ``torque_limit_n_m``, ``saturation_fraction`` (per joint, the share of
        samples whose demand exceeded the limit), ``max_torque_excess_n_m``
        (per joint, the largest demand beyond the limit), ``control_rate_hz``;
        None where the run had no such condition.
    """
    limit = result.settings.get("torque_limit")
    demand = result.control.tau_demand if result.control is not None else result.tau_demand
    metrics = {
        "torque_limit_n_m": None,
        "saturation_fraction": None,
        "max_torque_excess_n_m": None,
        "control_rate_hz": result.settings.get("control_rate"),
    }
    if limit is not None and demand is not None and len(demand):
        limit = np.asarray(limit, dtype=float)
        excess = np.abs(demand) - limit
        metrics.update(
            torque_limit_n_m=tuple(float(v) for v in limit),
            saturation_fraction=tuple(float(v) for v in np.mean(excess > 0.0, axis=0)),
            max_torque_excess_n_m=tuple(float(v) for v in np.maximum(np.max(excess, axis=0), 0.0)),
        )
    return metrics


def singularity_metrics(result: SimulationResult, arm, *, policy: str = "stop", damping: float = 0.0) -> dict:
    """How close the run came to a singularity, and what the singularity policy did.

    Parameters
    ----------
    result : SimulationResult
    arm : RRArm
        The controller's model, whose Jacobian the policy inverts.
    policy : {"stop", "damped"}
    damping : float
        The damped least-squares lambda [m] of the "damped" policy.

    Returns
    -------
    dict
        ``singularity_policy``, ``damping_m``, ``min_singular_value_m`` (the
        smallest singular value of J met), and ``damping_active_fraction``:
        the share of samples where that singular value was below lambda, so
        the damped inverse departed materially from J^-1 (None for "stop").
    """
    sigma_min = np.linalg.svd(arm.jacobian(result.q), compute_uv=False)[..., -1]
    active = float(np.mean(sigma_min < damping)) if policy == "damped" else None
    return {
        "singularity_policy": policy,
        "damping_m": damping if policy == "damped" else None,
        "min_singular_value_m": float(np.min(sigma_min)),
        "damping_active_fraction": active,
    }


def verify(
    result: SimulationResult,
    kp=None,
    kd=None,
    settings: VerificationSettings = VerificationSettings(),
    *,
    joint_error=None,
) -> Verdict:
    """Check a run against the designed error dynamics e'' + K_D e' + K_P e = 0.

    Parameters
    ----------
    result : SimulationResult
        The run; its first sample gives e(0) and e'(0).
    kp, kd : array_like, shape (2,), optional
        Diagonals of the gains K_P [1/s^2] and K_D [1/s] whose error dynamics
        the controller imposes. None for a controller without designed error
        dynamics (the PD laws): then only convergence is checked.
    settings : VerificationSettings
        Thresholds.
    joint_error : tuple of ndarray, shape (N, 2), optional
        (e_q, e_q') [rad], [rad/s] for a joint-space design (computed torque):
        the closed form is then compared with the joint error, and the
        settling time is not predicted (the task error has no closed form).

    Returns
    -------
    Verdict
    """
    tol = settings.tolerance
    t = result.t
    duration = float(result.settings.get("duration", t[-1]))
    err = result.error_norm
    designed = kp is not None
    if designed:
        kp = tuple(float(k) for k in np.broadcast_to(np.asarray(kp, float), (2,)))
        kd = tuple(float(k) for k in np.broadcast_to(np.asarray(kd, float), (2,)))
        e_sim, ed_sim = (result.e, result.ed) if joint_error is None else joint_error
        e_pred, ed_pred = predicted_error(t, e_sim[0], ed_sim[0], kp, kd)
        deviation = float(np.max(np.linalg.norm(e_sim - e_pred, axis=-1)))
        wn = tuple(math.sqrt(k) for k in kp)
        zeta = tuple(d / (2.0 * w) for d, w in zip(kd, wn))
    else:
        e_pred = ed_pred = np.full_like(result.e, np.nan)
        deviation, wn, zeta = math.nan, None, None
    t_pred = None
    if designed and joint_error is None:
        # A bracketing grid of a twentieth of the fastest damped period, at most 1 ms.
        resolution = min(1e-3, min(2.0 * math.pi / w for w in wn) / 20.0)
        t_pred = predicted_settling_time(result.e[0], result.ed[0], kp, kd, tol, duration, resolution=resolution)
    t_meas = settling_time(t, err, tol)
    # The steady state is the last steady_state_window seconds, at most the
    # second half of the run, so a short run's transient never counts.
    window_length = min(settings.steady_state_window, 0.5 * duration)
    window = t >= t[-1] - window_length
    rms = float(np.sqrt(np.mean(err[window] ** 2)))
    final = float(err[-1])
    min_det = float(np.min(np.abs(result.det_j)))
    threshold = float(result.settings.get("singularity_threshold", 0.0))

    if t_pred is not None:
        settle_limit = t_pred + settings.settling_margin
        settle_text = f"at most the predicted one plus {settings.settling_margin:g} s"
    else:
        settle_limit = duration
        settle_text = "within the run (no closed-form prediction for this design)"
    settles = result.success and t_meas is not None and t_meas <= settle_limit
    space = "joint" if joint_error is not None else "task"
    unit = "rad" if joint_error is not None else "m"
    checks = [Check("completed", f"the run reached its duration ({result.message})", t[-1], duration, "s", result.success)]
    if designed:
        checks.append(Check(
            "matches_error_dynamics",
            f"largest |e_sim - e_pred| of the {space}-space error against the closed-form solution of "
            "e'' + K_D e' + K_P e = 0",
            deviation, settings.accuracy, unit, result.success and deviation <= settings.accuracy,
        ))  # fmt: skip
    checks += [
        Check(
            "settles",
            f"time after which |e| stays below {tol:g} m, {settle_text}",
            t_meas if t_meas is not None else math.inf, settle_limit, "s", settles,
        ),
        Check("final_error", "|e| at the end of the run", final, tol, "m", result.success and final <= tol),
        Check(
            "steady_state_rms",
            f"RMS of |e| over the last {window_length:g} s",
            rms, tol, "m", result.success and rms <= tol,
        ),
        Check(
            "clear_of_singularity",
            "smallest |det J| = l1 l2 |sin q2| met, above the simulation's stop threshold",
            min_det, threshold, "m^2", min_det > threshold,
        ),
    ]  # fmt: skip
    metrics = {
        "kp": kp,
        "kd": kd,
        "natural_frequency_rad_s": wn,
        "damping_ratio": zeta,
        "error_dynamics_space": space if designed else None,
        "initial_error_m": tuple(float(v) for v in result.e[0]),
        "initial_error_rate_m_s": tuple(float(v) for v in result.ed[0]),
        "predicted_settling_time_s": t_pred if t_pred is not None else math.inf,
        "measured_settling_time_s": t_meas if t_meas is not None else math.inf,
        "final_error_m": final,
        "steady_state_rms_error_m": rms,
        "max_error_m": float(np.max(err)),
        "max_deviation_from_closed_form_m": deviation if space == "task" else math.nan,
        "max_deviation_from_closed_form_rad": deviation if space == "joint" else math.nan,
        "peak_torque_n_m": tuple(float(v) for v in np.max(np.abs(result.tau), axis=0)),
        "steady_state_peak_torque_n_m": tuple(float(v) for v in np.max(np.abs(result.tau[window]), axis=0)),
        "min_abs_det_j_m2": min_det,
        **loop_metrics(result),
        "duration_s": duration,
        "simulated_until_s": float(t[-1]),
        "status": result.status,
        "message": result.message,
    }
    return Verdict(
        passed=all(c.passed for c in checks),
        checks=tuple(checks),
        metrics=metrics,
        e_pred=e_pred,
        ed_pred=ed_pred,
        settings=settings,
    )
