"""The verdict of any n-link run, by its law: the one function :meth:`rrarm.PlanarRun._repr_html_` and the
library call (:func:`rrarm.verify_planar`), and the tip path a run is judged and drawn against.

Each n-link law has its verdict (:data:`PLANAR_VERDICTS`): the redundant task law's
(:func:`rrarm.verify_redundant`), the n-link sliding mode's (:func:`rrarm.verify_redundant_sliding`), joint computed torque's (:func:`rrarm.verify_joint_tracking`), PD with gravity
compensation's (:func:`rrarm.verify_posture_regulation`) and the n-link adaptive law's
(:func:`rrarm.verify_planar_adaptive`). A law of one's own has none, and is refused naming them.
"""

from __future__ import annotations

from ..control.planar_adaptive import PlanarAdaptiveController
from ..control.planar_joint import PlanarJointComputedTorque, PlanarJointPDGravity
from ..control.redundant import RedundantTaskController
from ..control.redundant_sliding import RedundantSlidingModeController
from .planar_adaptive import verify_planar_adaptive
from .planar_reference import tip_reference_of
from .planar_joint import verify_joint_tracking, verify_posture_regulation
from .redundant import verify_redundant
from .redundant_sliding import verify_redundant_sliding
from .verdict import VerificationSettings, Verdict

__all__ = ["PLANAR_VERDICTS", "verify_planar", "tip_reference_of"]

#: Each n-link law's verdict, by the law's class.
PLANAR_VERDICTS = {
    RedundantTaskController: verify_redundant,
    RedundantSlidingModeController: verify_redundant_sliding,
    PlanarJointComputedTorque: verify_joint_tracking,
    PlanarJointPDGravity: verify_posture_regulation,
    PlanarAdaptiveController: verify_planar_adaptive,
}


def verify_planar(run, settings: VerificationSettings = VerificationSettings()) -> Verdict:
    """The verdict of an n-link run, by its law (``rrarm.analysis.planar_verdicts.PLANAR_VERDICTS``).

    Parameters
    ----------
    run : rrarm.PlanarRun
    settings : VerificationSettings
        Thresholds of the common rows.

    Returns
    -------
    Verdict

    Raises
    ------
    TypeError
        A run of a law that has no verdict (one's own function): its theory is unknown.
    """
    judge = PLANAR_VERDICTS.get(type(run.controller))
    if judge is None:
        names = ", ".join(kind.__name__ for kind in PLANAR_VERDICTS)
        raise TypeError(f"a run of {type(run.controller).__name__} has no verdict: rrarm judges the runs of {names}")
    return judge(run, settings)
