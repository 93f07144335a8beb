"""What the interaction laws' theory says of a run with walls, measured (Siciliano et al., ch. 9).

- Compliance control (PD + gravity compensation, a fixed reference x_d) against elastic walls comes to rest at
  x_inf = (K_P + K)^-1 (K_P x_d + sum_i K_i x_ri), exerting h_inf = sum_i K_i (x_inf - x_ri), with
  K_i = k_i n_i n_i^T the stiffness of each wall in contact and x_ri a point of its surface (for a single wall
  h_inf = K (K_P + K)^-1 K_P (x_d - x_r), the textbook's form). Checked at the end of a run that has come to rest.
- Impedance control imposes M_d x~'' + K_D x~' + K_P x~ = M_d B_A^-1(q) h_e without force measurement and
  = h_e with it. The residual of that equation is evaluated at every sample from the plant's own accelerations
  (its forward dynamics under the applied torque and the walls' force), never from the controller's output, and
  held to 1e-9 of the equation's largest term.
- Admittance control's inner loop makes the tip's error from the compliant frame, e = x_t - x, obey
  e'' + K_D e' + K_P e = 0 (residual from the plant's accelerations, to 1e-9), and it rests on the walls where
  compliance control with K_Pt would.
- Hybrid force/motion control's error equations and release: :mod:`rrarm.analysis.hybrid`.
"""

from __future__ import annotations

import numpy as np

from ..control.interaction import force_loop_routh
from ..model.arm import RRArm
from ..sim.result import SimulationResult
from .interaction_premises import (
    IMPEDANCE_RESIDUAL_TOLERANCE,
    equation_premise,
    plant_task_acceleration,
    stopped_early,
)
from .verdict import Check

__all__ = [
    "compliance_steady_state",
    "compliance_checks",
    "impedance_residual",
    "impedance_checks",
    "force_control_checks",
    "controlled_wall",
    "admittance_inner_residual",
    "admittance_checks",
    "force_error_growth_rate",
    "late_contact_losses",
    "LIMIT_CYCLE_LOSSES",
    "STEADY_POSITION_TOLERANCE",
    "STEADY_FORCE_TOLERANCE",
    "REST_SPEED",
    "IMPEDANCE_RESIDUAL_TOLERANCE",
]

#: |x(T) - x_inf| [m] that passes: the run has come to its steady state to a micrometre.
STEADY_POSITION_TOLERANCE = 1e-6
#: |h(T) - h_inf| / max(1 N, |h_inf|) that passes.
STEADY_FORCE_TOLERANCE = 1e-6
#: Tip speed [m/s] below which a run's end counts as at rest (a steady-state check applies).
REST_SPEED = 1e-6
#: And the walls' force must change by less than this fraction of itself (at least 1 N) per second: on a stiff
#: wall a force still settling moves the tip by nanometres (delta' = f' / k), slower than REST_SPEED.
REST_FORCE_RATE = 1e-6

#: Losses of contact in a run's second half from which a tip that has not come to rest is in a limit cycle
#: (bouncing off the wall for good) rather than still settling.
LIMIT_CYCLE_LOSSES = 3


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
    pull = kp_matrix @ np.asarray(x_d, dtype=float) + sum(
        (w.stiffness_matrix() @ np.asarray(w.point) for w in walls), np.zeros(2)
    )
    x_inf = np.linalg.solve(kp_matrix + stiffness, pull)
    h_inf = sum((w.stiffness_matrix() @ (x_inf - np.asarray(w.point)) for w in walls), np.zeros(2))
    return x_inf, h_inf


def _rest_premise(result: SimulationResult, controller, model_reason: str) -> str:
    """Why a closed-form rest does not apply to the run ("" when it does): it stopped early, the model is wrong
    (``model_reason``), the reference moves, or the tip has not come to rest."""
    x_d, xd_d, _ = (np.asarray(v, dtype=float) for v in controller.reference(result.t[-1]))
    moving = np.any(xd_d != 0.0) or np.any(x_d != np.asarray(controller.reference(0.0)[0], dtype=float))
    speed = float(np.hypot(*result.pd[-1]))
    force_rate = _final_force_rate(result)
    force = float(np.hypot(*result.contact.exerted_force[-1])) if result.contact is not None else 0.0
    bounces = late_contact_losses(result)
    return (
        stopped_early(result)
        or model_reason
        or (
            "the reference moves: the rest is a fixed reference's"
            if moving
            else f"the tip keeps hitting and leaving the wall ({bounces} losses of contact in the run's second half): "
            "a limit cycle, which no longer run would bring to rest"
            if bounces >= LIMIT_CYCLE_LOSSES
            else f"the tip is still moving at the end (|p'| = {speed:.2g} m/s > {REST_SPEED:g} m/s): lengthen the run"
            if speed > REST_SPEED
            else f"the force on the walls still changes at the end ({force_rate:.2g} N/s, more than {REST_FORCE_RATE:g} of "
            f"it per second): lengthen the run"
            if force_rate > REST_FORCE_RATE * max(1.0, force)
            else ""
        )
    )


