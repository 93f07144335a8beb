"""The specification verdict: does the run meet what it claims?

The exercise's specification (spec file, "Controller") is that with a perfect
model the task error follows the designed linear dynamics, so e -> 0 with the
transient fixed by K_P and K_D. Every run gets the rows below; each kind of
controller and reference adds the checks its theory supports
(:mod:`rrarm.kinds.controllers`, :mod:`rrarm.kinds.references`), and a
row that does not fit the run reads "not evaluated" with the reason (a
closed form on a wrong model, tracking on a data run, anything on a run that
stopped early). A run passes when no row fails and one was evaluated:

============================  ==================================================
check                         passes when
============================  ==================================================
``completed``                 the run reached its duration (no singular stop,
                              no divergence, no integrator failure)
``matches_error_dynamics``    max_t |e_sim(t) - e_pred(t)| <= ``accuracy``,
                              e_pred the closed-form solution from e(0), e'(0)
``settles``                   |e| enters the ``tolerance`` band for good, no
                              later than the predicted settling time plus
                              ``settling_margin``
``final_error``               |e(T)| <= ``tolerance``
``steady_state_rms``          RMS of |e| over the steady-state window
                              <= ``tolerance``
``clear_of_singularity``      min_t |det J| > the simulation's singularity
                              threshold
============================  ==================================================

The measured figures (settling time, errors, torques, closeness to a
singularity) are :class:`rrarm.analysis.metrics.LoopMetrics`, defined once
for every path; the figures of the design (gains, the closed form and the
deviation from it) are :class:`DesignMetrics`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..control.error_dynamics import ErrorDesign, predicted_error, predicted_settling_time
from ..sim.result import SimulationResult
from .metrics import DEFAULT_STEADY_STATE_WINDOW, DEFAULT_TOLERANCE, LoopMetrics, loop_metrics, settled_by

__all__ = [
    "VerificationSettings",
    "Check",
    "DesignMetrics",
    "Verdict",
    "RecordedVerdict",
    "verify",
    "not_evaluated",
    "METRICS_SCHEMA_VERSION",
    "COMMON_CHECKS",
]

#: Version of the ``metrics.json`` layout. 2: the keys of version 1 (unversioned) kept, plus
#: ``steady_state_window_s``, ``damping_band_m`` and ``min_singular_value_m`` for every run.
#: 3: the keys of version 2 kept; the scenario's arms gain the friction keys, and adaptive runs add the
#: checks ``energy_balance`` and ``lyapunov_non_increasing`` and ``scenario.controller.estimates``.
#: 4: the keys of version 3 kept; a check may be not evaluated (``passed`` null, ``status`` "not evaluated",
#: ``reason`` why), the document gains ``reason`` (why it FAILed, one line) and ``not_evaluated_checks``,
#: and the checks of each kind's theory (``matches_forced_error_dynamics``, ``reaching_condition``,
#: ``boundary_layer_bound``, the data checks of an excitation run) appear where they apply.
METRICS_SCHEMA_VERSION = 5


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
        Length of the final stretch over which the steady-state RMS is taken [s]
        (at most half the run).
    """

    tolerance: float = DEFAULT_TOLERANCE
    accuracy: float = 1e-8
    settling_margin: float = 0.05
    steady_state_window: float = DEFAULT_STEADY_STATE_WINDOW

    def __post_init__(self):
        for name, unit in (("tolerance", "m"), ("accuracy", "m"), ("steady_state_window", "s")):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0 {unit}, got {value!r}")
        if not (math.isfinite(self.settling_margin) and self.settling_margin >= 0):
            raise ValueError(f"settling_margin must be a finite number >= 0 s, got {self.settling_margin!r}")


