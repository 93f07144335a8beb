"""Every metric of a run, defined once, from its output samples.

A run's metrics are functions of its output samples alone (the rows of
``timeseries.csv``: the uniform grid at the output rate, plus one sample at
the stop time of a run that stopped): the tracking error norm |e|, the
torque the controller demanded, the joint angles. Every execution path
records those samples and hands them to :func:`sample_metrics`, so a
single run (:func:`loop_metrics`), a batch (:func:`rrarm.simulate_batch`),
a sweep, ``rrarm compare`` and the report give the same number for the
same samples. The explorer's JavaScript mirrors this module and a browser
test holds it to it.

=================================  =============================================
metric                             definition
=================================  =============================================
``final_error_m``                  |e| at the last sample
``max_error_m``                    largest |e| over the samples
``settling_time_s``                time after which |e| stays <= ``tolerance``:
                                   the crossing after the last sample outside
                                   the band, interpolated linearly in log |e|
                                   between that sample and the next; 0 if never
                                   outside; inf if the last sample is outside
``steady_state_window_s``          min(``steady_state_window``, duration / 2)
``steady_state_rms_error_m``       RMS of |e| over the samples with
                                   t >= t_last - window
``peak_torque_n_m``                largest |tau| applied per joint (the demand
                                   saturated at the limit)
``steady_state_peak_torque_n_m``   the same over the steady-state window
``saturation_fraction``            share of samples at which |demand| > limit,
                                   per joint (None without a limit)
``max_torque_excess_n_m``          largest |demand| - limit, >= 0, per joint
``min_abs_det_j_m2``               smallest |det J| = l1 l2 |sin q2| of the plant
``min_singular_value_m``           smallest singular value of the plant's J (at
                                   the samples of least and greatest cos q2,
                                   where its minimum lies)
``damping_active_fraction``        share of samples where a damped policy's
                                   lambda >= sigma_min of the controller's J (its
                                   gain on the weakest direction at most half
                                   the exact one); None for "stop"
=================================  =============================================

Batches are NaN-padded: a sample with NaN time is not part of its run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control.singularity import damping_squared
from ..model.arm import RRArm
from ..sim.result import SimulationResult

__all__ = [
    "ENVELOPE_QUANTILES",
    "error_envelope",
    "MetricColumn",
    "METRIC_COLUMNS",
    "LoopMetrics",
    "BatchMetrics",
    "sample_metrics",
    "loop_metrics",
    "settling_time",
    "settled_by",
    "settling_counts",
    "steady_state_window",
    "DEFAULT_TOLERANCE",
    "DEFAULT_STEADY_STATE_WINDOW",
]

#: The error band for settling, final and steady-state error [m].
DEFAULT_TOLERANCE = 1e-3
#: The longest final stretch of a run over which the steady state is measured [s].
DEFAULT_STEADY_STATE_WINDOW = 5.0


def _pair_or_none(values):
    return None if values is None else tuple(float(v) for v in values)


@dataclass(frozen=True)
class MetricColumn:
    """One column of a table of runs (a sweep's ``runs.csv``, ``rrarm compare``'s table): a metric, or one joint of it.

    Attributes
    ----------
    name : str
        The column's name, e.g. ``"peak_torque1_n_m"``.
    metric : str
        The :class:`LoopMetrics` (and :class:`BatchMetrics`) field it reads.
    joint : int or None
        Which joint of a per-joint metric (0 or 1); None for a scalar.
    header : str
        What a table for people calls it, with its unit.
    percent : bool
        A fraction shown in % in a table for people.
    """

    name: str
    metric: str
    joint: int | None
    header: str
    percent: bool = False

    def of(self, metrics):
        """The column's value(s) from a LoopMetrics (a number) or a BatchMetrics (an array over runs)."""
        value = getattr(metrics, self.metric) if isinstance(metrics, LoopMetrics) else metrics.column(self.metric)
        if self.joint is None or value is None:
            return value
        return value[self.joint] if isinstance(metrics, LoopMetrics) else value[:, self.joint]