def late_contact_losses(result: SimulationResult) -> int:
    """How many times the tip left a wall in the run's second half (0 for a run without walls)."""
    if result.contact is None:
        return 0
    half = 0.5 * float(result.t[-1])
    return sum(1 for event in result.contact.events if event.kind == "loss" and event.t > half)


def _final_force_rate(result: SimulationResult) -> float:
    """How fast the walls in contact change their force at the run's end, k |n' p'| summed [N/s]."""
    log = result.contact
    if log is None:
        return 0.0
    return float(
        sum(
            w.stiffness * abs(float(np.asarray(w.normal) @ result.pd[-1]))
            for w, touching in zip(log.environment.walls, log.contact[-1])
            if touching
        )
    )


def compliance_checks(
    result: SimulationResult,
    controller,
    *,
    exact_model: bool,
    model_premise: str = "its gravity compensation, the premise of x_inf, is not exact",
    noisy: bool = False,
) -> list[Check]:
    """The steady state of compliance control against its closed form: position and force at the run's end.

    Parameters
    ----------
    result : SimulationResult
        A run with an environment (``result.contact``).
    controller : OperationalSpacePDController
        Its ``kp`` and fixed reference.
    exact_model : bool
        Whether the controller's model is the plant (its gravity compensation exact, the premise of x_inf).
    model_premise : str
        What a wrong model breaks, for the reason of the rows not evaluated.
    noisy : bool
        Whether the sensors are noisy (the rest is the noise-free law's; a held torque without noise rests there).

    Returns
    -------
    list of Check
        ``steady_position`` and ``steady_force``, or the same rows not evaluated with the reason.
    """
    log = result.contact
    position = (
        "steady_position",
        "|x(T) - x_inf|, x_inf = (K_P + K)^-1 (K_P x_d + K x_r) (rest on the walls)",
        "m",
        STEADY_POSITION_TOLERANCE,
    )
    force = ("steady_force", "|h(T) - h_inf| / max(1 N, |h_inf|), h_inf = K (x_inf - x_r)", "", STEADY_FORCE_TOLERANCE)
    x_d = np.asarray(controller.reference(result.t[-1])[0], dtype=float)
    model_reason = "" if exact_model else f"the controller's model is not the plant: {model_premise}"
    reason = _rest_premise(result, controller, model_reason) or (
        "noisy sensors: the rest is the noise-free law's" if noisy else ""
    )
    if reason:
        return [Check(name, doc, None, tol, unit, None, reason) for name, doc, unit, tol in (position, force)]
    touching = [] if log is None else [w for w, c in zip(log.environment.walls, log.contact[-1]) if c]
    x_inf, h_inf = compliance_steady_state(controller.kp, x_d, touching)
    position_error = float(np.hypot(*(result.p[-1] - x_inf)))
    exerted = np.zeros(2) if log is None else log.exerted_force[-1]
    force_error = float(np.hypot(*(exerted - h_inf)) / max(1.0, float(np.hypot(*h_inf))))
    return [
        Check(position[0], position[1], position_error, position[3], "m", position_error <= position[3]),
        Check(force[0], force[1], force_error, force[3], "", force_error <= force[3]),
    ]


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


