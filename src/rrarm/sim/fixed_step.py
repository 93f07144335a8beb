"""Fixed-step RK4 loops: the controller at every stage (method "RK4"), or sampled with a zero-order hold.

The run's grid is the union of the output samples and the control ticks;
each interval of it is covered by RK4 steps of at most ``step``, so no step
straddles a torque jump. After every step the run's stop rules
(:func:`rrarm.sim.loop.stop_status`) are checked, as the batch kernel does:
a run that comes within the singularity threshold ends with one more sample
at the end of that step; a run that diverges ends at its last good sample.
"""

from __future__ import annotations

import math

import numpy as np

from .limits import sample_count
from .loop import closed_loop_rhs, saturate, stop_message, stop_status
from .result import ControlLog
from .trajectory import Trajectory

__all__ = ["integrate_fixed_step", "rk4_step"]


def rk4_step(rhs, t, y, h):
    """One classical RK4 step of size ``h`` of y' = rhs(t, y) from (t, y); y shape (4,)."""
    k1 = rhs(t, y)
    k2 = rhs(t + 0.5 * h, y + 0.5 * h * k1)
    k3 = rhs(t + 0.5 * h, y + 0.5 * h * k2)
    k4 = rhs(t + h, y + h * k3)
    return y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def integrate_fixed_step(
    controller,
    forward_dynamics,
    arm,
    reference,
    y0,
    duration,
    t_eval,
    limit,
    threshold,
    *,
    control_rate,
    noise,
    step,
    integrand=None,
    on_time=None,
):
    """Integrate the loop by fixed-step RK4 into a :class:`~rrarm.sim.trajectory.Trajectory`.

    ``control_rate`` None: no ticks, the controller runs at every RK4 stage
    and the demand is not recorded (the caller evaluates it at the samples).
    Else the controller runs at the ticks on the measured state (plus
    ``noise``, one draw per tick), and its demand is held, saturated, until
    the next tick. ``on_time(t)`` (a :class:`rrarm.sim.progress.SimulatedTime`), if given, hears the time
    reached at every tick and output sample.
    """
    n_ticks = 0 if control_rate is None else sample_count(duration, control_rate)
    ticks = np.arange(n_ticks) / control_rate if n_ticks else np.empty(0)
    # Every tick and every output sample starts a new stretch of RK4 steps.
    grid = np.union1d(ticks, t_eval)
    grid = grid[grid <= duration + 1e-12]
    tick_index = np.searchsorted(grid, ticks)
    is_output = np.isin(grid, t_eval)
    deviations = noise.deviations(n_ticks) if noise is not None else None

    continuous_rhs = closed_loop_rhs(controller, forward_dynamics, limit, integrand)

    def held_rhs(s, state):
        # `tau` is the torque held since the last tick (read when called).
        return np.concatenate([state[2:], forward_dynamics(state[:2], state[2:], tau)])

    rhs = continuous_rhs if control_rate is None else held_rhs
    log = {k: [] for k in ("t", "q_measured", "qd_measured", "tau_demand", "tau", "y")}
    t_out, y_out, demand_out = [], [], []
    y = y0.copy()
    tau_demand = tau = None
    next_tick = 0
    status, message = "completed", f"reached t = {duration:g} s"
    for i, t in enumerate(grid):
        if on_time is not None:
            on_time(t)
        if next_tick < n_ticks and tick_index[next_tick] == i:
            measured = y.copy() if deviations is None else y + deviations[next_tick]
            q_meas, qd_meas = measured[:2], measured[2:]
            tau_demand = np.asarray(controller(t, q_meas, qd_meas), dtype=float).reshape(2)
            tau = saturate(tau_demand, limit)
            for key, value in (
                ("t", t),
                ("q_measured", q_meas),
                ("qd_measured", qd_meas),
                ("tau_demand", tau_demand),
                ("tau", tau),
                ("y", y.copy()),
            ):
                log[key].append(value)
            next_tick += 1
        if is_output[i]:
            t_out.append(t)
            y_out.append(y.copy())
            demand_out.append(tau_demand)
        if i + 1 == grid.size:
            break
        h_total = grid[i + 1] - t
        n = max(1, int(math.ceil(h_total / step - 1e-9)))
        h = h_total / n
        for j in range(n):
            y_next = rk4_step(rhs, t + j * h, y, h)
            stop = stop_status(y_next, arm.l1, arm.l2, threshold)
            if stop is not None:
                break
            y = y_next
        if stop is not None:
            t_stop = float(t + (j + 1) * h) if j + 1 < n else float(grid[i + 1])
            status, message = stop, stop_message(stop, t_stop, y_next, threshold)
            if stop == "singularity":  # the state where it stopped is a sample; a diverged one is not
                t_out.append(t_stop)
                y_out.append(y_next)
                demand_out.append(tau_demand)
            break
    t_out, y_out = np.array(t_out), np.array(y_out).reshape(-1, y0.size)
    if control_rate is None:
        return Trajectory(t_out, y_out, status, message)
    y_ticks = np.array(log["y"]).reshape(-1, 4)
    t_ticks = np.array(log["t"])
    control = ControlLog(
        t=t_ticks,
        q=y_ticks[:, :2],
        qd=y_ticks[:, 2:],
        q_measured=np.array(log["q_measured"]).reshape(-1, 2),
        qd_measured=np.array(log["qd_measured"]).reshape(-1, 2),
        tau_demand=np.array(log["tau_demand"]).reshape(-1, 2),
        tau=np.array(log["tau"]).reshape(-1, 2),
        p=arm.tip_position(y_ticks[:, :2]),
        p_ref=np.asarray(reference(t_ticks)[0], dtype=float).reshape(-1, 2),
    )
    return Trajectory(t_out, y_out, status, message, tau_demand=np.array(demand_out).reshape(-1, 2), control=control)