#: Every column a table of runs may show, defined once; each table picks its columns by name.
METRIC_COLUMNS = {
    c.name: c
    for c in (
        MetricColumn("settling_time_s", "settling_time_s", None, "settling time [s]"),
        MetricColumn("steady_state_rms_error_m", "steady_state_rms_error_m", None, "steady RMS |e| [m]"),
        MetricColumn("final_error_m", "final_error_m", None, "final |e| [m]"),
        MetricColumn("max_error_m", "max_error_m", None, "max |e| [m]"),
        MetricColumn("peak_torque1_n_m", "peak_torque_n_m", 0, "peak |tau1| [N m]"),
        MetricColumn("peak_torque2_n_m", "peak_torque_n_m", 1, "peak |tau2| [N m]"),
        MetricColumn("steady_peak_torque1_n_m", "steady_state_peak_torque_n_m", 0, "steady peak |tau1| [N m]"),
        MetricColumn("steady_peak_torque2_n_m", "steady_state_peak_torque_n_m", 1, "steady peak |tau2| [N m]"),
        MetricColumn("saturation1", "saturation_fraction", 0, "saturated tau1 [%]", percent=True),
        MetricColumn("saturation2", "saturation_fraction", 1, "saturated tau2 [%]", percent=True),
        MetricColumn("min_abs_det_j_m2", "min_abs_det_j_m2", None, "min |det J| [m^2]"),
        MetricColumn("min_singular_value_m", "min_singular_value_m", None, "min sigma(J) [m]"),
        MetricColumn("damping_active_fraction", "damping_active_fraction", None, "damping active [%]", percent=True),
    )
}


@dataclass(frozen=True)
class LoopMetrics:
    """What one closed-loop run measured; see the module's table for each definition.

    Attributes
    ----------
    final_error_m, max_error_m : float
    settling_time_s : float
        inf if the run never settled.
    steady_state_window_s, steady_state_rms_error_m : float
    peak_torque_n_m, steady_state_peak_torque_n_m : tuple of float, shape (2,)
    torque_limit_n_m, saturation_fraction, max_torque_excess_n_m : tuple of float, shape (2,), or None
        None where the run had no torque limit.
    min_abs_det_j_m2, min_singular_value_m : float
    damping_active_fraction : float or None
        None under the "stop" policy (or an unknown one).
    tolerance_m : float
        The band the settling time refers to.
    simulated_until_s : float
        Time of the last sample.
    """

    final_error_m: float
    max_error_m: float
    settling_time_s: float
    steady_state_window_s: float
    steady_state_rms_error_m: float
    peak_torque_n_m: tuple[float, float]
    steady_state_peak_torque_n_m: tuple[float, float]
    torque_limit_n_m: tuple[float, float] | None
    saturation_fraction: tuple[float, float] | None
    max_torque_excess_n_m: tuple[float, float] | None
    min_abs_det_j_m2: float
    min_singular_value_m: float
    damping_active_fraction: float | None
    tolerance_m: float
    simulated_until_s: float

    @property
    def settled(self) -> bool:
        """True if |e| entered the tolerance band and stayed in it for at least the steady-state window before the
        run's end: an error that only dips into the band in the run's last moments has not settled."""
        return settling_counts(self.settling_time_s, self.simulated_until_s, self.steady_state_window_s)


