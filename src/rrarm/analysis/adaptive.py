"""The adaptive controller's own theory, checked on a run: V never grows, and its decrease is the dissipation.

For the Slotine-Li law (:mod:`rrarm.control.adaptive`) with
V = 1/2 sigma^T B(q) sigma + 1/2 pi_err^T Gamma^-1 pi_err, pi_err = pi_hat - pi,

    V(t) - V(0) = - integral_0^t [ sigma^T K_D sigma + sigma^T (F(q_r') - F(q')) + sigma^T (u - u_d) ] ds,

where F is the plant's friction and u - u_d what saturation changed in the demand
(zero without a torque limit; the only term that can make V grow). V is evaluated on the run's samples with the
plant's true parameters (a simulation knows them); the integral is computed by
the integrator beside the motion (:func:`dissipation_integrand`, passed to
:func:`rrarm.simulate` as its ``integrand``), or, for a run made without it,
by Simpson's rule on the samples. The residual is then bounded by the
integrator's tolerance alone, and is small only if the law, the adaptation,
the regressor and the plant agree. The balance holds when the plant's
dynamics lie in the regressor's span: the same Coulomb smoothing v_c in plant
and model (or no Coulomb friction in the plant).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.adaptive import _frozen_error, dissipation_integrand
from ..model.regressor import base_parameters, slotine_li_regressor
from ..sim.result import SimulationResult

__all__ = ["EnergyBalance", "energy_balance", "balance_applies", "dissipation_integrand", "estimate_errors"]


@dataclass(frozen=True, eq=False)
class EnergyBalance:
    """V along a run, the energy dissipated, and how well they balance.

    Attributes
    ----------
    t : ndarray, shape (N,)
        [s].
    lyapunov_j : ndarray, shape (N,)
        V(t) [J] (sigma^T B sigma has units of energy; so does pi_err^T Gamma^-1 pi_err).
    dissipated_j : ndarray, shape (N,)
        The integral of the dissipation from 0 to t [J].
    relative_residual : float
        max_t |V(t) - V(0) + dissipated(t)| / V(0).
    max_relative_increase : float
        Largest rise of V between samples, relative to V(0) (0 when V never grows).
    saturated : bool
        Whether saturation changed the demand (then V may rise by that work).
    frozen_mismatch : bool
        Whether a frozen parameter (adaptation gain 0) differs from the plant's (then V may rise by its work).
    """

    t: np.ndarray
    lyapunov_j: np.ndarray
    dissipated_j: np.ndarray
    relative_residual: float
    max_relative_increase: float
    saturated: bool
    frozen_mismatch: bool = False


def balance_applies(result: SimulationResult, controller) -> bool:
    """True when the plant's dynamics lie in the controller's regressor (the balance must then hold)."""
    plant = result.arm
    if plant is None:
        return False
    return plant.coulomb_velocity == controller.arm_hat.coulomb_velocity or (plant.fc1 == 0.0 and plant.fc2 == 0.0)


def estimate_errors(result: SimulationResult) -> dict:
    """The final estimates' relative errors against the plant's base parameters, by name (nonzero ones only).

    Parameters
    ----------
    result : SimulationResult
        An adaptive run (``controller_state`` holds pi_hat; ``arm`` is the plant).

    Returns
    -------
    dict of str to float
        (pi_hat(T) - pi) / |pi| for every base parameter of the plant that is not zero.
    """
    from ..model.regressor import BASE_PARAMETERS

    truth = base_parameters(result.arm)
    final = result.controller_state[-1]
    return {name: float((e - v) / abs(v)) for name, e, v in zip(BASE_PARAMETERS, final, truth) if v != 0.0}


def _cumulative_simpson(t, f):
    """Integral of samples f(t) from t[0] to each t[k], Simpson on pairs of intervals, trapezoid on a last odd one."""
    out = np.zeros_like(f)
    h = np.diff(t)
    trapezoid = 0.5 * h * (f[1:] + f[:-1])
    out[1:] = np.cumsum(trapezoid)
    # Over each pair of intervals [k, k+2] replace the two trapezoids by Simpson's rule (uneven steps allowed).
    h0, h1 = h[0:-1:2], h[1::2]
    f0, f1, f2 = f[0:-2:2], f[1:-1:2], f[2::2]
    simpson = (h0 + h1) / 6.0 * ((2.0 - h1 / h0) * f0 + (h0 + h1) ** 2 / (h0 * h1) * f1 + (2.0 - h0 / h1) * f2)
    even = np.concatenate([[0.0], np.cumsum(simpson)])
    out[0::2] = even[: out[0::2].size]
    out[1::2] = even[: out[1::2].size] + trapezoid[0::2][: out[1::2].size]
    return out


def energy_balance(result: SimulationResult, controller, *, dissipation: bool = True) -> EnergyBalance:
    """Evaluate V and the dissipation along an adaptive run; see the module docstring.

    Parameters
    ----------
    result : SimulationResult
        A run of ``controller`` (its ``controller_state`` holds pi_hat), made with
        ``integrand=dissipation_integrand(plant, controller)`` for an exact integral.
    controller : rrarm.control.adaptive.AdaptiveController
    dissipation : bool
        False: V alone, without its dissipation (``dissipated_j`` and ``relative_residual`` NaN), for a run whose
        samples are too coarse to integrate it to the balance's tolerance and that carries no integral of it.

    Returns
    -------
    EnergyBalance
    """
    plant = result.arm
    t, q, qd = result.t, result.q, result.qd
    qrd, _, sigma = controller.sliding(t, q, qd)
    b = plant.mass_matrix(q)
    kinetic = 0.5 * np.einsum("ni,nij,nj->n", sigma, b, sigma)
    pi_err = result.controller_state - base_parameters(plant)
    gain = np.asarray(controller.adaptation_gain)
    # A frozen parameter (gain 0) is not in V: its error is constant and acts through the dissipation instead.
    adaptation = 0.5 * np.sum(np.where(gain > 0, pi_err**2 / np.where(gain > 0, gain, 1.0), 0.0), axis=1)
    lyapunov = kinetic + adaptation
    taken = result.tau - result.tau_demand  # what saturation changed (0 without a limit)
    if not dissipation:
        dissipated = np.full(t.shape, np.nan)
    elif result.integrals is not None:
        dissipated = result.integrals[:, 0]
    elif controller.projection:
        raise ValueError(
            "a projected adaptive run's balance needs its integral: simulate it with "
            "integrand=dissipation_integrand(plant, controller)"
        )
    else:
        kd = np.asarray(controller.kd)
        power = (
            np.sum(kd * sigma**2, axis=1)
            + np.sum(sigma * taken, axis=1)
            + np.sum(sigma * (plant.friction_torque(qrd) - plant.friction_torque(qd)), axis=1)
        )
        frozen_error = _frozen_error(plant, controller)
        if np.any(frozen_error != 0.0):
            _, qrdd, _ = controller.sliding(t, q, qd)
            y = slotine_li_regressor(q, qd, qrd, qrdd, coulomb_velocity=controller.arm_hat.coulomb_velocity)
            power = power + np.einsum("ni,nij,j->n", sigma, y, frozen_error)
        dissipated = _cumulative_simpson(t, power)
    scale = max(float(lyapunov[0]), 1e-300)
    return EnergyBalance(
        t=t,
        lyapunov_j=lyapunov,
        dissipated_j=dissipated,
        relative_residual=float(np.max(np.abs(lyapunov - lyapunov[0] + dissipated)) / scale) if dissipation else np.nan,
        max_relative_increase=float(max(0.0, np.max(np.diff(lyapunov), initial=0.0)) / scale),
        saturated=bool(np.any(taken != 0.0)),
        frozen_mismatch=bool(np.any(_frozen_error(plant, controller) != 0.0)),
    )
