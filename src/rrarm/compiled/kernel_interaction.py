"""The interaction laws of chapter 9 on scalars, for the compiled loop with walls (:mod:`rrarm.compiled.contact_loop`).

Each is a law of :mod:`rrarm.compiled.kernel_laws`'s form,
``law(y, tr, ref, c, model, sensed) -> (tau1, tau2)``, reading the force sensor's h_e (the force the tip
exerts on the walls, ``sensed[0:2]``) where the NumPy law reads its sensor, and hybrid control its phase
(``sensed[2]``). They are the laws of :mod:`rrarm.control.interaction`, :mod:`rrarm.control.force_control`
and :mod:`rrarm.control.hybrid` written out, formula for formula. Compliance control is the Jacobian-transpose
PD of :func:`rrarm.compiled.kernel_laws.operational_pd`. Not imported by ``import rrarm``.
"""

from __future__ import annotations

from ..sim.jit import njit
from .kernel_arm import inverse_dynamics, jacobian, jacobian_dot_times, solve, tip
from .kernel_laws import _task_errors

__all__ = ["impedance", "admittance", "force_control", "hybrid"]


@njit(forceinline=True, error_model="numpy")
def _with_force(model, tr, y, j11, j12, j21, j22, a1, a2, hx, hy):
    """tau = B y + C q' + N + J^T h_e with y = J^-1 (a - J' q'): the inner loop every sensing law shares."""
    d1, d2 = jacobian_dot_times(model, tr, y[2], y[3], y[2], y[3])
    v1, v2 = solve(j11, j12, j21, j22, a1 - d1, a2 - d2)
    tau1, tau2 = inverse_dynamics(model, tr, y[2], y[3], v1, v2)
    return tau1 + (j11 * hx + j21 * hy), tau2 + (j12 * hx + j22 * hy)


@njit(forceinline=True, error_model="numpy")
def _stateless(torque):
    """A law's (tau1, tau2, rate) from its torque, for a law with no state."""
    return torque[0], torque[1], ()


@njit(forceinline=True, error_model="numpy")
def _tip_motion(model, tr, y, j11, j12, j21, j22):
    """The tip's position and velocity by the model, p [m] and J q' [m/s] (x, y each)."""
    px, py = tip(model, tr)
    return px, py, j11 * y[2] + j12 * y[3], j21 * y[2] + j22 * y[3]


@njit(forceinline=True, error_model="numpy")
def impedance(y, tr, ref, c, model, sensed):
    """Impedance control (:class:`rrarm.control.interaction.ImpedanceController`).

    ``c``: md1, md2 [kg], kd1, kd2 [N s/m], kp1, kp2 [N/m], force measurement (1 or 0).
    """
    ex, ey, edx, edy, j11, j12, j21, j22 = _task_errors(y, ref, model, tr)
    hx, hy = (sensed[0], sensed[1]) if c[6] > 0.5 else (0.0, 0.0)
    a1 = ref[4] + (c[2] * edx + c[4] * ex - hx) / c[0]
    a2 = ref[5] + (c[3] * edy + c[5] * ey - hy) / c[1]
    return _stateless(_with_force(model, tr, y, j11, j12, j21, j22, a1, a2, hx, hy))


@njit(forceinline=True, error_model="numpy")
def admittance(y, tr, ref, c, model, sensed):
    """Admittance control (:class:`rrarm.control.interaction.AdmittanceController`); its state is the compliant
    frame (x_t, y_t, x_t', y_t'), its rate (x_t', x_t'').

    ``c``: mt1, mt2 [kg], kdt1, kdt2 [N s/m], kpt1, kpt2 [N/m], the inner loop's K_P [1/s^2] and K_D [1/s].
    """
    j11, j12, j21, j22 = jacobian(model, tr)
    hx, hy = sensed[0], sensed[1]
    f1 = ref[4] - (hx - c[2] * (ref[2] - y[6]) - c[4] * (ref[0] - y[4])) / c[0]
    f2 = ref[5] - (hy - c[3] * (ref[3] - y[7]) - c[5] * (ref[1] - y[5])) / c[1]
    px, py, vx, vy = _tip_motion(model, tr, y, j11, j12, j21, j22)
    a1 = f1 + c[7] * (y[6] - vx) + c[6] * (y[4] - px)
    a2 = f2 + c[7] * (y[7] - vy) + c[6] * (y[5] - py)
    tau1, tau2 = _with_force(model, tr, y, j11, j12, j21, j22, a1, a2, hx, hy)
    return tau1, tau2, (y[6], y[7], f1, f2)


