"""What hybrid force/motion control's theory says of a run with walls, measured (Siciliano et al., sec. 9.7).

Hybrid force/motion control makes the wall's elastic force error e_f = f_d - k delta obey
e_f'' + k_Df e_f' + k_Pf e_f = 0 where the reference lies beyond the wall, the tangential error
e_t'' + K_D e_t' + K_P e_t = 0 there and the whole error e'' + K_D e' + K_P e = 0 elsewhere: both residuals
from the plant's accelerations, to 1e-9. Where the reference leaves the wall, the two linear loops give the
instant the contact ends in closed form; the run's located loss is held to it to a microsecond.
"""

from __future__ import annotations

import numpy as np

from ..model.arm import RRArm
from ..sim.result import SimulationResult
from .interaction_premises import IMPEDANCE_RESIDUAL_TOLERANCE, equation_premise, plant_task_acceleration
from .verdict import Check

__all__ = [
    "hybrid_residuals",
    "hybrid_checks",
    "predicted_release",
    "hybrid_force_in_closed_form",
    "RELEASE_TIME_TOLERANCE",
]


#: |t_loss - t_loss predicted| [s] that passes: the contact ends where the two loops' closed forms say.
RELEASE_TIME_TOLERANCE = 1e-6


def hybrid_residuals(result: SimulationResult, plant: RRArm, controller) -> dict:
    """The residuals of hybrid control's two error equations at every sample, from the plant's accelerations.

    Parameters
    ----------
    result : SimulationResult
        A run with the controlled wall.
    plant : RRArm
        The simulated arm.
    controller : HybridController
        Bound to its wall (``controller.wall`` set).

    Returns
    -------
    dict
        ``on_wall`` (N,) bool, the force loop's samples; ``force`` (N,) e_f'' + k_Df e_f' + k_Pf e_f [N/s^2]
        (0 off the wall) and ``force_scale`` (N,) its largest term; ``motion`` (N,) |t'(e'' + K_D e' + K_P e)| on
        the wall, |e'' + K_D e' + K_P e| off it [m/s^2], and ``motion_scale`` (N,) its largest term or the larger
        of |x_d''| and |x''|, whose difference e'' is.
    """
    wall = controller.wall
    on_wall = np.asarray(controller.on_wall(result.t), dtype=bool)
    xdd = plant_task_acceleration(result, plant)
    n, tangent, k = np.asarray(controller.normal), controller.tangent, wall.stiffness
    kp, kd = controller.motion_gains
    kpf, kdf = controller.force_gains
    terms = [result.pdd_ref - xdd, kd * (result.pd_ref - result.pd), kp * (result.p_ref - result.p)]
    motion_sum = sum(terms)
    # The scale: each term, and e'' as the difference of x_d'' and x'' (a tip that tracks exactly has every
    # term at round-off, the residual's size only relative to the accelerations it is the difference of).
    terms += [result.pdd_ref, xdd]
    tangential = [np.abs(v @ tangent) for v in terms]
    whole = [np.hypot(v[:, 0], v[:, 1]) for v in terms]
    motion_terms = [np.where(on_wall, a, b) for a, b in zip(tangential, whole)]
    motion = np.where(on_wall, np.abs(motion_sum @ tangent), np.hypot(motion_sum[:, 0], motion_sum[:, 1]))
    force_error = controller.force - k * ((np.asarray(wall.point) - result.p) @ n)
    force_terms = [k * (xdd @ n), kdf * k * (result.pd @ n), kpf * force_error]
    force = np.where(on_wall, sum(force_terms), 0.0)
    force_scale = np.where(on_wall, np.max(np.abs(force_terms), axis=0), 0.0)
    return {
        "on_wall": on_wall,
        "force": force,
        "force_scale": force_scale,
        "motion": motion,
        "motion_scale": np.max(motion_terms, axis=0),
    }


def _companion(kp: float, kd: float) -> np.ndarray:
    """A of z' = A z for z = (e, e') of e'' + kd e' + kp e = 0."""
    return np.array([[0.0, 1.0], [-kp, -kd]])