@dataclass(frozen=True, eq=False)
class BatchMetrics:
    """The metrics of N runs, each field an array over the runs; ``run(i)`` is run i's :class:`LoopMetrics`.

    Attributes
    ----------
    final_error_m, max_error_m, settling_time_s, steady_state_rms_error_m : ndarray, shape (N,)
    peak_torque_n_m, steady_state_peak_torque_n_m : ndarray, shape (N, 2)
    torque_limit_n_m, saturation_fraction, max_torque_excess_n_m : ndarray, shape (N, 2)
        inf, NaN, NaN for runs without a limit.
    min_abs_det_j_m2, min_singular_value_m : ndarray, shape (N,)
    damping_active_fraction : ndarray, shape (N,)
        NaN for runs under the "stop" policy.
    steady_state_window_s, tolerance_m : float
    simulated_until_s : ndarray, shape (N,)
    """

    final_error_m: np.ndarray
    max_error_m: np.ndarray
    settling_time_s: np.ndarray
    steady_state_window_s: float
    steady_state_rms_error_m: np.ndarray
    peak_torque_n_m: np.ndarray
    steady_state_peak_torque_n_m: np.ndarray
    torque_limit_n_m: np.ndarray
    saturation_fraction: np.ndarray
    max_torque_excess_n_m: np.ndarray
    min_abs_det_j_m2: np.ndarray
    min_singular_value_m: np.ndarray
    damping_active_fraction: np.ndarray
    tolerance_m: float
    simulated_until_s: np.ndarray

    def __len__(self) -> int:
        return self.final_error_m.shape[0]

    def run(self, i: int) -> LoopMetrics:
        """Run ``i``'s metrics as plain numbers."""
        limited = bool(np.all(np.isfinite(self.torque_limit_n_m[i])))
        damping = float(self.damping_active_fraction[i])
        return LoopMetrics(
            final_error_m=float(self.final_error_m[i]),
            max_error_m=float(self.max_error_m[i]),
            settling_time_s=float(self.settling_time_s[i]),
            steady_state_window_s=float(self.steady_state_window_s),
            steady_state_rms_error_m=float(self.steady_state_rms_error_m[i]),
            peak_torque_n_m=_pair_or_none(self.peak_torque_n_m[i]),
            steady_state_peak_torque_n_m=_pair_or_none(self.steady_state_peak_torque_n_m[i]),
            torque_limit_n_m=_pair_or_none(self.torque_limit_n_m[i]) if limited else None,
            saturation_fraction=_pair_or_none(self.saturation_fraction[i]) if limited else None,
            max_torque_excess_n_m=_pair_or_none(self.max_torque_excess_n_m[i]) if limited else None,
            min_abs_det_j_m2=float(self.min_abs_det_j_m2[i]),
            min_singular_value_m=float(self.min_singular_value_m[i]),
            damping_active_fraction=None if math.isnan(damping) else damping,
            tolerance_m=float(self.tolerance_m),
            simulated_until_s=float(self.simulated_until_s[i]),
        )

    def column(self, name: str) -> np.ndarray:
        """One metric over the runs, shape (N,) or (N, 2)."""
        return getattr(self, name)


def steady_state_window(duration: float, window: float = DEFAULT_STEADY_STATE_WINDOW) -> float:
    """Length of the steady-state window [s]: ``window``, at most half the run, so no transient counts.

    Examples
    --------
    >>> steady_state_window(10.0), steady_state_window(2.5)
    (5.0, 1.25)
    """
    return min(float(window), 0.5 * float(duration))


def _settling_times(t, err, valid, last, tolerance):
    """Vectorized settling time over runs; see the module's table. Shapes (N, K) -> (N,); ``last``: (N,) last samples.

    Called inside an errstate that ignores invalid and divide: runs that never left the band or never came back
    pick their answer at the end, and their crossing, which may be NaN, is not used.
    """
    n, k = err.shape
    outside = valid & ~(err <= tolerance)
    any_outside = outside.any(axis=1)
    last_out = np.where(any_outside, k - 1 - np.argmax(outside[:, ::-1], axis=1), -1)
    rows = np.arange(n)
    before, after = np.maximum(last_out, 0), np.minimum(last_out + 1, k - 1)
    e_a, e_b = err[rows, before], np.maximum(err[rows, after], 1e-300)
    t_a, t_b = t[rows, before], t[rows, after]
    frac = (np.log(e_a) - math.log(tolerance)) / (np.log(e_a) - np.log(e_b))
    crossing = t_a + frac * (t_b - t_a)
    return np.where(~any_outside, 0.0, np.where(last_out >= last, np.inf, crossing))


def settled_by(simulated_until_s, steady_state_window_s):
    """The latest settling time [s] that counts as settled: the run's end less its steady-state window, so that the
    band held for that window at least (an error that dips into it in the run's last moments has not settled).

    Parameters
    ----------
    simulated_until_s, steady_state_window_s : float or ndarray
        The run's end [s] and its steady-state window [s].
    """
    return np.asarray(simulated_until_s, dtype=float) - np.asarray(steady_state_window_s, dtype=float)


