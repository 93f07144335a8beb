"""Joint-space laws of a planar n-link arm, and the joint path they track (Siciliano et al., sec. 8.5).

* :class:`JointPath`: a joint reference q_d(t) through the samples of a joint path, such as the one closed-loop
  inverse kinematics makes from a tip path (:func:`rrarm.closed_loop_inverse_kinematics`): a cubic spline, so
  q_d, q_d' and q_d'' are continuous and q_d'' is exactly the derivative of q_d';
* :class:`PlanarJointComputedTorque`: tau = B (q_d'' + K_D (q_d' - q') + K_P (q_d - q)) + C q' + N + F, with which
  the joint error e_q = q_d - q obeys e_q'' + K_D e_q' + K_P e_q = 0 exactly with the exact model (sec. 8.5.2);
* :class:`PlanarJointPDGravity`: tau = K_P (q_d - q) - K_D q' + N(q), PD with gravity compensation to a fixed
  posture (sec. 8.5.1): with the exact gravity, V = T + (q_d - q)^T K_P (q_d - q) / 2 never grows,
  V' = -q'^T K_D q' - q'^T F(q'), and the joints come to rest at q_d.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.planar import as_planar_arm

__all__ = ["JointPath", "PlanarJointComputedTorque", "PlanarJointPDGravity", "per_joint_gains"]


def per_joint_gains(value, n: int, name: str, unit: str) -> tuple:
    """One finite number > 0 per joint (one number: every joint), or ValueError naming ``name``.

    Parameters
    ----------
    value : float or sequence of float
        One gain or ``n``.
    n : int
        The joints.
    name, unit : str
        The gain's name and unit, for the message.
    """
    gains = np.broadcast_to(np.asarray(value, dtype=float), (n,)) if np.ndim(value) == 0 else np.asarray(value, float)
    if gains.shape != (n,) or not np.all(np.isfinite(gains)) or np.any(gains <= 0.0):
        raise ValueError(f"{name} must be one finite number > 0 {unit} or one per joint ({n}), got {value!r}")
    return tuple(float(k) for k in gains)


@dataclass(frozen=True, eq=False)
class JointPath:
    """q_d(t) through the samples of a joint path, by a cubic spline with the path's end rates.

    Parameters
    ----------
    t : array_like, shape (K,)
        Sample times [s], increasing.
    q, qd : array_like, shape (K, n)
        Joint angles [rad] and rates [rad/s] at the samples (the rates set the spline's end slopes).
    tip_reference : callable, optional
        The tip path the joint path was made for, ``reference(t) -> (p_d, p_d', p_d'')``: a run tracking this
        path is judged on the tip against it.
    settings : rrarm.ClikSettings, optional
        The inverse kinematics that made the path (its secondary objective is drawn along a run tracking it).

    Raises
    ------
    ValueError
        Fewer than two samples, times not increasing, angles not finite.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tip_reference: Callable | None = None
    settings: object = None

    def __post_init__(self):
        t, q, qd = (np.asarray(v, dtype=float) for v in (self.t, self.q, self.qd))
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0.0):
            raise ValueError("t must be two or more increasing times [s]")
        if q.shape != (t.size, q.shape[-1]) or qd.shape != q.shape or not np.all(np.isfinite(q)):
            raise ValueError(f"q and qd must be finite, shape ({t.size}, n), got {q.shape} and {qd.shape}")
        # Imported here: scipy.interpolate loads scipy.optimize, which `import rrarm` leaves to what needs it.
        from scipy.interpolate import CubicSpline

        object.__setattr__(self, "_spline", CubicSpline(t, q, axis=0, bc_type=((1, qd[0]), (1, qd[-1]))))
        for name, value in (("t", t), ("q", q), ("qd", qd)):
            object.__setattr__(self, name, value)

    @classmethod
    def from_clik(cls, path, tip_reference=None) -> "JointPath":
        """The joint path of a :class:`rrarm.ClikPath`, for the tip path ``tip_reference`` it was made from.

        Parameters
        ----------
        path : rrarm.ClikPath
        tip_reference : callable, optional
            The ``reference`` given to :func:`rrarm.closed_loop_inverse_kinematics`.

        Returns
        -------
        JointPath
        """
        return cls(path.t, path.q, path.qd, tip_reference, path.settings)

    @property
    def end(self) -> float:
        """The last sample's time [s]: a run tracking the path may not outlast it."""
        return float(self.t[-1])

    def __call__(self, t):
        """q_d, q_d', q_d'' at ``t``.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s], within [t[0], end].

        Returns
        -------
        q_d, qd_d, qdd_d : ndarray, shape (..., n)
            [rad], [rad/s], [rad/s^2].

        Raises
        ------
        ValueError
            A time after the path's end (a run longer than the path).
        """
        t = np.asarray(t, dtype=float)
        if np.any(t > self.end * (1.0 + 1e-12) + 1e-12):
            raise ValueError(
                f"the joint path ends at t = {self.end:g} s: run for at most that long, or make a longer path"
            )
        spline = self._spline
        return spline(t), spline(t, 1), spline(t, 2)


@dataclass(frozen=True)
class PlanarJointComputedTorque:
    """Computed torque in joint space on an n-link arm: e_q'' + K_D e_q' + K_P e_q = 0 with the exact model.

    Parameters
    ----------
    arm_hat : rrarm.PlanarArm
        The controller's model of the arm.
    reference : callable
        ``reference(t) -> (q_d, q_d', q_d'')``, shape (..., n) each (a :class:`JointPath`).
    kp, kd : float or tuple of float, shape (n,)
        Diagonals of K_P [1/s^2] and K_D [1/s], > 0.

    Examples
    --------
    >>> from rrarm.model.planar import preset
    >>> arm = preset("siciliano_3r")
    >>> path = JointPath([0.0, 1.0], [[0.0, 0.5, 0.5], [0.2, 0.6, 0.4]], [[0.0] * 3] * 2)
    >>> PlanarJointComputedTorque(arm, path, kp=100.0, kd=20.0)(0.5, [0.1, 0.5, 0.5], [0.0] * 3).shape
    (3,)
    """

    arm_hat: object
    reference: Callable
    kp: tuple = 100.0
    kd: tuple = 20.0

    def __post_init__(self):
        object.__setattr__(self, "arm_hat", as_planar_arm(self.arm_hat, "arm_hat"))
        if not callable(self.reference):
            raise TypeError("reference must be callable as reference(t) -> (q_d, qd_d, qdd_d)")
        n = self.arm_hat.n
        object.__setattr__(self, "kp", per_joint_gains(self.kp, n, "kp", "1/s^2"))
        object.__setattr__(self, "kd", per_joint_gains(self.kd, n, "kd", "1/s"))

    def __call__(self, t, q, qd):
        """Joint torques tau [N m], shape (..., n).

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., n)
            Measured joint angles [rad] and rates [rad/s].
        """
        q_d, qd_d, qdd_d = self.reference(t)
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        acceleration = qdd_d + np.asarray(self.kd) * (qd_d - qd) + np.asarray(self.kp) * (q_d - q)
        return self.arm_hat.inverse_dynamics(q, qd, acceleration)


@dataclass(frozen=True)
class PlanarJointPDGravity:
    """PD with gravity compensation to a fixed posture on an n-link arm (Takegaki and Arimoto 1981).

    Parameters
    ----------
    arm_hat : rrarm.PlanarArm
        The controller's model (its gravity is compensated).
    target : tuple of float, shape (n,)
        q_d [rad].
    kp, kd : float or tuple of float, shape (n,)
        Diagonals of K_P [N m/rad] and K_D [N m s/rad], > 0.
    """

    arm_hat: object
    target: tuple
    kp: tuple = 50.0
    kd: tuple = 10.0

    def __post_init__(self):
        object.__setattr__(self, "arm_hat", as_planar_arm(self.arm_hat, "arm_hat"))
        n = self.arm_hat.n
        target = tuple(float(v) for v in np.ravel(self.target))
        if len(target) != n or not all(math.isfinite(v) for v in target):
            raise ValueError(f"target must be {n} finite joint angles [rad], got {self.target!r}")
        object.__setattr__(self, "target", target)
        object.__setattr__(self, "kp", per_joint_gains(self.kp, n, "kp", "N m/rad"))
        object.__setattr__(self, "kd", per_joint_gains(self.kd, n, "kd", "N m s/rad"))

    def __call__(self, t, q, qd):
        """Joint torques tau [N m], shape (..., n).

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s] (unused: the target is fixed).
        q, qd : array_like, shape (..., n)
            Measured joint angles [rad] and rates [rad/s].
        """
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        error = np.asarray(self.target) - q
        return np.asarray(self.kp) * error - np.asarray(self.kd) * qd + self.arm_hat.gravity_torque(q)
