"""The sliding-mode law's own theory, checked on a run: the reaching condition and the boundary layer's bound.

For :class:`rrarm.control.sliding_mode.SlidingModeController`, with s = e' + Lambda e
on the plant's true task error and s' = e'' + Lambda e' from the plant's
acceleration at each sample (q'' = B^-1 (tau - n), p'' = J q'' + J' q'):

- ``reaching_condition``: at every sample outside the layer (|s_i| > phi_i),
  d|s_i|/dt = sign(s_i) s_i' <= -eta_i, i.e. s_i s_i' <= -eta_i |s_i|. It holds
  wherever the model error at the tip stays within the law's rho.
- ``boundary_layer_bound``: once axis i is inside the layer at a sample t_in it
  stays there (|s_i| <= phi_i), and e_i' + Lambda_i e_i = s_i bounds the error:
  |e_i(t)| <= |e_i(t_in)| exp(-Lambda_i (t - t_in)) + phi_i / Lambda_i (1 - exp(-Lambda_i (t - t_in))).
  The row measures the largest excess of |e_i| over that bound, held to the
  verdict's ``accuracy``; an axis that left the layer again shows in the
  reaching condition, which it then breaks.
"""

from __future__ import annotations

import numpy as np

from ..model.arm import RRArm
from ..model.linalg2 import matvec_2x2
from ..sim.result import SimulationResult
from .verdict import Check, not_evaluated

__all__ = ["sliding_mode_checks", "sliding_surface", "sliding_rows"]

_REACHING = "largest d|s_i|/dt + eta_i outside the boundary layer (reaching condition s s' <= -eta |s|)"
_LAYER = (
    "largest excess of |e_i| over the bound the layer implies, |e_i(t_in)| exp(-Lambda (t - t_in)) + "
    "phi / Lambda (1 - exp(-Lambda (t - t_in))), once inside it"
)


def sliding_surface(result: SimulationResult, plant: RRArm, sliding_gain):
    """s and s' along a run, each shape (N, 2) [m/s], [m/s^2], from the plant's accelerations."""
    lam = np.asarray(sliding_gain, dtype=float)
    qdd = plant.forward_dynamics(result.q, result.qd, result.tau)
    pdd = matvec_2x2(plant.jacobian(result.q), qdd) + matvec_2x2(plant.jacobian_dot(result.q, result.qd), result.qd)
    edd = result.pdd_ref - pdd
    return result.ed + lam * result.e, edd + lam * result.ed


def sliding_mode_checks(
    result: SimulationResult, plant: RRArm, controller, accuracy: float, *, continuous: bool
) -> list[Check]:
    """The sliding-mode law's verdict rows on a run.

    Parameters
    ----------
    result : SimulationResult
    plant : RRArm
    controller : SlidingModeController
    accuracy : float
        [m]: how far |e_i| may exceed the layer's bound (the integrator's and the samples' rounding).
    continuous : bool
        False under sampled-data control or noisy measurements, where the continuous-time law's statements
        do not hold sample by sample: both rows then read "not evaluated".

    Returns
    -------
    list of Check
    """
    reaching, layer = _REACHING, _LAYER
    if not continuous:
        reason = "sampled-data control or noisy measurements: the reaching condition is a continuous-time law's"
        return [
            not_evaluated("reaching_condition", reaching, reason, "m/s^2"),
            not_evaluated("boundary_layer_bound", layer, reason, "m"),
        ]
    lam = np.asarray(controller.sliding_gain)
    s, sd = sliding_surface(result, plant, lam)
    return sliding_rows(result.t, result.e, s, sd, controller, accuracy)


def sliding_rows(t, e, s, sd, controller, accuracy: float) -> list[Check]:
    """The rows ``reaching_condition`` and ``boundary_layer_bound`` from a run's samples, for any arm.

    Parameters
    ----------
    t : ndarray, shape (N,)
        [s].
    e : ndarray, shape (N, 2)
        The plant's task error [m].
    s, sd : ndarray, shape (N, 2)
        s = e' + Lambda e [m/s] and s' [m/s^2] from the plant's accelerations.
    controller : object
        With ``sliding_gain``, ``reaching_rate`` and ``boundary_layer`` (a sliding-mode law, two or n links).
    accuracy : float
        [m]: how far |e_i| may exceed the layer's bound.

    Returns
    -------
    list of Check
    """
    reaching, layer = _REACHING, _LAYER
    lam, eta = np.asarray(controller.sliding_gain), np.asarray(controller.reaching_rate)
    phi = np.asarray(controller.boundary_layer)
    outside = np.abs(s) > phi
    checks = []
    if np.any(outside):
        margin = np.where(outside, np.sign(s) * sd + eta, -np.inf)
        worst = float(np.max(margin))
        checks.append(Check("reaching_condition", reaching, worst, 0.0, "m/s^2", worst <= 0.0))
    else:
        checks.append(not_evaluated("reaching_condition", reaching, "the run never left the boundary layer", "m/s^2"))
    excess = -np.inf
    entered = False
    for i in range(2):
        inside = np.flatnonzero(~outside[:, i])
        if inside.size == 0:
            continue
        entered = True
        k = inside[0]
        if k + 1 >= t.size:
            continue
        # From the sample after the entry: at the entry itself the bound is |e| by construction.
        decay = np.exp(-lam[i] * (t[k + 1 :] - t[k]))
        bound = np.abs(e[k, i]) * decay + phi[i] / lam[i] * (1.0 - decay)
        excess = max(excess, float(np.max(np.abs(e[k + 1 :, i]) - bound)))
    if entered:
        checks.append(Check("boundary_layer_bound", layer, excess, accuracy, "m", excess <= accuracy))
    else:
        checks.append(not_evaluated("boundary_layer_bound", layer, "the run never reached the boundary layer", "m"))
    return checks
