"""Interaction control against ``[environment]``'s walls (Siciliano et al., ch. 9): compliance, impedance,
admittance, direct force and hybrid force/motion control, their settings, their contact theory and rows.

Compliance control's steady state on the walls (x_inf, h_inf in closed form), impedance control's equation
M_d x~'' + K_D x~' + K_P x~ = h_e (or M_d B_A^-1 h_e without force measurement) at every sample, admittance
control's inner loop at every sample and its rest, direct force control's Routh-Hurwitz limit and rest,
hybrid control's force and motion error equations at every sample and its release from the wall
(:mod:`rrarm.analysis.interaction`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.interaction import (
    admittance_checks,
    compliance_checks,
    compliance_steady_state,
    controlled_wall,
    force_control_checks,
    hybrid_checks,
    hybrid_force_in_closed_form,
    impedance_checks,
    impedance_residual,
)
from ..control.controllers import DEFAULT_DAMPING_RATIO, DEFAULT_NATURAL_FREQUENCY, OperationalSpacePDController
from ..control.interaction import (
    INNER_LOOPS,
    AdmittanceController,
    ComplianceController,
    ForceController,
    HybridController,
    ImpedanceController,
    force_loop_routh,
)
from .keys import FieldError, Key
from .pd import OperationalPDSettings
from .registry import RUN_COMMAND, Backends, Builder, FileForm, Kind, Report, Theory
from .shared import (
    Findings,
    continuous,
    exact_model,
    gain_features,
    gains_caption,
    given,
    kd_key,
    kp_key,
    law_default,
    normal_gain,
    pair_text,
    pd_gains,
    positive_pair,
    saturated,
    set_field,
)

__all__ = ["ComplianceSettings", "ImpedanceSettings", "ForceSettings", "AdmittanceSettings", "HybridSettings", "ROWS"]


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


def _check_normal_and_force(settings):
    """A force law's ``normal`` (normalized in place) and ``force`` f_d >= 0 (pressing, never pulling)."""
    normal = positive_pair(settings.normal, "normal", "", positive=False)
    if not math.hypot(*normal) > 0.0:
        raise FieldError("normal", f"must be a non-zero direction, got {list(settings.normal)}")
    set_field(settings, "normal", tuple(v / math.hypot(*normal) for v in normal))
    if not (math.isfinite(settings.force) and settings.force >= 0.0):
        raise FieldError(
            "force", f"must be >= 0 N: the tip presses on the wall, it cannot pull it (got {settings.force!r})"
        )


@dataclass(frozen=True)
class ForceSettings:
    """Direct force control: the force f_d [N] along the wall's normal, the inner loop and the force loop's gains."""

    normal: tuple = (-1.0, 0.0)
    force: float = 10.0
    md: float = 1.0
    kd: float = 60.0
    kp: float = 900.0
    kf: float = 0.0
    ki: float = 1e-3
    allow_unstable: bool = False
    inner_loop: str = "position"

    def __post_init__(self):
        _check_normal_and_force(self)
        for name, unit, strict in (
            ("md", "kg", True),
            ("kd", "N s/m", True),
            ("kp", "N/m", True),
            ("kf", "m/N", False),
            ("ki", "m/(N s)", False),
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and (value > 0.0 if strict else value >= 0.0)):
                raise FieldError(name, f"must be {'>' if strict else '>='} 0 {unit}, got {value!r}")
            set_field(self, name, float(value))
        if self.inner_loop not in INNER_LOOPS:
            raise FieldError(
                "inner_loop", f"must be one of {', '.join(repr(v) for v in INNER_LOOPS)}, got {self.inner_loop!r}"
            )
        if self.inner_loop == "velocity" and self.kf == 0.0:
            raise FieldError(
                "kf",
                "must be > 0 m/N with the inner velocity loop: without position feedback only k_F "
                "holds the force (k_D k_F > m_d k_I)",
            )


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


@dataclass(frozen=True)
class HybridSettings:
    """Hybrid force/motion control: the wall's normal, the force f_d [N] to wipe with, and both loops' design."""

    normal: tuple = (-1.0, 0.0)
    force: float = 10.0
    wn: float = DEFAULT_NATURAL_FREQUENCY
    zeta: float = DEFAULT_DAMPING_RATIO
    force_wn: float = 30.0
    force_zeta: float = 1.0

    def __post_init__(self):
        _check_normal_and_force(self)
        for name, unit in (("wn", "rad/s"), ("zeta", ""), ("force_wn", "rad/s"), ("force_zeta", "")):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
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
    return "h_inf in closed form", np.tile(h_inf, (result.t.size, 1))


