"""Adaptive control after Slotine and Li (Siciliano et al., sec. 8.5.4): the model learnt while tracking.

With a reference velocity q_r' and acceleration q_r'', and the sliding variable
sigma = q_r' - q', the law and the adaptation are

    tau      = Y(q, q', q_r', q_r'') pi_hat + K_D sigma,
    pi_hat'  = Gamma Y(q, q', q_r', q_r'')^T sigma,

with Y the Slotine-Li regressor (:func:`rrarm.model.regressor.slotine_li_regressor`):
Y pi = B(q) q_r'' + C(q, q') q_r' + F(q_r') + N(q). Along the closed loop
B sigma' = -Y pi_err - C sigma - K_D sigma - (F(q_r') - F(q')), pi_err = pi_hat - pi,
and with B' - 2C skew-symmetric the function

    V = 1/2 sigma^T B(q) sigma + 1/2 pi_err^T Gamma^-1 pi_err

has V' = -sigma^T K_D sigma - sigma^T (F(q_r') - F(q')) <= 0 (friction is monotone in
the rate, so its part is dissipative too): V never grows, sigma -> 0, and the
tracking error with it (:mod:`rrarm.analysis.adaptive` checks that balance on a run).

Two reference constructions:

* **joint space**: q_d from the task reference by inverse kinematics,
  e_q = q_d - q, q_r' = q_d' + Lambda e_q, q_r'' = q_d'' + Lambda e_q', so
  sigma = e_q' + Lambda e_q;
* **operational space**: e = p_d - p, q_r' = J^-1 (p_d' + Lambda e),
  q_r'' = J^-1 (p_d'' + Lambda e' - J'(q, q') q_r'), so sigma = J^-1 (e' + Lambda e):
  sigma -> 0 gives e' + Lambda e -> 0 in the task space directly.

The estimates start at the controller's model (``arm_hat``) and are the
controller's state: the simulation integrates them with the arm. An
adaptation gain of 0 freezes a parameter at the model's value (one known
well, say the link lengths' share in beta): it leaves V, and if it is wrong,
its error acts on sigma as sigma^T Y_i pi_err_i, which the energy balance
accounts for.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..model.arm import RRArm
from ..model.linalg2 import matvec_2x2, solve_2x2
from ..model.regressor import BASE_PARAMETERS, N_BASE, base_parameters, slotine_li_regressor
from .controllers import joint_reference, wrap_angle
from .law import Law

__all__ = [
    "AdaptiveController",
    "ADAPTIVE_SPACES",
    "DEFAULT_SLIDING_GAIN",
    "DEFAULT_ADAPTIVE_KD",
    "DEFAULT_ADAPTATION_GAIN",
    "project_rate",
    "PROJECTION_MARGIN",
    "dissipation_integrand",
]

#: The two constructions of the reference velocity.
ADAPTIVE_SPACES = ("joint", "task")
# The defaults, chosen on the exercise's vertical case with both masses 20 % heavier in the model
# (`.venv/bin/python validation/adaptive_defaults.py`, 10 s): steady RMS |e| 5.1 mm and a 85 N m peak
# (operational space), 3.7 mm and 83 N m (joint), against 43 mm and 116 N m for plain feedback linearization.
# A slow surface (small Lambda) keeps the start's sigma, and so the start's torque, small; a fast adaptation
# then removes the model error. The former defaults (Lambda 5, K_D 20, Gamma a fifth of these) did worse than
# plain feedback linearization: 35 mm, 501 N m.
#: Lambda [1/s]: sigma = e' + Lambda e sets the error's decay once sigma is 0.
DEFAULT_SLIDING_GAIN = (1.0, 1.0)
#: K_D [N m s/rad].
DEFAULT_ADAPTIVE_KD = (40.0, 40.0)
#: Gamma's diagonal, per base parameter (alpha, beta, delta, gamma1, gamma2, fv1, fv2, fc1, fc2).
DEFAULT_ADAPTATION_GAIN = (10.0, 10.0, 10.0, 100.0, 100.0, 10.0, 10.0, 10.0, 10.0)


#: How far inside the physical set the projection holds the estimates: delta >= PROJECTION_MARGIN [kg m^2] and
#: delta (alpha - delta) - beta^2 >= PROJECTION_MARGIN^2 [kg^2 m^4] (an arm's least eigenvalue of B then stays
#: above about a thousandth of a kg m^2).
PROJECTION_MARGIN = 1e-3


def project_rate(pi_hat, rate, gain):
    """The adaptation's rate with its outward part removed where the estimates are on the physical set's boundary.

    The set: friction fv1, fv2, fc1, fc2 >= 0 (half-spaces), delta >= m and
    h = delta (alpha - delta) - beta^2 >= m^2 (B(q) positive definite for every q; m = :data:`PROJECTION_MARGIN`).
    On a boundary where the rate points out, the Gamma-weighted projection rate - Gamma n (n . rate) / (n . Gamma n)
    (n the constraint's gradient) keeps the estimates inside; with the true parameters inside the set it can
    only lower V (Ioannou and Sun, *Robust Adaptive Control*, sec. 4.4), and its part of V' is what
    :mod:`rrarm.analysis.adaptive` adds to the energy balance.

    Parameters
    ----------
    pi_hat, rate, gain : ndarray, shape (9,)
        Estimates, their unprojected rate Gamma Y^T sigma, and Gamma's diagonal.

    Returns
    -------
    ndarray, shape (9,)
    """
    rate = np.array(rate, dtype=float)
    for i in range(5, 9):  # friction >= 0
        if pi_hat[i] <= 0.0 and rate[i] < 0.0:
            rate[i] = 0.0
    alpha, beta, delta = pi_hat[0], pi_hat[1], pi_hat[2]
    if delta <= PROJECTION_MARGIN and rate[2] < 0.0:
        rate[2] = 0.0
    if delta * (alpha - delta) - beta * beta <= PROJECTION_MARGIN**2:
        normal = np.zeros(9)
        normal[:3] = (delta, -2.0 * beta, alpha - 2.0 * delta)
        outward = normal @ rate
        weight = normal @ (gain * normal)
        if outward < 0.0 and weight > 0.0:
            rate = rate - gain * normal * (outward / weight)
    return rate


def _positive(value, n, name, unit, *, zero_ok=False):
    try:
        gain = np.broadcast_to(np.asarray(value, dtype=float), (n,))
    except ValueError:
        gain = np.array([np.nan])
    if not np.all(np.isfinite(gain)) or np.any(gain < 0.0 if zero_ok else gain <= 0.0):
        bound = ">= 0 (0 freezes that parameter)" if zero_ok else "> 0"
        raise ValueError(
            f"{name} must be one number or {n} finite numbers {bound} {unit}, got {value!r}".replace("  ", " ")
        )
    return tuple(float(v) for v in gain)


@dataclass(frozen=True)
class AdaptiveController(Law):
    """The Slotine-Li adaptive controller, in joint or operational space; see the module docstring.

    Parameters
    ----------
    arm_hat : RRArm
        The initial model: kinematics, v_c of the friction columns and the initial estimates pi_hat(0).
    reference : callable
        Task reference ``reference(t) -> (p_ref, pd_ref, pdd_ref)``.
    space : {"joint", "task"}
        How q_r' is built.
    sliding_gain : float or tuple of float, shape (2,)
        Lambda [1/s], > 0.
    kd : float or tuple of float, shape (2,)
        K_D [N m s/rad], > 0.
    adaptation_gain : float or tuple of float, shape (9,)
        Gamma's diagonal, >= 0, in the order of :data:`rrarm.model.regressor.BASE_PARAMETERS`; 0 freezes that
        parameter at ``arm_hat``'s value.
    elbow : {"up", "down"}
        Inverse-kinematics branch (joint space).
    projection : bool
        Keep the estimates physical (:func:`rrarm.control.adaptive.project_rate`): friction >= 0 and B(q) positive definite for every
        q (delta > 0, delta (alpha - delta) > beta^2), by removing from the adaptation's rate, on the boundary,
        the part that points out. Off by default (the textbook law).

    Notes
    -----
    A controller with state: call :meth:`torque_and_rate` with the estimates, not the
    controller itself; :func:`rrarm.simulate` integrates the estimates with the arm.
    """

    arm_hat: RRArm
    reference: Callable
    space: str = "task"
    sliding_gain: tuple = DEFAULT_SLIDING_GAIN
    kd: tuple = DEFAULT_ADAPTIVE_KD
    adaptation_gain: tuple = DEFAULT_ADAPTATION_GAIN
    elbow: str = "up"
    projection: bool = False

    def __post_init__(self):
        if not isinstance(self.arm_hat, RRArm):
            raise TypeError(f"arm_hat must be an RRArm, got {type(self.arm_hat).__name__}")
        if not callable(self.reference):
            raise TypeError("reference must be callable as reference(t) -> (p_ref, pd_ref, pdd_ref)")
        if self.space not in ADAPTIVE_SPACES:
            raise ValueError(f"space must be 'joint' or 'task', got {self.space!r}")
        if self.elbow not in ("up", "down"):
            raise ValueError(f"elbow must be 'up' or 'down', got {self.elbow!r}")
        object.__setattr__(self, "sliding_gain", _positive(self.sliding_gain, 2, "sliding_gain", "1/s"))
        object.__setattr__(self, "kd", _positive(self.kd, 2, "kd", "N m s/rad"))
        object.__setattr__(
            self, "adaptation_gain", _positive(self.adaptation_gain, N_BASE, "adaptation_gain", "", zero_ok=True)
        )

    #: Names of the controller's state, one per base parameter.
    has_state = True
    estimates_parameters = True
    state_names = tuple(f"{name}_hat" for name in BASE_PARAMETERS)

    def theory_integrand(self, plant, q0, qd0, torque_limit):
        """The energy balance's dissipation rate, integrated with the loop (:func:`rrarm.control.adaptive.dissipation_integrand`).

        Parameters
        ----------
        plant : RRArm
        q0, qd0 : ndarray, shape (2,)
            Unused: the balance starts at V(0) of the run.
        torque_limit : ndarray, shape (2,), or None
            Unused: the integrand reads the applied and demanded torques.

        Returns
        -------
        callable
        """
        return dissipation_integrand(plant, self)

    def initial_state(self) -> np.ndarray:
        """pi_hat(0): the base parameters of ``arm_hat``, shape (9,)."""
        return base_parameters(self.arm_hat)

    @property
    def frozen(self) -> np.ndarray:
        """The base parameters not adapted (adaptation gain 0), as a boolean mask, shape (9,)."""
        return np.asarray(self.adaptation_gain) == 0.0

    def sliding(self, t, q, qd):
        """The reference velocity and acceleration and the sliding variable, at one state or a batch.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., 2)
            Joint angles [rad] and rates [rad/s].

        Returns
        -------
        qrd, qrdd, sigma : ndarray, shape (..., 2)
            q_r' [rad/s], q_r'' [rad/s^2] and sigma = q_r' - q' [rad/s].
        """
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        lam = np.asarray(self.sliding_gain)
        arm = self.arm_hat
        if self.space == "joint":
            q_d, qd_d, qdd_d = joint_reference(arm, self.reference, t, elbow=self.elbow)
            qrd = qd_d + lam * wrap_angle(q_d - q)
            qrdd = qdd_d + lam * (qd_d - qd)
        else:
            p_d, pd_d, pdd_d = self.reference(t)
            jac = arm.jacobian(q)
            e = np.asarray(p_d) - arm.tip_position(q)
            ed = np.asarray(pd_d) - matvec_2x2(jac, qd)
            qrd = solve_2x2(jac, pd_d + lam * e)
            qrdd = solve_2x2(jac, pdd_d + lam * ed - matvec_2x2(arm.jacobian_dot(q, qd), qrd))
        return qrd, qrdd, qrd - qd

    def torque_and_rate(self, t, q, qd, pi_hat):
        """The law's torque and the estimates' rate at one state.

        Parameters
        ----------
        t : float
            [s].
        q, qd : array_like, shape (2,)
            Measured joint angles [rad] and rates [rad/s].
        pi_hat : array_like, shape (9,)
            Current estimates.

        Returns
        -------
        tau : ndarray, shape (2,)
            [N m].
        pi_hat_rate : ndarray, shape (9,)
            Gamma Y^T sigma.
        """
        tau, raw, projected = self.torque_and_rates(t, q, qd, pi_hat)
        return tau, projected

    def torque_and_rates(self, t, q, qd, pi_hat):
        """The torque, the adaptation's rate Gamma Y^T sigma, and that rate after the projection (the same without).

        Parameters
        ----------
        t : float
            Time [s].
        q, qd : array_like, shape (2,)
            Joint angles [rad] and rates [rad/s].
        pi_hat : array_like, shape (9,)
            The estimates of the base parameters.

        Returns
        -------
        tau : ndarray, shape (2,)
            [N m].
        raw, projected : ndarray, shape (9,)
        """
        qrd, qrdd, sigma = self.sliding(t, q, qd)
        y = slotine_li_regressor(q, qd, qrd, qrdd, coulomb_velocity=self.arm_hat.coulomb_velocity)
        pi_hat = np.asarray(pi_hat, dtype=float)
        tau = y @ pi_hat + np.asarray(self.kd) * sigma
        raw = np.asarray(self.adaptation_gain) * (y.T @ sigma)
        return tau, raw, (project_rate(pi_hat, raw, np.asarray(self.adaptation_gain)) if self.projection else raw)

    def __call__(self, t, q, qd):
        raise TypeError(
            "an AdaptiveController has state (its estimates): call torque_and_rate(t, q, qd, pi_hat); "
            "rrarm.simulate integrates the estimates with the arm"
        )


def _frozen_error(plant, controller) -> np.ndarray:
    """pi_err of the frozen parameters (0 elsewhere), shape (9,): constant, as they are not adapted."""
    return np.where(controller.frozen, base_parameters(controller.arm_hat) - base_parameters(plant), 0.0)


def dissipation_integrand(plant, controller):
    """integrand(t, y, tau, tau_demand) -> (1,): the balance's dissipation rate [W] for :func:`rrarm.simulate`.

    sigma^T K_D sigma + sigma^T (F(q_r') - F(q')) + sigma^T (tau - tau_demand) + sigma^T Y_f pi_err_f, F the
    plant's friction and Y_f pi_err_f what the frozen parameters' errors (adaptation gain 0) add to the torque.
    """
    kd = np.asarray(controller.kd)
    frozen_error = _frozen_error(plant, controller)
    frozen = bool(np.any(frozen_error != 0.0))

    truth = base_parameters(plant)
    gain = np.asarray(controller.adaptation_gain)

    def integrand(t, y, tau, tau_demand):
        q, qd = y[:2], y[2:4]
        qrd, qrdd, sigma = controller.sliding(t, q, qd)
        friction = plant.friction_torque(qrd) - plant.friction_torque(qd)
        power = sigma @ (kd * sigma) + sigma @ friction + sigma @ (tau - tau_demand)
        if frozen:
            power += sigma @ (
                slotine_li_regressor(q, qd, qrd, qrdd, coulomb_velocity=controller.arm_hat.coulomb_velocity)
                @ frozen_error
            )
        if controller.projection:
            # What the projection took from the rate: pi_err' Gamma^-1 (raw - projected) leaves V with it.
            _, raw, projected = controller.torque_and_rates(t, q, qd, y[4:])
            adapted = gain > 0
            power += float(np.sum(((y[4:] - truth) * (raw - projected) / np.where(adapted, gain, 1.0))[adapted]))
        return np.array([power])

    return integrand