@dataclass(frozen=True)
class Check:
    """One line of the verdict: ``measured`` compared with ``threshold``, or not evaluated and why.

    Attributes
    ----------
    name, description : str
        The check's id and what it measures, in a line.
    measured, threshold : float or None
        The figure and the bound it is held to, in ``unit``.
    unit : str
    passed : bool or None
        True PASS, False FAIL, None not evaluated (the check does not apply to this run; ``reason`` says why).
    reason : str
        Why a check was not evaluated ("" when it was).
    """

    name: str
    description: str
    measured: float | None
    threshold: float | None
    unit: str
    passed: bool | None
    reason: str = ""

    @property
    def status(self) -> str:
        """ "PASS", "FAIL" or "not evaluated"."""
        return "not evaluated" if self.passed is None else ("PASS" if self.passed else "FAIL")

    @property
    def summary(self) -> str:
        """One line: the check's name, status and, for FAIL or not evaluated, the figure or the reason."""
        if self.passed is None:
            return f"{self.name}: not evaluated: {self.reason}"
        if self.passed:
            return f"{self.name}: PASS"
        figure = "" if self.measured is None else f"{_format(self.measured)}"
        bound = "" if self.threshold is None else f" against {_format(self.threshold)}"
        unit = f" {self.unit}" if self.unit else ""
        return f"{self.name}: FAIL, {figure}{bound}{unit} ({self.description})"

    def not_evaluated(self, reason: str) -> "Check":
        """The same row, marked not evaluated.

        Parameters
        ----------
        reason : str
            Why the check does not apply to the run, in one line (shown in the verdict in place of PASS/FAIL).

        Returns
        -------
        Check
        """
        return Check(self.name, self.description, self.measured, self.threshold, self.unit, None, reason)

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "name": self.name,
            "description": self.description,
            "measured": _json_number(self.measured),
            "threshold": _json_number(self.threshold),
            "unit": self.unit,
            "passed": self.passed,
            "status": self.status,
            "reason": self.reason,
        }


#: The rows every verdict has, in order; any others are the checks of a kind's own theory.
COMMON_CHECKS = (
    "completed",
    "matches_error_dynamics",
    "settles",
    "final_error",
    "steady_state_rms",
    "clear_of_singularity",
)


#: The rows of a verdict that follow from the others, in the order a reason names them after the kind's own.
_CONSEQUENCES = COMMON_CHECKS[1:]


def _telling_order(check: "Check") -> int:
    """Where a failed check comes in a reason: completed, the kind's own theory, then what follows from it."""
    if check.name == "completed":
        return 0
    if check.name not in _CONSEQUENCES:
        return 1
    return 2 + _CONSEQUENCES.index(check.name)


def not_evaluated(name: str, description: str, reason: str, unit: str = "") -> Check:
    """A verdict row that does not apply to the run, with the reason."""
    return Check(name, description, None, None, unit, None, reason)


def _format(value) -> str:
    if isinstance(value, float):
        if not math.isfinite(value):
            return "never" if value > 0 else str(value)
        return f"{value:.3g}"
    return str(value)


@dataclass(frozen=True)
class DesignMetrics:
    """The designed error dynamics and how far the run was from them.

    Attributes
    ----------
    design : ErrorDesign or None
        None for a law without designed error dynamics (the PD laws).
    initial_error_m, initial_error_rate_m_s : tuple of float, shape (2,)
        The task error e(0) [m] and e'(0) [m/s].
    predicted_settling_time_s : float
        From the task-space closed form; inf without one.
    max_deviation_from_closed_form : float
        max_t |e_sim - e_pred| of the designed error (m for a task-space
        design, rad for a joint-space one); NaN without a design.
    """

    design: ErrorDesign | None
    initial_error_m: tuple[float, float]
    initial_error_rate_m_s: tuple[float, float]
    predicted_settling_time_s: float
    max_deviation_from_closed_form: float

    @property
    def space(self) -> str | None:
        """ "task", "joint" or None."""
        return None if self.design is None else self.design.space

    @property
    def max_deviation_from_closed_form_m(self) -> float:
        """The task-space deviation [m]; NaN unless the design is in task space."""
        return self.max_deviation_from_closed_form if self.space == "task" else math.nan

    @property
    def max_deviation_from_closed_form_rad(self) -> float:
        """The joint-space deviation [rad]; NaN unless the design is in joint space."""
        return self.max_deviation_from_closed_form if self.space == "joint" else math.nan