def _impedance_theory(record, controller, result):
    """The impedance equation's left side M_d x~'' + K_D x~' + K_P x~, which equals h_e with the sensor."""
    residual, _ = impedance_residual(result, record.plant, controller)
    if not controller.force_measurement:
        return None  # the equation's right side is M_d B_A^-1 h_e, not the force itself
    return "M_d x~'' + K_D x~' + K_P x~", result.contact.exerted_force + residual


def _force_checks(record, controller, result) -> Findings:
    return Findings(checks=tuple(force_control_checks(result, controller, exact_model=exact_model(record))))


def _force_theory(record, controller, result):
    """f_inf along -n (h_e = f_inf (-n) at rest): what the force loop brings the pressing force to."""
    wall = controlled_wall(result.contact.environment, controller.normal)
    if wall is None:
        return None
    _, force = controller.steady_state(wall)
    return "f_inf in closed form", np.tile(-force * np.asarray(controller.normal), (result.t.size, 1))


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


def _force_design(ctrl, wall) -> dict:
    """The force loop on the wall: its Routh-Hurwitz ratio, the largest stable k_I, the rest it comes to."""
    if not np.allclose(wall.normal, ctrl.normal, rtol=0.0, atol=1e-12):
        return {"note": "not the wall the force is controlled on"}
    stable, unstable = force_loop_routh(ctrl.md, ctrl.kd, ctrl.kf, ctrl.ki, wall.stiffness, ctrl.inner_loop)
    x_inf, f_inf = ctrl.steady_state(wall)
    return {
        "routh_ratio": unstable / stable,
        "ki_limit_m_n_s": stable / (ctrl.md * wall.stiffness),
        "dominant_rate_1_s": ctrl.dominant_rate(wall),
        "steady_force_n": f_inf,
        "steady_position_m": [float(v) for v in x_inf],
    }


def _wall_premise(law, environment):
    """A force law needs a wall with its normal."""
    if controlled_wall(environment, law.normal) is None:
        return "normal", (
            f"no wall of [[environment.walls]] has the normal {list(law.normal)} the force is "
            "controlled along: give the pressed wall's outward normal"
        )
    return None


def _force_premise(law, environment):
    """A force law needs a wall with its normal, and a stable force loop on it unless allow_unstable."""
    missing = _wall_premise(law, environment)
    if missing is not None:
        return missing
    wall = controlled_wall(environment, law.normal)
    stable, unstable = force_loop_routh(law.md, law.kd, law.kf, law.ki, wall.stiffness, law.inner_loop)
    if stable <= unstable and not law.allow_unstable:
        limit = stable / (law.md * wall.stiffness)
        side = "k_D k_F k" if law.inner_loop == "velocity" else "k_D (1 + k_F k)"
        return "ki", (
            f"the force loop is beyond its stability limit on the wall (k = {wall.stiffness:g} N/m): "
            f"Routh-Hurwitz needs {side} = {stable:.4g} > m_d k_I k = {unstable:.4g}; lower ki below "
            f"{limit:.3g} m/(N s), or set allow_unstable = true to run it anyway"
        )
    return None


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


def _bound_hybrid(controller, result):
    """The hybrid law bound to the run's wall with its normal, as the simulation bound it."""
    return controller.with_environment(result.contact.environment) if result.contact is not None else controller


def _hybrid_checks(record, controller, result) -> Findings:
    return Findings(
        checks=tuple(
            hybrid_checks(
                result,
                record.plant,
                _bound_hybrid(controller, result),
                exact_model=exact_model(record),
                saturated=saturated(record, result),
            )
        )
    )


def _hybrid_theory(record, controller, result):
    """The force the two loops' closed forms give, segment by segment (exact model: the decoupling's premise)."""
    law = _bound_hybrid(controller, result)
    if law.wall is None or not exact_model(record):
        return None
    return "closed form of e_f / e_n", hybrid_force_in_closed_form(result, law)


