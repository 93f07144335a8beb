"""Rules every simulation path shares: saturation, when a run stops, and what it says then.

A run stops when, after a step, its state has diverged (a non-finite value,
or a joint angle past :data:`ANGLE_LIMIT`) or it has come within the
singularity threshold of det J = 0. The fixed-step paths (single runs and
the batch kernel) check this after every RK4 step; the adaptive path after
every accepted step, locating the singular crossing on its dense output.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "DEFAULT_SINGULARITY_THRESHOLD",
    "ANGLE_LIMIT",
    "STATUSES",
    "saturate",
    "stop_status",
    "stop_message",
]

#: |det J| [m^2] below which a run is stopped as singular. For l1 = l2 = 1 m
#: it is |sin q2| = 0.01, q2 within 0.57 deg of stretched or folded, where the
#: torques of the exercise's controller grow past 10^3 N m.
DEFAULT_SINGULARITY_THRESHOLD = 1e-2

#: A joint angle beyond this [rad] (16,000 turns) counts as diverged. It also
#: keeps every angle the batch kernel meets inside the range where its sine
#: and cosine are accurate (:data:`rrarm.sim.trig.SINCOS_MAX_ARGUMENT`).
ANGLE_LIMIT = 1e5

#: Every way a run can end.
STATUSES = ("completed", "singularity", "diverged", "integrator failure")


def saturate(tau, limit):
    """``tau`` clipped to [-limit, limit] per joint; unchanged without a limit."""
    return tau if limit is None else np.clip(tau, -limit, limit)


def stop_status(y, l1: float, l2: float, threshold: float) -> str | None:
    """Why a run must stop at state ``y`` = (q1, q2, q1', q2'): "diverged", "singularity", or None to go on.

    Examples
    --------
    >>> stop_status([0.1, 1.0, 0.0, 0.0], 1.0, 1.0, 0.01) is None
    True
    >>> stop_status([0.1, 1e-3, 0.0, 0.0], 1.0, 1.0, 0.01), stop_status([0.1, 1.0, float("nan"), 0.0], 1.0, 1.0, 0.01)
    ('singularity', 'diverged')
    """
    q1, q2, w1, w2 = (float(v) for v in y)
    if not (abs(q1) < ANGLE_LIMIT and abs(q2) < ANGLE_LIMIT and abs(w1) < math.inf and abs(w2) < math.inf):
        return "diverged"
    if abs(l1 * l2 * math.sin(q2)) <= threshold:
        return "singularity"
    return None


def stop_message(status: str, t_stop: float, y, threshold: float) -> str:
    """The one-line message of a run that stopped with ``status`` at ``t_stop`` [s] in state ``y``."""
    if status == "singularity":
        q_deg = np.degrees(np.asarray(y[:2], dtype=float))
        return (
            f"stopped at t = {t_stop:.4f} s: |det J| fell to {threshold:g} m^2 at "
            f"q = ({q_deg[0]:.2f}, {q_deg[1]:.2f}) deg, near a singular configuration (q2 = 0 or 180 deg)"
        )
    if status == "diverged":
        return (f"diverged at t = {t_stop:.4f} s: the state became non-finite or a joint passed {ANGLE_LIMIT:g} rad "
                "(unstable gains, or a step too long for them)")  # fmt: skip
    raise ValueError(f"no stop message for status {status!r}")
