"""What the joint-space laws of an n-link arm claim (:mod:`rrarm.control.planar_joint`), checked on their runs.

Both verdicts are :func:`rrarm.analysis.planar_verdict.verify_planar_run`'s (the common rows on the tip's error, the
plant's energy balance, the joint limits) with the law's own rows:

* joint computed torque: ``matches_joint_error_dynamics``, the joint error q_d - q against the closed form of
  e_q'' + K_D e_q' + K_P e_q = 0 from its start, with the exact model; the tip is judged against the tip path the
  joint path was made for (:attr:`rrarm.control.planar_joint.JointPath.tip_reference`), or against p(q_d);
* PD with gravity compensation: ``lyapunov_non_increasing``, V = T + (q_d - q)^T K_P (q_d - q) / 2 never grows
  (V' = -q'^T K_D q' - q'^T F(q'), by B' - 2C skew-symmetric), with the exact gravity; the tip is judged against
  p(q_d).
"""

from __future__ import annotations

import numpy as np

from ..control.error_dynamics import predicted_error
from ..control.planar_joint import PlanarJointComputedTorque, PlanarJointPDGravity
from .planar_reference import tip_reference_of
from .planar_verdict import joint_limits_row, plant_energy_row, verify_planar_run
from .verdict import Check, VerificationSettings, Verdict, not_evaluated

__all__ = ["verify_joint_tracking", "verify_posture_regulation", "joint_path_tip_error"]

# A rise of V between samples that is round-off, relative to V(0).
_LYAPUNOV_ROUNDOFF = 1e-9
_JOINT_DESIGN = "the law designs the joints' error dynamics (matches_joint_error_dynamics), not the tip's"


def joint_path_tip_error(run, tip_reference=None) -> tuple[np.ndarray, np.ndarray]:
    """p_d - p [m] and its rate [m/s] along a run of a law tracking a joint path, shape (K, 2) each.

    Against ``tip_reference``, else the tip path the joint path was made for
    (:func:`rrarm.analysis.planar_reference.tip_reference_of`), else the tip of q_d(t).

    Parameters
    ----------
    run : rrarm.PlanarRun
        A run of a joint-space law whose ``reference`` is a joint path ``reference(t) -> (q_d, q_d', q_d'')``.
    tip_reference : callable, optional
        ``reference(t) -> (p_d, p_d', p_d'')``.
    """
    tip_reference = tip_reference_of(run) if tip_reference is None else tip_reference
    if tip_reference is not None:
        p_d, pd_d, _ = (np.asarray(part, dtype=float) for part in tip_reference(run.t))
    else:
        q_d, qd_d, _ = run.controller.reference(run.t)
        p_d, pd_d = run.arm.tip_position(q_d), run.arm.tip_velocity(q_d, qd_d)
    return p_d - run.tip, pd_d - run.tip_velocity


def _require(law, kind, function: str) -> None:
    if not isinstance(law, kind):
        raise TypeError(f"{function} judges runs of a {kind.__name__}, got {type(law).__name__}'s")


def verify_joint_tracking(
    run, settings: VerificationSettings = VerificationSettings(), *, tip_reference=None
) -> Verdict:
    """The verdict of a run of a :class:`rrarm.control.planar_joint.PlanarJointComputedTorque`.

    Parameters
    ----------
    run : rrarm.PlanarRun
    settings : VerificationSettings
        Thresholds; ``accuracy`` bounds the joint error's deviation from its closed form [rad].
    tip_reference : callable, optional
        The tip path the run is judged against; default the law's :class:`rrarm.JointPath`'s ``tip_reference``, else
        the tip of q_d(t).

    Returns
    -------
    Verdict

    Raises
    ------
    TypeError
        A run of another controller.
    """
    law = run.controller
    _require(law, PlanarJointComputedTorque, "verify_joint_tracking")
    q_d, qd_d, _ = law.reference(run.t)
    description = (
        "largest |e_q - e_q,pred| of the joint error against the closed-form solution of e_q'' + K_D e_q' + K_P e_q = 0"
    )
    if law.arm_hat == run.arm:
        error, rate = q_d - run.q, qd_d - run.qd
        predicted, _ = predicted_error(run.t, error[0], rate[0], law.kp, law.kd)
        deviation = float(np.max(np.linalg.norm(error - predicted, axis=-1)))
        design_row = Check(
            "matches_joint_error_dynamics",
            description,
            deviation,
            settings.accuracy,
            "rad",
            deviation <= settings.accuracy,
        )
    else:
        design_row = not_evaluated(
            "matches_joint_error_dynamics", description, "the law's model is not the plant", "rad"
        )
    return verify_planar_run(
        run,
        *joint_path_tip_error(run, tip_reference),
        design_reason=_JOINT_DESIGN,
        extra_checks=[design_row, plant_energy_row(run), joint_limits_row(run)],
        settings=settings,
    )


def verify_posture_regulation(run, settings: VerificationSettings = VerificationSettings()) -> Verdict:
    """The verdict of a run of a :class:`rrarm.control.planar_joint.PlanarJointPDGravity`.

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
        A run of another controller.
    """
    law, arm = run.controller, run.arm
    _require(law, PlanarJointPDGravity, "verify_posture_regulation")
    target = np.asarray(law.target)
    description = "largest rise of V = T + e_q^T K_P e_q / 2 between samples, relative to V(0)"
    if np.array_equal(law.arm_hat.gravity_torque(run.q), arm.gravity_torque(run.q)):
        error = target - run.q
        lyapunov = arm.kinetic_energy(run.q, run.qd) + 0.5 * np.sum(np.asarray(law.kp) * error**2, axis=-1)
        rise = float(max(np.max(np.diff(lyapunov), initial=0.0), 0.0)) / max(float(lyapunov[0]), 1e-300)
        lyapunov_row = Check(
            "lyapunov_non_increasing", description, rise, _LYAPUNOV_ROUNDOFF, "", rise <= _LYAPUNOV_ROUNDOFF
        )
    else:
        lyapunov_row = not_evaluated(
            "lyapunov_non_increasing", description, "the law's gravity is not the plant's, so V' has its residue"
        )
    target_tip = arm.tip_position(target)
    return verify_planar_run(
        run,
        target_tip - run.tip,
        -run.tip_velocity,
        design_reason="PD with gravity compensation designs no error dynamics: it only converges",
        extra_checks=[lyapunov_row, plant_energy_row(run), joint_limits_row(run)],
        settings=settings,
    )
