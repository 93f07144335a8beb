"""Feedback linearization with a wrong model: the verdict's check of the forced error equation on a run.

The equation and its companion ODE, :class:`~rrarm.control.forced_error.ForcedErrorCompanion`, are the law's
(:mod:`rrarm.control.forced_error`): a linearizing law on a mismatched model hands it to :func:`rrarm.simulate`
as its ``theory_integrand``, which integrates e_pred from e(0), e'(0) with the loop to the integrator's
tolerance. The run then meets the equation when max_t |e_sim - e_pred| is within the verdict's ``accuracy``
(:func:`forced_error_check`): a check that holds for any mismatch, and fails when the law, the plant or the
integration depart from the theory. Whether the controller is good enough is then the tracking specification's
call.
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
    return Check(
        FORCED_ERROR_CHECK,
        f"largest |e_sim - e_pred| of the {space}-space error against e'' + K_D e' + K_P e = {rhs}, "
        "integrated with the run (the model is not the plant)",
        deviation,
        accuracy,
        unit,
        deviation <= accuracy,
    )
