"""Slotine-Li adaptive control of a planar n-link arm in joint space (Siciliano et al., sec. 8.5.4).

The two-link law of :mod:`rrarm.control.adaptive` on n joints, tracking a joint path q_d(t) (a
:class:`rrarm.JointPath`, such as closed-loop inverse kinematics makes from a tip path). With
q_r' = q_d' + Lambda (q_d - q), q_r'' = q_d'' + Lambda (q_d' - q') and sigma = q_r' - q',

    tau     = Y(q, q', q_r', q_r'') pi_hat + K_D sigma,
    pi_hat' = Gamma Y(q, q', q_r', q_r'')^T sigma,

with Y the n-link Slotine-Li regressor and pi its 4n base parameters (:mod:`rrarm.model.planar_regressor`). Along
the closed loop B sigma' = -Y pi_err - C sigma - K_D sigma - (F(q_r') - F(q')), pi_err = pi_hat - pi, so with
B' - 2C skew-symmetric

    V = 1/2 sigma^T B(q) sigma + 1/2 pi_err^T Gamma^-1 pi_err,
    V' = -sigma^T K_D sigma - sigma^T (F(q_r') - F(q')) <= 0:

V never grows, sigma -> 0 and with it the joint error, since e_q' + Lambda e_q = sigma. The law needs no
square Jacobian: it holds for any number of joints, the spare ones following the path's self-motion. A parameter
with adaptation gain 0 is frozen at the model's value; its error then acts as sigma^T Y_f pi_err_f, which the
energy balance (:meth:`PlanarAdaptiveController.theory_integrand`) accounts for.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.planar import as_planar_arm
from ..model.planar_regressor import planar_base_parameter_names, planar_base_parameters, planar_slotine_li_regressor
from .planar_joint import per_joint_gains

__all__ = [
    "PlanarAdaptiveController",
    "DEFAULT_PLANAR_SLIDING_GAIN",
    "DEFAULT_PLANAR_ADAPTIVE_KD",
    "DEFAULT_PLANAR_ADAPTATION_GAIN",
]

# The defaults, chosen on scenarios/redundant/three_links_adaptive.toml (three links of 1 kg, 0.7 m, vertical, the
# model 20 % heavy). Sigma's time constant is about B / K_D: the two-link law's K_D = 40 N m s/rad on links this
# light is under 1 ms, too stiff for RK4 at 1 ms to integrate V's balance to 1e-6 (measured 2.3e-3); K_D = 5 gives
# 2e-7. A faster surface (Lambda) then keeps the joints' stiffness K_D Lambda near the gravity torques' scale.
#: Lambda [1/s].
DEFAULT_PLANAR_SLIDING_GAIN = 10.0
#: K_D [N m s/rad].
DEFAULT_PLANAR_ADAPTIVE_KD = 5.0

#: Gamma's diagonal by group of base parameters (J [kg m^2], h [kg m], fv, fc) where none is given. h's columns
#: carry g (about 10 times J's): the two-link defaults' gamma_i = g h_i with Gamma 100 is h's Gamma of about 1.
DEFAULT_PLANAR_ADAPTATION_GAIN = {"J": 10.0, "h": 1.0, "fv": 10.0, "fc": 10.0}


def _adaptation_gains(value, n: int) -> tuple:
    """Gamma's diagonal, 4n numbers >= 0: one number for all, 4n, or the group defaults (None)."""
    if value is None:
        return tuple(
            DEFAULT_PLANAR_ADAPTATION_GAIN[name.rstrip("0123456789")] for name in planar_base_parameter_names(n)
        )
    gains = np.asarray(value, dtype=float)
    gains = np.broadcast_to(gains, (4 * n,)) if gains.ndim == 0 else gains
    if gains.shape != (4 * n,) or not np.all(np.isfinite(gains)) or np.any(gains < 0.0):
        names = ", ".join(planar_base_parameter_names(n))
        raise ValueError(
            f"adaptation_gain must be one finite number >= 0 or {4 * n}, one per base parameter ({names}), got "
            f"{value!r}; 0 freezes a parameter at the model's value"
        )
    return tuple(float(k) for k in gains)