def settling_counts(settling_time_s, simulated_until_s, steady_state_window_s):
    """Whether a settling time counts as settled: at most :func:`settled_by`.

    Parameters
    ----------
    settling_time_s : float or ndarray
        [s], inf for never.
    simulated_until_s : float or ndarray
        The run's end [s].
    steady_state_window_s : float or ndarray
        [s].

    Returns
    -------
    bool or ndarray of bool
    """
    held = np.asarray(settling_time_s, dtype=float) <= settled_by(simulated_until_s, steady_state_window_s)
    return bool(held) if held.ndim == 0 else held


def settling_time(t, error_norm, tolerance):
    """Time after which a sampled |e| stays at or below ``tolerance`` (the module's definition).

    Parameters
    ----------
    t : array_like, shape (K,)
        Sample times [s].
    error_norm : array_like, shape (K,)
        |e| at those times [m].
    tolerance : float
        Band [m], > 0.

    Returns
    -------
    float or None
        The settling time [s]: 0 if never outside the band; None if the last
        sample is still outside.

    Examples
    --------
    >>> settling_time([0.0, 1.0, 2.0], [1.0, 1e-2, 1e-4], 1e-3)
    1.5
    """
    t = np.asarray(t, dtype=float)[None, :]
    err = np.asarray(error_norm, dtype=float)[None, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        value = float(
            _settling_times(t, err, np.ones_like(err, dtype=bool), np.array([t.size - 1]), float(tolerance))[0]
        )
    return None if math.isinf(value) else value


def sample_metrics(
    t,
    error_norm,
    tau_demand,
    sin_q2,
    cos_q2,
    *,
    plant_lengths,
    duration,
    torque_limit=None,
    model_lengths=None,
    damping=None,
    damping_band=None,
    tolerance=DEFAULT_TOLERANCE,
    window=DEFAULT_STEADY_STATE_WINDOW,
    closest_approach=None,
) -> BatchMetrics:
    """The metrics of N runs from their output samples: the one definition every path uses.

    Parameters
    ----------
    t : ndarray, shape (N, K)
        Sample times [s]; NaN after a run's last sample.
    error_norm : ndarray, shape (N, K)
        |e| [m]; NaN where ``t`` is.
    tau_demand : ndarray, shape (2, N, K)
        The controller's demand in force at each sample (before saturation), per joint [N m]; (n, N, K) for an
        arm of n joints (with ``closest_approach``; then no torque limit).
    sin_q2, cos_q2 : ndarray, shape (N, K), or None
        The trigonometry of q2, from which |det J| and sigma_min of J follow; None with ``closest_approach``.
    plant_lengths : ndarray, shape (N, 2)
        The plant's l1, l2 [m].
    duration : float
        The runs' length [s] (for the steady-state window).
    torque_limit : ndarray, shape (N, 2), optional
        Saturation per joint [N m]; inf where none.
    model_lengths : ndarray, shape (N, 2), optional
        The controller's l1, l2 [m], for the damping metric.
    damping, damping_band : ndarray, shape (N,), optional
        The damped policy's lambda_max and band eps [m]; damping 0 is "stop".
    tolerance : float
        Band [m].
    window : float
        Longest steady-state window [s].
    closest_approach : tuple of ndarray, shape (N,) each, optional
        The smallest |det J| [m^2] (sqrt(det J J^T) for n links) and sigma_min of J [m] each run met, for an arm
        other than the two-link one, whose q2 does not give them; then ``damping`` must be None.

    Returns
    -------
    BatchMetrics
    """
    t = np.asarray(t, dtype=float)
    err = np.asarray(error_norm, dtype=float)  # NaN after each run's last sample, as t
    n, k = err.shape
    valid = ~np.isnan(t)
    rows = np.arange(n)
    counts = valid.sum(axis=1)
    last = np.maximum(counts - 1, 0)  # the samples of a run come first, its NaN padding after
    t_last = t[rows, last]
    length = steady_state_window(duration, window)
    limited = torque_limit is not None and bool(np.isfinite(torque_limit).any())
    # One errstate for all: NaN padding and never-settled runs make invalid values that the masks discard.
    with np.errstate(invalid="ignore", divide="ignore"):
        in_window = valid & (t >= (t_last - length)[:, None])
        windowed = np.where(in_window, err, 0.0)
        rms = np.sqrt(np.einsum("nk,nk->n", windowed, windowed) / np.maximum(in_window.sum(axis=1), 1))
        # Per joint, as (2, N, K): the reductions run along contiguous samples.
        abs_applied = abs_demand = np.abs(np.asarray(tau_demand, dtype=float))  # NaN where there is no sample
        saturation = max_excess = np.full((n, 2), np.nan)
        limit = np.full((n, 2), np.inf)
        if limited:
            limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (n, 2)).copy()
            lim = limit.T[:, :, None]
            abs_applied = np.minimum(abs_demand, lim)  # |sat(tau)| = min(|tau|, limit)
            excess = abs_demand - lim
            capped = np.isfinite(limit)
            saturation = np.where(capped, (np.sum(excess > 0.0, axis=2) / np.maximum(counts, 1)).T, np.nan)
            max_excess = np.where(capped, np.maximum(np.fmax.reduce(excess, axis=2), 0.0).T, np.nan)
        peak = np.fmax.reduce(abs_applied, axis=2).T
        steady_peak = np.max(abs_applied, axis=2, where=in_window, initial=0.0).T
        damping_fraction = np.full(n, np.nan)
        plant = np.asarray(plant_lengths, dtype=float)
        if closest_approach is not None:
            min_det, min_sigma = (np.asarray(part, dtype=float) for part in closest_approach)
        else:
            sin_q2, cos_q2 = np.asarray(sin_q2, dtype=float), np.asarray(cos_q2, dtype=float)
            min_det, min_sigma = _closest_approach(sin_q2, cos_q2, plant)
        if damping is not None:
            damping = np.broadcast_to(np.asarray(damping, float), (n,))
            band = np.broadcast_to(np.asarray(damping_band if damping_band is not None else np.inf, float), (n,))
            model = plant if model_lengths is None else np.asarray(model_lengths, dtype=float)
            sigma_model = _arm_smallest_singular_value(sin_q2, cos_q2, model)
            lambda2 = damping_squared(sigma_model, damping[:, None], band[:, None])
            active = valid & (lambda2 >= sigma_model**2) & (lambda2 > 0.0)
            damping_fraction = np.where(damping > 0.0, active.sum(axis=1) / np.maximum(counts, 1), np.nan)
        settling = _settling_times(t, err, valid, last, tolerance)
    return BatchMetrics(
        final_error_m=err[rows, last],
        max_error_m=np.fmax.reduce(err, axis=1),
        settling_time_s=settling,
        steady_state_window_s=length,
        steady_state_rms_error_m=rms,
        peak_torque_n_m=peak,
        steady_state_peak_torque_n_m=steady_peak,
        torque_limit_n_m=limit,
        saturation_fraction=saturation,
        max_torque_excess_n_m=max_excess,
        min_abs_det_j_m2=min_det,
        min_singular_value_m=min_sigma,
        damping_active_fraction=damping_fraction,
        tolerance_m=float(tolerance),
        simulated_until_s=t_last,
    )


