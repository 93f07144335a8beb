"""The PD laws with gravity compensation, in the task space (Jacobian transpose, sec. 8.6.1) and in joint
space (sec. 8.4): no dynamics cancelled, so no closed-form error dynamics; tracking alone judges them."""

from __future__ import annotations

from dataclasses import dataclass

from ..control.controllers import JointPDController, OperationalSpacePDController
from .registry import Backends, Builder, FileForm, Kind, Report, Theory
from .redundancy import PD_GRAVITY_LAW
from .shared import (
    ELBOW_KEY,
    RUN_AND_BATCH,
    Findings,
    check_elbow,
    elbow_sign,
    gain_features,
    gains_caption,
    given,
    kd_key,
    kernel_law,
    kp_key,
    law_default,
    pair_text,
    pd_gains,
    positive_pair,
    set_field,
)

__all__ = ["OperationalPDSettings", "JointPDSettings", "ROWS"]


@dataclass(frozen=True)
class OperationalPDSettings:
    """Jacobian-transpose PD: task stiffness kp [N/m] and damping kd [N s/m]; None: the law's defaults."""

    kp: tuple | None = None
    kd: tuple | None = None

    def __post_init__(self):
        for name, unit in (("kp", self._units[0]), ("kd", self._units[1])):
            if getattr(self, name) is not None:
                set_field(self, name, positive_pair(getattr(self, name), name, unit))

    _units = ("N/m", "N s/m")


@dataclass(frozen=True)
class JointPDSettings(OperationalPDSettings):
    """Joint PD: joint stiffness kp [N m/rad], damping kd [N m s/rad], the inverse-kinematics branch."""

    elbow: str = "up"
    _units = ("N m/rad", "N m s/rad")

    def __post_init__(self):
        super().__post_init__()
        check_elbow(self.elbow)


def _tracking_only(record, controller, result) -> Findings:
    return Findings()


#: This family's rows, in the order the registry lists them (:mod:`rrarm.kinds.controllers`).
ROWS = (
    Kind(
        name="operational_pd",
        title="Jacobian-transpose PD + gravity compensation",
        doc="tau = N + J^T (K_P e + K_D e') (sec. 8.6.1): no dynamics cancelled, so no closed-form error dynamics.",
        noun="the Jacobian-transpose PD controller",
        file=FileForm(
            settings=OperationalPDSettings,
            keys=(
                kp_key("N/m", f"task stiffness (default {law_default(OperationalSpacePDController, 'kp')[0]:g})"),
                kd_key("N s/m", f"task damping (default {law_default(OperationalSpacePDController, 'kd')[0]:g})"),
            ),
            example={"kp": [400.0, 400.0], "kd": [80.0, 80.0]},
        ),
        builder=Builder(
            build=lambda s, *, arm_hat, reference: OperationalSpacePDController(
                arm_hat, reference, **given(kp=s.law.kp, kd=s.law.kd)
            ),
            builds=OperationalSpacePDController,
            features=gain_features,
        ),
        theory=Theory(summary="tracking only", checks=_tracking_only),
        report=Report(caption=gains_caption, gains=pd_gains),
        backends=Backends(
            run_seconds_per_second=0.1, paths=RUN_AND_BATCH, rows=kernel_law("operational_pd", lambda c: (*c.kp, *c.kd))
        ),
    ),
    Kind(
        name="joint_pd",
        title="joint PD + gravity compensation",
        doc="tau = N + K_P e_q + K_D e_q' on the joint reference (sec. 8.4): no closed-form error dynamics.",
        noun="the joint PD controller",
        file=FileForm(
            settings=JointPDSettings,
            keys=(
                kp_key("N m/rad", f"joint stiffness (default {pair_text(law_default(JointPDController, 'kp'))})"),
                kd_key("N m s/rad", f"joint damping (default {pair_text(law_default(JointPDController, 'kd'))})"),
                ELBOW_KEY,
            ),
            example={"kp": [200.0, 100.0], "kd": [40.0, 20.0], "elbow": "up"},
        ),
        builder=Builder(
            build=lambda s, *, arm_hat, reference: JointPDController(
                arm_hat, reference, elbow=s.law.elbow, **given(kp=s.law.kp, kd=s.law.kd)
            ),
            builds=JointPDController,
            planar=PD_GRAVITY_LAW,
            features=gain_features,
        ),
        theory=Theory(summary="tracking only", checks=_tracking_only),
        report=Report(caption=gains_caption, describe=lambda ctrl: {"elbow": ctrl.elbow}, gains=pd_gains),
        backends=Backends(
            run_seconds_per_second=0.06,
            paths=RUN_AND_BATCH,
            rows=kernel_law("joint_pd", lambda c: (*c.kp, *c.kd, elbow_sign(c)), elbow=4),
        ),
    ),
)
