"""Secondary objectives of a redundant planar arm: what its spare joints may climb (Siciliano et al., sec. 3.5.1).

Each objective w(q) is to be maximized; its gradient drives the null-space motion of the velocity-level loop
(:mod:`.clik`) and the null-space acceleration of the torque-level laws (:mod:`.redundant`):

* ``"manipulability"``: Yoshikawa's index sqrt(det(J J^T)) [m^2], away from singularities;
* ``"joint_range"``: -1/(2n) sum ((q_i - q_mid_i) / (q_max_i - q_min_i))^2, towards the middle of the arm's
  joint limits;
* ``"posture"``: -|q - q_posture|^2 / 2 [rad^2], towards a chosen posture.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SECONDARY_OBJECTIVES", "objective_value", "objective_gradient", "objective_problem", "checked_objective"]

#: The secondary objectives a redundant arm's spare joints may climb.
SECONDARY_OBJECTIVES = ("manipulability", "joint_range", "posture")
# Central-difference step of the manipulability's gradient [rad] (its error ~1e-12 relative: w is smooth).
_GRADIENT_STEP = 1e-6


def checked_objective(secondary: str | None, posture) -> tuple | None:
    """The posture as a tuple of floats (None without one), once ``secondary`` and ``posture`` agree.

    Parameters
    ----------
    secondary : str or None
        One of :data:`SECONDARY_OBJECTIVES`, or None.
    posture : sequence of float or None
        q_posture [rad], given exactly when ``secondary`` is ``"posture"``.

    Raises
    ------
    ValueError
        An unknown objective, a posture given without ``"posture"`` or missing with it, an angle not finite.
    """
    if secondary is not None and secondary not in SECONDARY_OBJECTIVES:
        raise ValueError(f"secondary must be one of {', '.join(SECONDARY_OBJECTIVES)} or None, got {secondary!r}")
    if (secondary == "posture") != (posture is not None):
        raise ValueError("posture must be given exactly when secondary is 'posture'")
    if posture is None:
        return None
    angles = tuple(float(v) for v in posture)
    if not all(math.isfinite(v) for v in angles):
        raise ValueError(f"posture must be finite angles [rad], got {angles!r}")
    return angles


def objective_problem(arm, objective: str | None, posture) -> str:
    """ "" when ``objective`` (and ``posture``) can be climbed by ``arm``'s spare joints, else why not, in a line.

    Parameters
    ----------
    arm : rrarm.PlanarArm
    objective : str or None
        One of :data:`SECONDARY_OBJECTIVES`, or None (no objective: always "").
    posture : tuple of float or None
        q_posture [rad] of the ``"posture"`` objective.
    """
    if objective is None:
        return ""
    if arm.n <= 2:
        return (
            f"secondary: an arm of {arm.n} links has no spare joint for a secondary objective (the tip task takes "
            "both); drop secondary or give 3 or more links"
        )
    if objective == "joint_range" and arm.joint_limits is None:
        return (
            "secondary: 'joint_range' needs the arm's joint limits (limits_deg in every [[arm.links]] of a "
            "scenario, PlanarArm(joint_limits=...) in Python)"
        )
    if posture is not None and len(posture) != arm.n:
        return f"posture must give {arm.n} angles, one per joint, got {len(posture)}"
    return ""


def _joint_ranges(arm) -> tuple[np.ndarray, np.ndarray]:
    """Each joint's mid-range and span [rad], shape (n,) each, from the arm's joint limits."""
    low, high = np.asarray(arm.joint_limits).T
    return 0.5 * (low + high), high - low


def objective_value(arm, q, objective: str | None, posture=None):
    """w(q), shape (...); NaN without an objective.

    Parameters
    ----------
    arm : rrarm.PlanarArm
    q : array_like, shape (..., n)
        Joint angles [rad].
    objective : str or None
        One of :data:`SECONDARY_OBJECTIVES`.
    posture : tuple of float, optional
        q_posture [rad], one angle per joint, for ``"posture"``.
    """
    q = np.asarray(q, dtype=float)
    if objective == "manipulability":
        return arm.manipulability(q)
    if objective == "joint_range":
        middle, span = _joint_ranges(arm)
        return -np.sum(((q - middle) / span) ** 2, axis=-1) / (2 * arm.n)
    if objective == "posture":
        return -0.5 * np.sum((q - np.asarray(posture)) ** 2, axis=-1)
    return np.full(q.shape[:-1], np.nan)


def objective_gradient(arm, q, objective: str | None, posture=None):
    """grad w(q), shape (..., n): in closed form for the joint range and the posture, by central differences
    (step 1e-6 rad) for the manipulability; zero without an objective.

    Parameters
    ----------
    arm : rrarm.PlanarArm
    q : array_like, shape (..., n)
        Joint angles [rad].
    objective : str or None
        One of :data:`SECONDARY_OBJECTIVES`.
    posture : tuple of float, optional
        q_posture [rad], one angle per joint, for ``"posture"``.
    """
    q = np.asarray(q, dtype=float)
    if objective == "joint_range":
        middle, span = _joint_ranges(arm)
        return -(q - middle) / (span**2 * arm.n)
    if objective == "posture":
        return -(q - np.asarray(posture))
    if objective == "manipulability":
        shift = _GRADIENT_STEP * np.eye(arm.n)
        ahead = objective_value(arm, q[..., None, :] + shift, objective)
        behind = objective_value(arm, q[..., None, :] - shift, objective)
        return (ahead - behind) / (2.0 * _GRADIENT_STEP)
    return np.zeros_like(q)