@dataclass(frozen=True, eq=False)
class Verdict:
    """The outcome of :func:`verify`.

    Attributes
    ----------
    passed : bool
        True only if every check passed.
    checks : tuple of Check
        Each check with its measurement and threshold.
    design : DesignMetrics
    loop : LoopMetrics
        What the run measured, as every path defines it.
    status, message : str
        How the run ended.
    duration_s : float
        The run's intended length [s].
    e_pred, ed_pred : ndarray, shape (N, 2)
        The closed-form error and rate on the result's time grid [m], [m/s].
    settings : VerificationSettings
    control_rate_hz : float or None
        The controller's rate under sampled-data control.
    singularity_policy : str
    damping_m, damping_band_m : float or None
        lambda_max and the band eps of a damped policy [m].
    """

    passed: bool
    checks: tuple[Check, ...]
    design: DesignMetrics
    loop: LoopMetrics
    status: str
    message: str
    duration_s: float
    e_pred: np.ndarray = field(repr=False)
    ed_pred: np.ndarray = field(repr=False)
    settings: VerificationSettings = VerificationSettings()
    control_rate_hz: float | None = None
    singularity_policy: str = "stop"
    damping_m: float | None = None
    damping_band_m: float | None = None

    @property
    def failed_checks(self) -> list[str]:
        """Names of the checks that failed (not those that were not evaluated)."""
        return [c.name for c in self.checks if c.passed is False]

    @property
    def not_evaluated_checks(self) -> list[str]:
        """Names of the checks that do not apply to this run."""
        return [c.name for c in self.checks if c.passed is None]

    @property
    def label(self) -> str:
        """ "PASS" or "FAIL"."""
        return "PASS" if self.passed else "FAIL"

    @property
    def reason(self) -> str:
        """Why the run FAILed, in one line: the telling failed check in full, then the names of the others.

        The telling one is the first of: ``completed`` (a run that stopped early), a check of the kind's own
        theory (a reaching condition broken explains the tracking that follows from it), the closed form, the
        tracking rows, the singularity's. "" for a PASS.
        """
        failed = sorted((c for c in self.checks if c.passed is False), key=_telling_order)
        if not failed:
            return ""
        others = f"; also FAILed: {', '.join(c.name for c in failed[1:])}" if len(failed) > 1 else ""
        return failed[0].summary + others

    def metrics_dict(self) -> dict:
        """The figures as ``metrics.json``'s ``metrics`` table (its keys since version 1, SI units in the names)."""
        d, m = self.design, self.loop
        design = d.design
        return {
            k: _json_number(v)
            for k, v in {
                "kp": None if design is None else design.kp,
                "kd": None if design is None else design.kd,
                "natural_frequency_rad_s": None if design is None else design.natural_frequency,
                "damping_ratio": None if design is None else design.damping_ratio,
                "error_dynamics_space": d.space,
                "initial_error_m": d.initial_error_m,
                "initial_error_rate_m_s": d.initial_error_rate_m_s,
                "predicted_settling_time_s": d.predicted_settling_time_s,
                "measured_settling_time_s": m.settling_time_s,
                "final_error_m": m.final_error_m,
                "steady_state_rms_error_m": m.steady_state_rms_error_m,
                "steady_state_window_s": m.steady_state_window_s,
                "max_error_m": m.max_error_m,
                "max_deviation_from_closed_form_m": d.max_deviation_from_closed_form_m,
                "max_deviation_from_closed_form_rad": d.max_deviation_from_closed_form_rad,
                "peak_torque_n_m": m.peak_torque_n_m,
                "steady_state_peak_torque_n_m": m.steady_state_peak_torque_n_m,
                "min_abs_det_j_m2": m.min_abs_det_j_m2,
                "torque_limit_n_m": m.torque_limit_n_m,
                "saturation_fraction": m.saturation_fraction,
                "max_torque_excess_n_m": m.max_torque_excess_n_m,
                "control_rate_hz": self.control_rate_hz,
                "duration_s": self.duration_s,
                "simulated_until_s": m.simulated_until_s,
                "status": self.status,
                "message": self.message,
                "singularity_policy": self.singularity_policy,
                "damping_m": self.damping_m,
                "damping_band_m": self.damping_band_m,
                "min_singular_value_m": m.min_singular_value_m,
                "damping_active_fraction": m.damping_active_fraction,
            }.items()
        }

    def to_dict(self) -> dict:
        """JSON-ready form: schema version, verdict, failed checks, each check, metrics, thresholds."""
        return {
            "schema_version": METRICS_SCHEMA_VERSION,
            "verdict": self.label,
            "reason": self.reason,
            "failed_checks": self.failed_checks,
            "not_evaluated_checks": self.not_evaluated_checks,
            "checks": [c.to_dict() for c in self.checks],
            "metrics": self.metrics_dict(),
            "thresholds": {
                "tolerance_m": self.settings.tolerance,
                "accuracy_m": self.settings.accuracy,
                "settling_margin_s": self.settings.settling_margin,
                "steady_state_window_s": self.settings.steady_state_window,
            },
        }