@dataclass(frozen=True)
class PlanarAdaptiveController:
    """The Slotine-Li adaptive law on an n-link arm, tracking a joint path; see the module docstring.

    Parameters
    ----------
    arm_hat : rrarm.PlanarArm
        The initial model: its lengths, g and v_c make the regressor, its masses and inertias pi_hat(0).
    reference : callable
        ``reference(t) -> (q_d, q_d', q_d'')``, shape (..., n) each (a :class:`rrarm.JointPath`).
    sliding_gain : float or tuple of float, shape (n,)
        Lambda [1/s], > 0.
    kd : float or tuple of float, shape (n,)
        K_D [N m s/rad], > 0.
    adaptation_gain : float or tuple of float, shape (4n,), optional
        Gamma's diagonal, >= 0, in the order of :func:`rrarm.model.planar_regressor.planar_base_parameter_names`; 0
        freezes that parameter at ``arm_hat``'s value. Default ``DEFAULT_PLANAR_ADAPTATION_GAIN`` by group.

    Notes
    -----
    A law with state: call :meth:`torque_and_rate` with the estimates; :func:`rrarm.simulate_planar` integrates
    them with the arm (and the energy balance's dissipation beside them, :meth:`theory_integrand`).

    Examples
    --------
    >>> from rrarm.model.planar import preset
    >>> from rrarm.control.planar_joint import JointPath
    >>> arm = preset("siciliano_3r", g=9.81)
    >>> path = JointPath([0.0, 1.0], [[0.0, 0.5, 0.5], [0.2, 0.6, 0.4]], [[0.0] * 3] * 2)
    >>> law = PlanarAdaptiveController(arm, path)
    >>> tau, rate = law.torque_and_rate(0.5, [0.1, 0.5, 0.5], [0.0] * 3, law.initial_state())
    >>> tau.shape, rate.shape
    ((3,), (12,))
    """

    arm_hat: object
    reference: Callable
    sliding_gain: tuple = DEFAULT_PLANAR_SLIDING_GAIN
    kd: tuple = DEFAULT_PLANAR_ADAPTIVE_KD
    adaptation_gain: tuple | None = None

    #: The law's state is its estimates, integrated with the arm.
    has_state = True

    def __post_init__(self):
        object.__setattr__(self, "arm_hat", as_planar_arm(self.arm_hat, "arm_hat"))
        if not callable(self.reference):
            raise TypeError("reference must be callable as reference(t) -> (q_d, qd_d, qdd_d)")
        n = self.arm_hat.n
        object.__setattr__(self, "sliding_gain", per_joint_gains(self.sliding_gain, n, "sliding_gain", "1/s"))
        object.__setattr__(self, "kd", per_joint_gains(self.kd, n, "kd", "N m s/rad"))
        object.__setattr__(self, "adaptation_gain", _adaptation_gains(self.adaptation_gain, n))

    @property
    def state_names(self) -> tuple[str, ...]:
        """The state's names, one per base parameter: ``J1_hat``, ..., ``fcn_hat``."""
        return tuple(f"{name}_hat" for name in planar_base_parameter_names(self.arm_hat.n))

    def initial_state(self) -> np.ndarray:
        """pi_hat(0): the base parameters of ``arm_hat``, shape (4n,)."""
        return planar_base_parameters(self.arm_hat)

    @property
    def frozen(self) -> np.ndarray:
        """The base parameters not adapted (adaptation gain 0), as a boolean mask, shape (4n,)."""
        return np.asarray(self.adaptation_gain) == 0.0

    def sliding(self, t, q, qd):
        """The reference velocity and acceleration and the sliding variable, at one state or along a run.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., n)
            Joint angles [rad] and rates [rad/s].

        Returns
        -------
        qrd, qrdd, sigma : ndarray, shape (..., n)
            q_r' [rad/s], q_r'' [rad/s^2] and sigma = q_r' - q' [rad/s].
        """
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        q_d, qd_d, qdd_d = self.reference(t)
        lam = np.asarray(self.sliding_gain)
        qrd = qd_d + lam * (q_d - q)
        qrdd = qdd_d + lam * (qd_d - qd)
        return qrd, qrdd, qrd - qd

    def regressor(self, t, q, qd):
        """Y(q, q', q_r', q_r'') and sigma at one state or along a run.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].
        q, qd : array_like, shape (..., n)
            Joint angles [rad] and rates [rad/s].

        Returns
        -------
        y : ndarray, shape (..., n, 4n)
        sigma : ndarray, shape (..., n)
            [rad/s].
        """
        qrd, qrdd, sigma = self.sliding(t, q, qd)
        return planar_slotine_li_regressor(self.arm_hat, q, qd, qrd, qrdd), sigma

    def torque_and_rate(self, t, q, qd, pi_hat):
        """The law's torque and the estimates' rate at one state.

        Parameters
        ----------
        t : float
            Time [s].
        q, qd : array_like, shape (n,)
            Measured joint angles [rad] and rates [rad/s].
        pi_hat : array_like, shape (4n,)
            The current estimates.

        Returns
        -------
        tau : ndarray, shape (n,)
            [N m].
        pi_hat_rate : ndarray, shape (4n,)
            Gamma Y^T sigma.
        """
        y, sigma = self.regressor(t, q, qd)
        tau = y @ np.asarray(pi_hat, dtype=float) + np.asarray(self.kd) * sigma
        return tau, np.asarray(self.adaptation_gain) * (y.T @ sigma)

    def frozen_error(self, plant) -> np.ndarray:
        """pi_err of the frozen parameters against ``plant`` (0 elsewhere), shape (4n,): constant, not adapted."""
        truth = planar_base_parameters(plant)
        return np.where(self.frozen, self.initial_state() - truth, 0.0)

    def theory_integrand(self, plant):
        """The energy balance's dissipation rate on ``plant``, for :func:`rrarm.simulate_planar` to integrate.

        Parameters
        ----------
        plant : rrarm.PlanarArm
            The simulated arm (its friction acts on sigma; its base parameters give the frozen ones' error).

        Returns
        -------
        callable
            ``integrand(t, q, qd, pi_hat) -> float`` [W]: sigma^T K_D sigma + sigma^T (F(q_r') - F(q')) +
            sigma^T Y_f pi_err_f, so that V(t) - V(0) = -(its integral).
        """
        kd = np.asarray(self.kd)
        frozen_error = self.frozen_error(plant)
        frozen = bool(np.any(frozen_error != 0.0))

        def integrand(t, q, qd, pi_hat):
            qrd, qrdd, sigma = self.sliding(t, q, qd)
            power = sigma @ (kd * sigma) + sigma @ (plant.friction_torque(qrd) - plant.friction_torque(qd))
            if frozen:
                power += sigma @ (planar_slotine_li_regressor(self.arm_hat, q, qd, qrd, qrdd) @ frozen_error)
            return float(power)

        return integrand

    def __call__(self, t, q, qd):
        raise TypeError(
            "a PlanarAdaptiveController has state (its estimates): call torque_and_rate(t, q, qd, pi_hat); "
            "rrarm.simulate_planar integrates the estimates with the arm"
        )
