"""Sliding-mode control of a redundant planar arm's tip, with a boundary layer: the exercise's robust law on n links.

The two-link law (:mod:`.sliding_mode`, Siciliano et al. sec. 8.5.3, Slotine and Li ch. 7) on n links: with the
tip error e = p_d - p and the sliding variable s = e' + Lambda e [m/s] per axis, the tip is commanded

    a = p_d'' + Lambda e' + K sat(s / phi),     K = rho + eta,

resolved on the joints with the model as the redundant task law resolves a* (:meth:`RedundantTaskController.resolve`:
Khatib's, the joint-space or the pseudo-inverse resolution, a secondary command in the null space). On the plant
s' = -K sat(s / phi) + d, d the model error at the tip (what the model's resolution and bias miss, the null-space
torque's leak through a wrong B included). Wherever |d_i| <= rho_i, each axis outside the layer |s_i| > phi_i meets
the reaching condition s_i s_i' <= -eta_i |s_i|, never leaves the layer once in it, and inside it
|e_i| <= phi_i / Lambda_i after a decay at rate Lambda_i: this law's verdict
(:func:`rrarm.analysis.redundant_sliding.verify_redundant_sliding`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.planar import as_planar_arm
from .controllers import positive_diagonal
from .redundant import RedundantTaskController
from .sliding_mode import (
    BoundaryLayerGains,
    DEFAULT_BOUNDARY_LAYER,
    DEFAULT_DISTURBANCE_BOUND,
    DEFAULT_REACHING_RATE,
    DEFAULT_SLIDING_MODE_GAIN,
)

__all__ = ["RedundantSlidingModeController"]


@dataclass(frozen=True)
class RedundantSlidingModeController(BoundaryLayerGains):
    """Task-space sliding-mode control on n links with a boundary layer; see the module's docstring.

    Parameters
    ----------
    arm_hat : rrarm.PlanarArm
        The controller's model (an :class:`rrarm.RRArm` is taken as its two links).
    reference : callable
        ``reference(t) -> (p_d, p_d', p_d'')``, each shape (..., 2).
    sliding_gain, disturbance_bound, reaching_rate, boundary_layer : float or tuple of float, shape (2,)
        Lambda [1/s], rho [m/s^2], eta [m/s^2] and phi [m/s], each > 0, as the two-link law's.
    compensation, secondary, k0, null_damping, posture
        The resolution and the null-space settings, as :class:`rrarm.RedundantTaskController`'s.

    Raises
    ------
    ValueError
        Naming the setting, as the two laws it combines.
    """

    arm_hat: object
    reference: Callable
    sliding_gain: tuple = DEFAULT_SLIDING_MODE_GAIN
    disturbance_bound: tuple = DEFAULT_DISTURBANCE_BOUND
    reaching_rate: tuple = DEFAULT_REACHING_RATE
    boundary_layer: tuple = DEFAULT_BOUNDARY_LAYER
    compensation: str = "joint_space"
    secondary: str | None = None
    k0: float = 0.0
    null_damping: float = 0.0
    posture: tuple | None = None

    def __post_init__(self):
        object.__setattr__(self, "arm_hat", as_planar_arm(self.arm_hat, "arm_hat"))
        for name, unit in (
            ("sliding_gain", "1/s"),
            ("disturbance_bound", "m/s^2"),
            ("reaching_rate", "m/s^2"),
            ("boundary_layer", "m/s"),
        ):
            object.__setattr__(self, name, positive_diagonal(getattr(self, name), name, unit))
        # The resolution and the null space are the redundant task law's, checked and applied by it.
        resolver = RedundantTaskController(
            self.arm_hat,
            self.reference,
            compensation=self.compensation,
            secondary=self.secondary,
            k0=self.k0,
            null_damping=self.null_damping,
            posture=self.posture,
        )
        object.__setattr__(self, "_resolver", resolver)
        for name in ("k0", "null_damping", "posture"):
            object.__setattr__(self, name, getattr(resolver, name))

    @property
    def resolver(self) -> RedundantTaskController:
        """The redundant task law whose resolution and null-space command this law uses for its demand."""
        return self._resolver

    @property
    def acts_in_null_space(self) -> bool:
        """Whether the law commands any null-space motion."""
        return self._resolver.acts_in_null_space

    @property
    def resolves_accelerations(self) -> bool:
        """Whether the secondary command is an acceleration (``"pseudo_inverse"``), not a torque."""
        return self._resolver.resolves_accelerations

    def secondary_command(self, q, qd):
        """u = k0 grad w(q) - k_N q', shape (..., n), as :meth:`rrarm.RedundantTaskController.secondary_command`.

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Joint angles [rad] and rates [rad/s].
        """
        return self._resolver.secondary_command(q, qd)

    def sliding_variable(self, t, q, qd):
        """s = e' + Lambda e and the tip error, with the model's kinematics.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., n)
            Measured joint angles [rad] and rates [rad/s].

        Returns
        -------
        s, e, ed : ndarray, shape (..., 2)
            [m/s], [m], [m/s].
        """
        arm = self.arm_hat
        p_d, pd_d, _ = self.reference(t)
        e = np.asarray(p_d, dtype=float) - arm.tip_position(q)
        ed = np.asarray(pd_d, dtype=float) - arm.tip_velocity(q, qd)
        return ed + np.asarray(self.sliding_gain) * e, e, ed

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
        tau, tau_null : ndarray, shape (..., n)
            [N m], as :meth:`rrarm.RedundantTaskController.torques`.
        """
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        s, _, ed = self.sliding_variable(t, q, qd)
        switching = np.asarray(self.switching_gain) * np.clip(s / np.asarray(self.boundary_layer), -1.0, 1.0)
        demand = (
            np.asarray(self.reference(t)[2], dtype=float)
            + np.asarray(self.sliding_gain) * ed
            + switching
            - self.arm_hat.jacobian_dot_times_qd(q, qd)
        )
        return self._resolver.resolve(q, qd, demand)

    def __call__(self, t, q, qd):
        """Joint torques tau [N m], shape (..., n).

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., n)
            Measured joint angles [rad] and rates [rad/s].
        """
        return self.torques(t, q, qd)[0]
