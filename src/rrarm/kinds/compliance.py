"""Compliance, impedance and admittance control against ``[environment]``'s walls (Siciliano et al., secs. 9.2-9.3):
their settings, their contact theory and rows.

Compliance control's steady state on the walls (x_inf, h_inf in closed form), impedance control's equation
M_d x~'' + K_D x~' + K_P x~ = h_e (or M_d B_A^-1 h_e without force measurement) at every sample, admittance
control's inner loop at every sample and its rest (:mod:`rrarm.analysis.interaction`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.interaction import (
    admittance_checks,
    compliance_checks,
    compliance_steady_state,
    impedance_checks,
    impedance_residual,
)
from ..control.controllers import OperationalSpacePDController
from ..control.interaction import (
    AdmittanceController,
    ComplianceController,
    ImpedanceController,
)
from .keys import FieldError, Key
from .pd import OperationalPDSettings
from .registry import Backends, Builder, ContactForce, FileForm, Kind, Report, Theory
from .shared import (
    RUN_AND_BATCH,
    Findings,
    continuous,
    exact_model,
    gain_features,
    gains_caption,
    given,
    interaction_law,
    kd_key,
    kernel_law,
    kp_key,
    law_default,
    normal_gain,
    pair_text,
    pd_gains,
    positive_pair,
    saturated,
    set_field,
)

__all__ = ["ComplianceSettings", "ImpedanceSettings", "AdmittanceSettings", "ROWS"]


def _compliant_frame_at_tip(model_rows, y0) -> np.ndarray:
    """The compliant frame at t = 0 at the tip, moving with it, by each run's model
    (:meth:`AdmittanceController.initial_state_at`), shape (N, 4): x_t [m], x_t' [m/s]."""
    l1, l2 = model_rows[:, 0], model_rows[:, 1]
    q1, q12, w1, w2 = y0[:, 0], y0[:, 0] + y0[:, 1], y0[:, 2], y0[:, 3]
    s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q12), np.cos(q12)
    return np.column_stack(
        [
            l1 * c1 + l2 * c12,
            l1 * s1 + l2 * s12,
            (-l1 * s1 - l2 * s12) * w1 + (-l2 * s12) * w2,
            (l1 * c1 + l2 * c12) * w1 + (l2 * c12) * w2,
        ]
    )


@dataclass(frozen=True)
class ComplianceSettings(OperationalPDSettings):
    """Compliance control: task stiffness kp [N/m] and damping kd [N s/m] of the PD; None: the law's defaults."""


@dataclass(frozen=True)
class ImpedanceSettings:
    """Impedance control: apparent mass md [kg], damping kd [N s/m], stiffness kp [N/m], and the force sensor."""

    md: tuple = (1.0, 1.0)
    kd: tuple = (40.0, 40.0)
    kp: tuple = (400.0, 400.0)
    force_measurement: bool = False

    def __post_init__(self):
        for name, unit in (("md", "kg"), ("kd", "N s/m"), ("kp", "N/m")):
            set_field(self, name, positive_pair(getattr(self, name), name, unit))
        if not isinstance(self.force_measurement, bool):
            raise FieldError("force_measurement", f"must be true or false, got {self.force_measurement!r}")


@dataclass(frozen=True)
class AdmittanceSettings:
    """Admittance control: the compliant frame's mass mt [kg], damping kdt [N s/m], stiffness kpt [N/m], and the
    inner motion loop's natural frequency wn [rad/s] and damping ratio zeta."""

    mt: tuple = (1.0, 1.0)
    kdt: tuple = (100.0, 100.0)
    kpt: tuple = (500.0, 500.0)
    wn: float = 30.0
    zeta: float = 1.0

    def __post_init__(self):
        for name, unit in (("mt", "kg"), ("kdt", "N s/m"), ("kpt", "N/m")):
            set_field(self, name, positive_pair(getattr(self, name), name, unit))
        for name, unit in (("wn", "rad/s"), ("zeta", "")):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise FieldError(name, f"must be > 0{' ' + unit if unit else ''}, got {value!r}")
            set_field(self, name, float(value))


def _compliance_checks(record, controller, result) -> Findings:
    # The law reads the joints only: the force sensor's noise leaves its rest where it was.
    noise = record.noise
    noisy = noise is not None and (any(noise.q_std) or any(noise.qd_std))
    return Findings(checks=tuple(compliance_checks(result, controller, exact_model=exact_model(record), noisy=noisy)))


def _impedance_checks(record, controller, result) -> Findings:
    return Findings(
        checks=tuple(
            impedance_checks(
                result,
                record.plant,
                controller,
                exact_model=exact_model(record),
                saturated=saturated(record, result),
                continuous=continuous(record),
            )
        )
    )


def _compliance_theory(record, controller, result):
    """h_inf on the walls in contact at the end, at every sample (a fixed reference)."""
    log = result.contact
    touching = [w for w, c in zip(log.environment.walls, log.contact[-1]) if c]
    _, h_inf = compliance_steady_state(controller.kp, controller.reference(result.t[-1])[0], touching)
    return ContactForce("h_inf, the rest in closed form", np.tile(h_inf, (result.t.size, 1)))


