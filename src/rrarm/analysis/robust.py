"""Joint-space robust control's own theory, checked on a run: its robustness condition and Lyapunov envelope.

For :class:`rrarm.control.robust.JointRobustController`, with the joint error xi = (q~, q~') of the run and
q~'' from the plant's acceleration at each sample (q'' = B^-1 (tau - n), never the law's own output):

- ``robustness_condition``: the model error as a joint acceleration, eta = q~'' + K_D q~' + K_P q~ + w (what
  the closed loop xi' = H xi + D (eta - w) leaves of it), within the law's rho at every sample: the premise of
  the redesign. The row measures the largest |eta| - rho [rad/s^2].
- ``lyapunov_envelope``: V = xi^T Q xi below V(0) exp(-mu t) + rho epsilon / (2 mu) (1 - exp(-mu t)) at every
  sample, what V' <= -xi^T P xi + rho epsilon / 2 <= -mu V + rho epsilon / 2 implies (the comparison lemma):
  the error decays at rate mu down to the ultimate bound. The row measures the largest excess of V over the
  envelope relative to the larger of V(0) and the bound, held to :data:`ENVELOPE_TOLERANCE`.

Both are continuous-time statements: under sampled-data control or noisy measurements they read
"not evaluated", as they do on a run that stopped early.
"""

from __future__ import annotations

import numpy as np

from ..control.robust import lyapunov_matrices
from ..model.arm import RRArm
from ..sim.result import SimulationResult
from .interaction_premises import stopped_early
from .verdict import Check, not_evaluated

__all__ = ["robust_checks", "robust_error_dynamics", "lyapunov_function", "ENVELOPE_TOLERANCE"]

#: How far V may exceed its envelope, relative to max(V(0), rho epsilon / (2 mu)): the integrator's tolerance
#: on the state, squared into V, with room for the samples' rounding.
ENVELOPE_TOLERANCE = 1e-6


def robust_error_dynamics(result: SimulationResult, plant: RRArm, controller) -> tuple[np.ndarray, ...]:
    """The run's joint error, its derivative, eta and z, from the plant's accelerations.

    Parameters
    ----------
    result : SimulationResult
    plant : RRArm
        The arm that was simulated.
    controller : JointRobustController

    Returns
    -------
    error, error_rate : ndarray, shape (N, 2)
        q~ [rad], q~' [rad/s].
    eta : ndarray, shape (N, 2)
        The model error as a joint acceleration [rad/s^2].
    z : ndarray, shape (N, 2)
        D^T Q xi [rad].
    """
    error, error_rate, qdd_d = controller.joint_errors(result.t, result.q, result.qd)
    qdd = plant.forward_dynamics(result.q, result.qd, result.tau)
    w, z = controller.robust_term(error, error_rate)
    eta = (qdd_d - qdd) + np.asarray(controller.kd) * error_rate + np.asarray(controller.kp) * error + w
    return error, error_rate, eta, z


def lyapunov_function(controller, error, error_rate) -> np.ndarray:
    """V = xi^T Q xi [rad^2/s], shape (N,), summed over the two axes."""
    _, q = lyapunov_matrices(controller.kp, controller.kd)
    xi = np.stack([np.asarray(error), np.asarray(error_rate)], axis=-1)  # (N, axis, 2)
    return np.einsum("nai,aij,naj->n", xi, q, xi)


def robust_checks(result: SimulationResult, plant: RRArm, controller, *, continuous: bool) -> list[Check]:
    """The robust law's verdict rows on a run.

    Parameters
    ----------
    result : SimulationResult
    plant : RRArm
    controller : JointRobustController
    continuous : bool
        False under sampled-data control or noisy measurements, where the continuous-time statements do not
        hold sample by sample: both rows then read "not evaluated".

    Returns
    -------
    list of Check
    """
    condition = "largest |eta| - rho, eta = q~'' + K_D q~' + K_P q~ + w the model error as a joint acceleration"
    envelope = (
        "largest excess of V = xi^T Q xi over V(0) exp(-mu t) + rho epsilon / (2 mu) (1 - exp(-mu t)), "
        "relative to the larger of V(0) and that bound"
    )
    # A stopped run's samples may hold non-finite values: its rows are not evaluated (as the verdict says of them).
    reason = stopped_early(result) or (
        ""
        if continuous
        else "sampled-data control or noisy measurements: the redesign's statements are a continuous-time law's"
    )
    if reason:
        return [
            not_evaluated("robustness_condition", condition, reason, "rad/s^2"),
            not_evaluated("lyapunov_envelope", envelope, reason, ""),
        ]
    error, error_rate, eta, _ = robust_error_dynamics(result, plant, controller)
    margin = float(np.max(np.linalg.norm(eta, axis=-1)) - controller.robust_gain)
    v = lyapunov_function(controller, error, error_rate)
    mu, bound = controller.decay_rate, controller.ultimate_bound
    decay = np.exp(-mu * (result.t - result.t[0]))
    # After the first sample, where V meets its envelope by construction: a negative excess is the slack left.
    gap = (v - (v[0] * decay + bound * (1.0 - decay)))[1:] if v.size > 1 else np.zeros(1)
    excess = float(np.max(gap) / max(v[0], bound))
    return [
        Check("robustness_condition", condition, margin, 0.0, "rad/s^2", margin <= 0.0),
        Check("lyapunov_envelope", envelope, excess, ENVELOPE_TOLERANCE, "", excess <= ENVELOPE_TOLERANCE),
    ]