def _arm_smallest_singular_value(sin_q2, cos_q2, lengths):
    """sigma_min of the arm's J, shape (N, K), from q2 alone: |J|_F^2 = l1^2 + 2 l2^2 + 2 l1 l2 cos q2, det J = l1 l2 sin q2.

    The value :func:`rrarm.control.singularity.smallest_singular_value` gives for J(q), from two sines instead of a
    whole Jacobian per sample, computed in place (a batch has millions of samples).
    """
    l1, l2 = lengths[:, :1], lengths[:, 1:]
    s = cos_q2 * (2.0 * l1 * l2)
    s += l1 * l1 + 2.0 * l2 * l2
    d2 = np.square(sin_q2)
    d2 *= np.square(l1 * l2)
    root = np.square(s)
    root -= 4.0 * d2
    np.maximum(root, 0.0, out=root)
    np.sqrt(root, out=root)
    root += s
    d2 *= 2.0
    d2 /= root  # 0 / 0 where J = 0 cannot be (l1, l2 > 0); the callers' errstate covers the NaN padding
    return np.sqrt(d2, out=d2)


def _closest_approach(sin_q2, cos_q2, lengths):
    """Smallest |det J| and smallest sigma_min of J over each run's samples, shape (N,) each.

    sigma_min depends on q2 through x = cos q2 alone and has a single maximum in x on [-1, 1]
    (d sigma^2 / dx = 0 only where sigma^2 = -l1 l2 x, and that curve is crossed once, upwards), so its
    minimum over a run's samples is at its least or greatest cos q2: evaluated there, with
    sin^2 q2 = 1 - cos^2 q2, instead of at every sample.
    """
    l1l2 = np.abs(lengths[:, 0] * lengths[:, 1])
    min_det = l1l2 * np.fmin.reduce(np.abs(sin_q2), axis=1)
    ends = np.empty((sin_q2.shape[0], 2))
    ends[:, 0], ends[:, 1] = np.fmin.reduce(cos_q2, axis=1), np.fmax.reduce(cos_q2, axis=1)
    sin_ends = np.sqrt(np.maximum(1.0 - ends * ends, 0.0))
    return min_det, np.min(_arm_smallest_singular_value(sin_ends, ends, lengths), axis=1)