@njit(forceinline=True, error_model="numpy")
def force_control(y, tr, ref, c, model, sensed):
    """Direct force control (:class:`rrarm.control.force_control.ForceController`); its state is the integral of the
    force error [N s], its rate the error e_f [N].

    ``c``: f_d [N], md [kg], kd [N s/m], kp [N/m], kf [m/N], ki [m/(N s)], the normal nx, ny, and 1 for the inner
    velocity loop (0: position).
    """
    j11, j12, j21, j22 = jacobian(model, tr)
    hx, hy = sensed[0], sensed[1]
    px, py, vx, vy = _tip_motion(model, tr, y, j11, j12, j21, j22)
    nx, ny = c[6], c[7]
    force_error = c[0] - (-(hx * nx + hy * ny))
    push = c[4] * force_error + c[5] * y[4]  # [m]: how far into the wall the loop asks
    if c[8] > 0.5:
        # Along the wall the position loop on x_d; along n only the damping, driven by the force loop.
        along1 = ref[4] + (c[2] * (ref[2] - vx) + c[3] * (ref[0] - px)) / c[1]
        along2 = ref[5] + (c[2] * (ref[3] - vy) + c[3] * (ref[1] - py)) / c[1]
        normal = (-c[2] * (nx * vx + ny * vy) - c[3] * push) / c[1]
        along_n = along1 * nx + along2 * ny
        a1 = along1 - along_n * nx + normal * nx
        a2 = along2 - along_n * ny + normal * ny
    else:
        # The inner position loop's target x_F = x_d - push n.
        a1 = ref[4] + (c[2] * (ref[2] - vx) + c[3] * ((ref[0] - push * nx) - px)) / c[1]
        a2 = ref[5] + (c[2] * (ref[3] - vy) + c[3] * ((ref[1] - push * ny) - py)) / c[1]
    tau1, tau2 = _with_force(model, tr, y, j11, j12, j21, j22, a1, a2, hx, hy)
    return tau1, tau2, (force_error,)


@njit(forceinline=True, error_model="numpy")
def hybrid(y, tr, ref, c, model, sensed):
    """Hybrid force/motion control (:class:`rrarm.control.hybrid.HybridController`), in the phase ``sensed[2]``.

    ``c``: the motion loop's K_P [1/s^2] and K_D [1/s], the force loop's k_Pf [1/s^2] and k_Df [1/s], f_d [N],
    the normal nx, ny, the modelled wall's surface point x_r (x, y) [m] and stiffness k [N/m] (0: no wall).
    """
    j11, j12, j21, j22 = jacobian(model, tr)
    px, py, vx, vy = _tip_motion(model, tr, y, j11, j12, j21, j22)
    m1 = ref[4] + c[1] * (ref[2] - vx) + c[0] * (ref[0] - px)
    m2 = ref[5] + c[1] * (ref[3] - vy) + c[0] * (ref[1] - py)
    a1, a2 = m1, m2
    k = c[9]
    if sensed[2] > 0.5 and k > 0.0:
        nx, ny = c[5], c[6]
        tx, ty = -ny, nx
        force = k * (nx * (c[7] - px) + ny * (c[8] - py))  # the wall's elastic force k delta [N]
        force_rate = -k * (nx * vx + ny * vy)
        normal = (c[3] * force_rate - c[2] * (c[4] - force)) / k
        along = tx * m1 + ty * m2
        a1 = along * tx + normal * nx
        a2 = along * ty + normal * ny
    return _stateless(_with_force(model, tr, y, j11, j12, j21, j22, a1, a2, sensed[0], sensed[1]))
