"""The tip path an n-link run is judged and drawn against, whatever its law: a task law's own reference, a joint
path's tip path, the fixed tip of a regulated posture."""

from __future__ import annotations

from ..control.planar_joint import JointPath, PlanarJointPDGravity
from ..control.redundant import RedundantTaskController
from ..control.redundant_sliding import RedundantSlidingModeController
from ..control.references import FixedPoint

__all__ = ["tip_reference_of", "secondary_objective_of"]


def tip_reference_of(run):
    """The tip path ``run`` is judged and drawn against, ``reference(t) -> (p_d, p_d', p_d'')``, or None.

    The redundant task law's reference; a joint path's ``tip_reference`` (else None); the posture's tip, fixed,
    for PD with gravity compensation; None for a law of one's own.

    Parameters
    ----------
    run : rrarm.PlanarRun
    """
    law = run.controller
    if isinstance(law, (RedundantTaskController, RedundantSlidingModeController)):
        return law.reference
    if isinstance(getattr(law, "reference", None), JointPath):  # any joint-space law tracking a joint path
        return law.reference.tip_reference
    if isinstance(law, PlanarJointPDGravity):
        return FixedPoint(tuple(float(v) for v in run.arm.tip_position(law.target)))
    return None


def secondary_objective_of(law) -> tuple[str | None, tuple | None, float, str]:
    """The secondary objective an n-link law's spare joints climb: the law's own, or its joint path's.

    Parameters
    ----------
    law : object
        An n-link law (a joint law tracking a :class:`rrarm.JointPath` made by inverse kinematics).

    Returns
    -------
    secondary : str or None
        One of ``rrarm.control.objectives.SECONDARY_OBJECTIVES``, None without one.
    posture : tuple of float or None
        q_posture [rad] of ``"posture"``.
    k0 : float
        Its gain (in the law's units: N m, rad/s^2 or rad/s per unit of grad w).
    where : str
        "the law" or "the joint path's inverse kinematics".
    """
    settings = getattr(getattr(law, "reference", None), "settings", None)
    if not hasattr(law, "secondary") and settings is not None:
        return settings.secondary, settings.posture, settings.k0, "the joint path's inverse kinematics"
    return getattr(law, "secondary", None), getattr(law, "posture", None), getattr(law, "k0", 0.0), "the law"
