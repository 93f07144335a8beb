"""The forced error equation of feedback linearization with a wrong model, as a companion ODE of the loop.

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
at the simulated state, with its own y (never the controller's output), and
is integrated from e(0), e'(0) with the loop to the integrator's tolerance:
it is what the linearizing laws' :meth:`~rrarm.control.law.Law.theory_integrand`
gives :func:`rrarm.simulate` on a mismatched model. The verdict's check of it
is :func:`rrarm.analysis.forced_error.forced_error_check`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.arm import RRArm
from ..model.linalg2 import matvec_2x2, solve_2x2
from .angles import wrap_angle
from .singularity import damped_inverse_apply, smallest_singular_value

__all__ = ["ForcedErrorCompanion"]


@dataclass(frozen=True, eq=False)
class ForcedErrorCompanion:
    """The forced error equation as a companion ODE w = (e_pred, e_pred') of :func:`rrarm.simulate`.

    Parameters
    ----------
    plant : RRArm
        The simulated arm (B, n).
    controller : OperationalSpaceController or JointComputedTorqueController
        Gives K_P, K_D, the model (B_hat, n_hat), the reference, the policy or the IK branch; its torque is
        never called.
    space : {"task", "joint"}
        Which error the equation is written for.
    e0, ed0 : ndarray, shape (2,)
        e(0) [m or rad] and e'(0) [m/s or rad/s] of the run.
    torque_limit : ndarray, shape (2,), or None
        The loop's saturation [N m].
    """

    plant: RRArm
    controller: object
    space: str
    e0: np.ndarray
    ed0: np.ndarray
    torque_limit: np.ndarray | None = None

    @property
    def initial(self) -> np.ndarray:
        """w(0) = (e(0), e'(0)), shape (4,)."""
        return np.concatenate([np.asarray(self.e0, dtype=float), np.asarray(self.ed0, dtype=float)])

    def forcing(self, t, q, qd) -> np.ndarray:
        """The right-hand side of the forced equation at one state, shape (2,) [m/s^2 or rad/s^2]."""
        c, plant, model = self.controller, self.plant, self.controller.arm_hat
        kp, kd = np.asarray(c.kp), np.asarray(c.kd)
        if self.space == "task":
            p_ref, pd_ref, pdd_ref = c.reference(t)
            jac = model.jacobian(q)
            a = (
                pdd_ref
                + kd * (pd_ref - matvec_2x2(jac, qd))
                + kp * (p_ref - model.tip_position(q))
                - matvec_2x2(model.jacobian_dot(q, qd), qd)
            )
            policy = c.policy
            y = (
                solve_2x2(jac, a)
                if policy.stops
                else damped_inverse_apply(jac, a, policy.damping_squared(smallest_singular_value(jac)))
            )
            residual = a - matvec_2x2(jac, y)
        else:
            q_ref, qd_ref, qdd_ref = c.joint_reference(t)
            y = qdd_ref + kd * (qd_ref - qd) + kp * wrap_angle(q_ref - q)
            residual = np.zeros(2)
        demand = model.inverse_dynamics(q, qd, y)
        saturation = (
            demand - np.clip(demand, -self.torque_limit, self.torque_limit) if self.torque_limit is not None else 0.0
        )
        mismatch = (
            matvec_2x2(plant.mass_matrix(q) - model.mass_matrix(q), y)
            + plant.bias_torque(q, qd)
            + plant.friction_torque(qd)
            - model.bias_torque(q, qd)
            - model.friction_torque(qd)
            + saturation
        )
        joint = solve_2x2(plant.mass_matrix(q), mismatch)
        return residual + (matvec_2x2(plant.jacobian(q), joint) if self.space == "task" else joint)

    def __call__(self, t, y, tau, tau_demand, w):
        """w' = (e_pred', -K_D e_pred' - K_P e_pred + forcing) at loop state y = (q, q')."""
        c = self.controller
        e, ed = w[:2], w[2:4]
        edd = -np.asarray(c.kd) * ed - np.asarray(c.kp) * e + self.forcing(t, y[:2], y[2:4])
        return np.concatenate([ed, edd])