def predicted_release(result: SimulationResult, controller, exit_time: float) -> float | None:
    """When the contact ends after the reference leaves the wall at ``exit_time`` [s], in closed form.

    From the last sample of force control before the exit, the force loop's linear equation carries
    (e_f, e_f') to the exit (``scipy.linalg.expm`` of its companion matrix), where the penetration delta and its
    rate start the motion loop's normal error e_n = n'(x_d - x) = s + delta (s = n'(x_d - x_r)); its equation
    carries e_n on, and the contact ends at the first root of min(delta, f_n / k) (the integrator's event
    function), f_n the wall's own law of delta = e_n - s and delta' = e_n' - s'.

    Parameters
    ----------
    result : SimulationResult
    controller : HybridController
        Bound to its wall.
    exit_time : float
        A switch from force to motion control [s].

    Returns
    -------
    float or None
        The predicted loss [s], or None when no sample of force control precedes the exit or no loss
        follows within a second.
    """
    from scipy.linalg import expm
    from scipy.optimize import brentq

    wall, n = controller.wall, np.asarray(controller.normal)
    before = np.flatnonzero((result.t < exit_time) & np.asarray(controller.on_wall(result.t), dtype=bool))
    if before.size == 0:
        return None
    i = before[-1]
    k = wall.stiffness
    force_error = controller.force - k * float(n @ (np.asarray(wall.point) - result.p[i]))
    z = expm(_companion(*controller.force_gains) * (exit_time - result.t[i])) @ np.array(
        [force_error, k * float(n @ result.pd[i])]
    )
    delta, delta_rate = (controller.force - z[0]) / k, -z[1] / k
    gap_rate_at_exit = float(n @ np.asarray(controller.reference(exit_time)[1], dtype=float))
    w0 = np.array([delta, gap_rate_at_exit + delta_rate])  # s(t_e) = 0
    motion = _companion(*controller.motion_gains)
    point = np.asarray(wall.point)

    def event_value(s):
        e_n, e_n_rate = expm(motion * (s - exit_time)) @ w0
        x_d, xd_d, _ = (np.asarray(v, dtype=float) for v in controller.reference(s))
        depth, depth_rate = e_n - float(n @ (x_d - point)), e_n_rate - float(n @ xd_d)
        f_n = float(wall.normal_force_law(point - depth * n, -depth_rate * n))
        return min(depth, f_n / k)

    grid = exit_time + np.linspace(0.0, 1.0, 10_001)[1:]
    values = np.array([event_value(s) for s in grid])
    below = np.flatnonzero(values <= 0.0)
    if below.size == 0:
        return None
    j = below[0]
    low = exit_time if j == 0 else grid[j - 1]
    eps = float(np.finfo(float).eps)
    return float(brentq(event_value, low, grid[j], xtol=4 * eps, rtol=4 * eps))


def hybrid_checks(
    result: SimulationResult, plant: RRArm, controller, *, exact_model: bool, saturated: bool
) -> list[Check]:
    """Hybrid force/motion control against its theory: both error equations along the run, and the release.

    Parameters
    ----------
    result : SimulationResult
    plant : RRArm
    controller : HybridController
        Bound to its wall (the one with its normal).
    exact_model : bool
        Whether the controller's model is the plant (the decoupling, every equation's premise).
    saturated : bool
        Whether a torque limit clipped the law's torque.

    Returns
    -------
    list of Check
        ``force_error_dynamics`` and ``motion_error_dynamics`` (max residual / largest term <= 1e-9),
        ``leaves_with_reference`` (|t_loss - predicted| <= 1 us at each exit of the reference from the wall).
    """
    force_doc = "max |e_f'' + k_Df e_f' + k_Pf e_f| / its largest term, e_f = f_d - k delta (on the wall)"
    motion_doc = "max |t'(e'' + K_D e' + K_P e)| on the wall, |e'' + K_D e' + K_P e| off it, / its largest term"
    release_doc = "max |t_loss - t_loss in closed form| where the reference leaves the wall"
    rows = (
        ("force_error_dynamics", force_doc, IMPEDANCE_RESIDUAL_TOLERANCE, ""),
        ("motion_error_dynamics", motion_doc, IMPEDANCE_RESIDUAL_TOLERANCE, ""),
        ("leaves_with_reference", release_doc, RELEASE_TIME_TOLERANCE, "s"),
    )
    reason = (
        "no wall has the law's normal"
        if controller.wall is None and result.success
        else equation_premise(result, exact_model, saturated)
    )
    if reason:
        return [Check(name, doc, None, tol, unit, None, reason) for name, doc, tol, unit in rows]
    res = hybrid_residuals(result, plant, controller)
    checks = []
    for (name, doc, tol, unit), key in zip(rows[:2], ("force", "motion")):
        if key == "force" and not np.any(res["on_wall"]):
            checks.append(Check(name, doc, None, tol, unit, None, "the reference never lies beyond the wall"))
            continue
        relative = float(np.max(np.abs(res[key])) / max(float(np.max(res[f"{key}_scale"])), 1e-300))
        checks.append(Check(name, doc, relative, tol, unit, relative <= tol))
    checks.append(_release_check(result, controller, rows[2]))
    return checks


