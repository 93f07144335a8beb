"""Dynamic parameter identification: the base parameters pi from sampled joint angles and torques.

Siciliano et al., sec. 7.4: the torques are linear in pi, tau = Y(q, q', q'') pi, so with
enough exciting samples pi follows by least squares. The steps, each a standard choice:

1. **Filtering and differentiation.** The measured angles are low-pass filtered with a
   zero-phase Butterworth filter (``filtfilt``: no delay between q and its derivatives) and
   differentiated twice by central differences; the torques pass the same filter (parallel
   filtering, Gautier 1997), so both sides of tau = Y pi see the same attenuation.
2. **Decimation.** Filtered samples are kept every ~1/(2.5 f_c) s: closer samples would
   carry the same information and correlated residuals, and the standard errors would
   claim more certainty than the data hold. The ends (three filter time constants) are
   dropped.
3. **Weighted least squares.** Ordinary least squares, then each joint's equations weighted
   by the inverse standard deviation of its residual (the joints' torques differ in noise
   and scale), then pi's covariance sigma^2 (W'W)^-1 and standard errors.
4. **Friction.** The friction model (none, viscous, Coulomb or both) is the one given, or the one
   the data support (the smallest BIC of the four fits), and friction is kept >= 0 by bounded least
   squares (BVLS): frictionless data give zero friction, not a negative estimate.
5. **Checks.** The condition number of the regressor; B(q) positive definite for every q
   (:func:`rrarm.model.regressor.mass_matrix_margin`); beta g / l1 against gamma2, which a real
   arm makes equal.

v_c, the Coulomb smoothing speed, is part of the model's structure and is given, not fitted.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..model.arm import DEFAULT_COULOMB_VELOCITY, RRArm
from ..model.regressor import (
    BASE_PARAMETERS,
    BASE_UNITS,
    N_BASE,
    arm_from_base_parameters,
    mass_matrix_margin,
    regressor,
)

__all__ = [
    "FRICTION_MODELS",
    "IdentifiedModel",
    "identify_parameters",
    "filtered_motion",
    "FilteredMotion",
    "DEFAULT_CUTOFF_HZ",
    "MIN_SAMPLES",
]

#: Cut-off of the zero-phase low-pass filter [Hz], ten times the designed excitation's highest harmonic. A
#: trade-off: higher lets less of the Coulomb term's fast turn at a velocity reversal be smeared (noise-free,
#: 5 Hz biases fc2 by -0.3 %, 10 Hz by -0.02 %), lower lets less angle noise into q'' (at 0.01 deg of noise,
#: 10 Hz biased alpha and delta low by 1-2 %: noise in the regressor shrinks its estimates).
DEFAULT_CUTOFF_HZ = 5.0
#: Fewest samples identification accepts after decimation, per parameter.
MIN_SAMPLES = 10


@dataclass(frozen=True, eq=False)
class FilteredMotion:
    """The samples least squares uses: filtered, differentiated, trimmed and decimated.

    Attributes
    ----------
    t : ndarray, shape (M,)
        [s].
    q, qd, qdd : ndarray, shape (M, 2)
        [rad], [rad/s], [rad/s^2].
    tau : ndarray, shape (M, 2)
        The torques through the same filter [N m].
    source_samples : int
        N, the samples given (before trimming the ends and decimating).
    decimation : int
        Every how many filtered samples one was kept.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    source_samples: int = 0
    decimation: int = 1


