"""Task-space feedback linearization of a redundant planar arm: the exercise's law on n links.

The tip task is the exercise's (Siciliano et al., sec. 8.6.2): with a* = p_d'' + K_D (p_d' - J q') + K_P (p_d - p)
the tip must accelerate as a*, so that e = p_d - p obeys e'' + K_D e' + K_P e = 0. On n > 2 joints the task takes
two of them; the n - 2 spare ones get a secondary command u = k0 grad w(q) - k_N q' from a secondary objective w
(:mod:`.objectives`) and null-space damping k_N. Three ways to resolve the task on the joints, differing in what
the null space feels and in what u is (Nakanishi et al. 2008 compare them on a real arm):

* ``"khatib"``: tau = J^T (Lambda (a* - J'q') + J_bar^T h) + (I - J^T J_bar^T) u, Khatib's (1987) operational
  space law with Lambda = (J B^-1 J^T)^-1, the dynamically consistent inverse J_bar = B^-1 J^T Lambda, the bias
  h = C q' + N + F and u a torque [N m]. Only the task-space part J_bar^T h of the bias is compensated: the null
  space still feels (I - J^T J_bar^T) h, gravity and Coriolis, and stays a passive mechanical system; once the
  tip holds a fixed target, V = q'^T B q' / 2 + U(q) - k0 w(q) never grows (V' = -k_N |q'|^2, by B' - 2C skew),
  so the spare joints settle at a minimum of U - k0 w on the task's self-motion manifold.
* ``"joint_space"``: tau = J^T Lambda (a* - J'q') + h + (I - J^T J_bar^T) u, the whole bias compensated in joint
  space as most controllers do: the null space feels neither gravity nor Coriolis, and at rest it settles where
  (I - J^T J_bar^T) grad w = 0, the objective's optimum on the self-motion manifold, gravity or not; no V is
  known to decrease (cancelling C q' as well leaves q'^T B' q' / 2 in V').
* ``"pseudo_inverse"``: tau = B (J^+ (a* - J'q') + (I - J^+ J) u) + h, the resolved acceleration of Hsu, Hauser
  and Sastry (1989) with J^+ = J^T (J J^T)^-1 and u an acceleration [rad/s^2]. Without null-space damping its
  self-motion drifts; once the tip holds a fixed target, V = |q'|^2 / 2 - k0 w(q) never grows (V' = -k_N |q'|^2).

In all three J B^-1 tau_null = 0 for the null-space part tau_null of the torque: the tip's acceleration is a*
whatever u is, with the exact model.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.planar import as_planar_arm
from .controllers import DEFAULT_KD, DEFAULT_KP, positive_diagonal
from .error_dynamics import ErrorDesign
from .objectives import checked_objective, objective_gradient, objective_problem

__all__ = ["RedundantTaskController", "COMPENSATIONS"]

#: The ways a redundant task law may resolve the tip task on the joints (see the module's docstring).
COMPENSATIONS = ("joint_space", "khatib", "pseudo_inverse")


def _matvec(matrix, vector):
    """matrix @ vector over leading axes: (..., r, c) and (..., c) -> (..., r)."""
    return np.einsum("...ij,...j->...i", matrix, vector)


def _transpose(matrix):
    return np.swapaxes(matrix, -1, -2)


@dataclass(frozen=True)
class RedundantTaskController:
    """The exercise's task law on a planar arm of n links, with a secondary task in the null space.

    Parameters
    ----------
    arm_hat : rrarm.PlanarArm
        The controller's model of the arm (an :class:`rrarm.RRArm` is taken as its two links); with the plant's,
        the tip error obeys e'' + K_D e' + K_P e = 0 exactly.
    reference : callable
        ``reference(t) -> (p_d, p_d', p_d'')``, each shape (..., 2) [m], [m/s], [m/s^2].
    kp, kd : float or tuple of float, shape (2,)
        Diagonals of K_P [1/s^2] and K_D [1/s], > 0; default 25 and 10 (wn = 5 rad/s, zeta = 1).
    compensation : {"joint_space", "khatib", "pseudo_inverse"}
        How the task is resolved on the joints, with h = C q' + N + F and u the secondary command:
        ``"khatib"`` tau = J^T (Lambda (a* - J'q') + J_bar^T h) + (I - J^T J_bar^T) u (the null space feels
        gravity and Coriolis), ``"joint_space"`` tau = J^T Lambda (a* - J'q') + h + (I - J^T J_bar^T) u,
        ``"pseudo_inverse"`` tau = B (J^+ (a* - J'q') + (I - J^+ J) u) + h (u an acceleration).
    secondary : {"manipulability", "joint_range", "posture"} or None
        The objective w the spare joints climb; only on a redundant arm (n > 2).
    k0 : float
        Its gain, >= 0; > 0 with a secondary objective: [N m per unit of grad w] for ``"khatib"`` and
        ``"joint_space"`` (u is a torque), [rad/s^2 per unit] for ``"pseudo_inverse"`` (u is an acceleration).
    null_damping : float
        k_N, >= 0: the secondary command's -k_N q' [N m s/rad], or [1/s] for ``"pseudo_inverse"``.
    posture : tuple of float or None
        q_posture [rad] of the ``"posture"`` objective, one angle per joint.

    Raises
    ------
    ValueError
        Naming the setting: an unknown compensation or objective, a secondary task or null-space damping on an
        arm with no spare joint (n = 2), the joint range without joint limits, a posture of the wrong length.

    Examples
    --------
    >>> import rrarm
    >>> from rrarm.model.planar import preset
    >>> arm = preset("siciliano_3r")
    >>> law = RedundantTaskController(arm, rrarm.FixedPoint((0.8, 0.6)), secondary="posture", k0=25.0,
    ...                               null_damping=10.0, posture=(0.0, 1.0, 1.0))
    >>> law(0.0, [0.3, 1.1, -0.7], [0.0, 0.0, 0.0]).shape
    (3,)
    """

    arm_hat: object
    reference: Callable
    kp: tuple[float, float] = DEFAULT_KP
    kd: tuple[float, float] = DEFAULT_KD
    compensation: str = "joint_space"
    secondary: str | None = None
    k0: float = 0.0
    null_damping: float = 0.0
    posture: tuple | None = None

    def __post_init__(self):
        object.__setattr__(self, "arm_hat", as_planar_arm(self.arm_hat, "arm_hat"))
        if not callable(self.reference):
            raise TypeError("reference must be callable as reference(t) -> (p_d, pd_d, pdd_d)")
        object.__setattr__(self, "kp", positive_diagonal(self.kp, "kp", "1/s^2"))
        object.__setattr__(self, "kd", positive_diagonal(self.kd, "kd", "1/s"))
        if self.compensation not in COMPENSATIONS:
            raise ValueError(f"compensation must be one of {', '.join(COMPENSATIONS)}, got {self.compensation!r}")
        object.__setattr__(self, "posture", checked_objective(self.secondary, self.posture))
        for name in ("k0", "null_damping"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be a finite number >= 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        if (self.secondary is not None) != (self.k0 > 0.0):
            raise ValueError("k0 must be > 0 exactly when a secondary objective is given (its gain)")
        problem = objective_problem(self.arm_hat, self.secondary, self.posture)
        if not problem and self.null_damping > 0.0 and self.arm_hat.n <= 2:
            problem = f"null_damping: an arm of {self.arm_hat.n} links has no null space to damp; drop null_damping"
        if problem:
            raise ValueError(problem)

    @property
    def design(self) -> ErrorDesign:
        """The error dynamics this law imposes with a perfect model: task space, K_P, K_D."""
        return ErrorDesign("task", self.kp, self.kd)

    @property
    def acts_in_null_space(self) -> bool:
        """Whether the law commands any null-space motion (a secondary objective or null-space damping)."""
        return self.secondary is not None or self.null_damping > 0.0

    @property
    def resolves_accelerations(self) -> bool:
        """Whether the secondary command u is an acceleration (``"pseudo_inverse"``), not a torque."""
        return self.compensation == "pseudo_inverse"

    def secondary_command(self, q, qd):
        """u = k0 grad w(q) - k_N q', shape (..., n): [rad/s^2] under ``"pseudo_inverse"``, [N m] otherwise.

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Joint angles [rad] and rates [rad/s].
        """
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        command = -self.null_damping * qd
        if self.secondary is not None:
            command = command + self.k0 * objective_gradient(self.arm_hat, q, self.secondary, self.posture)
        return command

    def torques(self, t, q, qd):
        """The joint torque and its null-space part, with the controller's model.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., n)
            Measured joint angles [rad] and rates [rad/s].

        Returns
        -------
        tau : ndarray, shape (..., n)
            Joint torques [N m].
        tau_null : ndarray, shape (..., n)
            The part of ``tau`` that the secondary command adds [N m]: (I - J^T J_bar^T) u, or B (I - J^+ J) u
            for ``"pseudo_inverse"``; J B^-1 tau_null = 0 with the model's J and B.
        """
        arm = self.arm_hat
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        p_d, pd_d, pdd_d = (np.asarray(part, dtype=float) for part in self.reference(t))
        kp, kd = np.asarray(self.kp), np.asarray(self.kd)
        # a* - J'q': the tip acceleration the task demands, less what the joints' rates already give it.
        demand = (
            pdd_d
            + kd * (pd_d - arm.tip_velocity(q, qd))
            + kp * (p_d - arm.tip_position(q))
            - arm.jacobian_dot_times_qd(q, qd)
        )
        return self.resolve(q, qd, demand)

    def resolve(self, q, qd, demand):
        """The torque that gives the tip the acceleration ``demand`` + J'q', and the secondary command's part.

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Measured joint angles [rad] and rates [rad/s].
        demand : array_like, shape (..., 2)
            The tip acceleration demanded less J'q' [m/s^2].

        Returns
        -------
        tau, tau_null : ndarray, shape (..., n)
            As :meth:`torques` [N m].
        """
        arm = self.arm_hat
        q, qd, demand = (np.asarray(v, dtype=float) for v in (q, qd, demand))
        jac, mass = arm.jacobian(q), arm.mass_matrix(q)
        bias = arm.bias_torque(q, qd) + arm.friction_torque(qd)
        command = self.secondary_command(q, qd)
        if self.resolves_accelerations:
            pseudo = arm.pseudo_inverse(q)
            tau_null = _matvec(mass, command - _matvec(pseudo, _matvec(jac, command)))  # B (I - J^+ J) u
            return _matvec(mass, _matvec(pseudo, demand)) + tau_null + bias, tau_null
        b_inv_jt = np.linalg.solve(mass, _transpose(jac))
        task_inertia = np.linalg.inv(jac @ b_inv_jt)
        jac_bar = b_inv_jt @ task_inertia
        jac_t = _transpose(jac)

        def null_projection(torque):
            """(I - J^T J_bar^T) torque."""
            return torque - _matvec(jac_t, _matvec(_transpose(jac_bar), torque))

        tau_null = null_projection(command)
        task = _matvec(jac_t, _matvec(task_inertia, demand))
        if self.compensation == "joint_space":
            return task + bias + tau_null, tau_null
        # Khatib: the bias compensated through the task only, J^T J_bar^T h = h - (I - J^T J_bar^T) h.
        return task + bias - null_projection(bias) + tau_null, tau_null

    def __call__(self, t, q, qd):
        """Joint torques tau [N m], shape (..., n) (:meth:`torques`, without the null-space part apart).

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., n)
            Measured joint angles [rad] and rates [rad/s].
        """
        return self.torques(t, q, qd)[0]