def _release_check(result: SimulationResult, controller, row) -> Check:
    """The release row: each exit of the reference from the wall against the run's next loss of contact."""
    name, doc, tol, unit = row
    wall_index = result.contact.environment.walls.index(controller.wall)
    exits = [start for start, _, law in controller.segments(result.t[-1])[1:] if law.phase == "motion"]
    losses = [e.t for e in result.contact.events if e.wall == wall_index and e.kind == "loss"]
    misses = []
    for exit_time in exits:
        predicted = predicted_release(result, controller, exit_time)
        measured = next((t for t in losses if t >= exit_time), None)
        if predicted is None or measured is None:
            return Check(
                name,
                doc,
                None,
                tol,
                unit,
                None,
                f"the reference leaves the wall at t = {exit_time:.4g} s but the run "
                f"{'has no loss of contact after it' if measured is None else 'has no release in closed form'}",
            )
        misses.append(abs(measured - predicted))
    if not misses:
        return Check(name, doc, None, tol, unit, None, "the reference does not leave the wall during the run")
    worst = max(misses)
    return Check(name, doc, worst, tol, unit, worst <= tol)


def hybrid_force_in_closed_form(result: SimulationResult, controller) -> np.ndarray:
    """The tip's force on the controlled wall as hybrid control's two loops say, at every sample [N], shape (N, 2).

    Over each of the law's segments, from the segment's first sample, the normal axis follows its linear
    equation in closed form: the force error e_f on the wall, the normal error e_n = n'(x_d - x) off it. That gives
    the penetration delta and its rate; the wall's law gives the normal force of them and its friction at the
    measured slip. A segment without a sample is skipped (NaN).

    Parameters
    ----------
    result : SimulationResult
    controller : HybridController
        Bound to its wall.

    Returns
    -------
    ndarray, shape (N, 2)
        -(f_n n + f_t t): the force the tip exerts, as the measured h_e is.
    """
    from scipy.linalg import expm

    wall, n, k = controller.wall, np.asarray(controller.normal), controller.wall.stiffness
    point = np.asarray(wall.point)
    depth = np.full(result.t.size, np.nan)
    depth_rate = np.full(result.t.size, np.nan)
    gap = (result.p_ref - point) @ n
    gap_rate = result.pd_ref @ n
    for start, end, law in controller.segments(result.t[-1]):
        inside = np.flatnonzero((result.t >= start) & ((result.t < end) | (end == result.t[-1])))
        if inside.size == 0:
            continue
        first = inside[0]
        if law.phase == "force":
            gains = controller.force_gains
            z0 = np.array(
                [controller.force - k * float(n @ (point - result.p[first])), k * float(n @ result.pd[first])]
            )
        else:
            gains = controller.motion_gains
            z0 = np.array(
                [
                    float(n @ (result.p_ref[first] - result.p[first])),
                    float(n @ (result.pd_ref[first] - result.pd[first])),
                ]
            )
        a = _companion(*gains)
        z = np.array([expm(a * (t - result.t[first])) @ z0 for t in result.t[inside]])
        if law.phase == "force":
            depth[inside], depth_rate[inside] = (controller.force - z[:, 0]) / k, -z[:, 1] / k
        else:
            depth[inside], depth_rate[inside] = z[:, 0] - gap[inside], z[:, 1] - gap_rate[inside]
    tangent = controller.tangent
    p = point - depth[:, None] * n + ((result.p - point) @ tangent)[:, None] * tangent
    pd = -depth_rate[:, None] * n + (result.pd @ tangent)[:, None] * tangent
    in_contact = (depth > 0.0) & (wall.normal_force_law(p, pd) > 0.0)
    return -wall.force_on_tip(p, pd, in_contact)
