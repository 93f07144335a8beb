"""Direct force control and hybrid force/motion control against ``[environment]``'s walls (Siciliano et al.,
secs. 9.4 and 9.7): their settings, their contact theory and rows.

Direct force control's Routh-Hurwitz limit and rest, hybrid control's force and motion error equations at every
sample and its release from the wall (:mod:`rrarm.analysis.interaction`, :mod:`rrarm.analysis.hybrid`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.hybrid import hybrid_checks, hybrid_force_in_closed_form
from ..analysis.interaction import controlled_wall, force_control_checks
from ..control.controllers import DEFAULT_DAMPING_RATIO, DEFAULT_NATURAL_FREQUENCY
from ..control.interaction import (
    INNER_LOOPS,
    ForceController,
    HybridController,
    force_loop_routh,
)
from .keys import FieldError, Key
from .registry import Backends, Builder, ContactForce, FileForm, Kind, Report, Theory
from .shared import (
    RUN_AND_BATCH,
    Findings,
    exact_model,
    interaction_law,
    pd_gains,
    positive_pair,
    saturated,
    set_field,
)

__all__ = ["ForceSettings", "HybridSettings", "ROWS"]


def _hybrid_row(ctrl) -> tuple:
    """Hybrid control's row in the batch: its gains, f_d, normal, and its model of the wall (none: k = 0)."""
    point, stiffness = (ctrl.wall.point, ctrl.wall.stiffness) if ctrl.wall is not None else ((0.0, 0.0), 0.0)
    return (*ctrl.motion_gains, *ctrl.force_gains, ctrl.force, *ctrl.normal, *point, stiffness)


def _hybrid_switches(ctrl, duration: float) -> tuple:
    """Where hybrid control switches between motion and force control, and each segment's phase (1: force)."""
    segments = ctrl.segments(duration)
    return (
        np.array([start for start, _, _ in segments[1:]]),
        np.array([1.0 if law.phase == "force" else 0.0 for _, _, law in segments]),
    )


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


def _force_checks(record, controller, result) -> Findings:
    return Findings(checks=tuple(force_control_checks(result, controller, exact_model=exact_model(record))))


def _force_theory(record, controller, result):
    """f_inf along -n (h_e = f_inf (-n) at rest): what the force loop brings the pressing force to."""
    wall = controlled_wall(result.contact.environment, controller.normal)
    if wall is None:
        return None
    _, force = controller.steady_state(wall)
    return ContactForce(
        "f_inf, the rest the force loop comes to",
        np.tile(-force * np.asarray(controller.normal), (result.t.size, 1)),
        set_point=controller.force,
    )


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
    return ContactForce(
        "the force and motion loops' closed forms", hybrid_force_in_closed_form(result, law), set_point=law.force
    )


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
        backends=Backends(
            run_seconds_per_second=0.085,
            paths=RUN_AND_BATCH,
            rows=interaction_law(
                "force_control",
                lambda c: (
                    c.force,
                    c.md,
                    c.kd,
                    c.kp,
                    c.kf,
                    c.ki,
                    *c.normal,
                    1.0 if c.inner_loop == "velocity" else 0.0,
                ),
                states=1,
                initial_state=lambda model_rows, y0: np.zeros((model_rows.shape[0], 1)),
            ),
        ),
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
        backends=Backends(
            run_seconds_per_second=0.13,
            paths=RUN_AND_BATCH,
            rows=interaction_law("hybrid", _hybrid_row, switches=_hybrid_switches, models_walls=True),
        ),
    ),
)