def filtered_motion(
    t, q, tau, *, cutoff_hz: float = DEFAULT_CUTOFF_HZ, order: int = 4, zero_order_hold: bool = False
) -> FilteredMotion:
    """Zero-phase filter q and tau, differentiate q twice, trim the ends and decimate.

    Parameters
    ----------
    t : array_like, shape (N,)
        Uniformly spaced sample times [s].
    q, tau : array_like, shape (N, 2)
        Measured joint angles [rad] and applied torques [N m].
    cutoff_hz : float
        Low-pass cut-off [Hz], below the Nyquist frequency.
    order : int
        Butterworth order (doubled by the forward-backward pass).
    zero_order_hold : bool
        True when tau[k] was held from t[k] to t[k+1] (a sampled-data controller's log): the
        staircase is centred half a sample later than its samples, so the filtered torque at
        t[k] is the mean of samples k - 1 and k. Without it the estimates of a 1 kHz log are
        biased by up to 2 % (the friction terms).

    Raises
    ------
    ValueError
        If the samples are not uniform, not finite, too few, or the cut-off is above Nyquist.
    """
    from scipy.signal import butter, filtfilt

    t = np.asarray(t, dtype=float)
    q, tau = np.asarray(q, dtype=float), np.asarray(tau, dtype=float)
    if t.ndim != 1 or q.shape != (t.size, 2) or tau.shape != (t.size, 2):
        raise ValueError(f"t must have shape (N,) and q, tau shape (N, 2); got {t.shape}, {q.shape}, {tau.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q)) and np.all(np.isfinite(tau))):
        raise ValueError("t, q and tau must be finite (a diverged or stopped run cannot be identified from)")
    if t.size < 3:
        raise ValueError(f"need many samples, got {t.size}")
    dt = np.diff(t)
    step = float(np.median(dt))
    if not step > 0 or np.max(np.abs(dt - step)) > 1e-6 * step + 1e-12:
        raise ValueError("the samples must be uniformly spaced in time (resample them first)")
    nyquist = 0.5 / step
    if not 0.0 < cutoff_hz < nyquist:
        raise ValueError(f"cutoff_hz must lie in (0, {nyquist:g}) Hz, the Nyquist frequency of these samples")
    b, a = butter(order, cutoff_hz / nyquist)
    edge = int(math.ceil(3.0 / cutoff_hz / step))  # three filter time constants from each end
    every = max(1, int(nyquist / (1.25 * cutoff_hz)))  # keep ~2.5 f_c samples per second
    if t.size <= 2 * edge + MIN_SAMPLES * N_BASE * every // 2:
        raise ValueError(
            f"{t.size} samples over {t[-1] - t[0]:.3g} s are too few to identify {N_BASE} parameters "
            f"with a {cutoff_hz:g} Hz filter; record at least "
            f"{(2 * edge + MIN_SAMPLES * N_BASE * every // 2) * step:.3g} s"
        )
    q_f = filtfilt(b, a, q, axis=0)
    tau_f = filtfilt(b, a, tau, axis=0)
    if zero_order_hold:
        tau_f[1:] = 0.5 * (tau_f[1:] + tau_f[:-1])
    qd = np.gradient(q_f, step, axis=0)
    qdd = np.gradient(qd, step, axis=0)
    keep = slice(edge, t.size - edge, every)
    return FilteredMotion(
        t[keep], q_f[keep], qd[keep], qdd[keep], tau_f[keep], source_samples=int(t.size), decimation=every
    )


@dataclass(frozen=True, eq=False)
class IdentifiedModel:
    """Estimated base parameters with their uncertainty and the checks on them.

    Attributes
    ----------
    estimate : ndarray, shape (9,)
        pi, in :data:`rrarm.model.regressor.BASE_PARAMETERS` order and units.
    standard_error : ndarray, shape (9,)
        One standard deviation of each estimate.
    covariance : ndarray, shape (9, 9)
    condition_number : float
        cond(Y) of the stacked (unweighted) regressor the samples made.
    residual_rms_n_m : ndarray, shape (2,)
        RMS of tau - Y pi per joint [N m].
    mass_matrix_margin_kg_m2 : float
        Least eigenvalue of B(q) over every q [kg m^2]; > 0 when physically consistent.
    gravity_mismatch_sigma : float or None
        (gamma2 - g beta / l1) in standard errors of that difference; None in the horizontal plane.
    coulomb_velocity_rad_s : float
        The v_c the regressor used.
    motion : FilteredMotion
        The samples fitted.
    tau_predicted : ndarray, shape (M, 2)
        Y pi at those samples [N m].
    friction : str
        The friction model fitted: "none", "viscous", "coulomb" or "both" (the others' parameters are 0, se 0).
    friction_chosen : bool
        Whether ``friction`` was chosen from the data (the smallest BIC of the four) rather than given.
    at_bound : tuple of str
        The friction parameters the bounded least squares held at 0 (the data pushed them below).
    """

    estimate: np.ndarray
    standard_error: np.ndarray
    covariance: np.ndarray
    condition_number: float
    residual_rms_n_m: np.ndarray
    mass_matrix_margin_kg_m2: float
    gravity_mismatch_sigma: float | None
    coulomb_velocity_rad_s: float
    motion: FilteredMotion
    tau_predicted: np.ndarray
    friction: str = "both"
    friction_chosen: bool = False
    at_bound: tuple = ()

    @property
    def physically_consistent(self) -> bool:
        """B(q) positive definite for every q (friction is >= 0 by construction: bounded least squares)."""
        return not self.problems()

    def problems(self) -> list[str]:
        """What makes the estimate physically inconsistent, one sentence each (empty when it is not)."""
        out = []
        if self.mass_matrix_margin_kg_m2 <= 0.0:
            out.append(
                f"B(q) is not positive definite for every q (least eigenvalue "
                f"{self.mass_matrix_margin_kg_m2:.3g} kg m^2): the motion did not excite the inertias"
            )
        return out

    def as_dict(self) -> dict:
        """JSON-ready: every estimate with its unit and standard error, and the checks."""
        return {
            "parameters": {
                name: {"estimate": float(v), "standard_error": float(s), "unit": unit}
                for name, unit, v, s in zip(BASE_PARAMETERS, BASE_UNITS, self.estimate, self.standard_error)
            },
            "condition_number": self.condition_number,
            "residual_rms_n_m": self.residual_rms_n_m.tolist(),
            "samples": int(self.motion.t.size),
            "source_samples": int(self.motion.source_samples),
            "decimation": int(self.motion.decimation),
            "friction_model": self.friction,
            "friction_model_chosen_from_data": self.friction_chosen,
            "friction_at_bound": list(self.at_bound),
            "mass_matrix_margin_kg_m2": self.mass_matrix_margin_kg_m2,
            "physically_consistent": self.physically_consistent,
            "problems": self.problems(),
            "gravity_mismatch_sigma": self.gravity_mismatch_sigma,
            "coulomb_velocity_rad_s": self.coulomb_velocity_rad_s,
        }

    def arm(self, nominal: RRArm) -> RRArm:
        """A physical arm with these base parameters and ``nominal``'s geometry and gravity.

        beta and gamma2 (both m2 r2, measured twice in the vertical plane) are combined with
        inverse-variance weights. See :func:`rrarm.model.regressor.arm_from_base_parameters`.
        """
        var_from_beta = self.covariance[1, 1] / nominal.l1**2
        var_from_gamma = self.covariance[4, 4] / nominal.g**2 if nominal.g > 0 else math.inf
        weight = 1.0 if math.isinf(var_from_gamma) else var_from_gamma / (var_from_beta + var_from_gamma)
        nominal = dataclasses.replace(nominal, coulomb_velocity=self.coulomb_velocity_rad_s)
        return arm_from_base_parameters(self.estimate, nominal, beta_weight=weight)


#: The friction models identification fits: which of fv1, fv2, fc1, fc2 (base parameters 5-8) each frees.
FRICTION_MODELS = {"none": (), "viscous": (5, 6), "coulomb": (7, 8), "both": (5, 6, 7, 8)}


def _weighted_fit(y, tau, free):
    """Least squares over the columns ``free`` of y (M, 2, 9), friction kept >= 0, joints weighted by residual.

    Returns (pi (9,), covariance (9, 9), residual (M, 2) [N m], at_bound (indices held at 0)).
    """
    from scipy.optimize import lsq_linear

    m = y.shape[0]
    columns = np.array(sorted(set(range(5)) | set(free)))
    lower = np.where(columns >= 5, 0.0, -np.inf)

    def solve(a, b):
        return lsq_linear(a, b, bounds=(lower, np.full(columns.size, np.inf)), method="bvls", tol=1e-12).x

    pi0 = np.zeros(N_BASE)
    pi0[columns] = solve(y[:, :, columns].reshape(-1, columns.size), tau.reshape(-1))
    sigma = np.sqrt(np.sum((tau - y @ pi0) ** 2, axis=0) / (m - columns.size / 2.0))
    sigma = np.maximum(sigma, 1e-15 * max(1.0, float(np.max(np.abs(tau)))))
    w = y / sigma[None, :, None]
    pi = np.zeros(N_BASE)
    pi[columns] = solve(w[:, :, columns].reshape(-1, columns.size), (tau / sigma).reshape(-1))
    # A friction parameter the bound holds at 0 is fixed there: the covariance is the free columns'.
    at_bound = tuple(int(c) for c in columns if c >= 5 and pi[c] <= 0.0)
    active = np.array([c for c in columns if c not in at_bound])
    residual = tau - y @ pi
    scale = float(np.sum((residual / sigma) ** 2)) / (2 * m - active.size)  # ~1 when the weights were right
    covariance = np.zeros((N_BASE, N_BASE))
    wa = w[:, :, active].reshape(-1, active.size)
    covariance[np.ix_(active, active)] = scale * np.linalg.inv(wa.T @ wa)
    return pi, covariance, residual, at_bound


def identify_parameters(
    t,
    q,
    tau,
    *,
    l1: float,
    g: float,
    coulomb_velocity: float = DEFAULT_COULOMB_VELOCITY,
    cutoff_hz: float = DEFAULT_CUTOFF_HZ,
    zero_order_hold: bool = False,
    friction: str | None = None,
) -> IdentifiedModel:
    """Identify the base parameters from sampled angles and torques; see the module docstring.

    Parameters
    ----------
    t : array_like, shape (N,)
        Uniform sample times [s].
    q, tau : array_like, shape (N, 2)
        Measured joint angles [rad] and applied torques [N m] (after any saturation: what the motors gave).
    l1, g : float
        Link 1's length [m] and gravity [m/s^2], known: they only enter the beta-gamma2 check.
    coulomb_velocity : float
        v_c of the friction model [rad/s].
    cutoff_hz : float
        Low-pass cut-off [Hz].
    zero_order_hold : bool
        The torques were held between samples (see :func:`filtered_motion`).
    friction : {"none", "viscous", "coulomb", "both"} or None
        The friction model to fit; None chooses the one the data support: the smallest Bayesian
        information criterion, sum_j M ln(RSS_j / M) + k ln(2M) (RSS_j joint j's residual, k the free
        parameters), of the four fits.
        Friction is kept >= 0 by bounded least squares (a parameter the data push below 0 is held at 0
        and reported in ``at_bound``), so frictionless data give zero friction, not an inconsistent model.

    Returns
    -------
    IdentifiedModel

    Raises
    ------
    ValueError
        Bad samples (see :func:`filtered_motion`), or a regressor that does not excite every parameter.
    """
    motion = filtered_motion(t, q, tau, cutoff_hz=cutoff_hz, zero_order_hold=zero_order_hold)
    y = regressor(motion.q, motion.qd, motion.qdd, coulomb_velocity=coulomb_velocity)  # (M, 2, 9)
    m = motion.t.size
    condition = float(np.linalg.cond(y.reshape(-1, N_BASE)))
    if not condition < 1e10:
        raise ValueError(
            f"the motion does not excite every parameter (cond(Y) = {condition:.3g}); record a richer "
            "motion, e.g. the designed excitation (`rrarm excitation`)"
        )
    if friction is not None and friction not in FRICTION_MODELS:
        raise ValueError(f"friction must be one of {', '.join(FRICTION_MODELS)}, got {friction!r}")
    fits = {
        name: _weighted_fit(y, motion.tau, free)
        for name, free in FRICTION_MODELS.items()
        if friction is None or name == friction
    }

    def bic(name):
        # Gaussian residuals with a variance per joint: -2 log L = sum_j M ln(RSS_j / M), plus k ln(2M).
        residual_j = np.sum(fits[name][2] ** 2, axis=0)
        k = 5 + len(FRICTION_MODELS[name]) - len(fits[name][3])
        return float(np.sum(m * np.log(np.maximum(residual_j, 1e-300) / m))) + k * math.log(2 * m)

    # A model whose extra terms the bound holds at 0 fits exactly as the smaller one: a tie (to rounding), which
    # the smaller model wins.
    chosen = friction if friction is not None else min(fits, key=lambda n: (round(bic(n), 3), len(FRICTION_MODELS[n])))
    pi, covariance, residual, at_bound = fits[chosen]
    se = np.sqrt(np.diag(covariance))
    mismatch = None
    if g > 0.0:
        grad = np.zeros(N_BASE)
        grad[1], grad[4] = -g / l1, 1.0
        spread = math.sqrt(float(grad @ covariance @ grad))
        mismatch = float((pi[4] - g * pi[1] / l1) / spread) if spread > 0 else 0.0
    return IdentifiedModel(
        estimate=pi,
        standard_error=se,
        covariance=covariance,
        condition_number=condition,
        residual_rms_n_m=np.sqrt(np.mean(residual**2, axis=0)),
        mass_matrix_margin_kg_m2=mass_matrix_margin(pi),
        gravity_mismatch_sigma=mismatch,
        coulomb_velocity_rad_s=float(coulomb_velocity),
        motion=motion,
        tau_predicted=y @ pi,
        friction=chosen,
        friction_chosen=friction is None,
        at_bound=tuple(BASE_PARAMETERS[i] for i in at_bound),
    )