def impedance_checks(
    result: SimulationResult, plant: RRArm, controller, *, exact_model: bool, saturated: bool, continuous: bool = True
) -> list[Check]:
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
    continuous : bool
        Whether the law ran at every instant on the true state and force (not sampled-data control, no noise).

    Returns
    -------
    list of Check
        ``matches_impedance``.
    """
    equation = "h_e" if controller.force_measurement else "M_d B_A^-1 h_e"
    name, doc = "matches_impedance", f"max |M_d x~'' + K_D x~' + K_P x~ - {equation}| / its largest term"
    reason = equation_premise(result, exact_model, saturated, continuous)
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
    stable_doc = (
        "m_d k_I k / (k_D k_F k): the force loop's Routh-Hurwitz ratio, stable below 1"
        if controller.inner_loop == "velocity"
        else "m_d k_I k / (k_D (1 + k_F k)): the force loop's Routh-Hurwitz ratio, stable below 1"
    )
    force_doc = (
        "|f(T) - f_inf| / max(1 N, f_inf), f_inf = f_d (PI, or the velocity loop) or "
        "k (n'(x_r - x_d) + k_F f_d) / (1 + k k_F) (P on the position loop)"
    )
    position_doc = "|x(T) - x_inf|, x_inf: f_inf / k inside the wall, at x_d along it"
    if wall is None:
        why = "no wall has the law's normal"
        return [
            Check(name, doc, None, tol, unit, None, why)
            for name, doc, tol, unit in (
                ("force_loop_stable", stable_doc, 1.0, ""),
                ("steady_force", force_doc, STEADY_FORCE_TOLERANCE, ""),
                ("steady_position", position_doc, STEADY_POSITION_TOLERANCE, "m"),
            )
        ]
    stable, unstable = controller_routh(controller, wall.stiffness)
    ratio = unstable / stable if stable > 0.0 else np.inf
    checks = [Check("force_loop_stable", stable_doc, ratio, 1.0, "", ratio < 1.0)]
    reason = _rest_premise(
        result,
        controller,
        ""
        if exact_model
        else ("the controller's model is not the plant (the inner loop's decoupling, the rest's premise)"),
    )
    if reason:
        return checks + [
            Check("steady_force", force_doc, None, STEADY_FORCE_TOLERANCE, "", None, reason),
            Check("steady_position", position_doc, None, STEADY_POSITION_TOLERANCE, "m", None, reason),
        ]
    x_inf, f_inf = controller.steady_state(wall)
    force = controller.pressing_force(result.contact.exerted_force[-1])
    force_error = abs(force - f_inf) / max(1.0, f_inf)
    position_error = float(np.hypot(*(result.p[-1] - x_inf)))
    return checks + [
        Check(
            "steady_force", force_doc, force_error, STEADY_FORCE_TOLERANCE, "", force_error <= STEADY_FORCE_TOLERANCE
        ),
        Check(
            "steady_position",
            position_doc,
            position_error,
            STEADY_POSITION_TOLERANCE,
            "m",
            position_error <= STEADY_POSITION_TOLERANCE,
        ),
    ]


def admittance_inner_residual(result: SimulationResult, plant: RRArm, controller) -> tuple[np.ndarray, np.ndarray]:
    """The inner loop's residual e'' + K_D e' + K_P e, e = x_t - x, at every sample [m/s^2], and its scale.

    x_t and x_t' are the integrated compliant frame (``result.controller_state``), x_t'' the admittance's
    acceleration at the sample (from the frame and the sensed force), x'' the plant's (its forward dynamics under the
    applied torque and the walls' force).

    Parameters
    ----------
    result : SimulationResult
    plant : RRArm
    controller : AdmittanceController

    Returns
    -------
    residual : ndarray, shape (N,)
        |e'' + K_D e' + K_P e| [m/s^2].
    scale : ndarray, shape (N,)
        The largest of |x_t''|, |x''|, |K_D e'| and |K_P e| [m/s^2].
    """
    frame = result.controller_state
    h_e = result.contact.exerted_force if result.contact is not None else np.zeros((result.t.size, 2))
    frame_acceleration = np.array([controller.frame_acceleration(t, z, h) for t, z, h in zip(result.t, frame, h_e)])
    xdd = plant_task_acceleration(result, plant)
    kp, kd = controller.inner_gains
    terms = [frame_acceleration, -xdd, kd * (frame[:, 2:] - result.pd), kp * (frame[:, :2] - result.p)]
    residual = sum(terms)
    return np.hypot(residual[:, 0], residual[:, 1]), np.max([np.hypot(v[:, 0], v[:, 1]) for v in terms], axis=0)


def admittance_checks(
    result: SimulationResult, plant: RRArm, controller, *, exact_model: bool, saturated: bool
) -> list[Check]:
    """Admittance control against its theory: the inner loop's equation along the run, and the rest on the walls.

    Parameters
    ----------
    result : SimulationResult
    plant : RRArm
    controller : AdmittanceController
    exact_model : bool
        Whether the controller's model is the plant (the inner loop's decoupling).
    saturated : bool
        Whether a torque limit clipped the law's torque.

    Returns
    -------
    list of Check
        ``inner_loop_dynamics`` (max residual / largest term <= 1e-9), then compliance control's
        ``steady_position`` and ``steady_force`` with K_Pt.
    """
    name, doc = (
        "inner_loop_dynamics",
        "max |e'' + K_D e' + K_P e| / its largest term, e = x_t - x (tip to compliant frame)",
    )
    reason = equation_premise(result, exact_model, saturated)
    if reason:
        inner = Check(name, doc, None, IMPEDANCE_RESIDUAL_TOLERANCE, "", None, reason)
    else:
        residual, scale = admittance_inner_residual(result, plant, controller)
        relative = float(np.max(residual) / max(float(np.max(scale)), 1e-300))
        inner = Check(name, doc, relative, IMPEDANCE_RESIDUAL_TOLERANCE, "", relative <= IMPEDANCE_RESIDUAL_TOLERANCE)
    rest = compliance_checks(
        result,
        controller,
        exact_model=exact_model,
        model_premise="the inner loop's decoupling, the premise of x_inf, is not exact",
    )
    return [inner, *rest]


def controller_routh(controller, stiffness: float) -> tuple[float, float]:
    """(stable side, unstable side) of a force controller's Routh-Hurwitz condition on a wall of ``stiffness``."""
    return force_loop_routh(
        controller.md, controller.kd, controller.kf, controller.ki, stiffness, controller.inner_loop
    )


