"""Feedback linearization with a wrong model: the forced error equation, integrated beside the run and checked.

With a perfect model the operational-space law gives e'' + K_D e' + K_P e = 0.
With a model (B_hat, n_hat) other than the plant (B, n), where n = C q' + N + F
collects the Coriolis, gravity and friction terms, the plant's acceleration is
q'' = B^-1 (B_hat y + n_hat - n) for the commanded joint acceleration y, and so

    e'' + K_D e' + K_P e = J B^-1 [ (B - B_hat) y + (n - n_hat) ]                 (task space)
    e_q'' + K_D e_q' + K_P e_q = B^-1 [ (B - B_hat) y + (n - n_hat) ]             (joint computed torque)

plus, where the torque saturates, J B^-1 (u_d - sat(u_d)) of the demand u_d the
law computes, and, under a damped singularity policy, the residual a - J y of
the damped inverse (a the desired tip acceleration of eq. 8.116).

:class:`ForcedErrorCompanion` evaluates the right-hand side from the theory,
at the simulated state, with its own y (never the controller's output) and
integrates e_pred from e(0), e'(0) with the loop to the integrator's tolerance
(:func:`rrarm.simulate`'s ``integrand``). The run then meets the equation
when max_t |e_sim - e_pred| is within the verdict's ``accuracy``: a check that
holds for any mismatch, and fails when the law, the plant or the integration
depart from the theory. Whether the controller is good enough is then the
tracking specification's call.
"""

from __future__ import annotations

import numpy as np

from ..control.forced_error import ForcedErrorCompanion
from ..sim.result import SimulationResult
from .verdict import Check

__all__ = ["ForcedErrorCompanion", "forced_error_check", "FORCED_ERROR_CHECK"]

#: The verdict row's name.
FORCED_ERROR_CHECK = "matches_forced_error_dynamics"


def forced_error_check(result: SimulationResult, errors, accuracy: float, space: str) -> Check:
    """The verdict row: max_t |e_sim - e_pred| of the run's forced error equation against ``accuracy``.

    Parameters
    ----------
    result : SimulationResult
        A run made with a :class:`ForcedErrorCompanion` as its integrand (``result.integrals`` holds w).
    errors : tuple of ndarray, shape (N, 2)
        (e, e') of the run in the companion's space.
    accuracy : float
        [m] (task) or [rad] (joint).
    space : {"task", "joint"}

    Returns
    -------
    Check
    """
    e_pred = result.integrals[:, :2]
    deviation = float(np.max(np.linalg.norm(np.asarray(errors[0]) - e_pred, axis=-1)))
    unit = "m" if space == "task" else "rad"
    rhs = "J B^-1 [(B - B_hat) y + (n - n_hat)]" if space == "task" else "B^-1 [(B - B_hat) y + (n - n_hat)]"
    return Check(FORCED_ERROR_CHECK,
                 f"largest |e_sim - e_pred| of the {space}-space error against e'' + K_D e' + K_P e = {rhs}, "
                 "integrated with the run (the model is not the plant)", deviation, accuracy, unit,
                 deviation <= accuracy)  # fmt: skip
