"""What the n-link Slotine-Li law claims (:mod:`rrarm.control.planar_adaptive`), checked on its runs.

With V = 1/2 sigma^T B(q) sigma + 1/2 pi_err^T Gamma^-1 pi_err (the plant's B and base parameters: a simulation
knows them), the theory says

    V(t) - V(0) = -integral_0^t [sigma^T K_D sigma + sigma^T (F(q_r') - F(q')) + sigma^T Y_f pi_err_f] ds,

which :func:`rrarm.simulate_planar` integrates beside the motion (the run's ``dissipated``), so the residual is
bounded by the integrator's error alone and is small only if the law, the adaptation, the n-link regressor and the
plant agree. Without frozen parameters that differ from the plant's, V never grows. The balance holds when the
plant's dynamics lie in the regressor's span: the model's lengths and g are the plant's, and so is the Coulomb
smoothing v_c (or the plant has no Coulomb friction).

The verdict (:func:`verify_planar_adaptive`) has these two rows (``energy_balance``, ``lyapunov_non_increasing``,
the two-link adaptive law's names), the common rows on the tip's error against the tip path the joint path was
made for, the plant's energy balance and the joint limits.
"""

from __future__ import annotations

import numpy as np

from ..control.planar_adaptive import PlanarAdaptiveController
from ..model.planar_regressor import planar_base_parameters
from .adaptive import EnergyBalance
from .planar_joint import joint_path_tip_error
from .planar_verdict import joint_limits_row, plant_energy_row, verify_planar_run
from .verdict import Check, VerificationSettings, Verdict, not_evaluated

__all__ = ["planar_energy_balance", "outside_regressor", "verify_planar_adaptive", "PLANAR_BALANCE_TOLERANCE"]

#: How far V(t) - V(0) + dissipated(t) may stray, relative to V(0): RK4's error at 1 ms on the shipped runs is
#: 1e-8 to 1e-7 of V(0) (it grows as step^4, and with K_D / B: sigma's time constant must span RK4 steps).
PLANAR_BALANCE_TOLERANCE = 1e-6

_BALANCE = "max |V(t) - V(0) + integral of sigma' K_D sigma + friction + frozen parameters' work| / V(0)"
_RISE = "largest rise of V between samples, / V(0)"


def outside_regressor(run) -> str:
    """Why the plant's dynamics lie outside the law's regressor, or "" when they lie in it.

    Parameters
    ----------
    run : rrarm.PlanarRun
        A run of a :class:`rrarm.PlanarAdaptiveController`.
    """
    plant, model = run.arm, run.controller.arm_hat
    if [link.length for link in plant.links] != [link.length for link in model.links]:
        return "the model's link lengths differ from the plant's, so the plant is outside the regressor"
    if plant.g != model.g:
        return "the model's g differs from the plant's, so the plant is outside the regressor"
    coulomb = any(link.fc != 0.0 for link in plant.links)
    if coulomb and plant.coulomb_velocity != model.coulomb_velocity:
        return "the plant's Coulomb smoothing v_c differs from the model's, so its friction is outside the regressor"
    return ""


def planar_energy_balance(run) -> EnergyBalance:
    """V along an n-link adaptive run, the energy dissipated, and how well they balance.

    Parameters
    ----------
    run : rrarm.PlanarRun
        A run of a :class:`rrarm.PlanarAdaptiveController` (its ``controller_state`` holds pi_hat, ``dissipated``
        the integral of the law's ``theory_integrand``).

    Returns
    -------
    rrarm.analysis.adaptive.EnergyBalance
        ``saturated`` is False (no n-link run saturates).
    """
    law, plant = run.controller, run.arm
    _, _, sigma = law.sliding(run.t, run.q, run.qd)
    kinetic = 0.5 * np.einsum("ki,kij,kj->k", sigma, plant.mass_matrix(run.q), sigma)
    gain = np.asarray(law.adaptation_gain)
    error = run.controller_state - planar_base_parameters(plant)
    # A frozen parameter (gain 0) is not in V: its error is constant and acts through the dissipation instead.
    adaptation = 0.5 * np.sum(np.where(gain > 0, error**2 / np.where(gain > 0, gain, 1.0), 0.0), axis=1)
    lyapunov = kinetic + adaptation
    scale = max(float(lyapunov[0]), 1e-300)
    return EnergyBalance(
        t=run.t,
        lyapunov_j=lyapunov,
        dissipated_j=run.dissipated,
        relative_residual=float(np.max(np.abs(lyapunov - lyapunov[0] + run.dissipated))) / scale,
        max_relative_increase=float(max(0.0, np.max(np.diff(lyapunov), initial=0.0))) / scale,
        saturated=False,
        frozen_mismatch=bool(np.any(law.frozen_error(plant) != 0.0)),
    )


def _theory_rows(run) -> list[Check]:
    """``energy_balance`` and ``lyapunov_non_increasing``, or why they cannot apply."""
    reason = outside_regressor(run)
    if not reason and run.dissipated is None:
        reason = "the run carries no integral of the dissipation (simulate it with rrarm.simulate_planar)"
    if reason:
        return [
            not_evaluated("energy_balance", _BALANCE, reason),
            not_evaluated("lyapunov_non_increasing", _RISE, reason),
        ]
    balance = planar_energy_balance(run)
    if balance.lyapunov_j[0] == 0.0:
        why = "V(0) = 0: the model is exact and the arm starts on the path at its rate, so there is nothing to balance"
        return [not_evaluated("energy_balance", _BALANCE, why), not_evaluated("lyapunov_non_increasing", _RISE, why)]
    tol = PLANAR_BALANCE_TOLERANCE
    rows = [Check("energy_balance", _BALANCE, balance.relative_residual, tol, "", balance.relative_residual <= tol)]
    if balance.frozen_mismatch:
        why = "a frozen parameter (adaptation gain 0) differs from the plant's: its work can raise V, and the energy "
        rows.append(not_evaluated("lyapunov_non_increasing", _RISE, why + "balance accounts for it"))
    else:
        rise = balance.max_relative_increase
        rows.append(Check("lyapunov_non_increasing", _RISE, rise, tol, "", rise <= tol))
    return rows


def verify_planar_adaptive(run, settings: VerificationSettings = VerificationSettings()) -> Verdict:
    """The verdict of a run of a :class:`rrarm.PlanarAdaptiveController`.

    Parameters
    ----------
    run : rrarm.PlanarRun
    settings : VerificationSettings
        Thresholds of the common rows on the tip's error.

    Returns
    -------
    Verdict

    Raises
    ------
    TypeError
        A run of another controller.
    """
    law = run.controller
    if not isinstance(law, PlanarAdaptiveController):
        raise TypeError(f"verify_planar_adaptive judges runs of a PlanarAdaptiveController, got {type(law).__name__}'s")
    return verify_planar_run(
        run,
        *joint_path_tip_error(run),
        design_reason="the adaptive law designs no closed-form error dynamics: V never grows and sigma -> 0",
        extra_checks=[*_theory_rows(run), plant_energy_row(run), joint_limits_row(run)],
        settings=settings,
    )
