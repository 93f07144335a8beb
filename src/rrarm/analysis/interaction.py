"""What the interaction laws' theory says of a run with walls, measured (Siciliano et al., ch. 9).

- Compliance control (PD + gravity compensation, a fixed reference x_d) against elastic walls comes to rest at
  x_inf = (K_P + K)^-1 (K_P x_d + sum_i K_i x_ri), exerting h_inf = sum_i K_i (x_inf - x_ri), with
  K_i = k_i n_i n_i^T the stiffness of each wall in contact and x_ri a point of its surface (for a single wall
  h_inf = K (K_P + K)^-1 K_P (x_d - x_r), the textbook's form). Checked at the end of a run that has come to rest.
- Impedance control imposes M_d x~'' + K_D x~' + K_P x~ = M_d B_A^-1(q) h_e without force measurement and
  = h_e with it. The residual of that equation is evaluated at every sample from the plant's own accelerations
  (its forward dynamics under the applied torque and the walls' force), never from the controller's output, and
  held to 1e-9 of the equation's largest term.
"""

from __future__ import annotations

import numpy as np

from ..model.arm import RRArm
from ..sim.result import SimulationResult
from .verdict import Check

__all__ = ["compliance_steady_state", "compliance_checks", "impedance_residual", "impedance_checks", "force_control_checks",
           "controlled_wall",
           "STEADY_POSITION_TOLERANCE", "STEADY_FORCE_TOLERANCE", "REST_SPEED", "IMPEDANCE_RESIDUAL_TOLERANCE"]

#: |x(T) - x_inf| [m] that passes: the run has come to its steady state to a micrometre.
STEADY_POSITION_TOLERANCE = 1e-6
#: |h(T) - h_inf| / max(1 N, |h_inf|) that passes.
STEADY_FORCE_TOLERANCE = 1e-6
#: Tip speed [m/s] below which a run's end counts as at rest (a steady-state check applies).
REST_SPEED = 1e-6
#: Largest residual of the impedance equation relative to its largest term.
IMPEDANCE_RESIDUAL_TOLERANCE = 1e-9


def compliance_steady_state(kp, x_d, walls) -> tuple[np.ndarray, np.ndarray]:
    """The equilibrium of compliance control on the walls ``walls`` in contact.

    Parameters
    ----------
    kp : array_like, shape (2,)
        Diagonal of K_P [N/m].
    x_d : array_like, shape (2,)
        The fixed reference [m].
    walls : sequence of Wall
        The walls in contact at the equilibrium.

    Returns
    -------
    x_inf : ndarray, shape (2,)
        The tip's rest position [m].
    h_inf : ndarray, shape (2,)
        The force it exerts on the walls [N].
    """
    kp_matrix = np.diag(np.asarray(kp, dtype=float))
    stiffness = sum((w.stiffness_matrix() for w in walls), np.zeros((2, 2)))
    pull = kp_matrix @ np.asarray(x_d, dtype=float) + sum((w.stiffness_matrix() @ np.asarray(w.point) for w in walls),
                                                           np.zeros(2))  # fmt: skip
    x_inf = np.linalg.solve(kp_matrix + stiffness, pull)
    h_inf = sum((w.stiffness_matrix() @ (x_inf - np.asarray(w.point)) for w in walls), np.zeros(2))
    return x_inf, h_inf


def _stopped_early(result: SimulationResult) -> str:
    return "" if result.success else f"the run stopped early ({result.status})"


def _rest_premise(result: SimulationResult, controller, model_reason: str) -> str:
    """Why a closed-form rest does not apply to the run ("" when it does): it stopped early, the model is wrong
    (``model_reason``), the reference moves, or the tip has not come to rest."""
    x_d, xd_d, _ = (np.asarray(v, dtype=float) for v in controller.reference(result.t[-1]))
    moving = np.any(xd_d != 0.0) or np.any(x_d != np.asarray(controller.reference(0.0)[0], dtype=float))
    speed = float(np.hypot(*result.pd[-1]))
    return _stopped_early(result) or model_reason or (
        "the reference moves: the rest is a fixed reference's" if moving else
        f"the tip is still moving at the end (|p'| = {speed:.2g} m/s > {REST_SPEED:g} m/s): lengthen the run"
        if speed > REST_SPEED else "")  # fmt: skip