def _impedance_theory(record, controller, result):
    """The impedance equation's left side M_d x~'' + K_D x~' + K_P x~, which equals h_e with the sensor."""
    residual, _ = impedance_residual(result, record.plant, controller)
    if not controller.force_measurement:
        return None  # the equation's right side is M_d B_A^-1 h_e, not the force itself
    return ContactForce(
        "the impedance equation's left side, M_d x~'' + K_D x~' + K_P x~", result.contact.exerted_force + residual
    )


def _impedance_design(ctrl, wall) -> dict:
    """Along the wall's normal in contact: m_d x'' + (k_D + c) x' + (k_P + k) x = ..., with the sensor."""
    if not ctrl.force_measurement:
        return {
            "note": "without force measurement the apparent mass is M_d B_A^-1(q)'s: it depends on the "
            "configuration, so the contact's frequency does too"
        }
    md, kd, kp = (normal_gain(g, wall.normal) for g in (ctrl.md, ctrl.kd, ctrl.kp))
    stiffness = kp + wall.stiffness
    return {
        "wn_contact_rad_s": math.sqrt(stiffness / md),
        "zeta_contact": kd / (2.0 * math.sqrt(md * stiffness)),
        "zeta_contact_with_wall_damping": (kd + wall.damping) / (2.0 * math.sqrt(md * stiffness)),
    }


def _admittance_checks(record, controller, result) -> Findings:
    return Findings(
        checks=tuple(
            admittance_checks(
                result, record.plant, controller, exact_model=exact_model(record), saturated=saturated(record, result)
            )
        )
    )


def _admittance_design(ctrl, wall) -> dict:
    """Along the wall's normal in contact the tip follows the frame, M_t x'' + K_Dt x' + (K_Pt + k) x = ...:
    its natural frequency and damping ratio in contact, and the inner loop's."""
    mt, kdt, kpt = (normal_gain(g, wall.normal) for g in (ctrl.mt, ctrl.kdt, ctrl.kpt))
    stiffness = kpt + wall.stiffness
    return {
        "wn_contact_rad_s": math.sqrt(stiffness / mt),
        "zeta_contact": kdt / (2.0 * math.sqrt(mt * stiffness)),
        "inner_loop": {"wn_rad_s": ctrl.wn, "zeta": ctrl.zeta},
    }