def loop_metrics(
    result: SimulationResult,
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    steady_state_window: float = DEFAULT_STEADY_STATE_WINDOW,
) -> LoopMetrics:
    """The metrics of one run, from its samples (:func:`rrarm.analysis.metrics.sample_metrics` with N = 1).

    Parameters
    ----------
    result : SimulationResult
    tolerance : float
        Error band [m].
    steady_state_window : float
        Longest steady-state window [s].

    Returns
    -------
    LoopMetrics
    """
    s = result.settings
    arm = result.arm if result.arm is not None else RRArm()
    model = s.model if s.model is not None else arm
    policy = s.singularity_policy
    damped = policy is not None and not policy.stops
    limit = None if s.torque_limit_n_m is None else np.asarray(s.torque_limit_n_m, dtype=float)[None, :]
    demand = result.tau_demand if result.tau_demand is not None else result.tau
    q2 = result.q[None, :, 1]
    metrics = sample_metrics(
        result.t[None, :],
        result.error_norm[None, :],
        demand.T[:, None, :],
        np.sin(q2),
        np.cos(q2),
        plant_lengths=np.array([[arm.l1, arm.l2]]),
        duration=s.duration_s,
        torque_limit=limit,
        model_lengths=np.array([[model.l1, model.l2]]),
        damping=np.array([policy.damping]) if damped else None,
        damping_band=np.array([policy.band]) if damped else None,
        tolerance=tolerance,
        window=steady_state_window,
    )
    return metrics.run(0)


#: The error envelope's quantiles: column name -> percentile of |e| over the runs at each sample.
ENVELOPE_QUANTILES = {"p05_m": 5, "p25_m": 25, "median_m": 50, "p75_m": 75, "p95_m": 95}


def error_envelope(t, error_norm) -> dict:
    """The error norm's quantiles over many runs at each sample: what a sweep's envelope figure draws.

    Parameters
    ----------
    t : array_like, shape (K,)
        The samples [s].
    error_norm : array_like, shape (N, K)
        |e| of each run [m]; NaN after a run stopped.

    Returns
    -------
    dict of str to ndarray, shape (K,)
        ``t_s``, then ``ENVELOPE_QUANTILES`` (|e| [m], floored at 1e-16 for a log axis; the runs that stopped
        leave the quantiles of those still running).
    """
    errors = np.maximum(np.asarray(error_norm, dtype=float), 1e-16)
    bands = np.nanpercentile(errors, list(ENVELOPE_QUANTILES.values()), axis=0)
    return {"t_s": np.asarray(t, dtype=float), **dict(zip(ENVELOPE_QUANTILES, bands))}