def compliance_checks(result: SimulationResult, controller, *, exact_model: bool) -> list[Check]:
    """The steady state of compliance control against its closed form: position and force at the run's end.

    Parameters
    ----------
    result : SimulationResult
        A run with an environment (``result.contact``).
    controller : OperationalSpacePDController
        Its ``kp`` and fixed reference.
    exact_model : bool
        Whether the controller's model is the plant (its gravity compensation exact, the premise of x_inf).

    Returns
    -------
    list of Check
        ``steady_position`` and ``steady_force``, or the same rows not evaluated with the reason.
    """
    log = result.contact
    position = ("steady_position", "|x(T) - x_inf|, x_inf = (K_P + K)^-1 (K_P x_d + K x_r) (rest on the walls)", "m",
                STEADY_POSITION_TOLERANCE)  # fmt: skip
    force = ("steady_force", "|h(T) - h_inf| / max(1 N, |h_inf|), h_inf = K (x_inf - x_r)", "", STEADY_FORCE_TOLERANCE)
    x_d = np.asarray(controller.reference(result.t[-1])[0], dtype=float)
    reason = _rest_premise(result, controller, "" if exact_model else (
        "the controller's model is not the plant: its gravity compensation, the premise of x_inf, is not exact"))
    if reason:
        return [Check(name, doc, None, tol, unit, None, reason) for name, doc, unit, tol in (position, force)]
    walls = log.environment.walls
    touching = [w for w, c in zip(walls, log.contact[-1]) if c]
    x_inf, h_inf = compliance_steady_state(controller.kp, x_d, touching)
    position_error = float(np.hypot(*(result.p[-1] - x_inf)))
    force_error = float(np.hypot(*(log.exerted_force[-1] - h_inf)) / max(1.0, float(np.hypot(*h_inf))))
    return [Check(position[0], position[1], position_error, position[3], "m", position_error <= position[3]),
            Check(force[0], force[1], force_error, force[3], "", force_error <= force[3])]


def impedance_residual(result: SimulationResult, plant: RRArm, controller) -> tuple[np.ndarray, np.ndarray]:
    """The residual of the impedance equation at every sample, from the plant's accelerations.

    r = M_d x~'' + K_D x~' + K_P x~ - rhs, with rhs = h_e (force measurement) or M_d J B^-1 J^T h_e (none), and
    x'' = J q'' + J' q', q'' the plant's forward dynamics under the applied torque and the walls' force.

    Parameters
    ----------
    result : SimulationResult
    plant : RRArm
        The simulated arm.
    controller : ImpedanceController

    Returns
    -------
    residual : ndarray, shape (N, 2)
        r [N].
    scale : ndarray, shape (N,)
        The largest of |M_d x~''|, |K_D x~'|, |K_P x~| and |rhs| at each sample [N], the equation's size.
    """
    q, qd, tau = result.q, result.qd, result.tau
    h_e = result.contact.exerted_force if result.contact is not None else np.zeros_like(tau)
    jac = plant.jacobian(q)
    jac_t = np.swapaxes(jac, -1, -2)
    qdd = plant.forward_dynamics(q, qd, tau - np.einsum("nij,nj->ni", jac_t, h_e))
    xdd = np.einsum("nij,nj->ni", jac, qdd) + np.einsum("nij,nj->ni", plant.jacobian_dot(q, qd), qd)
    md, kd, kp = (np.asarray(v) for v in (controller.md, controller.kd, controller.kp))
    terms = [md * (result.pdd_ref - xdd), kd * (result.pd_ref - result.pd), kp * (result.p_ref - result.p)]
    if controller.force_measurement:
        rhs = h_e
    else:  # M_d B_A^-1 h_e, B_A^-1 = J B^-1 J^T
        b_inv_jt_h = np.linalg.solve(plant.mass_matrix(q), np.einsum("nij,nj->ni", jac_t, h_e)[..., None])[..., 0]
        rhs = md * np.einsum("nij,nj->ni", jac, b_inv_jt_h)
    residual = terms[0] + terms[1] + terms[2] - rhs
    scale = np.max([np.hypot(v[:, 0], v[:, 1]) for v in (*terms, rhs)], axis=0)
    return residual, scale


