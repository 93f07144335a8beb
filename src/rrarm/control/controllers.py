"""Controllers: ``controller(t, q, qd) -> tau``, stateless.

Four laws, each carrying its own model of the arm (``arm_hat``), which may
differ from the simulated plant:

* :class:`OperationalSpaceController`, the exercise's feedback linearization
  in the task space (below);
* :class:`JointComputedTorqueController`, feedback linearization in joint
  space on joint references from inverse kinematics;
* :class:`OperationalSpacePDController`, Jacobian-transpose PD with gravity
  compensation, no dynamic cancellation;
* :class:`JointPDController`, joint PD with gravity compensation.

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

from ..model.arm import RRArm
from ..model.linalg2 import matvec_2x2, solve_2x2
from .angles import wrap_angle
from .error_dynamics import ErrorDesign
from .forced_error import ForcedErrorCompanion
from .law import Law
from .singularity import SingularityPolicy, damped_inverse_apply, smallest_singular_value

__all__ = [
    "OperationalSpaceController",
    "JointComputedTorqueController",
    "OperationalSpacePDController",
    "JointPDController",
    "joint_reference",
    "wrap_angle",
    "forced_premise",
    "gains_from_natural_frequency",
    "positive_diagonal",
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


def _check_model_and_reference(arm_hat, reference):
    if not isinstance(arm_hat, RRArm):
        raise TypeError(f"arm_hat must be an RRArm, got {type(arm_hat).__name__}")
    if not callable(reference):
        raise TypeError("reference must be callable as reference(t) -> (p_ref, pd_ref, pdd_ref)")


def joint_reference(arm: RRArm, reference, t, *, elbow: str = "up"):
    """The task reference mapped to joint references by inverse kinematics.

    q_ref = IK(p_ref), q_ref' = J^-1 p_ref', q_ref'' = J^-1 (p_ref'' - J' q_ref').

    Parameters
    ----------
    arm : RRArm
        The model used for the mapping.
    reference : callable
        ``reference(t) -> (p_ref, pd_ref, pdd_ref)``.
    t : float or array_like, shape (...)
        Time [s].
    elbow : {"up", "down"}
        Inverse-kinematics branch.

    Returns
    -------
    q_ref, qd_ref, qdd_ref : ndarray, shape (..., 2)
        [rad], [rad/s], [rad/s^2].
    """
    p_ref, pd_ref, pdd_ref = reference(t)
    q_ref = arm.inverse_kinematics(p_ref, elbow=elbow)
    jac = arm.jacobian(q_ref)
    qd_ref = solve_2x2(jac, np.asarray(pd_ref, dtype=float))
    qdd_ref = solve_2x2(jac, pdd_ref - matvec_2x2(arm.jacobian_dot(q_ref, qd_ref), qd_ref))
    return q_ref, qd_ref, qdd_ref


def positive_diagonal(value, name, unit):
    """A diagonal gain (or any per-axis quantity) as two finite numbers > 0; one number is both axes.

    Examples
    --------
    >>> positive_diagonal(5.0, "kp", "1/s^2")
    (5.0, 5.0)
    """
    if isinstance(value, tuple) and len(value) == 2 and all(type(k) is float for k in value):
        gain = value  # already two plain floats (a law rebuilt from checked settings): only the bounds to check
    else:
        gain = tuple(float(k) for k in np.broadcast_to(np.asarray(value, dtype=float), (2,)))
    if not all(math.isfinite(k) and k > 0.0 for k in gain):
        raise ValueError(f"{name} must be two finite numbers > 0 {unit} (a positive-definite diagonal), got {value!r}")
    return gain


def forced_premise(arm_hat: RRArm, plant: RRArm, space: str) -> str:
    """ "" where the forced error equation holds for a law with model ``arm_hat`` on ``plant``, else why not.

    In task space the law's J and p are its model's: with other link lengths than the plant's they are not the
    plant's, and the equation (written with the plant's J) does not describe the run.
    """
    if space == "task" and (arm_hat.l1, arm_hat.l2) != (plant.l1, plant.l2):
        return "the model's link lengths differ from the plant's, so its J and p are not the plant's"
    return ""


@dataclass(frozen=True)
class OperationalSpaceController(Law):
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
    damping : float
        lambda_max [m] of the damped least-squares inverse J^T (J J^T + lambda^2 I)^-1;
        0 (the default) is the exact inverse J^-1, which grows without bound
        as det J -> 0, so the simulation stops at its singularity threshold.
    damping_band : float
        eps [m]: the damping acts only where the smallest singular value of J
        is below it, growing as lambda^2 = lambda_max^2 (1 - (sigma_min/eps)^2)
        (:mod:`rrarm.control.singularity`), so tracking away from
        singularities is exact. inf (the default) damps everywhere by lambda_max.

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
    damping: float = 0.0
    damping_band: float = math.inf

    def __post_init__(self):
        _check_model_and_reference(self.arm_hat, self.reference)
        object.__setattr__(self, "kp", positive_diagonal(self.kp, "kp", "1/s^2"))
        object.__setattr__(self, "kd", positive_diagonal(self.kd, "kd", "1/s"))
        if not (math.isfinite(self.damping) and self.damping >= 0.0):
            raise ValueError(f"damping must be a finite number >= 0 m, got {self.damping!r}")
        if not self.damping_band > 0.0:
            raise ValueError(f"damping_band must be > 0 m (inf for damping everywhere), got {self.damping_band!r}")
        object.__setattr__(self, "damping", float(self.damping))
        object.__setattr__(self, "damping_band", float(self.damping_band))

    @property
    def design(self) -> ErrorDesign:
        """The error dynamics this law imposes with a perfect model: task space, K_P, K_D."""
        return ErrorDesign("task", self.kp, self.kd)

    @property
    def policy(self) -> SingularityPolicy:
        """The singularity policy: "stop", "damped" (with a band) or "damped_constant"."""
        if self.damping == 0.0:
            return SingularityPolicy()
        if self.damping_band == math.inf:
            return SingularityPolicy.constant(self.damping)
        return SingularityPolicy.damped(self.damping, self.damping_band)

    @property
    def natural_frequency(self) -> tuple[float, float]:
        """wn = sqrt(K_P) per axis [rad/s]."""
        return tuple(math.sqrt(k) for k in self.kp)

    @property
    def damping_ratio(self) -> tuple[float, float]:
        """zeta = K_D / (2 sqrt(K_P)) per axis."""
        return tuple(d / (2.0 * math.sqrt(p)) for p, d in zip(self.kp, self.kd))

    def theory_integrand(self, plant, q0, qd0, torque_limit):
        """The forced error equation's companion on a mismatched model (:mod:`rrarm.control.forced_error`).

        None with the exact model (the closed form of e'' + K_D e' + K_P e = 0 needs no integral), and where
        the model's link lengths differ from the plant's (its J and p are then not the plant's, so the equation
        does not hold).

        Parameters
        ----------
        plant : RRArm
        q0, qd0 : ndarray, shape (2,)
            [rad], [rad/s].
        torque_limit : ndarray, shape (2,), or None
            [N m].

        Returns
        -------
        ForcedErrorCompanion or None
        """
        if self.arm_hat == plant or forced_premise(self.arm_hat, plant, "task"):
            return None
        p_ref, pd_ref, _ = self.reference(0.0)
        q0, qd0 = np.asarray(q0, dtype=float), np.asarray(qd0, dtype=float)
        return ForcedErrorCompanion(
            plant,
            self,
            "task",
            np.asarray(p_ref) - plant.tip_position(q0),
            np.asarray(pd_ref) - plant.tip_velocity(q0, qd0),
            torque_limit,
        )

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
        if self.damping == 0.0:
            # J^-1 a; det J = l1 l2 sin q2 vanishes at singularities, which the
            # simulation detects and stops at before this blows up.
            return solve_2x2(jac, a)
        # Damped least squares where the policy's lambda^2 > 0, the exact J^-1 elsewhere.
        return damped_inverse_apply(jac, a, self.policy.damping_squared(smallest_singular_value(jac)))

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


def _check_elbow(elbow):
    if elbow not in ("up", "down"):
        raise ValueError(f"elbow must be 'up' or 'down', got {elbow!r}")


@dataclass(frozen=True)
class JointComputedTorqueController(Law):
    """Computed torque in joint space on joint references from inverse kinematics.

    tau = B(q) (q_ref'' + K_D (q_ref' - q') + K_P wrap(q_ref - q)) + C(q, q') q' + N(q),
    with (q_ref, q_ref', q_ref'') from :func:`joint_reference`. With a perfect
    model the joint error e_q = q_ref - q obeys e_q'' + K_D e_q' + K_P e_q = 0.

    Parameters
    ----------
    arm_hat : RRArm
        The controller's model.
    reference : callable
        Task reference ``reference(t) -> (p_ref, pd_ref, pdd_ref)``.
    kp, kd : float or tuple of float, shape (2,)
        Joint gain diagonals [1/s^2], [1/s], > 0.
    elbow : {"up", "down"}
        Inverse-kinematics branch of the joint reference.
    """

    arm_hat: RRArm
    reference: Callable
    kp: tuple[float, float] = DEFAULT_KP
    kd: tuple[float, float] = DEFAULT_KD
    elbow: str = "up"

    def __post_init__(self):
        _check_model_and_reference(self.arm_hat, self.reference)
        _check_elbow(self.elbow)
        object.__setattr__(self, "kp", positive_diagonal(self.kp, "kp", "1/s^2"))
        object.__setattr__(self, "kd", positive_diagonal(self.kd, "kd", "1/s"))

    @property
    def design(self) -> ErrorDesign:
        """The error dynamics this law imposes with a perfect model: joint space, K_P, K_D."""
        return ErrorDesign("joint", self.kp, self.kd)

    def theory_integrand(self, plant, q0, qd0, torque_limit):
        """The joint forced error equation's companion on a mismatched model; None with the exact one.

        Parameters
        ----------
        plant : RRArm
        q0, qd0 : ndarray, shape (2,)
            [rad], [rad/s].
        torque_limit : ndarray, shape (2,), or None
            [N m].

        Returns
        -------
        ForcedErrorCompanion or None
        """
        if self.arm_hat == plant:
            return None
        q_ref, qd_ref, _ = self.joint_reference(0.0)
        q0, qd0 = np.asarray(q0, dtype=float), np.asarray(qd0, dtype=float)
        return ForcedErrorCompanion(
            plant, self, "joint", wrap_angle(np.asarray(q_ref) - q0), np.asarray(qd_ref) - qd0, torque_limit
        )

    def joint_reference(self, t):
        """The joint reference the law tracks, from the task reference by inverse kinematics of its model.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].

        Returns
        -------
        q_ref, qd_ref, qdd_ref : ndarray, shape (..., 2)
            Joint angles [rad], rates [rad/s] and accelerations [rad/s^2].
        """
        return joint_reference(self.arm_hat, self.reference, t, elbow=self.elbow)

    def __call__(self, t, q, qd):
        """Joint torques [N m], shape (..., 2), for measured q [rad], qd [rad/s]."""
        q_ref, qd_ref, qdd_ref = self.joint_reference(t)
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        v = qdd_ref + np.asarray(self.kd) * (qd_ref - qd) + np.asarray(self.kp) * wrap_angle(q_ref - q)
        return self.arm_hat.inverse_dynamics(q, qd, v)


@dataclass(frozen=True)
class OperationalSpacePDController(Law):
    """Task-space PD with gravity compensation through the Jacobian transpose.

    tau = N(q) + J^T(q) (K_P e + K_D e'), e = p_ref - p, e' = p_ref' - J q'
    (Siciliano et al., sec. 8.6.1, eq. 8.110, with the reference's velocity in
    the damping term so that it also follows a moving target). No dynamics are
    cancelled: regulation to a fixed point is asymptotically stable, tracking
    a moving target leaves an error.

    Parameters
    ----------
    arm_hat : RRArm
        The controller's model (only N and J are used).
    reference : callable
    kp : float or tuple of float, shape (2,)
        Task stiffness [N/m], > 0.
    kd : float or tuple of float, shape (2,)
        Task damping [N s/m], > 0.
    """

    arm_hat: RRArm
    reference: Callable
    kp: tuple[float, float] = (400.0, 400.0)
    kd: tuple[float, float] = (80.0, 80.0)

    def __post_init__(self):
        _check_model_and_reference(self.arm_hat, self.reference)
        object.__setattr__(self, "kp", positive_diagonal(self.kp, "kp", "N/m"))
        object.__setattr__(self, "kd", positive_diagonal(self.kd, "kd", "N s/m"))

    def __call__(self, t, q, qd):
        """Joint torques [N m], shape (..., 2), for measured q [rad], qd [rad/s]."""
        arm = self.arm_hat
        p_ref, pd_ref, _ = self.reference(t)
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        jac = arm.jacobian(q)
        force = np.asarray(self.kp) * (p_ref - arm.tip_position(q)) + np.asarray(self.kd) * (
            pd_ref - matvec_2x2(jac, qd)
        )
        return arm.gravity_torque(q) + matvec_2x2(np.swapaxes(jac, -1, -2), force)


@dataclass(frozen=True)
class JointPDController(Law):
    """Joint-space PD with gravity compensation on joint references from inverse kinematics.

    tau = N(q) + K_P wrap(q_ref - q) + K_D (q_ref' - q') (Siciliano et al., sec. 8.4).

    Parameters
    ----------
    arm_hat : RRArm
        The controller's model (N and the inverse kinematics).
    reference : callable
    kp : float or tuple of float, shape (2,)
        Joint stiffness [N m/rad], > 0.
    kd : float or tuple of float, shape (2,)
        Joint damping [N m s/rad], > 0.
    elbow : {"up", "down"}
    """

    arm_hat: RRArm
    reference: Callable
    kp: tuple[float, float] = (200.0, 100.0)
    kd: tuple[float, float] = (40.0, 20.0)
    elbow: str = "up"

    def __post_init__(self):
        _check_model_and_reference(self.arm_hat, self.reference)
        _check_elbow(self.elbow)
        object.__setattr__(self, "kp", positive_diagonal(self.kp, "kp", "N m/rad"))
        object.__setattr__(self, "kd", positive_diagonal(self.kd, "kd", "N m s/rad"))

    def __call__(self, t, q, qd):
        """Joint torques [N m], shape (..., 2), for measured q [rad], qd [rad/s]."""
        q_ref, qd_ref, _ = joint_reference(self.arm_hat, self.reference, t, elbow=self.elbow)
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        return (
            self.arm_hat.gravity_torque(q)
            + np.asarray(self.kp) * wrap_angle(q_ref - q)
            + np.asarray(self.kd) * (qd_ref - qd)
        )
