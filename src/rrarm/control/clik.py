"""Closed-loop inverse kinematics of a planar arm (Siciliano et al., sec. 3.7): a joint path from a tip path.

The joints move so that the tip error e = p_d - p(q) obeys e' = -K e, and a redundant arm's spare motion
climbs a secondary objective w(q) in the null space of the tip task:

    q' = J^# (p_d' + K e) + (I - J^+ J) k0 grad w(q)

with J^# the pseudo-inverse J^+ = J^T (J J^T)^-1 (sec. 3.7.1), the damped least-squares inverse
J^T (J J^T + lambda^2 I)^-1 (sec. 3.7.3; then e' = -K e only approximately, near singularities), or the
transpose, q' = J^T K e with no feedforward (sec. 3.7.2: e -> 0 for a fixed target, by V = e^T K e / 2).
The secondary objectives (sec. 3.5.1): the manipulability sqrt(det(J J^T)), the distance from the joints'
mid-range -1/(2n) sum ((q_i - q_mid_i) / (q_max_i - q_min_i))^2 (the arm's joint limits), or a posture
-|q - q_posture|^2 / 2.

Integrated by classical RK4 at a fixed step. Every run records which inverse and damping it used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .objectives import SECONDARY_OBJECTIVES, checked_objective, objective_gradient, objective_problem, objective_value

__all__ = [
    "ClikSettings",
    "ClikPath",
    "INVERSES",
    "SECONDARY_OBJECTIVES",
    "MAX_CLIK_STEPS",
    "closed_loop_inverse_kinematics",
    "secondary_objective",
    "secondary_gradient",
]

#: The Jacobian inverses the loop may use.
INVERSES = ("pseudo_inverse", "damped", "transpose")
#: The most RK4 steps one call takes; longer paths are refused up front with an estimate.
MAX_CLIK_STEPS = 1_000_000
# Seconds per RK4 step of the loop here (3 links: 2,000 steps in 0.77 s), for that estimate.
_SECONDS_PER_STEP = 4e-4


@dataclass(frozen=True)
class ClikSettings:
    """How the loop inverts the Jacobian and what the spare joints do.

    Attributes
    ----------
    inverse : {"pseudo_inverse", "damped", "transpose"}
    gain : float
        K [1/s], > 0: the tip error's rate of decay.
    damping : float
        lambda [m] of the damped inverse, > 0 for ``"damped"``; 0 otherwise.
    secondary : {"manipulability", "joint_range", "posture"} or None
        The objective the null-space velocity climbs; only on a redundant arm (n > 2).
    k0 : float
        Its gain, >= 0: the null-space velocity is k0 grad w [rad/s].
    posture : tuple of float or None
        q_posture [rad] of the ``"posture"`` objective, one angle per joint.
    """

    inverse: str = "pseudo_inverse"
    gain: float = 100.0
    damping: float = 0.0
    secondary: str | None = None
    k0: float = 1.0
    posture: tuple | None = None

    def __post_init__(self):
        if self.inverse not in INVERSES:
            raise ValueError(f"inverse must be one of {', '.join(INVERSES)}, got {self.inverse!r}")
        for name, strict in (("gain", True), ("damping", False), ("k0", False)):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and (value > 0.0 if strict else value >= 0.0)):
                raise ValueError(f"{name} must be a finite number {'>' if strict else '>='} 0, got {value!r}")
            object.__setattr__(self, name, value)
        if (self.inverse == "damped") != (self.damping > 0.0):
            raise ValueError(
                "damping must be > 0 m exactly when inverse is 'damped' (the damped least-squares inverse)"
            )
        object.__setattr__(self, "posture", checked_objective(self.secondary, self.posture))


@dataclass(frozen=True)
class ClikPath:
    """A joint path the loop produced, at every step.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Time [s].
    q, qd : ndarray, shape (K, n)
        Joint angles [rad] and the loop's joint velocity [rad/s] (qd at the last sample: the loop's at that state).
    error : ndarray, shape (K, 2)
        p_d - p(q) [m].
    objective : ndarray, shape (K,)
        The secondary objective w(q) (NaN without one).
    settings : ClikSettings
        The inverse, damping and objective used.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    error: np.ndarray
    objective: np.ndarray
    settings: ClikSettings


def secondary_objective(arm, q, settings: ClikSettings):
    """w(q) of ``settings.secondary``, shape (...) (:func:`rrarm.control.objectives.objective_value`).

    Parameters
    ----------
    arm : rrarm.PlanarArm
    q : array_like, shape (..., n)
        Joint angles [rad].
    settings : ClikSettings
    """
    return objective_value(arm, q, settings.secondary, settings.posture)


