"""Sliding-mode (robust) control in the operational space, with a boundary layer.

After Siciliano et al., sec. 8.5.3 (robust control: a feedback-linearizing
law on the model B_hat, n_hat plus a term that overcomes a bounded model
error) and Slotine and Li, *Applied Nonlinear Control*, ch. 7 (the boundary
layer). With the task error e = p_ref - p and the sliding variable

    s = e' + Lambda e                                        [m/s], per axis

the law commands the tip acceleration and resolves it through the model:

    a   = p_ref'' + Lambda e' + K sat(s / phi) - J'(q, q') q'
    tau = B_hat(q) J^-1(q) a + n_hat(q, q'),     K = rho + eta

where sat clips each axis to [-1, 1]. On the plant the error then obeys

    s' = -K sat(s / phi) + d,     d = J B^-1 [ (B - B_hat) y + (n - n_hat) ],

y = J^-1 a. Wherever the model error keeps |d_i| <= rho_i, each axis outside
the layer |s_i| > phi_i meets the reaching condition s_i s_i' <= -eta_i |s_i|
(it reaches the layer within |s_i(0)| / eta_i seconds), the layer is never
left again, and inside it e_i' + Lambda_i e_i = s_i with |s_i| <= phi_i bounds
the error by |e_i| <= phi_i / Lambda_i after a decay at rate Lambda_i. Those
two statements are this law's verdict (:mod:`rrarm.analysis.sliding_mode`).
The layer trades the ideal law's chattering (K sign(s)) for that bound.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.arm import RRArm
from ..model.linalg2 import matvec_2x2, solve_2x2
from .controllers import positive_diagonal
from .law import Law

__all__ = [
    "SlidingModeController",
    "BoundaryLayerGains",
    "DEFAULT_SLIDING_MODE_GAIN",
    "DEFAULT_DISTURBANCE_BOUND",
    "DEFAULT_REACHING_RATE",
    "DEFAULT_BOUNDARY_LAYER",
]

#: Lambda [1/s]: on the surface s = 0 the error decays as exp(-Lambda t), a time constant of 0.1 s.
DEFAULT_SLIDING_MODE_GAIN = (10.0, 10.0)
#: rho [m/s^2]: the model error the law is sized to overcome (a 20 % mass error of the exercise's vertical arm
#: stays below about 1 m/s^2 at the tip once the tip is on the circle).
DEFAULT_DISTURBANCE_BOUND = (2.0, 2.0)
#: eta [m/s^2]: how fast |s| must shrink outside the layer even against the worst model error.
DEFAULT_REACHING_RATE = (1.0, 1.0)
#: phi [m/s]: the layer's half-width; the error inside it stays within phi / Lambda = 2 mm. A thinner layer
#: tightens that bound but stiffens the loop inside it (gain (rho + eta) / phi): phi = 0.0025 m/s took the
#: adaptive integrator ten times the evaluations of this default on the exercise with a 20 % mass error.
DEFAULT_BOUNDARY_LAYER = (0.02, 0.02)


class BoundaryLayerGains:
    """What a boundary-layer sliding-mode law's gains make (its ``sliding_gain`` Lambda, ``disturbance_bound``
    rho, ``reaching_rate`` eta and ``boundary_layer`` phi, per axis), for the two-link law and the n-link one."""

    @property
    def switching_gain(self) -> tuple[float, float]:
        """K = rho + eta per axis [m/s^2]."""
        return tuple(r + e for r, e in zip(self.disturbance_bound, self.reaching_rate))

    @property
    def error_bound_m(self) -> tuple[float, float]:
        """phi / Lambda per axis [m]: the error the layer allows once the transient inside it has decayed."""
        return tuple(p / lam for p, lam in zip(self.boundary_layer, self.sliding_gain))


@dataclass(frozen=True)
class SlidingModeController(BoundaryLayerGains, Law):
    """Operational-space sliding-mode control with a boundary layer; see the module docstring.

    Parameters
    ----------
    arm_hat : RRArm
        The controller's model (B_hat, n_hat and the kinematics).
    reference : callable
        ``reference(t) -> (p_ref, pd_ref, pdd_ref)``, each shape (..., 2).
    sliding_gain : float or tuple of float, shape (2,)
        Lambda [1/s], > 0: the surface s = e' + Lambda e.
    disturbance_bound : float or tuple of float, shape (2,)
        rho [m/s^2], > 0: the bound on the model error at the tip the law overcomes.
    reaching_rate : float or tuple of float, shape (2,)
        eta [m/s^2], > 0: the reaching condition's rate.
    boundary_layer : float or tuple of float, shape (2,)
        phi [m/s], > 0: the layer's half-width.

    Examples
    --------
    >>> from rrarm import RRArm, Circle
    >>> law = SlidingModeController(RRArm(), Circle())
    >>> law.switching_gain, law.error_bound_m
    ((3.0, 3.0), (0.002, 0.002))
    """

    arm_hat: RRArm
    reference: Callable
    sliding_gain: tuple = DEFAULT_SLIDING_MODE_GAIN
    disturbance_bound: tuple = DEFAULT_DISTURBANCE_BOUND
    reaching_rate: tuple = DEFAULT_REACHING_RATE
    boundary_layer: tuple = DEFAULT_BOUNDARY_LAYER

    def __post_init__(self):
        if not isinstance(self.arm_hat, RRArm):
            raise TypeError(f"arm_hat must be an RRArm, got {type(self.arm_hat).__name__}")
        if not callable(self.reference):
            raise TypeError("reference must be callable as reference(t) -> (p_ref, pd_ref, pdd_ref)")
        for name, unit in (
            ("sliding_gain", "1/s"),
            ("disturbance_bound", "m/s^2"),
            ("reaching_rate", "m/s^2"),
            ("boundary_layer", "m/s"),
        ):
            object.__setattr__(self, name, positive_diagonal(getattr(self, name), name, unit))

    def sliding_variable(self, t, q, qd):
        """The sliding variable s = e' + Lambda e and the task error, with the model's kinematics.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., 2)
            Measured joint angles [rad] and rates [rad/s].

        Returns
        -------
        s, e, ed : ndarray, shape (..., 2)
            [m/s], [m], [m/s].
        """
        arm = self.arm_hat
        p_ref, pd_ref, _ = self.reference(t)
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        e = np.asarray(p_ref) - arm.tip_position(q)
        ed = np.asarray(pd_ref) - matvec_2x2(arm.jacobian(q), qd)
        return ed + np.asarray(self.sliding_gain) * e, e, ed

    def commanded_acceleration(self, t, q, qd):
        """The commanded joint acceleration y = J^-1 a of the law.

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
        arm = self.arm_hat
        _, _, pdd_ref = self.reference(t)
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        s, _, ed = self.sliding_variable(t, q, qd)
        switching = np.asarray(self.switching_gain) * np.clip(s / np.asarray(self.boundary_layer), -1.0, 1.0)
        a = pdd_ref + np.asarray(self.sliding_gain) * ed + switching - matvec_2x2(arm.jacobian_dot(q, qd), qd)
        # J^-1 a: the simulation stops at its singularity threshold before det J = l1 l2 sin q2 reaches 0.
        return solve_2x2(arm.jacobian(q), a)

    def __call__(self, t, q, qd):
        """Joint torques tau = B_hat y + n_hat [N m], shape (..., 2), for measured q [rad], qd [rad/s]."""
        return self.arm_hat.inverse_dynamics(q, qd, self.commanded_acceleration(t, q, qd))
