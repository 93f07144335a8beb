"""Robust control in joint space by Lyapunov redesign (Siciliano et al., sec. 8.5.3), with a boundary layer.

On the joint reference from inverse kinematics (q_d, q_d', q_d''), with q~ = q_d - q and xi = (q~, q~'),
the law linearizes through the controller's model and adds a term w that overcomes what the model gets wrong:

    y   = q_d'' + K_D q~' + K_P q~ + w
    tau = B_hat(q) y + n_hat(q, q')

On the plant the error then obeys xi' = H xi + D (eta - w), H = [[0, I], [-K_P, -K_D]], D = [0; I], with
eta = (I - B^-1 B_hat) y - B^-1 (n_hat - n) the model's error as a joint acceleration [rad/s^2]. With
V = xi^T Q xi, Q the solution of H^T Q + Q H = -P,

    V' = -xi^T P xi + 2 z^T (eta - w),    z = D^T Q xi.

The redesign takes w = rho z / |z| (the unit vector of z scaled by rho) outside a boundary layer |z| < epsilon
and w = rho z / epsilon inside it. Wherever |eta| <= rho the second term is <= 0 outside the layer and at most
rho epsilon / 2 inside it (its largest value, at |z| = epsilon / 2), so V' <= -xi^T P xi + rho epsilon / 2
everywhere: the error is uniformly ultimately bounded. With xi^T P xi >= mu V (mu the least generalized
eigenvalue of P against Q), the comparison lemma gives the envelope

    V(t) <= V(0) exp(-mu t) + rho epsilon / (2 mu) (1 - exp(-mu t)),

and V >= s |q~_i|^2 (s the Schur complement of Q's velocity block) bounds the joint error by
sqrt(rho epsilon / (2 mu s)). Those two statements are the law's verdict (:mod:`rrarm.analysis.robust`).

P is chosen per axis as diag(k_P, 1), which keeps V's terms in one unit (rad^2/s) and gives Q in closed form,
Q = [[k_D / 2 + k_P / k_D, 1/2], [1/2, 1/k_D]]: z_i = q~_i / 2 + q~_i' / k_D,i is an angle [rad], rho an
acceleration [rad/s^2] and epsilon an angle [rad].
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.arm import RRArm
from .angles import wrap_angle
from .controllers import (
    DEFAULT_KD,
    DEFAULT_KP,
    ErrorDesign,
    _check_elbow,
    _check_model_and_reference,
    joint_reference,
    positive_diagonal,
)
from .law import Law

__all__ = ["JointRobustController", "DEFAULT_ROBUST_GAIN", "DEFAULT_ROBUST_LAYER", "lyapunov_matrices"]

#: rho [rad/s^2]: the model error as a joint acceleration the law is sized to overcome. The exercise's vertical
#: arm with both link masses 20 % heavier in the model needs 7.7 rad/s^2 at the start and 1.7 rad/s^2 on the
#: circle (`tests/test_robust.py` measures it).
DEFAULT_ROBUST_GAIN = 10.0
#: epsilon [rad]: the boundary layer's half-width in z. Inside it w is linear in z with gain rho / epsilon
#: (500 1/s^2 here): a thinner layer tightens the error, and the ultimate bound sqrt(rho epsilon / (2 mu s)),
#: but stiffens the loop. On that 20 % mass error, 10 s with K_P = 25, K_D = 10, the tip's RMS error over the
#: last 5 s and the adaptive integrator's evaluations: epsilon = 0.1 rad 15 mm (11,000), 0.02 rad 4.1 mm
#: (28,000), 0.01 rad 2.1 mm (42,000), 0.001 rad 0.22 mm (175,000); joint computed torque on the same model
#: leaves 4.9 cm at the end.
DEFAULT_ROBUST_LAYER = 0.02


def lyapunov_matrices(kp, kd) -> tuple[np.ndarray, np.ndarray]:
    """P and Q of the law's Lyapunov function, per axis: P_i = diag(k_P,i, 1), H_i^T Q_i + Q_i H_i = -P_i.

    Parameters
    ----------
    kp, kd : array_like, shape (2,)
        The diagonal gains [1/s^2], [1/s].

    Returns
    -------
    P, Q : ndarray, shape (2, 2, 2)
        One 2x2 matrix per axis, on (q~_i [rad], q~_i' [rad/s]).
    """
    kp, kd = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float)
    p = np.zeros((2, 2, 2))
    p[:, 0, 0], p[:, 1, 1] = kp, 1.0
    q = np.empty((2, 2, 2))
    q[:, 0, 0] = kd / 2.0 + kp / kd
    q[:, 0, 1] = q[:, 1, 0] = 0.5
    q[:, 1, 1] = 1.0 / kd
    return p, q


@dataclass(frozen=True)
class JointRobustController(Law):
    """Joint-space robust control by Lyapunov redesign with a boundary layer; see the module docstring.

    Parameters
    ----------
    arm_hat : RRArm
        The controller's model (B_hat, n_hat and the inverse kinematics of the joint reference).
    reference : callable
        Task reference ``reference(t) -> (p_ref, pd_ref, pdd_ref)``, each shape (..., 2).
    kp, kd : float or tuple of float, shape (2,)
        Joint gain diagonals K_P [1/s^2], K_D [1/s], > 0.
    robust_gain : float
        rho [rad/s^2], > 0: the bound on the model error (as a joint acceleration) the law overcomes.
    boundary_layer : float
        epsilon [rad], > 0: the half-width of the layer in z inside which w is linear.
    elbow : {"up", "down"}
        Inverse-kinematics branch of the joint reference.

    Examples
    --------
    >>> from rrarm import RRArm, Circle
    >>> law = JointRobustController(RRArm(), Circle(), kp=25.0, kd=10.0)
    >>> round(law.decay_rate, 4), round(law.ultimate_bound, 5), round(law.error_bound_rad, 4)
    (2.9289, 0.03414, 0.0826)
    """

    arm_hat: RRArm
    reference: Callable
    kp: tuple[float, float] = DEFAULT_KP
    kd: tuple[float, float] = DEFAULT_KD
    robust_gain: float = DEFAULT_ROBUST_GAIN
    boundary_layer: float = DEFAULT_ROBUST_LAYER
    elbow: str = "up"

    def __post_init__(self):
        _check_model_and_reference(self.arm_hat, self.reference)
        _check_elbow(self.elbow)
        object.__setattr__(self, "kp", positive_diagonal(self.kp, "kp", "1/s^2"))
        object.__setattr__(self, "kd", positive_diagonal(self.kd, "kd", "1/s"))
        for name, unit in (("robust_gain", "rad/s^2"), ("boundary_layer", "rad")):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a finite number > 0 [{unit}], got {value!r}")
            object.__setattr__(self, name, float(value))

    @property
    def design(self) -> ErrorDesign:
        """The linear part of the error dynamics, joint space, K_P, K_D (w acts on top of it)."""
        return ErrorDesign("joint", self.kp, self.kd)

    @property
    def decay_rate(self) -> float:
        """mu [1/s]: the least generalized eigenvalue of P against Q over both axes, so xi^T P xi >= mu V."""
        p, q = lyapunov_matrices(self.kp, self.kd)
        return float(min(np.min(np.linalg.eigvals(np.linalg.solve(qi, pi)).real) for pi, qi in zip(p, q)))

    @property
    def ultimate_bound(self) -> float:
        """rho epsilon / (2 mu) [rad^2/s]: the level V settles below wherever the model error stays within rho."""
        return self.robust_gain * self.boundary_layer / (2.0 * self.decay_rate)

    @property
    def error_bound_rad(self) -> float:
        """The joint error |q~_i| [rad] the ultimate bound allows: sqrt(V_inf / s), s = min_i (k_D/4 + k_P/k_D)."""
        kp, kd = np.asarray(self.kp), np.asarray(self.kd)
        return float(np.sqrt(self.ultimate_bound / np.min(kd / 4.0 + kp / kd)))

    def joint_errors(self, t, q, qd):
        """The joint error against the joint reference from inverse kinematics, at one state or a batch.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., 2)
            Measured joint angles [rad] and rates [rad/s].

        Returns
        -------
        error, error_rate, qdd_d : ndarray, shape (..., 2)
            q~ = wrap(q_d - q) [rad], q~' = q_d' - q' [rad/s] and q_d'' [rad/s^2].
        """
        q_d, qd_d, qdd_d = joint_reference(self.arm_hat, self.reference, t, elbow=self.elbow)
        return wrap_angle(q_d - np.asarray(q, dtype=float)), qd_d - np.asarray(qd, dtype=float), qdd_d

    def robust_term(self, error, error_rate):
        """w = rho z / max(|z|, epsilon), z = q~ / 2 + q~' / K_D [rad], at one state or a batch.

        Parameters
        ----------
        error, error_rate : array_like, shape (..., 2)
            q~ [rad], q~' [rad/s].

        Returns
        -------
        w, z : ndarray, shape (..., 2)
            [rad/s^2], [rad].
        """
        z = 0.5 * np.asarray(error, dtype=float) + np.asarray(error_rate, dtype=float) / np.asarray(self.kd)
        size = np.linalg.norm(z, axis=-1, keepdims=True)
        return self.robust_gain * z / np.maximum(size, self.boundary_layer), z

    def commanded_acceleration(self, t, q, qd):
        """The commanded joint acceleration y = q_d'' + K_D q~' + K_P q~ + w.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., 2)
            Measured joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (..., 2)
            y [rad/s^2].
        """
        error, error_rate, qdd_d = self.joint_errors(t, q, qd)
        w, _ = self.robust_term(error, error_rate)
        return qdd_d + np.asarray(self.kd) * error_rate + np.asarray(self.kp) * error + w

    def __call__(self, t, q, qd):
        """Joint torques tau = B_hat y + n_hat [N m], shape (..., 2), for measured q [rad], qd [rad/s]."""
        return self.arm_hat.inverse_dynamics(q, qd, self.commanded_acceleration(t, q, qd))
