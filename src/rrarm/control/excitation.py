"""Excitation trajectories for identification: a finite Fourier series per joint (Swevers et al., 1997).

q_i(t) = q_i0 + sum_k [a_ik / (k w) sin(k w t) - b_ik / (k w) cos(k w t)],  w = 2 pi / T,

so q_i'(t) = sum_k [a_ik cos(k w t) + b_ik sin(k w t)]: periodic, band-limited to K w,
and smooth, which lets the measured signals be filtered without losing the dynamics.
:class:`FourierExcitation` is a task-space reference like the circle (the tip follows
p(q_ref(t))), so every controller can track it. :func:`design_excitation` chooses the
coefficients that minimise the condition number of the stacked regressor over one
period, starting at rest, with q2 kept away from the singular configurations and the
model's torques within a limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.arm import RRArm
from ..model.linalg2 import matvec_2x2
from ..model.regressor import regressor

__all__ = ["FourierExcitation", "ExcitationDesign", "design_excitation", "regressor_condition_number"]


def _matrix(value, name, k=None):
    a = np.asarray(value, dtype=float)
    if a.ndim != 2 or a.shape[0] != 2 or a.shape[1] < 1 or (k is not None and a.shape[1] != k):
        want = "2 rows (one per joint) of K >= 1 numbers" if k is None else f"2 rows of {k} numbers"
        raise ValueError(f"{name} must be {want} [rad/s], got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return tuple(tuple(float(v) for v in row) for row in a)


@dataclass(frozen=True)
class FourierExcitation:
    """A joint-space Fourier series followed by the tip: a task reference ``reference(t) -> (p, p', p'')``.

    Parameters
    ----------
    l1, l2 : float
        Link lengths of the arm that maps q_ref(t) to the tip [m].
    period : float
        Base period T [s], > 0; the trajectory repeats every T.
    offset : tuple of float, shape (2,)
        q_i0 [rad].
    sine, cosine : tuple of tuple of float, shape (2, K)
        a_ik and b_ik [rad/s]: the amplitudes of q_i' harmonics.
    rate_limit : float
        The bound on |q_i'| the trajectory was designed within [rad/s] (inf: none declared); a data run's
        verdict checks that the arm kept it.
    """

    l1: float
    l2: float
    period: float
    offset: tuple[float, float]
    sine: tuple
    cosine: tuple
    rate_limit: float = math.inf

    def __post_init__(self):
        for name in ("l1", "l2", "period"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be a finite number > 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        offset = np.asarray(self.offset, dtype=float).reshape(-1)
        if offset.shape != (2,) or not np.all(np.isfinite(offset)):
            raise ValueError(f"offset must be two finite angles [rad], got {self.offset!r}")
        object.__setattr__(self, "offset", tuple(float(v) for v in offset))
        object.__setattr__(self, "sine", _matrix(self.sine, "sine"))
        object.__setattr__(self, "cosine", _matrix(self.cosine, "cosine", len(self.sine[0])))
        if not float(self.rate_limit) > 0.0:
            raise ValueError(f"rate_limit must be a number > 0 rad/s, got {self.rate_limit!r}")
        object.__setattr__(self, "rate_limit", float(self.rate_limit))
        # The arm that maps q_ref to the tip, made once (a controller asks at every tick).
        object.__setattr__(self, "_kinematics", RRArm(l1=self.l1, l2=self.l2))

    @property
    def harmonics(self) -> int:
        """K, the number of harmonics per joint."""
        return len(self.sine[0])

    def joint(self, t):
        """q_ref, q_ref', q_ref'' at ``t``.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].

        Returns
        -------
        q, qd, qdd : ndarray, shape (..., 2)
            [rad], [rad/s], [rad/s^2].
        """
        t = np.asarray(t, dtype=float)
        w = 2.0 * math.pi / self.period
        k = np.arange(1, self.harmonics + 1)
        angle = np.multiply.outer(t, k * w)  # (..., K)
        sin, cos = np.sin(angle), np.cos(angle)
        a, b = np.asarray(self.sine), np.asarray(self.cosine)  # (2, K)
        q = np.asarray(self.offset) + (sin @ (a / (k * w)).T) - (cos @ (b / (k * w)).T)
        qd = cos @ a.T + sin @ b.T
        qdd = (-sin * (k * w)) @ a.T + (cos * (k * w)) @ b.T
        return q, qd, qdd

    def __call__(self, t):
        """The tip's reference p(q_ref), J q_ref', J q_ref'' + J' q_ref' at ``t``; each shape (..., 2) [m, m/s, m/s^2]."""
        q, qd, qdd = self.joint(t)
        arm = self._kinematics
        jac = arm.jacobian(q)
        return arm.tip_position(q), matvec_2x2(jac, qd), matvec_2x2(jac, qdd) + matvec_2x2(arm.jacobian_dot(q, qd), qd)

    def start(self) -> tuple[float, float]:
        """q_ref(0) [rad], where a run that starts on the trajectory begins (at rest when designed so)."""
        q, _, _ = self.joint(0.0)
        return float(q[0]), float(q[1])


def regressor_condition_number(arm: RRArm, excitation: FourierExcitation, n_samples: int = 256) -> float:
    """cond(Y) of the regressor stacked over ``n_samples`` instants of one period.

    Parameters
    ----------
    arm : RRArm
        Gives v_c of the Coulomb columns.
    excitation : FourierExcitation
    n_samples : int

    Returns
    -------
    float
        Ratio of Y's largest to smallest singular value (inf when a parameter is not excited).
    """
    t = np.linspace(0.0, excitation.period, n_samples, endpoint=False)
    y = regressor(*excitation.joint(t), coulomb_velocity=arm.coulomb_velocity).reshape(-1, 9)
    return float(np.linalg.cond(y))


@dataclass(frozen=True)
class ExcitationDesign:
    """A designed excitation and the figures it was designed against.

    Attributes
    ----------
    excitation : FourierExcitation
    condition_number : float
        cond(Y) over one period.
    starting_condition_number : float
        The same for the best random start, before optimisation.
    min_abs_sin_q2 : float
        Closest approach to the singular configurations q2 = 0, pi.
    peak_torque_n_m : tuple of float, shape (2,)
        max |tau_i| the arm's model needs to follow it.
    peak_rate_rad_s : tuple of float, shape (2,)
        max |q_i'|.
    """

    excitation: FourierExcitation
    condition_number: float
    starting_condition_number: float
    min_abs_sin_q2: float
    peak_torque_n_m: tuple[float, float]
    peak_rate_rad_s: tuple[float, float]


def _coefficients(x, k):
    """(offset, a, b) from the free variables; a_i1 and b_i1 make q'(0) = 0 and q''(0) = 0."""
    offset = x[:2]
    a_rest = x[2 : 2 + 2 * (k - 1)].reshape(2, k - 1)
    b_rest = x[2 + 2 * (k - 1) :].reshape(2, k - 1)
    orders = np.arange(2, k + 1)
    a = np.column_stack([-a_rest.sum(axis=1), a_rest])
    b = np.column_stack([-(b_rest * orders).sum(axis=1), b_rest])
    return offset, a, b


#: Wall time of one start of the default design [s] on the project's machine, for a machine that has measured
#: none of its own (rrarm.studies.excitation_scenario.excitation_seconds; 8 starts of the shipped design: 13.6 s
#: on the AVX-512 machine of 2026-12, 29 s on the Zen 1 machine before).
SECONDS_PER_START = 1.7


def design_excitation(
    arm: RRArm,
    *,
    period: float = 10.0,
    harmonics: int = 5,
    torque_limit=20.0,
    rate_limit: float = 2.0,
    min_abs_sin_q2: float = 0.3,
    n_samples: int = 256,
    starts: int = 8,
    seed: int = 0,
    max_iterations: int = 300,
    progress=None,
) -> ExcitationDesign:
    """Fourier coefficients that make the regressor well conditioned, within the arm's limits.

    Minimises log cond(Y) over one period with quadratic penalties on leaving
    |sin q2| >= ``min_abs_sin_q2`` (elbow up, q2 in (0, pi)), |tau_i| <= ``torque_limit``
    (the model's inverse dynamics; keep headroom for feedback) and |q_i'| <= ``rate_limit``,
    by L-BFGS-B from ``starts`` random starts. The trajectory begins at rest (q'(0) = q''(0) = 0).

    Parameters
    ----------
    arm : RRArm
        The model the design trusts (a nominal model is enough: conditioning is robust).
    period : float
        T [s]; harmonics k / T Hz, k = 1 .. K.
    harmonics : int
        K >= 2.
    torque_limit : float or tuple of float
        [N m] per joint.
    rate_limit : float
        [rad/s].
    min_abs_sin_q2 : float
        In (0, 1).
    n_samples : int
        Instants per period the conditions are checked at.
    starts, seed : int
        Random starts, and their seed (the design is reproducible).
    max_iterations : int
        Per start.
    progress : callable, optional
        ``progress(starts_done, starts)`` before each start and once all are done.

    Returns
    -------
    ExcitationDesign

    Raises
    ------
    ValueError
        For bad settings, or when no start meets the limits (the message says which limit).
    """
    from scipy.optimize import minimize

    if not (isinstance(starts, int) and 1 <= starts <= 64):
        raise ValueError(f"starts must be a whole number from 1 to 64 (each takes a few seconds), got {starts!r}")
    if not (isinstance(harmonics, int) and 2 <= harmonics <= 20):
        raise ValueError(f"harmonics must be a whole number from 2 to 20, got {harmonics!r}")
    if not 0.0 < min_abs_sin_q2 < 1.0:
        raise ValueError(f"min_abs_sin_q2 must lie in (0, 1), got {min_abs_sin_q2!r}")
    limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (2,))
    if not (period > 0 and rate_limit > 0 and np.all(limit > 0)):
        raise ValueError("period, rate_limit and torque_limit must be > 0")
    k = harmonics
    t = np.linspace(0.0, period, n_samples, endpoint=False)
    q2_low, q2_high = math.asin(min_abs_sin_q2), math.pi - math.asin(min_abs_sin_q2)

    def trajectory(x):
        offset, a, b = _coefficients(x, k)
        return FourierExcitation(arm.l1, arm.l2, period, offset, a, b, rate_limit)

    def violations(q, qd, tau):
        return np.concatenate(
            [
                np.maximum(q2_low - q[:, 1], 0.0),
                np.maximum(q[:, 1] - q2_high, 0.0),
                (np.maximum(np.abs(tau) - limit, 0.0) / limit).ravel(),
                np.maximum(np.abs(qd) - rate_limit, 0.0).ravel() / rate_limit,
            ]
        )

    def cost(x):
        q, qd, qdd = trajectory(x).joint(t)
        y = regressor(q, qd, qdd, coulomb_velocity=arm.coulomb_velocity).reshape(-1, 9)
        s = np.linalg.svd(y, compute_uv=False)
        penalty = np.sum(violations(q, qd, arm.inverse_dynamics(q, qd, qdd)) ** 2)
        return math.log(s[0] / max(s[-1], 1e-300)) + 1e4 * penalty

    rng = np.random.default_rng(seed)
    best, best_start = None, math.inf
    for done in range(starts):
        if progress is not None:
            progress(done, starts)
        x0 = np.concatenate(
            [[rng.uniform(-1.0, 1.0), 0.5 * (q2_low + q2_high)], rng.normal(0.0, 0.2 * rate_limit / k, 4 * (k - 1))]
        )
        best_start = min(best_start, math.exp(min(cost(x0), 700.0)))
        found = minimize(cost, x0, method="L-BFGS-B", options={"maxiter": max_iterations})
        q, qd, qdd = trajectory(found.x).joint(t)
        feasible = np.max(violations(q, qd, arm.inverse_dynamics(q, qd, qdd)), initial=0.0) <= 1e-3
        if feasible and (best is None or found.fun < best.fun):
            best = found
    if progress is not None:
        progress(starts, starts)
    if best is None:
        raise ValueError(
            f"no excitation met the limits (|sin q2| >= {min_abs_sin_q2}, |tau| <= {list(limit)} N m, "
            f"|q'| <= {rate_limit} rad/s) from {starts} starts; loosen a limit or add starts"
        )
    excitation = trajectory(best.x)
    q, qd, qdd = excitation.joint(t)
    tau = arm.inverse_dynamics(q, qd, qdd)
    return ExcitationDesign(
        excitation=excitation,
        condition_number=regressor_condition_number(arm, excitation, n_samples),
        starting_condition_number=best_start,
        min_abs_sin_q2=float(np.min(np.abs(np.sin(q[:, 1])))),
        peak_torque_n_m=tuple(float(v) for v in np.max(np.abs(tau), axis=0)),
        peak_rate_rad_s=tuple(float(v) for v in np.max(np.abs(qd), axis=0)),
    )