#: This family's rows, in the order the registry lists them (:mod:`rrarm.kinds.controllers`).
ROWS = (
    Kind(
        name="compliance",
        title="compliance control (PD + gravity compensation)",
        doc="tau = N + J^T (K_P x~ - K_D x') on a fixed x_d (sec. 9.2.1): against elastic walls it rests at "
        "x_inf = (K_P + K)^-1 (K_P x_d + K x_r), exerting h_inf = K (K_P + K)^-1 K_P (x_d - x_r).",
        noun="the compliance controller",
        file=FileForm(
            settings=ComplianceSettings,
            keys=(
                kp_key("N/m", f"task stiffness K_P (default {law_default(OperationalSpacePDController, 'kp')[0]:g})"),
                kd_key("N s/m", f"task damping K_D (default {law_default(OperationalSpacePDController, 'kd')[0]:g})"),
            ),
            example={"kp": 400.0, "kd": 80.0},
        ),
        builder=Builder(
            build=lambda s, *, arm_hat, reference: ComplianceController(
                arm_hat, reference, **given(kp=s.law.kp, kd=s.law.kd)
            ),
            builds=ComplianceController,
            features=gain_features,
        ),
        theory=Theory(
            summary="at rest on the walls: x(T) = x_inf to 1 um and h(T) = h_inf to 1e-6, in closed form",
            checks=_compliance_checks,
            tracking=False,
            contact_force=_compliance_theory,
        ),
        report=Report(caption=gains_caption, gains=pd_gains),
        backends=Backends(
            run_seconds_per_second=0.065,
            paths=RUN_AND_BATCH,
            rows=kernel_law("operational_pd", lambda c: (*c.kp, *c.kd)),
        ),
    ),
    Kind(
        name="impedance",
        title="impedance control",
        doc="tau = B y + n (+ J^T h_e with force measurement), y = J^-1 M_d^-1 (M_d x_d'' + K_D x~' + K_P x~ - "
        "M_d J' q' (- h_e)) (sec. 9.3): M_d x~'' + K_D x~' + K_P x~ = M_d B_A^-1 h_e, or = h_e with the sensor.",
        noun="the impedance controller",
        file=FileForm(
            settings=ImpedanceSettings,
            keys=(
                Key("md", "pair_or_number", "diagonal of the apparent mass M_d", "kg", default=1.0, what="kg"),
                kd_key("N s/m", "diagonal of the damping K_D (default 40)"),
                kp_key("N/m", "diagonal of the stiffness K_P (default 400)"),
                Key(
                    "force_measurement",
                    "boolean",
                    "whether the law reads the force sensor at the tip",
                    default=False,
                    what="true or false",
                ),
            ),
            example={"md": 1.0, "kd": 40.0, "kp": 400.0, "force_measurement": True},
        ),
        builder=Builder(
            build=lambda s, *, arm_hat, reference: ImpedanceController(
                arm_hat, reference, s.law.md, s.law.kd, s.law.kp, force_measurement=s.law.force_measurement
            ),
            builds=ImpedanceController,
            features=lambda law: (
                {"per_axis_gains"} if len({*law.md}) > 1 or len({*law.kd}) > 1 or len({*law.kp}) > 1 else set()
            ),
        ),
        theory=Theory(
            summary="the impedance equation's residual at every sample to 1e-9 of its largest term (exact model)",
            checks=_impedance_checks,
            tracking=False,
            contact_force=_impedance_theory,
            contact_design=_impedance_design,
        ),
        report=Report(
            gains=pd_gains,
            caption=lambda c: (
                f"M_d = {pair_text(c.md)} kg, K_D = {pair_text(c.kd)} N s/m, K_P = {pair_text(c.kp)} N/m, "
                f"{'with' if c.force_measurement else 'without'} force measurement"
            ),
            describe=lambda c: {
                "md_kg": list(c.md),
                "kd_n_s_m": list(c.kd),
                "kp_n_m": list(c.kp),
                "force_measurement": c.force_measurement,
            },
        ),
        backends=Backends(
            run_seconds_per_second=0.1,
            paths=RUN_AND_BATCH,
            rows=interaction_law("impedance", lambda c: (*c.md, *c.kd, *c.kp, 1.0 if c.force_measurement else 0.0)),
        ),
    ),
    Kind(
        name="admittance",
        title="admittance control (compliant frame + inner motion loop)",
        doc="M_t x~'' + K_Dt x~' + K_Pt x~ = h_e, x~ = x_d - x_t, moves a compliant frame x_t; tau = B J^-1 (a - "
        "J' q') + C q' + N + J^T h_e with a = x_t'' + K_D (x_t' - x') + K_P (x_t - x) tracks it (sec. 9.3): "
        "e = x_t - x obeys e'' + K_D e' + K_P e = 0, and on elastic walls the tip rests at "
        "(K_Pt + K)^-1 (K_Pt x_d + K x_r).",
        noun="the admittance controller",
        file=FileForm(
            settings=AdmittanceSettings,
            keys=(
                Key("mt", "pair_or_number", "diagonal of the compliant frame's mass M_t", "kg", default=1.0, what="kg"),
                Key(
                    "kdt",
                    "pair_or_number",
                    "diagonal of the compliant frame's damping K_Dt",
                    "N s/m",
                    default=100.0,
                    what="N s/m",
                ),
                Key(
                    "kpt",
                    "pair_or_number",
                    "diagonal of the compliant frame's stiffness K_Pt",
                    "N/m",
                    default=500.0,
                    what="N/m",
                ),
                Key(
                    "wn",
                    "number",
                    "the inner motion loop's natural frequency (K_P = wn^2)",
                    "rad/s",
                    default=30.0,
                    what="rad/s, > 0",
                ),
                Key(
                    "zeta",
                    "number",
                    "the inner motion loop's damping ratio (K_D = 2 zeta wn)",
                    "",
                    default=1.0,
                    what="> 0",
                ),
            ),
            example={"mt": 1.0, "kdt": 100.0, "kpt": 500.0, "wn": 30.0, "zeta": 1.0},
        ),
        builder=Builder(
            build=lambda s, *, arm_hat, reference: AdmittanceController(
                arm_hat, reference, s.law.mt, s.law.kdt, s.law.kpt, s.law.wn, s.law.zeta
            ),
            builds=AdmittanceController,
            features=lambda law: (
                {"per_axis_gains"} if len({*law.mt}) > 1 or len({*law.kdt}) > 1 or len({*law.kpt}) > 1 else set()
            ),
            sampled_control=False,
        ),
        theory=Theory(
            summary="the inner loop's equation at every sample to 1e-9 of its largest term (exact model); at rest on the walls "
            "x(T) = x_inf to 1 um and h(T) = h_inf to 1e-6, compliance control's closed form with K_Pt",
            checks=_admittance_checks,
            tracking=False,
            contact_force=_compliance_theory,
            contact_design=_admittance_design,
        ),
        report=Report(
            gains=lambda c: (c.kp, None),
            caption=lambda c: (
                f"M_t = {pair_text(c.mt)} kg, K_Dt = {pair_text(c.kdt)} N s/m, K_Pt = {pair_text(c.kpt)} "
                f"N/m; inner loop wn = {c.wn:g} rad/s, zeta = {c.zeta:g}"
            ),
            describe=lambda c: {
                "mt_kg": list(c.mt),
                "kdt_n_s_m": list(c.kdt),
                "kpt_n_m": list(c.kpt),
                "wn_rad_s": c.wn,
                "zeta": c.zeta,
            },
        ),
        backends=Backends(
            run_seconds_per_second=0.09,
            paths=RUN_AND_BATCH,
            rows=interaction_law(
                "admittance",
                lambda c: (*c.mt, *c.kdt, *c.kpt, *c.inner_gains),
                states=4,
                initial_state=_compliant_frame_at_tip,
            ),
        ),
    ),
)
