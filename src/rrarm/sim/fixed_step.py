"""Fixed-step RK4 loops: the controller at every stage (method "RK4"), or sampled with a zero-order hold."""

from __future__ import annotations

import math

import numpy as np

from .loop import saturate, singular_stop_message
from .result import ControlLog

__all__ = ["integrate_fixed_step", "rk4_steps"]


def rk4_steps(rhs, t, y, h, n):
    """n classical RK4 steps of size h of y' = rhs(t, y) from (t, y); y shape (4,)."""
    for j in range(n):
        s = t + j * h
        k1 = rhs(s, y)
        k2 = rhs(s + 0.5 * h, y + 0.5 * h * k1)
        k3 = rhs(s + 0.5 * h, y + 0.5 * h * k2)
        k4 = rhs(s + h, y + h * k3)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y



def integrate_fixed_step(controller, forward_dynamics, arm, reference, y0, duration, t_eval, limit, threshold, *,
                       control_rate, noise, plant_step):  # fmt: skip
    # control_rate None: no ticks, the controller runs at every RK4 stage (method "RK4").
    n_ticks = 0 if control_rate is None else int(math.floor(duration * control_rate + 1e-9)) + 1
    ticks = np.arange(n_ticks) / control_rate if n_ticks else np.empty(0)
    # Every tick and every output sample starts a new stretch of RK4 steps.
    grid = np.union1d(ticks, t_eval)
    grid = grid[grid <= duration + 1e-12]
    tick_index = np.searchsorted(grid, ticks)
    is_output = np.isin(grid, t_eval)
    rng = np.random.default_rng(noise.seed) if noise is not None else None
    q_std = np.asarray(noise.q_std) if noise is not None else None
    qd_std = np.asarray(noise.qd_std) if noise is not None else None

    def continuous_rhs(s, state):
        u = saturate(np.asarray(controller(s, state[:2], state[2:]), dtype=float), limit)
        return np.concatenate([state[2:], forward_dynamics(state[:2], state[2:], u)])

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
        if next_tick < n_ticks and tick_index[next_tick] == i:
            q_meas, qd_meas = y[:2].copy(), y[2:].copy()
            if rng is not None:
                q_meas += rng.normal(0.0, 1.0, 2) * q_std
                qd_meas += rng.normal(0.0, 1.0, 2) * qd_std
            tau_demand = np.asarray(controller(t, q_meas, qd_meas), dtype=float).reshape(2)
            tau = saturate(tau_demand, limit)
            for key, value in (("t", t), ("q_measured", q_meas), ("qd_measured", qd_meas),
                               ("tau_demand", tau_demand), ("tau", tau), ("y", y.copy())):  # fmt: skip
                log[key].append(value)
            next_tick += 1
        if is_output[i]:
            t_out.append(t)
            y_out.append(y.copy())
            demand_out.append(tau_demand)
        if i + 1 == grid.size:
            break
        h_total = grid[i + 1] - t
        n = max(1, int(math.ceil(h_total / plant_step - 1e-9)))
        y_next = rk4_steps(rhs, t, y, h_total / n, n)
        if not np.all(np.isfinite(y_next)):
            status, message = "integrator failure", f"the state became non-finite after t = {t:g} s"
            break
        if abs(arm.l1 * arm.l2 * math.sin(y_next[1])) <= threshold:
            t_stop = float(grid[i + 1])
            t_out.append(t_stop)
            y_out.append(y_next)
            demand_out.append(tau_demand)
            status, message = "singularity", singular_stop_message(t_stop, y_next[:2], threshold)
            break
        y = y_next
    if control_rate is None:
        return np.array(t_out), np.array(y_out).reshape(-1, 4), None, status, message, None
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
    return np.array(t_out), np.array(y_out).reshape(-1, 4), np.array(demand_out).reshape(-1, 2), status, message, control

