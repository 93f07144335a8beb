"""Continuous control integrated by SciPy's ``solve_ivp``, with a terminal event at the singularity threshold."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from .loop import saturate, singular_stop_message

__all__ = ["integrate_continuous"]


def integrate_continuous(controller, forward_dynamics, arm, y0, duration, t_eval, limit, threshold, **options):
    def rhs(t, y):
        q, qd = y[:2], y[2:]
        return np.concatenate([qd, forward_dynamics(q, qd, saturate(controller(t, q, qd), limit))])

    def near_singularity(t, y):
        return abs(arm.l1 * arm.l2 * math.sin(y[1])) - threshold

    near_singularity.terminal = True
    near_singularity.direction = -1
    sol = solve_ivp(rhs, (0.0, float(duration)), y0, t_eval=t_eval, events=near_singularity, **options)
    t, y = sol.t, sol.y.T
    if sol.status == 1:
        t_stop, y_stop = sol.t_events[0][0], sol.y_events[0][0]
        if t.size == 0 or t_stop > t[-1]:
            t, y = np.append(t, t_stop), np.vstack([y, y_stop])
        return t, y, "singularity", singular_stop_message(t_stop, y_stop[:2], threshold), int(sol.nfev)
    if sol.status == 0:
        return t, y, "completed", f"reached t = {duration:g} s", int(sol.nfev)
    failed_at = sol.t[-1] if sol.t.size else 0.0
    return t, y, "integrator failure", f"integrator failed at t = {failed_at:g} s: {sol.message}", int(sol.nfev)

