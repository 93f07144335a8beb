"""Continuous control integrated by one of SciPy's adaptive solvers, stepped here so a run can stop cleanly.

This is ``solve_ivp``'s loop (the same solver classes, dense output at the
sample times, the singular crossing located by Brent's method on the dense
output as its terminal events are), with the run's stop rules added after
every accepted step: a state that has diverged (:func:`rrarm.sim.loop.stop_status`)
ends the run at its last good sample, and an integrator that needs more
right-hand side evaluations than :func:`evaluation_budget` allows (stiff or
absurd parameters drive its step towards zero) ends it with a message saying
when, instead of running on for hours.
"""

from __future__ import annotations

import math

import numpy as np

from .loop import closed_loop_rhs, stop_message, stop_status
from .trajectory import Trajectory

__all__ = ["integrate_continuous", "SOLVERS", "solver_class", "evaluation_budget", "EVALUATIONS_PER_SECOND"]

#: The adaptive methods, as ``solve_ivp`` names them.
SOLVERS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")


def solver_class(method: str):
    """SciPy's solver class of ``method`` (one of :data:`SOLVERS`).

    Imported on first use: ``scipy.integrate`` loads ``scipy.optimize``, a third of a second that
    ``import rrarm`` and every command that runs no continuous simulation should not pay.
    """
    import scipy.integrate

    return getattr(scipy.integrate, method)

#: Right-hand side evaluations per simulated second the exercise takes at the
#: default tolerances (4,388 for its 10 s in DOP853), the base of the budget.
EVALUATIONS_PER_SECOND = 450.0

_EPS = np.finfo(float).eps


def evaluation_budget(duration: float) -> int:
    """Right-hand side evaluations a run of ``duration`` [s] may take: 50 times the exercise's rate, at least 20,000.

    About 30 s of NumPy per 10 s run at most; the stiffest shipped study (a Jacobian-transpose PD at 1600 N/m)
    needs 11 times the exercise's rate.

    Examples
    --------
    >>> evaluation_budget(10.0)
    225000
    """
    return int(max(20_000, 50.0 * EVALUATIONS_PER_SECOND * duration))


class _BudgetExceeded(Exception):
    pass


def integrate_continuous(controller, forward_dynamics, arm, y0, duration, t_eval, limit, threshold, *, method, rtol,
                         atol, max_step, integrand=None):  # fmt: skip
    """Integrate the loop under continuous control into a :class:`~rrarm.sim.trajectory.Trajectory`.

    y = (q, q', z, I) holds the controller's state z after the arm's, if it has one, and the integrals I of
    ``integrand`` (:func:`rrarm.sim.loop.closed_loop_rhs`).
    """
    budget = evaluation_budget(duration)
    evaluations = 0
    loop = closed_loop_rhs(controller, forward_dynamics, limit, integrand)

    def rhs(t, y):
        nonlocal evaluations
        evaluations += 1
        if evaluations > budget:
            raise _BudgetExceeded
        return loop(t, y)

    def margin(y):
        # > 0 while clear of the singularity threshold; the run stops where it reaches 0.
        return abs(arm.l1 * arm.l2 * math.sin(y[1])) - threshold

    # The first sample is the initial state itself.
    ts, ys = [t_eval[:1]], [np.asarray(y0, dtype=float)[None, :]]
    next_sample = 1
    status, message = "completed", f"reached t = {duration:g} s"
    try:
        solver = solver_class(method)(rhs, 0.0, y0, float(duration), rtol=rtol, atol=atol, max_step=max_step)
        g = margin(y0)
        while solver.status == "running":
            reason = solver.step()
            if solver.status == "failed":
                status = "integrator failure"
                message = f"integrator failed at t = {solver.t:g} s: {reason}"
                break
            t_old, t, y = solver.t_old, solver.t, solver.y
            stop = stop_status(y, arm.l1, arm.l2, -1.0)  # divergence only; the crossing is found below
            if stop == "diverged":
                status, message = stop, stop_message(stop, t, y, threshold)
                break
            sol = solver.dense_output()
            g_new = margin(y)
            crossed = g >= 0.0 and g_new <= 0.0
            if crossed:
                from scipy.optimize import brentq  # loaded already with scipy.integrate's solvers

                t = brentq(lambda s: margin(sol(s)), t_old, t, xtol=4 * _EPS, rtol=4 * _EPS)
                y = sol(t)
            # Samples in (t_old, t]; the first sample (t = 0) is the initial state.
            last = np.searchsorted(t_eval, t, side="right")
            if last > next_sample:
                ts.append(t_eval[next_sample:last])
                ys.append(sol(t_eval[next_sample:last]).T)
                next_sample = last
            g = g_new
            if crossed:
                if ts[-1][-1] != t:  # the stop is a sample of its own, unless a sample fell exactly on it
                    ts.append(np.array([t]))
                    ys.append(y[None, :])
                status, message = "singularity", stop_message("singularity", t, y, threshold)
                break
    except _BudgetExceeded:
        reached = ts[-1][-1]
        status = "integrator failure"
        message = (f"integrator stopped after {budget:,} right-hand side evaluations, at t = {reached:.4g} s of "
                   f"{duration:g} s: its step shrank towards zero (stiff or non-physical parameters or gains)")  # fmt: skip
    return Trajectory(np.concatenate(ts), np.concatenate(ys), status, message, evaluations=evaluations)
