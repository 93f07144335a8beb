"""Feedback linearization, in the task space (the exercise's law, sec. 8.6.2) and in joint space (computed
torque, sec. 8.5.2): their settings, their theory on a run and their rows.

With the exact model under continuous control, the closed form of e'' + K_D e' + K_P e = 0; with a model
mismatch, the forced equation (:mod:`rrarm.control.forced_error`) the run integrated, and tracking decides;
under sampled-data control or noisy measurements neither holds sample by sample, and tracking decides."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.forced_error import FORCED_ERROR_CHECK, forced_error_check
from ..analysis.verdict import Check
from ..control.controllers import (
    JointComputedTorqueController,
    OperationalSpaceController,
    forced_premise,
    wrap_angle,
)
from ..control.singularity import DEFAULT_DAMPING_BAND, SINGULARITY_POLICIES, SingularityPolicy
from ..sim.result import BATCH_SIMULATOR
from .keys import FieldError, Key
from .redundancy import JOINT_LAW, TASK_LAW
from .registry import ALL_PATHS, Backends, Builder, FileForm, Kind, Report, Theory
from .shared import (
    DesignedGains,
    ELBOW_KEY,
    RUN_AND_BATCH,
    WN_KEY,
    ZETA_KEY,
    Findings,
    check_elbow,
    continuous,
    elbow_sign,
    exact_model,
    gain_features,
    kd_key,
    kernel_law,
    kp_key,
    pair_text,
    pd_gains,
)

__all__ = ["OperationalSpaceSettings", "JointComputedTorqueSettings", "ROWS"]


@dataclass(frozen=True)
class OperationalSpaceSettings(DesignedGains):
    """The exercise's law: gains, and what it does near det J = 0.

    Parameters
    ----------
    kp, kd : float or tuple of float, shape (2,), optional
        K_P [1/s^2] and K_D [1/s]; or ``wn`` [rad/s] and ``zeta`` (default 5 rad/s, 1).
    singularity_policy : {"stop", "damped", "damped_constant"}
    damping : float or None
        lambda_max [m] of a damped policy (required there, refused with "stop").
    damping_band : float or None
        eps [m] of "damped" (default 0.1 m).
    """

    singularity_policy: str = "stop"
    damping: float | None = None
    damping_band: float | None = None

    def __post_init__(self):
        super().__post_init__()
        policy = self.singularity_policy
        if policy not in SINGULARITY_POLICIES:
            raise FieldError(
                "singularity_policy", f"must be one of {', '.join(map(repr, SINGULARITY_POLICIES))}, got {policy!r}"
            )
        if policy == "stop":
            if self.damping is not None:
                raise FieldError("damping", "is used only with singularity_policy = 'damped' or 'damped_constant'")
        elif self.damping is None:
            raise FieldError(None, f"missing value: singularity_policy = {policy!r} needs damping (lambda, m)")
        elif not (math.isfinite(self.damping) and self.damping > 0.0):
            raise FieldError("damping", f"must be > 0 m, got {self.damping!r}")
        if self.damping_band is not None:
            if policy != "damped":
                raise FieldError(
                    "damping_band", "is used only with singularity_policy = 'damped' (the band where damping acts)"
                )
            if not (math.isfinite(self.damping_band) and self.damping_band > 0.0):
                raise FieldError("damping_band", f"must be > 0 m, got {self.damping_band!r}")

    def varied(self, **changes):
        """As :meth:`DesignedGains.varied`; a varied ``damping`` on the "stop" policy means the damped one."""
        if "damping" in changes and self.singularity_policy == "stop":
            changes.setdefault("singularity_policy", "damped")
        return super().varied(**changes)

    @property
    def policy(self) -> SingularityPolicy:
        """The singularity policy with its parameters."""
        if self.singularity_policy == "damped":
            return SingularityPolicy.damped(
                self.damping, DEFAULT_DAMPING_BAND if self.damping_band is None else self.damping_band
            )
        if self.singularity_policy == "damped_constant":
            return SingularityPolicy.constant(self.damping)
        return SingularityPolicy()


@dataclass(frozen=True)
class JointComputedTorqueSettings(DesignedGains):
    """Joint computed torque: joint gains (or wn, zeta) and the inverse-kinematics branch."""

    elbow: str = "up"

    def __post_init__(self):
        super().__post_init__()
        check_elbow(self.elbow)


def _forced_premise(record, space: str) -> str:
    """ "" when the forced error equation applies to a mismatched run, else why not."""
    if not continuous(record):
        return "sampled-data control or noisy measurements: the forced equation is the continuous law's"
    if not record.theory_integrals and record.simulated_by == BATCH_SIMULATOR:
        return (
            "not evaluated in the batch: its compiled loop integrates the motion only, not the law's forced "
            "error equation beside it (rrarm run of the same scenario does)"
        )
    if not record.theory_integrals:
        return (
            "the run did not integrate the law's forced error equation (simulate was given another integrand, "
            "or theory_integrand=False)"
        )
    return forced_premise(record.arm_hat, record.plant, space)


def _joint_errors(controller, result):
    q_ref, qd_ref, _ = controller.joint_reference(result.t)
    return wrap_angle(q_ref - result.q), np.asarray(qd_ref) - result.qd


def _linearizing_checks(space: str):
    def checks(record, controller, result) -> Findings:
        joint_error = _joint_errors(controller, result) if space == "joint" else None
        if exact_model(record):
            if not continuous(record):
                return Findings(
                    design_reason="sampled-data control or noisy measurements: the closed form is the "
                    "continuous law's on the exact state"
                )
            return Findings(kp=controller.kp, kd=controller.kd, joint_error=joint_error)
        reason = "the controller's model is not the plant (an exact-model check); the forced equation applies"
        premise = _forced_premise(record, space)
        description = "largest |e_sim - e_pred| against the forced error equation (the model is not the plant)"
        if premise:
            row = Check(FORCED_ERROR_CHECK, description, None, None, "m" if space == "task" else "rad", None, premise)
        else:
            errors = (result.e, result.ed) if space == "task" else joint_error
            row = forced_error_check(result, errors, record.verification.accuracy, space)
        return Findings(checks=(row,), design_reason=reason)

    return checks


def _design_caption(ctrl) -> str:
    # Through the law's ErrorDesign, which every feedback-linearizing law declares (task or joint space).
    design = ctrl.design
    return f"wn = {pair_text(design.natural_frequency)} rad/s, zeta = {pair_text(design.damping_ratio)}"


def _design_description(ctrl) -> dict:
    design = ctrl.design
    out = {"natural_frequency_rad_s": list(design.natural_frequency), "damping_ratio": list(design.damping_ratio)}
    return {**out, "elbow": ctrl.elbow} if design.space == "joint" else out


#: This family's rows, in the order the registry lists them (:mod:`rrarm.kinds.controllers`).
ROWS = (
    Kind(
        name="operational_space",
        title="operational-space feedback linearization",
        doc="The exercise's law (Siciliano et al., sec. 8.6.2): tau = B J^-1 (p_ref'' + K_D e' + K_P e - J' q') + "
        "C q' + N, so that e'' + K_D e' + K_P e = 0 with the exact model.",
        noun="the operational-space controller",
        file=FileForm(
            settings=OperationalSpaceSettings,
            keys=(
                WN_KEY,
                ZETA_KEY,
                kp_key("1/s^2"),
                kd_key("1/s"),
                Key(
                    "singularity_policy",
                    "string",
                    "what to do near det J = 0: stop, damp J^-1 in a band or everywhere",
                    default="stop",
                    choices=SINGULARITY_POLICIES,
                    what="what to do near det J = 0",
                ),
                Key(
                    "damping",
                    "number",
                    "damped least-squares lambda_max (a damped policy)",
                    "m",
                    what="damped least-squares lambda in m",
                ),
                Key(
                    "damping_band",
                    "number",
                    'smallest singular value of J below which "damped" acts',
                    "m",
                    default=DEFAULT_DAMPING_BAND,
                    what="m, the smallest singular value below which damping acts",
                ),
            ),
            example={"wn": 5.0, "zeta": 1.0, "singularity_policy": "damped", "damping": 0.05, "damping_band": 0.1},
            vary=OperationalSpaceSettings.varied,
        ),
        builder=Builder(
            build=lambda s, *, arm_hat, reference: OperationalSpaceController(
                arm_hat, reference, s.law.kp, s.law.kd, damping=s.policy.damping, damping_band=s.policy.band
            ),
            builds=OperationalSpaceController,
            planar=TASK_LAW,
            features=lambda law: (
                gain_features(law)
                | ({f"singularity:{law.singularity_policy}"} if law.singularity_policy != "stop" else set())
            ),
        ),
        theory=Theory(
            summary="exact model: the closed form of e'' + K_D e' + K_P e = 0 to the accuracy; a model mismatch: the forced "
            "equation e'' + K_D e' + K_P e = J B^-1 [(B - B_hat) y + (n - n_hat)] to the accuracy; then tracking",
            checks=_linearizing_checks("task"),
        ),
        report=Report(caption=_design_caption, describe=_design_description, gains=pd_gains),
        backends=Backends(
            run_seconds_per_second=0.05,
            paths=ALL_PATHS,
            rows=kernel_law(
                "operational_space",
                lambda c: (*c.kp, *c.kd, c.damping, c.damping_band),
                variant=lambda rows: "operational_space_damped" if np.any(rows[:, 4] > 0) else "operational_space",
            ),
            vectorized=lambda s: {
                "kp": s.law.kp,
                "kd": s.law.kd,
                "damping": s.policy.damping,
                "damping_band": s.policy.band,
            },
        ),
    ),
    Kind(
        name="joint_computed_torque",
        title="joint-space computed torque",
        doc="Feedback linearization in joint space on the joint reference from inverse kinematics (sec. 8.5.2): "
        "e_q'' + K_D e_q' + K_P e_q = 0 with the exact model.",
        noun="the joint computed-torque controller",
        file=FileForm(
            settings=JointComputedTorqueSettings,
            keys=(WN_KEY, ZETA_KEY, kp_key("1/s^2"), kd_key("1/s"), ELBOW_KEY),
            example={"kp": [25.0, 36.0], "kd": [10.0, 12.0], "elbow": "up"},
            vary=JointComputedTorqueSettings.varied,
        ),
        builder=Builder(
            build=lambda s, *, arm_hat, reference: JointComputedTorqueController(
                arm_hat, reference, s.law.kp, s.law.kd, elbow=s.law.elbow
            ),
            builds=JointComputedTorqueController,
            planar=JOINT_LAW,
            features=gain_features,
        ),
        theory=Theory(
            summary="exact model: the joint closed form; a model mismatch: the joint forced equation, then tracking",
            checks=_linearizing_checks("joint"),
        ),
        report=Report(caption=_design_caption, describe=_design_description, gains=pd_gains),
        backends=Backends(
            run_seconds_per_second=0.05,
            paths=RUN_AND_BATCH,
            rows=kernel_law("joint_computed_torque", lambda c: (*c.kp, *c.kd, elbow_sign(c)), elbow=4),
        ),
    ),
)