def _hybrid_design(ctrl, wall) -> dict:
    """Both loops' characteristic polynomials, and the force loop's premise: the law's model of k is the wall's."""
    if not np.allclose(wall.normal, ctrl.normal, rtol=0.0, atol=1e-12):
        return {"note": "not the wall the force is controlled on"}
    kpf, kdf = ctrl.force_gains
    kp, kd = ctrl.motion_gains
    return {
        "force_loop": {"k_pf_1_s2": kpf, "k_df_1_s": kdf, "wn_rad_s": ctrl.force_wn, "zeta": ctrl.force_zeta},
        "motion_loop": {"kp_1_s2": kp, "kd_1_s": kd, "wn_rad_s": ctrl.wn, "zeta": ctrl.zeta},
        "wipe_penetration_m": ctrl.force / wall.stiffness,
        "wipe_force_n": ctrl.force,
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
        backends=Backends(paths=frozenset({RUN_COMMAND})),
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
        backends=Backends(paths=frozenset({RUN_COMMAND})),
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
        backends=Backends(paths=frozenset({RUN_COMMAND})),
    ),
    Kind(
        name="force_control",
        title="direct force control (inner position loop, PI on the force)",
        doc="x_F = x_d - (k_F e_f + k_I integral e_f) n, e_f = f_d - f; tau = B y + n + J^T h_e, y = J^-1 (x_d'' + "
        "M_d^-1 (K_D (x_d' - x') + K_P (x_F - x)) - J' q') (sec. 9.4.1): at rest f = f_d, the tip f_d / k inside "
        "the wall; stable iff k_D (1 + k_F k) > m_d k_I k.",
        noun="the force controller",
        file=FileForm(
            settings=ForceSettings,
            keys=(
                Key(
                    "normal",
                    "pair",
                    "the pressed wall's outward normal, along which the force is controlled",
                    "",
                    default=(-1.0, 0.0),
                    what="a direction (x, y)",
                ),
                Key(
                    "force",
                    "number",
                    "f_d, the normal force to press with (>= 0: pressing, never pulling)",
                    "N",
                    default=10.0,
                    what="N, >= 0",
                ),
                Key("md", "number", "the inner loop's apparent mass M_d", "kg", default=1.0, what="kg, > 0"),
                Key("kd", "number", "the inner loop's damping K_D", "N s/m", default=60.0, what="N s/m, > 0"),
                Key("kp", "number", "the inner loop's stiffness K_P", "N/m", default=900.0, what="N/m, > 0"),
                Key("kf", "number", "k_F, the force loop's proportional gain", "m/N", default=0.0, what="m/N, >= 0"),
                Key(
                    "ki",
                    "number",
                    "k_I, the force loop's integral gain (0: P only)",
                    "m/(N s)",
                    default=1e-3,
                    what="m/(N s), >= 0",
                ),
                Key(
                    "allow_unstable",
                    "boolean",
                    "run a force loop beyond its Routh-Hurwitz limit anyway",
                    default=False,
                    what="true or false",
                ),
                Key(
                    "inner_loop",
                    "string",
                    "the inner loop along the normal: a position loop the force moves the target "
                    "of (sec. 9.4.1), or a velocity loop, the position feedback removed (sec. 9.4.2)",
                    default="position",
                    choices=INNER_LOOPS,
                    what="the inner loop",
                ),
            ),
            example={
                "normal": [-1.0, 0.0],
                "force": 10.0,
                "md": 1.0,
                "kd": 60.0,
                "kp": 900.0,
                "kf": 0.0,
                "ki": 1e-3,
                "allow_unstable": False,
                "inner_loop": "position",
            },
        ),
        builder=Builder(
            build=lambda s, *, arm_hat, reference: ForceController(
                arm_hat,
                reference,
                s.law.normal,
                s.law.force,
                s.law.md,
                s.law.kd,
                s.law.kp,
                s.law.kf,
                s.law.ki,
                inner_loop=s.law.inner_loop,
            ),
            builds=ForceController,
            sampled_control=False,
        ),
        theory=Theory(
            summary="the force loop's Routh-Hurwitz ratio below 1; at rest f(T) = f_inf (f_d with an integral) to 1e-6 "
            "and x(T) = x_inf to 1 um",
            checks=_force_checks,
            tracking=False,
            premise=_force_premise,
            contact_force=_force_theory,
            contact_design=_force_design,
        ),
        report=Report(
            gains=pd_gains,
            caption=lambda c: (
                f"f_d = {c.force:g} N, k_F = {c.kf:g} m/N, k_I = {c.ki:g} m/(N s); inner {c.inner_loop} loop "
                f"M_d = {c.md:g} kg, "
                f"K_D = {c.kd:g} N s/m, K_P = {c.kp:g} N/m"
            ),
            describe=lambda c: {
                "normal": list(c.normal),
                "force_n": c.force,
                "md_kg": c.md,
                "kd_n_s_m": c.kd,
                "kp_n_m": c.kp,
                "kf_m_n": c.kf,
                "ki_m_n_s": c.ki,
                "inner_loop": c.inner_loop,
            },
        ),
        backends=Backends(paths=frozenset({RUN_COMMAND})),
    ),
    Kind(
        name="hybrid",
        title="hybrid force/motion control",
        doc="tau = B J^-1 (a - J' q') + C q' + N + J^T h_e; where the reference lies beyond the wall, t'a tracks it "
        "along the wall and n'a = (k_Df f' - k_Pf (f_d - f)) / k drives the elastic force f = k delta to f_d, "
        "elsewhere a = x_d'' + K_D e' + K_P e (sec. 9.7): e_f'' + k_Df e_f' + k_Pf e_f = 0 on the wall, "
        "e_t'' + K_D e_t' + K_P e_t = 0 along it, e'' + K_D e' + K_P e = 0 off it.",
        noun="the hybrid controller",
        file=FileForm(
            settings=HybridSettings,
            keys=(
                Key(
                    "normal",
                    "pair",
                    "the wiped wall's outward normal: force control along it, motion along the wall",
                    "",
                    default=(-1.0, 0.0),
                    what="a direction (x, y)",
                ),
                Key(
                    "force",
                    "number",
                    "f_d, the normal force to wipe with (>= 0: pressing, never pulling)",
                    "N",
                    default=10.0,
                    what="N, >= 0",
                ),
                Key(
                    "wn",
                    "number",
                    "the motion loop's natural frequency (K_P = wn^2)",
                    "rad/s",
                    default=DEFAULT_NATURAL_FREQUENCY,
                    what="rad/s, > 0",
                ),
                Key(
                    "zeta",
                    "number",
                    "the motion loop's damping ratio (K_D = 2 zeta wn)",
                    "",
                    default=DEFAULT_DAMPING_RATIO,
                    what="> 0",
                ),
                Key(
                    "force_wn",
                    "number",
                    "the force loop's natural frequency (k_Pf = force_wn^2)",
                    "rad/s",
                    default=30.0,
                    what="rad/s, > 0",
                ),
                Key(
                    "force_zeta",
                    "number",
                    "the force loop's damping ratio (k_Df = 2 force_zeta force_wn)",
                    "",
                    default=1.0,
                    what="> 0",
                ),
            ),
            example={"normal": [-1.0, 0.0], "force": 10.0, "wn": 5.0, "zeta": 1.0, "force_wn": 30.0, "force_zeta": 1.0},
        ),
        builder=Builder(
            build=lambda s, *, arm_hat, reference: HybridController(
                arm_hat, reference, s.law.normal, s.law.force, s.law.wn, s.law.zeta, s.law.force_wn, s.law.force_zeta
            ),
            builds=HybridController,
            sampled_control=False,
        ),
        theory=Theory(
            summary="the force error's and the motion error's equations at every sample to 1e-9 of their largest term, and "
            "each release from the wall at its closed-form instant to 1 us (exact model)",
            checks=_hybrid_checks,
            tracking=False,
            premise=_wall_premise,
            contact_force=_hybrid_theory,
            contact_design=_hybrid_design,
        ),
        report=Report(
            caption=lambda c: (
                f"f_d = {c.force:g} N; force loop wn = {c.force_wn:g} rad/s, zeta = {c.force_zeta:g}; "
                f"motion loop wn = {c.wn:g} rad/s, zeta = {c.zeta:g}"
            ),
            describe=lambda c: {
                "normal": list(c.normal),
                "force_n": c.force,
                "wn_rad_s": c.wn,
                "zeta": c.zeta,
                "force_wn_rad_s": c.force_wn,
                "force_zeta": c.force_zeta,
            },
        ),
        backends=Backends(paths=frozenset({RUN_COMMAND})),
    ),
)
