"""What the operational-space controller does where J is nearly singular: its singularity policy.

The exact law needs J^-1, whose norm 1/sigma_min grows without bound as the
smallest singular value sigma_min of J falls to 0 (the arm stretched or
folded). Three policies:

* ``stop``: the exact J^-1 everywhere; the simulation stops the run at its
  singularity threshold.
* ``damped``: damped least squares J^T (J J^T + lambda^2 I)^-1 with a
  damping that acts only near a singularity (Nakamura and Hanafusa 1986;
  Chiaverini 1997, "Singularity-robust task-priority redundancy resolution",
  IEEE Trans. Robot. Autom. 13(3)):

      lambda^2 = lambda_max^2 (1 - (sigma_min / eps)^2)   if sigma_min < eps,  else 0

  so away from the band eps the law is the exact one (bit for bit: the same
  J^-1), and inside it the joint accelerations stay bounded.
* ``damped_constant``: lambda = lambda_max everywhere (eps = inf), bounded
  near a singularity but never exact.

:func:`damping_squared` is the one definition of lambda^2; the batch kernel
and the explorer's JavaScript repeat it on scalars and are checked against
it by the conformance tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.linalg2 import pack2, solve_2x2

__all__ = [
    "SingularityPolicy",
    "SINGULARITY_POLICIES",
    "DEFAULT_DAMPING_BAND",
    "smallest_singular_value",
    "damping_squared",
    "damped_inverse_apply",
]

#: The policies a scenario may name.
SINGULARITY_POLICIES = ("stop", "damped", "damped_constant")

#: Default band eps [m] of the "damped" policy: sigma_min below which the
#: damping acts. The exercise's circle keeps sigma_min above 0.25 m, so the
#: exercise is tracked exactly; a circle reaching 1.9999 m of the 2 m reach
#: brings sigma_min down to 0.01 m, well inside it.
DEFAULT_DAMPING_BAND = 0.1


def smallest_singular_value(jac):
    """sigma_min of 2x2 matrices, in closed form.

    sigma_min^2 = (s - sqrt(s^2 - 4 d^2)) / 2 with s = |J|_F^2 and d = det J,
    written as 2 d^2 / (s + sqrt(s^2 - 4 d^2)) so it does not cancel when J is
    nearly singular.

    Parameters
    ----------
    jac : ndarray, shape (..., 2, 2)

    Returns
    -------
    ndarray, shape (...)
        sigma_min, in the units of J (m/rad for the arm's Jacobian).

    Examples
    --------
    >>> float(smallest_singular_value(np.diag([3.0, 0.5])))
    0.5
    """
    jac = np.asarray(jac, dtype=float)
    s = np.sum(jac**2, axis=(-2, -1))
    d = jac[..., 0, 0] * jac[..., 1, 1] - jac[..., 0, 1] * jac[..., 1, 0]
    root = np.sqrt(np.maximum(s * s - 4.0 * d * d, 0.0))
    denominator = s + root
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.sqrt(np.where(denominator > 0.0, 2.0 * d * d / denominator, 0.0))


def damping_squared(sigma_min, damping, band):
    """lambda^2 of the damped policy at a smallest singular value sigma_min.

    Parameters
    ----------
    sigma_min : array_like, shape (...)
        Smallest singular value of J [m].
    damping : float or array_like, shape (...)
        lambda_max [m], >= 0; 0 is the exact inverse.
    band : float or array_like, shape (...)
        eps [m], > 0: below it the damping acts; inf for constant damping.

    Returns
    -------
    ndarray, shape (...)
        lambda^2 [m^2]: lambda_max^2 (1 - (sigma_min / eps)^2) inside the band, 0 outside.

    Examples
    --------
    >>> damping_squared([0.0, 0.05, 0.2], 0.1, 0.1).round(6).tolist()
    [0.01, 0.0075, 0.0]
    >>> round(float(damping_squared(0.5, 0.1, np.inf)), 12)
    0.01
    """
    sigma_min, damping, band = (np.asarray(a, dtype=float) for a in (sigma_min, damping, band))
    ratio = sigma_min / band  # 0 for an infinite band
    return damping * damping * np.maximum(0.0, 1.0 - ratio * ratio)


def damped_inverse_apply(jac, a, lambda2):
    """J^T (J J^T + lambda^2 I)^-1 a where lambda^2 > 0, and the exact J^-1 a where it is 0.

    Written out for 2x2 matrices in the same order of operations as the batch
    kernel, so both paths round alike.

    Parameters
    ----------
    jac : ndarray, shape (..., 2, 2)
    a : ndarray, shape (..., 2)
    lambda2 : float or ndarray, shape (...)
        lambda^2 [m^2], >= 0.

    Returns
    -------
    ndarray, shape (..., 2)

    Examples
    --------
    >>> j = np.array([[1.0, 0.0], [0.0, 1e-3]])
    >>> damped_inverse_apply(j, np.array([1.0, 1.0]), 0.0).tolist()  # the exact inverse
    [1.0, 1000.0]
    >>> damped_inverse_apply(j, np.array([1.0, 1.0]), 1e-2).round(6).tolist()  # bounded
    [0.990099, 0.09999]
    """
    j11, j12, j21, j22 = jac[..., 0, 0], jac[..., 0, 1], jac[..., 1, 0], jac[..., 1, 1]
    a1, a2 = a[..., 0], a[..., 1]
    lambda2 = np.asarray(lambda2, dtype=float)
    g11 = j11 * j11 + j12 * j12 + lambda2
    g12 = j11 * j21 + j12 * j22
    g22 = j21 * j21 + j22 * j22 + lambda2
    det_g = g11 * g22 - g12 * g12
    with np.errstate(invalid="ignore", divide="ignore"):
        y1 = (g22 * a1 - g12 * a2) / det_g
        y2 = (g11 * a2 - g12 * a1) / det_g
    damped = pack2(j11 * y1 + j21 * y2, j12 * y1 + j22 * y2)
    exact = solve_2x2(jac, a)
    return np.where((lambda2 > 0.0)[..., None], damped, exact)


@dataclass(frozen=True)
class SingularityPolicy:
    """A singularity policy and its parameters.

    Parameters
    ----------
    name : {"stop", "damped", "damped_constant"}
    damping : float
        lambda_max [m]; 0 for "stop", > 0 otherwise.
    band : float
        eps [m] of "damped", > 0; inf for "stop" and "damped_constant".

    Examples
    --------
    >>> SingularityPolicy.damped(0.05).band
    0.1
    >>> SingularityPolicy.constant(0.05).band
    inf
    """

    name: str = "stop"
    damping: float = 0.0
    band: float = math.inf

    def __post_init__(self):
        if self.name not in SINGULARITY_POLICIES:
            raise ValueError(f"singularity_policy must be one of {', '.join(SINGULARITY_POLICIES)}, got {self.name!r}")
        object.__setattr__(self, "damping", float(self.damping))
        object.__setattr__(self, "band", float(self.band))
        if self.name == "stop":
            if self.damping != 0.0 or self.band != math.inf:
                raise ValueError("the 'stop' policy takes no damping and no band")
            return
        if not (math.isfinite(self.damping) and self.damping > 0.0):
            raise ValueError(f"damping must be a finite number > 0 m, got {self.damping!r}")
        if self.name == "damped" and not (math.isfinite(self.band) and self.band > 0.0):
            raise ValueError(f"damping_band must be a finite number > 0 m, got {self.band!r}")
        if self.name == "damped_constant" and self.band != math.inf:
            raise ValueError("the 'damped_constant' policy has no band (it damps everywhere)")

    @classmethod
    def damped(cls, damping: float, band: float = DEFAULT_DAMPING_BAND) -> SingularityPolicy:
        """Damping lambda_max [m] acting below the band eps [m] of sigma_min."""
        return cls("damped", damping, band)

    @classmethod
    def constant(cls, damping: float) -> SingularityPolicy:
        """Constant damping lambda [m] everywhere."""
        return cls("damped_constant", damping, math.inf)

    @property
    def stops(self) -> bool:
        """True for "stop": the exact inverse, and the run ends at the singularity threshold."""
        return self.name == "stop"

    def damping_squared(self, sigma_min):
        """lambda^2 [m^2] at ``sigma_min`` [m], shape as ``sigma_min``; see :func:`damping_squared`."""
        return damping_squared(sigma_min, self.damping, self.band)