@dataclass(frozen=True)
class RecordedVerdict:
    """A verdict as a run's ``metrics.json`` recorded it: what the code of its day concluded, to compare with now.

    Attributes
    ----------
    label : str
        "PASS" or "FAIL".
    reason : str
        Why it FAILed, one line ("" for a PASS).
    checks : tuple of Check
        Every check, in the recorded order.
    metrics : dict
        The recorded figures (``metrics.json``'s ``metrics``).
    schema_version : int
        The layout of the document it was read from (:data:`METRICS_SCHEMA_VERSION` of its day).
    """

    label: str
    reason: str
    checks: tuple
    metrics: dict
    schema_version: int

    @property
    def passed(self) -> bool:
        """True for PASS."""
        return self.label == "PASS"

    @staticmethod
    def from_dict(document: dict) -> "RecordedVerdict":
        """Read the verdict of a ``metrics.json`` document (as :meth:`Verdict.to_dict` wrote it).

        Parameters
        ----------
        document : dict

        Returns
        -------
        RecordedVerdict
        """
        nan = math.nan
        checks = tuple(
            Check(
                name=c["name"],
                description=c["description"],
                # JSON has no infinity: a recorded null stands for a figure that was not finite (or none).
                measured=nan if c["measured"] is None and c["passed"] is not None else c["measured"],
                threshold=c["threshold"],
                unit=c["unit"],
                passed=c["passed"],
                reason=c.get("reason", ""),
            )
            for c in document["checks"]
        )
        return RecordedVerdict(
            label=document["verdict"],
            reason=document.get("reason", ""),
            checks=checks,
            metrics=dict(document.get("metrics", {})),
            schema_version=int(document.get("schema_version", 1)),
        )

    def differences(self, verdict, *, rtol: float = 1e-9) -> list[str]:
        """How ``verdict`` (the run judged again, by today's code) differs from this record, one line each.

        Parameters
        ----------
        verdict : Verdict or RecordedVerdict
        rtol : float
            Relative difference of a measured figure still taken as the same.

        Returns
        -------
        list of str
            Empty when they agree: the same label, the same checks in the same order, each with the same
            status and the same figure.
        """
        out = []
        if verdict.label != self.label:
            out.append(f"verdict: recorded {self.label}, now {verdict.label}")
        recorded = {c.name: c for c in self.checks}
        now = {c.name: c for c in verdict.checks}
        for name in recorded.keys() - now.keys():
            out.append(f"{name}: recorded, no longer checked")
        for name in now.keys() - recorded.keys():
            out.append(f"{name}: checked now, not recorded")
        for name in recorded.keys() & now.keys():
            old, new = recorded[name], now[name]
            if old.status != new.status:
                out.append(f"{name}: recorded {old.status}, now {new.status}")
            elif not _same_figure(old.measured, new.measured, rtol):
                out.append(f"{name}: measured {old.measured!r} recorded, {new.measured!r} now")
        return sorted(out)


