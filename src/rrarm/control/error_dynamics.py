"""Closed-form solution of the designed task-error dynamics.

With a perfect model, feedback linearization leaves each axis of the task
error e = p_ref - p obeying the linear equation (spec, "Controller")

    e'' + k_d e' + k_p e = 0,     e(0) = e0,  e'(0) = ed0.

Write sigma = k_d / 2. With the impulse response h (h(0) = 0, h'(0) = 1) and
g(t) = h'(t) + sigma h(t), the solution is

    e(t)  = e0 (g + sigma h) + ed0 h
    e'(t) = -k_p e0 h + ed0 (g - sigma h)

where, with wd = sqrt(k_p - sigma^2) or gamma = sqrt(sigma^2 - k_p),

    underdamped   h = exp(-sigma t) sin(wd t) / wd,        g = exp(-sigma t) cos(wd t)
    critical      h = t exp(-sigma t),                     g = exp(-sigma t)
    overdamped    h = exp(-sigma t) sinh(gamma t) / gamma, g = exp(-sigma t) cosh(gamma t)

The overdamped forms are evaluated as exp((gamma - sigma) t) times bounded
factors (with expm1), so they neither overflow nor cancel as gamma -> 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ErrorDesign", "predicted_error", "predicted_settling_time"]


@dataclass(frozen=True)
class ErrorDesign:
    """The error dynamics a controller imposes with a perfect model: e'' + K_D e' + K_P e = 0.

    Parameters
    ----------
    space : {"task", "joint"}
        Whose error obeys them: the tip's (e = p_ref - p, m) or the joints' (rad).
    kp, kd : tuple of float, shape (2,)
        Diagonals of K_P [1/s^2] and K_D [1/s].

    Examples
    --------
    >>> ErrorDesign("task", (25.0, 25.0), (10.0, 10.0)).damping_ratio
    (1.0, 1.0)
    """

    space: str
    kp: tuple[float, float]
    kd: tuple[float, float]

    def __post_init__(self):
        if self.space not in ("task", "joint"):
            raise ValueError(f"space must be 'task' or 'joint', got {self.space!r}")
        object.__setattr__(self, "kp", tuple(float(k) for k in np.broadcast_to(np.asarray(self.kp, float), (2,))))
        object.__setattr__(self, "kd", tuple(float(k) for k in np.broadcast_to(np.asarray(self.kd, float), (2,))))

    @property
    def natural_frequency(self) -> tuple[float, float]:
        """wn = sqrt(K_P) per axis [rad/s]."""
        return tuple(math.sqrt(k) for k in self.kp)

    @property
    def damping_ratio(self) -> tuple[float, float]:
        """zeta = K_D / (2 wn) per axis."""
        return tuple(d / (2.0 * w) for d, w in zip(self.kd, self.natural_frequency))


def _impulse_response(t, kp, kd):
    """h(t) and g(t) of one axis; t shape (N,)."""
    sigma = 0.5 * kd
    disc = kp - sigma * sigma
    if disc > 0.0:
        wd = math.sqrt(disc)
        decay = np.exp(-sigma * t)
        return decay * np.sin(wd * t) / wd, decay * np.cos(wd * t)
    if disc == 0.0:
        decay = np.exp(-sigma * t)
        return t * decay, decay
    gamma = math.sqrt(-disc)
    slow = np.exp((gamma - sigma) * t)
    fast_ratio = np.exp(-2.0 * gamma * t)
    return slow * (-np.expm1(-2.0 * gamma * t)) / (2.0 * gamma), slow * 0.5 * (1.0 + fast_ratio)


def predicted_error(t, e0, ed0, kp, kd):
    """Solution of e'' + K_D e' + K_P e = 0 for diagonal gains.

    Parameters
    ----------
    t : array_like, shape (N,)
        Times since the start [s], >= 0.
    e0, ed0 : array_like, shape (2,) or (n,)
        Initial error [m] and error rate [m/s] (or, for n joints, [rad] and [rad/s]).
    kp, kd : array_like, shape (2,) or (n,)
        Diagonals of K_P [1/s^2] and K_D [1/s], > 0 (one number: every axis).

    Returns
    -------
    e, ed : ndarray, shape (N, 2) or (N, n)
        Predicted error [m] and error rate [m/s].

    Examples
    --------
    Critically damped, wn = 5 rad/s, from e0 = 1 m at rest: e(t) = (1 + 5t) exp(-5t).

    >>> e, ed = predicted_error([0.0, 1.0], [1.0, 0.0], [0.0, 0.0], [25.0, 25.0], [10.0, 10.0])
    >>> round(float(e[1, 0]), 12) == round(6.0 * math.exp(-5.0), 12)
    True
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    e0, ed0 = np.asarray(e0, dtype=float).reshape(-1), np.asarray(ed0, dtype=float).reshape(-1)
    axes = e0.size  # two for the tip, n for the joints of an n-link arm
    kp, kd = np.broadcast_to(np.asarray(kp, float), (axes,)), np.broadcast_to(np.asarray(kd, float), (axes,))
    e = np.empty((t.size, axes))
    ed = np.empty((t.size, axes))
    for axis in range(axes):
        h, g = _impulse_response(t, float(kp[axis]), float(kd[axis]))
        sigma = 0.5 * kd[axis]
        e[:, axis] = e0[axis] * (g + sigma * h) + ed0[axis] * h
        ed[:, axis] = -kp[axis] * e0[axis] * h + ed0[axis] * (g - sigma * h)
    return e, ed


def predicted_settling_time(e0, ed0, kp, kd, tolerance, horizon, *, resolution=1e-3):
    """Time after which the closed-form |e(t)| stays within ``tolerance``.

    The last exit from the band before ``horizon`` is bracketed on a grid of
    step ``resolution`` and refined by Brent's method to machine precision.

    Parameters
    ----------
    e0, ed0 : array_like, shape (2,)
        Initial error [m] and rate [m/s].
    kp, kd : array_like, shape (2,)
        Gain diagonals [1/s^2], [1/s].
    tolerance : float
        Band [m], > 0.
    horizon : float
        Latest time considered [s].
    resolution : float
        Bracketing grid step [s]; it must be finer than any excursion of |e|
        back out of the band (a fraction of the fastest period is ample).

    Returns
    -------
    float or None
        The settling time [s], 0 if |e| never leaves the band, None if |e|
        is still outside at ``horizon``.
    """
    n = max(int(math.ceil(horizon / resolution)), 1) + 1
    grid = np.linspace(0.0, horizon, n)

    def excess(t):
        e, _ = predicted_error(np.atleast_1d(t), e0, ed0, kp, kd)
        return np.linalg.norm(e, axis=-1) - tolerance

    values = excess(grid)
    outside = np.flatnonzero(values > 0.0)
    if outside.size == 0:
        return 0.0
    k = int(outside[-1])
    if k == n - 1:
        return None
    from scipy.optimize import brentq  # on first use: it costs a third of a second to import

    return float(brentq(lambda s: float(excess(s)[0]), grid[k], grid[k + 1], xtol=1e-14, rtol=4 * np.finfo(float).eps))
