"""Controllers: ``controller(t, q, qd) -> tau``, stateless.

The operational-space feedback-linearizing controller of the exercise
(Siciliano et al., sec. 8.6.2, eqs. 8.114 and 8.116):

    tau = B(q) v + C(q, q') q' + N(q)
    v   = J^-1(q) (p_ref'' + K_D (p_ref' - J(q) q') + K_P (p_ref - p) - J'(q, q') q')

With a perfect model this gives q'' = v and hence the task error e = p_ref - p
obeys e'' + K_D e' + K_P e = 0 exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .arm import RRArm
from .linalg2 import matvec_2x2, solve_2x2

__all__ = [
    "OperationalSpaceController",
    "gains_from_natural_frequency",
    "DEFAULT_NATURAL_FREQUENCY",
    "DEFAULT_DAMPING_RATIO",
]

#: Default design of the error dynamics: critically damped (no overshoot, so
#: the tip never swings past the circle towards the workspace boundary) with
#: wn = 5 rad/s, five times the target's 1 rad/s, so the error settles to
#: 1 mm in under 2 s while the start torques stay below 110 N m.
DEFAULT_NATURAL_FREQUENCY = 5.0
DEFAULT_DAMPING_RATIO = 1.0


def gains_from_natural_frequency(wn, zeta):
    """Diagonal gains giving each error axis natural frequency ``wn`` and damping ``zeta``.

    K_P = wn^2, K_D = 2 zeta wn, so e'' + K_D e' + K_P e = 0 has characteristic
    polynomial s^2 + 2 zeta wn s + wn^2.

    Parameters
    ----------
    wn : float or array_like, shape (2,)
        Natural frequency per axis [rad/s], > 0.
    zeta : float or array_like, shape (2,)
        Damping ratio per axis, > 0.

    Returns
    -------
    kp : tuple of float, shape (2,)
        Proportional gains [1/s^2].
    kd : tuple of float, shape (2,)
        Derivative gains [1/s].

    Examples
    --------
    >>> gains_from_natural_frequency(5.0, 1.0)
    ((25.0, 25.0), (10.0, 10.0))
    """
    wn = np.broadcast_to(np.asarray(wn, dtype=float), (2,))
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), (2,))
    if not np.all(np.isfinite(wn)) or np.any(wn <= 0.0):
        raise ValueError(f"wn must be finite and > 0 rad/s, got {wn.tolist()}")
    if not np.all(np.isfinite(zeta)) or np.any(zeta <= 0.0):
        raise ValueError(f"zeta must be finite and > 0, got {zeta.tolist()}")
    kp = wn**2
    kd = 2.0 * zeta * wn
    return tuple(float(k) for k in kp), tuple(float(k) for k in kd)


DEFAULT_KP, DEFAULT_KD = gains_from_natural_frequency(DEFAULT_NATURAL_FREQUENCY, DEFAULT_DAMPING_RATIO)


def _diagonal_gain(value, name, unit):
    gain = np.broadcast_to(np.asarray(value, dtype=float), (2,))
    if not np.all(np.isfinite(gain)) or np.any(gain <= 0.0):
        raise ValueError(f"{name} must be two finite numbers > 0 {unit} (a positive-definite diagonal), got {value!r}")
    return tuple(float(k) for k in gain)


@dataclass(frozen=True)
class OperationalSpaceController:
    """Task-space feedback linearization with p_ref'' feed-forward and the J' q' term.

    Parameters
    ----------
    arm_hat : RRArm
        The controller's model of the arm. It may differ from the simulated
        plant; when it equals it, the error dynamics are exactly linear.
    reference : callable
        ``reference(t) -> (p_ref, pd_ref, pdd_ref)``, each shape (..., 2).
    kp : float or tuple of float, shape (2,)
        Diagonal of K_P [1/s^2], > 0; default 25 (wn = 5 rad/s).
    kd : float or tuple of float, shape (2,)
        Diagonal of K_D [1/s], > 0; default 10 (zeta = 1).

    Examples
    --------
    >>> from rrarm import RRArm, Circle
    >>> ctrl = OperationalSpaceController(RRArm(), Circle(), kp=25.0, kd=10.0)
    >>> ctrl.natural_frequency, ctrl.damping_ratio
    ((5.0, 5.0), (1.0, 1.0))
    """

    arm_hat: RRArm
    reference: Callable
    kp: tuple[float, float] = DEFAULT_KP
    kd: tuple[float, float] = DEFAULT_KD

    def __post_init__(self):
        if not isinstance(self.arm_hat, RRArm):
            raise TypeError(f"arm_hat must be an RRArm, got {type(self.arm_hat).__name__}")
        if not callable(self.reference):
            raise TypeError("reference must be callable as reference(t) -> (p_ref, pd_ref, pdd_ref)")
        object.__setattr__(self, "kp", _diagonal_gain(self.kp, "kp", "1/s^2"))
        object.__setattr__(self, "kd", _diagonal_gain(self.kd, "kd", "1/s"))

    @property
    def natural_frequency(self) -> tuple[float, float]:
        """wn = sqrt(K_P) per axis [rad/s]."""
        return tuple(math.sqrt(k) for k in self.kp)

    @property
    def damping_ratio(self) -> tuple[float, float]:
        """zeta = K_D / (2 sqrt(K_P)) per axis."""
        return tuple(d / (2.0 * math.sqrt(p)) for p, d in zip(self.kp, self.kd))

    def commanded_acceleration(self, t, q, qd):
        """The resolved joint acceleration v that feedback linearization imposes.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., 2)
            Measured joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (..., 2)
            v [rad/s^2].
        """
        arm = self.arm_hat
        p_ref, pd_ref, pdd_ref = self.reference(t)
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        jac = arm.jacobian(q)
        p = arm.tip_position(q)
        pd = matvec_2x2(jac, qd)
        jd_qd = matvec_2x2(arm.jacobian_dot(q, qd), qd)
        kp, kd = np.asarray(self.kp), np.asarray(self.kd)
        # Desired tip acceleration, eq. 8.116 of Siciliano et al.
        a = pdd_ref + kd * (pd_ref - pd) + kp * (p_ref - p) - jd_qd
        # J^-1 a; det J = l1 l2 sin q2 vanishes at singularities, which the
        # simulation detects and stops at before this blows up.
        return solve_2x2(jac, a)

    def __call__(self, t, q, qd):
        """Joint torques tau = B v + C q' + N with the controller's model.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., 2)
            Measured joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (..., 2)
            Joint torques tau [N m].
        """
        return self.arm_hat.inverse_dynamics(q, qd, self.commanded_acceleration(t, q, qd))