def _same_figure(a, b, rtol: float) -> bool:
    """Whether two measured figures agree (None or non-finite as JSON records them: the same)."""
    finite_a = a is not None and math.isfinite(a)
    finite_b = b is not None and math.isfinite(b)
    if not (finite_a and finite_b):
        return finite_a == finite_b
    return abs(a - b) <= rtol * max(abs(a), abs(b), 1e-300)


def _json_number(value):
    """Map floats (and tuples of them) to JSON-safe values; inf and nan become None."""
    if isinstance(value, (tuple, list, np.ndarray)):
        return [_json_number(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def verify(
    result: SimulationResult,
    kp=None,
    kd=None,
    settings: VerificationSettings = VerificationSettings(),
    *,
    joint_error=None,
    extra_checks=(),
    design_reason: str = "",
    tracking_reason: str = "",
    metrics: LoopMetrics | None = None,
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
    extra_checks : sequence of Check
        The checks of the kind's theory (the adaptive law's energy balance, the sliding-mode law's
        reaching condition, a data run's quality), appended to the verdict's.
    design_reason : str
        Why the closed-form check does not apply (a model mismatch, say), when ``kp`` is None for that
        reason: the row ``matches_error_dynamics`` then reads "not evaluated" with it. "" leaves the row out.
    tracking_reason : str
        Why tracking is not the run's specification (an identification data run): the rows ``settles``,
        ``final_error`` and ``steady_state_rms`` then read "not evaluated" with it.
    metrics : LoopMetrics, optional
        The run's metrics where they are already measured with ``settings``' tolerance and window: a batch's
        (:func:`rrarm.analysis.metrics.sample_metrics` over every run, the function :func:`loop_metrics` calls
        with one). Default: measured here.

    Notes
    -----
    A run that stopped early FAILs ``completed`` (with the time and the reason) and every other row reads
    "not evaluated: stopped at t = ... s (status)": no figure of a truncated run passes or fails it. The run
    PASSes when no row FAILs and at least one row was evaluated.

    Returns
    -------
    Verdict
    """
    tol = settings.tolerance
    t = result.t
    run = result.settings
    duration = run.duration_s
    if metrics is None:
        metrics = loop_metrics(result, tolerance=tol, steady_state_window=settings.steady_state_window)
    design = None if kp is None else ErrorDesign("task" if joint_error is None else "joint", kp, kd)
    if design is not None:
        e_sim, ed_sim = (result.e, result.ed) if joint_error is None else joint_error
        e_pred, ed_pred = predicted_error(t, e_sim[0], ed_sim[0], design.kp, design.kd)
        deviation = float(np.max(np.linalg.norm(e_sim - e_pred, axis=-1)))
    else:
        e_pred = ed_pred = np.full_like(result.e, np.nan)
        deviation = math.nan
    t_pred = math.inf
    if design is not None and design.space == "task":
        # A bracketing grid of a twentieth of the fastest damped period, at most 1 ms.
        resolution = min(1e-3, min(2.0 * math.pi / w for w in design.natural_frequency) / 20.0)
        predicted = predicted_settling_time(
            result.e[0], result.ed[0], design.kp, design.kd, tol, duration, resolution=resolution
        )
        t_pred = math.inf if predicted is None else predicted
    design_metrics = DesignMetrics(
        design=design,
        initial_error_m=tuple(float(v) for v in result.e[0]),
        initial_error_rate_m_s=tuple(float(v) for v in result.ed[0]),
        predicted_settling_time_s=t_pred,
        max_deviation_from_closed_form=deviation,
    )
    # The band must hold for the steady-state window at least: an error that dips into it in the run's last
    # moments has not settled (the same rule as LoopMetrics.settled and a sweep's count of settled runs).
    held_by = float(settled_by(duration, metrics.steady_state_window_s))
    if math.isfinite(t_pred) and t_pred + settings.settling_margin <= held_by:
        settle_limit = t_pred + settings.settling_margin
        settle_text = f"at most the predicted one plus {settings.settling_margin:g} s"
    elif math.isfinite(t_pred):
        settle_limit = held_by
        settle_text = (
            f"at most {held_by:g} s, the band then held for the last {metrics.steady_state_window_s:g} s "
            f"(the prediction, {t_pred:.3g} s, is later)"
        )
    else:
        settle_limit = held_by
        settle_text = (
            f"at most {held_by:g} s, the band then held for the last {metrics.steady_state_window_s:g} s "
            "(no closed-form prediction)"
        )
    t_meas = metrics.settling_time_s
    space = design.space if design is not None else "task"
    unit = "rad" if space == "joint" else "m"
    completed = (
        f"the run reached its duration ({result.message})"
        if result.success
        else f"the run stopped early: {result.message}"
    )
    checks = [Check("completed", completed, t[-1], duration, "s", result.success)]
    design_text = (
        "largest |e_sim - e_pred| of the {space}-space error against the closed-form solution of "
        "e'' + K_D e' + K_P e = 0"
    )
    if design is not None:
        checks.append(
            Check(
                "matches_error_dynamics",
                design_text.format(space=space),
                deviation,
                settings.accuracy,
                unit,
                deviation <= settings.accuracy,
            )
        )
    elif design_reason:
        checks.append(
            not_evaluated(
                "matches_error_dynamics",
                "largest |e_sim - e_pred| against the closed-form solution of e'' + K_D e' + K_P e = 0",
                design_reason,
            )
        )
    tracking = [
        Check(
            "settles",
            f"time after which |e| stays below {tol:g} m, {settle_text}",
            t_meas,
            settle_limit,
            "s",
            t_meas <= settle_limit,
        ),
        Check(
            "final_error", "|e| at the end of the run", metrics.final_error_m, tol, "m", metrics.final_error_m <= tol
        ),
        Check(
            "steady_state_rms",
            f"RMS of |e| over the last {metrics.steady_state_window_s:g} s",
            metrics.steady_state_rms_error_m,
            tol,
            "m",
            metrics.steady_state_rms_error_m <= tol,
        ),
    ]
    if tracking_reason:
        tracking = [c.not_evaluated(tracking_reason) for c in tracking]
    checks += [
        *tracking,
        Check(
            "clear_of_singularity",
            "smallest |det J| met (l1 l2 |sin q2| on two links, sqrt(det J J^T) on more), above the simulation's stop "
            "threshold",
            metrics.min_abs_det_j_m2,
            run.singularity_threshold_m2,
            "m^2",
            metrics.min_abs_det_j_m2 > run.singularity_threshold_m2,
        ),
        *extra_checks,
    ]
    if not result.success:
        stopped = f"stopped at t = {float(t[-1]):.4g} s ({result.status})"
        checks = [checks[0]] + [c if c.passed is None else c.not_evaluated(stopped) for c in checks[1:]]
    evaluated = [c.passed for c in checks if c.passed is not None]
    policy = run.singularity_policy
    return Verdict(
        passed=bool(evaluated) and all(evaluated),
        checks=tuple(checks),
        design=design_metrics,
        loop=metrics,
        status=result.status,
        message=result.message,
        duration_s=duration,
        e_pred=e_pred,
        ed_pred=ed_pred,
        settings=settings,
        control_rate_hz=run.control_rate_hz,
        singularity_policy="stop" if policy is None else policy.name,
        damping_m=None if policy is None or policy.stops else policy.damping,
        damping_band_m=None if policy is None or policy.name != "damped" else policy.band,
    )