def force_error_growth_rate(result: SimulationResult, controller, *, window: float = 0.1) -> float:
    """How fast a force law's error grows (> 0) or decays (< 0) while the tip stays on the wall, measured [1/s].

    Over the run's longest stretch of contact (an unstable loop ends its stretch by bouncing off the wall, where
    e_f = f_d stops growing; a tip may bounce at its first touch; a stable one rests to the end), past its first
    fifth: the least-squares slope of ln max |e_f| over consecutive windows of ``window`` seconds (the envelope of
    an oscillating error), counting the windows whose maximum lies between 1e-9 f_d (the integrator's floor) and
    0.9 f_d (still in contact). The force loop's dominant root predicts it
    (:meth:`rrarm.control.interaction.ForceController.dominant_rate`).

    Parameters
    ----------
    result : SimulationResult
        A run with walls.
    controller : ForceController
        Its ``force`` f_d and ``pressing_force``.
    window : float
        The envelope's window [s]; about a period of the loop's oscillation or more.

    Returns
    -------
    float
        NaN with fewer than three such windows.
    """
    t = result.t
    error = np.abs(controller.force - np.array([controller.pressing_force(h) for h in result.contact.exerted_force]))
    touching = np.concatenate([[False], np.any(result.contact.contact, axis=1), [False]])
    edges = np.flatnonzero(np.diff(touching.astype(int)))
    if edges.size == 0:
        return float("nan")
    starts, stops = edges[::2], edges[1::2]
    longest = int(np.argmax(stops - starts))
    start, stop = int(starts[longest]), int(stops[longest])
    first = t[start] + 0.2 * (t[stop - 1] - t[start])
    bins = np.floor((t[start:stop] - first) / window)
    centres, peaks = [], []
    f_d = max(1.0, controller.force)
    for b in np.unique(bins[bins >= 0]):
        inside = start + np.flatnonzero(bins == b)
        if inside.size < 3:
            continue
        peak = float(np.max(error[inside]))
        if 1e-9 * f_d < peak < 0.9 * controller.force:
            centres.append(float(np.mean(t[inside])))
            peaks.append(peak)
    if len(peaks) < 3:
        return float("nan")
    return float(np.polyfit(centres, np.log(peaks), 1)[0])


# Hybrid control's checks were here before they had a module of their own: they import from there, lazily
# (rrarm.analysis.hybrid imports this module's premises).
_MOVED_TO_HYBRID = (
    "hybrid_residuals",
    "hybrid_checks",
    "predicted_release",
    "hybrid_force_in_closed_form",
    "RELEASE_TIME_TOLERANCE",
)


def __getattr__(name):
    if name in _MOVED_TO_HYBRID:
        from . import hybrid

        return getattr(hybrid, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