def impedance_checks(result: SimulationResult, plant: RRArm, controller, *, exact_model: bool,
                     saturated: bool) -> list[Check]:  # fmt: skip
    """The impedance equation's residual along the run, relative to its largest term, as a verdict row.

    Parameters
    ----------
    result : SimulationResult
    plant : RRArm
    controller : ImpedanceController
    exact_model : bool
        Whether the controller's model is the plant (the equation's premise).
    saturated : bool
        Whether a torque limit clipped the demand (the law's torque was then not applied).

    Returns
    -------
    list of Check
        ``matches_impedance``.
    """
    equation = "h_e" if controller.force_measurement else "M_d B_A^-1 h_e"
    name, doc = "matches_impedance", f"max |M_d x~'' + K_D x~' + K_P x~ - {equation}| / its largest term"
    reason = _stopped_early(result) or (
        "the controller's model is not the plant (an exact-model check)" if not exact_model else
        "saturation clipped the law's torque" if saturated else "")  # fmt: skip
    if reason:
        return [Check(name, doc, None, IMPEDANCE_RESIDUAL_TOLERANCE, "", None, reason)]
    residual, scale = impedance_residual(result, plant, controller)
    relative = float(np.max(np.hypot(residual[:, 0], residual[:, 1])) / max(float(np.max(scale)), 1e-300))
    return [Check(name, doc, relative, IMPEDANCE_RESIDUAL_TOLERANCE, "", relative <= IMPEDANCE_RESIDUAL_TOLERANCE)]


def controlled_wall(environment, normal):
    """The wall of ``environment`` whose outward normal is ``normal`` (the one a force law presses on), or None."""
    if environment is None:
        return None
    return next((w for w in environment.walls if np.allclose(w.normal, normal, rtol=0.0, atol=1e-12)), None)


def force_control_checks(result: SimulationResult, controller, *, exact_model: bool) -> list[Check]:
    """Direct force control against its closed forms: the force loop's Routh-Hurwitz limit, and the rest.

    Parameters
    ----------
    result : SimulationResult
        A run with walls.
    controller : ForceController
    exact_model : bool
        Whether the controller's model is the plant (the inner loop's decoupling, the rest's premise).

    Returns
    -------
    list of Check
        ``force_loop_stable`` (m_d k_I k / (k_D (1 + k_F k)) < 1), ``steady_force`` (|f(T) - f_inf| / max(1 N,
        f_inf) <= 1e-6, f_inf = f_d with an integral) and ``steady_position`` (|x(T) - x_inf| <= 1 um).
    """
    wall = controlled_wall(result.contact.environment if result.contact is not None else None, controller.normal)
    stable_doc = "m_d k_I k / (k_D (1 + k_F k)): the force loop's Routh-Hurwitz ratio, stable below 1"
    force_doc = "|f(T) - f_inf| / max(1 N, f_inf), f_inf = f_d (PI) or k (n'(x_r - x_d) + k_F f_d) / (1 + k k_F) (P)"
    position_doc = "|x(T) - x_inf|, x_inf: f_inf / k inside the wall, at x_d along it"
    if wall is None:
        why = "no wall has the law's normal"
        return [Check(name, doc, None, tol, unit, None, why) for name, doc, tol, unit in
                (("force_loop_stable", stable_doc, 1.0, ""), ("steady_force", force_doc, STEADY_FORCE_TOLERANCE, ""),
                 ("steady_position", position_doc, STEADY_POSITION_TOLERANCE, "m"))]  # fmt: skip
    ratio = controller.md * controller.ki * wall.stiffness / (controller.kd * (1.0 + controller.kf * wall.stiffness))
    checks = [Check("force_loop_stable", stable_doc, ratio, 1.0, "", ratio < 1.0)]
    reason = _rest_premise(result, controller, "" if exact_model else (
        "the controller's model is not the plant (the inner loop's decoupling, the rest's premise)"))
    if reason:
        return checks + [Check("steady_force", force_doc, None, STEADY_FORCE_TOLERANCE, "", None, reason),
                         Check("steady_position", position_doc, None, STEADY_POSITION_TOLERANCE, "m", None, reason)]
    x_inf, f_inf = controller.steady_state(wall)
    force = controller.pressing_force(result.contact.exerted_force[-1])
    force_error = abs(force - f_inf) / max(1.0, f_inf)
    position_error = float(np.hypot(*(result.p[-1] - x_inf)))
    return checks + [
        Check("steady_force", force_doc, force_error, STEADY_FORCE_TOLERANCE, "", force_error <= STEADY_FORCE_TOLERANCE),
        Check("steady_position", position_doc, position_error, STEADY_POSITION_TOLERANCE, "m",
              position_error <= STEADY_POSITION_TOLERANCE),
    ]  # fmt: skip