def secondary_gradient(arm, q, settings: ClikSettings):
    """grad w(q) of ``settings.secondary``, shape (..., n) (:func:`rrarm.control.objectives.objective_gradient`).

    Parameters
    ----------
    arm : rrarm.PlanarArm
    q : array_like, shape (..., n)
        Joint angles [rad].
    settings : ClikSettings
    """
    return objective_gradient(arm, q, settings.secondary, settings.posture)


def _joint_velocity(arm, reference, settings: ClikSettings, t: float, q: np.ndarray):
    """q' of the loop at (t, q), and the tip error e [m]."""
    p_d, pd_d, _ = reference(t)
    error = np.asarray(p_d) - arm.tip_position(q)
    jac = arm.jacobian(q)
    spare = settings.secondary is not None and settings.k0 > 0.0
    # The undamped pseudo-inverse, where the law or the null space needs it: computed once.
    pseudo = arm.pseudo_inverse(q) if spare or settings.inverse == "pseudo_inverse" else None
    if settings.inverse == "transpose":
        qd = jac.T @ (settings.gain * error)
    else:
        inverse = pseudo if settings.inverse == "pseudo_inverse" else arm.pseudo_inverse(q, damping=settings.damping)
        qd = inverse @ (np.asarray(pd_d) + settings.gain * error)
    if spare:
        qd = qd + (np.eye(arm.n) - pseudo @ jac) @ (settings.k0 * secondary_gradient(arm, q, settings))
    return qd, error


def closed_loop_inverse_kinematics(arm, reference, q0, duration: float, *, step: float = 1e-3, settings=None):
    """The joint path that makes ``arm``'s tip follow ``reference``, by closed-loop inverse kinematics.

    Parameters
    ----------
    arm : rrarm.PlanarArm
    reference : callable
        ``reference(t) -> (p_d, p_d', p_d'')``, [m], [m/s], [m/s^2] (a :class:`rrarm.Circle` or any reference kind).
    q0 : array_like, shape (n,)
        The joints at t = 0 [rad] (the tip need not be on the path: the error decays).
    duration, step : float
        [s], > 0; the path is sampled at every step.
    settings : ClikSettings, optional
        Default: the pseudo-inverse, K = 100 1/s, no secondary objective.

    Returns
    -------
    ClikPath

    Raises
    ------
    ValueError
        Naming the setting: a secondary objective on an arm with no spare joint (n = 2), the joint range on an
        arm without joint limits, a posture of the wrong length, a path of more than
        ``rrarm.control.clik.MAX_CLIK_STEPS`` steps.
    """
    settings = ClikSettings() if settings is None else settings
    q = np.asarray(q0, dtype=float).copy()
    if q.shape != (arm.n,) or not np.all(np.isfinite(q)):
        raise ValueError(f"q0 must be {arm.n} finite joint angles [rad], got shape {q.shape}")
    problem = objective_problem(arm, settings.secondary, settings.posture)
    if problem:
        raise ValueError(problem)
    duration, step = float(duration), float(step)
    if not (math.isfinite(duration) and duration > 0.0 and math.isfinite(step) and 0.0 < step <= duration):
        raise ValueError(f"duration and step must be finite, 0 < step <= duration [s], got {duration!r}, {step!r}")
    n_steps = int(round(duration / step))
    if n_steps > MAX_CLIK_STEPS:
        raise ValueError(
            f"duration / step = {n_steps:,} RK4 steps, more than {MAX_CLIK_STEPS:,} (about "
            f"{n_steps * _SECONDS_PER_STEP:,.0f} s of NumPy): lengthen step or shorten duration"
        )
    t = np.arange(n_steps + 1) * step
    path_q, path_qd = np.empty((n_steps + 1, arm.n)), np.empty((n_steps + 1, arm.n))
    errors = np.empty((n_steps + 1, 2))
    for k in range(n_steps + 1):
        rate, errors[k] = _joint_velocity(arm, reference, settings, t[k], q)
        path_q[k], path_qd[k] = q, rate
        if k == n_steps:
            break
        # Classical RK4 on q' = f(t, q); the first stage is the sample's.
        k2, _ = _joint_velocity(arm, reference, settings, t[k] + 0.5 * step, q + 0.5 * step * rate)
        k3, _ = _joint_velocity(arm, reference, settings, t[k] + 0.5 * step, q + 0.5 * step * k2)
        k4, _ = _joint_velocity(arm, reference, settings, t[k] + step, q + step * k3)
        q = q + (step / 6.0) * (rate + 2.0 * k2 + 2.0 * k3 + k4)
    return ClikPath(t, path_q, path_qd, errors, secondary_objective(arm, path_q, settings), settings)
