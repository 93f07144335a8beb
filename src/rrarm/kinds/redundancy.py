"""What a scenario says about an arm's spare joints: ``[controller.redundancy]``, and the n-link form of the laws.

An arm of 3 to 7 links (``[[arm.links]]`` or a preset) has n - 2 joints the tip task leaves free. A controller
kind that runs on such an arm says so in its row (:attr:`rrarm.kinds.registry.Builder.planar`): how its settings,
the arm and the tip reference become an n-link law of :mod:`rrarm.control`, given the table below. The
table's keys mean what the library's do (:class:`rrarm.RedundantTaskController`, :class:`rrarm.ClikSettings`):
the torque-level resolution (``compensation``) and its null-space command u = k0 grad w - k_N q', or, for the
joint-space laws, the closed-loop inverse kinematics that turns the tip path into the joint path they track.
On a two-link arm the table is refused: it has no spare joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..control.clik import INVERSES
from ..control.objectives import SECONDARY_OBJECTIVES
from ..control.redundant import COMPENSATIONS
from .keys import FieldError, Key
from .registry import PlanarForm

__all__ = [
    "RedundancySettings",
    "REDUNDANCY_KEYS",
    "TORQUE_LEVEL_KEYS",
    "PATH_KEYS",
    "refuse_non_default",
    "TASK_LAW",
    "SLIDING_LAW",
    "JOINT_LAW",
    "PD_GRAVITY_LAW",
    "ADAPTIVE_JOINT_LAW",
]

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class RedundancySettings:
    """``[controller.redundancy]``: what an n-link law does with the spare joints.

    Parameters
    ----------
    compensation : {"joint_space", "khatib", "pseudo_inverse"}
        The torque-level resolution of the task (:class:`rrarm.RedundantTaskController`).
    secondary : {"manipulability", "joint_range", "posture"} or None
        The objective w the spare joints climb.
    k0 : float
        Its gain, >= 0 (> 0 with an objective): [N m per unit of grad w] for a torque-level law under
        ``"khatib"`` or ``"joint_space"``, [rad/s^2 per unit] under ``"pseudo_inverse"``, [rad/s per unit] in the
        joint-space laws' inverse kinematics.
    null_damping : float
        k_N >= 0 of the torque-level laws' -k_N q' [N m s/rad], or [1/s] under ``"pseudo_inverse"``.
    posture : tuple of float or None
        q_posture [rad] of the ``"posture"`` objective, one angle per joint.
    inverse : {"pseudo_inverse", "damped", "transpose"}
        The inverse kinematics' inverse of J (the joint-space laws).
    clik_gain : float
        K [1/s] > 0 of the inverse kinematics' tip error.
    clik_damping : float
        lambda [m] of its ``"damped"`` inverse.

    Raises
    ------
    FieldError
        An unknown compensation, objective or inverse, a gain that is negative or not finite.
    """

    compensation: str = "joint_space"
    secondary: str | None = None
    k0: float = 0.0
    null_damping: float = 0.0
    posture: tuple | None = None
    inverse: str = "pseudo_inverse"
    clik_gain: float = 100.0
    clik_damping: float = 0.0

    def __post_init__(self):
        for name, choices in (("compensation", COMPENSATIONS), ("inverse", INVERSES)):
            if getattr(self, name) not in choices:
                raise FieldError(name, f"must be one of {', '.join(map(repr, choices))}, got {getattr(self, name)!r}")
        if self.secondary is not None and self.secondary not in SECONDARY_OBJECTIVES:
            raise FieldError("secondary", f"must be one of {', '.join(map(repr, SECONDARY_OBJECTIVES))}")
        for name in ("k0", "null_damping", "clik_damping"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise FieldError(name, f"must be a finite number >= 0, got {value!r}")
        if not (math.isfinite(self.clik_gain) and self.clik_gain > 0.0):
            raise FieldError("clik_gain", f"must be a finite number > 0 1/s, got {self.clik_gain!r}")


#: ``[controller.redundancy]``'s keys, each setting a field of :class:`RedundancySettings`.
REDUNDANCY_KEYS = (
    Key(
        "compensation",
        "string",
        "how a task-space law resolves the tip task on n joints: the bias h = C q' + N + F compensated in joint "
        "space, only its task part (Khatib's: the null space feels gravity), or resolved accelerations "
        "B (J^+ a + (I - J^+ J) u) + h",
        default="joint_space",
        choices=COMPENSATIONS,
        what="the resolution of the task",
    ),
    Key(
        "secondary",
        "string",
        "the objective w the spare joints climb (default: none)",
        choices=SECONDARY_OBJECTIVES,
        what="a secondary objective",
    ),
    Key(
        "k0",
        "number",
        "its gain, > 0 with an objective: N m per unit of grad w (rad/s^2 under pseudo_inverse, rad/s in a "
        "joint-space law's inverse kinematics)",
        default=0.0,
        what="the objective's gain, >= 0",
    ),
    Key(
        "null_damping",
        "number",
        "k_N of the null-space command -k_N q' (1/s under pseudo_inverse)",
        "N m s/rad",
        default=0.0,
        what="null-space damping, >= 0",
    ),
    Key(
        "posture_deg",
        "joint_values",
        'q_posture of secondary = "posture", one angle per joint',
        "deg",
        field="posture",
        scale=_DEG,
        what="the posture's joint angles, deg",
    ),
    Key(
        "posture_rad",
        "joint_values",
        "as posture_deg",
        "rad",
        field="posture",
        what="the posture's joint angles, rad",
    ),
    Key(
        "inverse",
        "string",
        "a joint-space law's inverse kinematics (sec. 3.7): J's inverse",
        default="pseudo_inverse",
        choices=INVERSES,
        what="the inverse kinematics' inverse of J",
    ),
    Key(
        "clik_gain",
        "number",
        "the inverse kinematics' gain K on the tip error",
        "1/s",
        default=100.0,
        what="1/s, > 0",
    ),
    Key(
        "clik_damping",
        "number",
        'lambda of inverse = "damped"',
        "m",
        default=0.0,
        what="m, > 0 with the damped inverse",
    ),
)
#: The keys of the torque-level resolution (a task-space law's), and of the joint-space laws' inverse kinematics.
TORQUE_LEVEL_KEYS = ("compensation", "null_damping")
PATH_KEYS = ("inverse", "clik_gain", "clik_damping")


def refuse_non_default(settings, fields, reason: str) -> None:
    """Raise :class:`FieldError` on the first of ``fields`` whose value is not its default, saying ``reason``.

    Parameters
    ----------
    settings : dataclass instance
        A kind's settings (or :class:`RedundancySettings`).
    fields : sequence of str
        Fields that have no meaning on the arm at hand.
    reason : str
        Why, completing "<field> ...".
    """
    defaults = type(settings)()
    for name in fields:
        if getattr(settings, name) != getattr(defaults, name):
            raise FieldError(name, reason)


_TORQUE_LEVEL_ONLY = (
    "is the torque-level resolution of a task-space law; a joint-space law tracks the joint path of the inverse "
    "kinematics ([controller.redundancy] inverse, clik_gain, clik_damping, secondary, k0)"
)
_PATH_ONLY = (
    "is a joint-space law's inverse kinematics; a task-space law resolves the task on the joints by "
    "compensation (and secondary, k0, null_damping)"
)


def _null_space(redundancy: RedundancySettings) -> dict:
    """The n-link task laws' resolution and null-space settings, from the table."""
    return {
        "compensation": redundancy.compensation,
        "secondary": redundancy.secondary,
        "k0": redundancy.k0,
        "null_damping": redundancy.null_damping,
        "posture": redundancy.posture,
    }


def _task_law(settings, redundancy, *, arm_hat, reference, **_):
    from ..control.redundant import RedundantTaskController

    refuse_non_default(
        settings,
        ("singularity_policy",),
        "on an arm of 3 or more links the task law stops where sqrt(det J J^T) falls below the threshold; "
        "remove singularity_policy (a damped policy is the two-link law's)",
    )
    refuse_non_default(redundancy, PATH_KEYS, _PATH_ONLY)
    return RedundantTaskController(arm_hat, reference, settings.kp, settings.kd, **_null_space(redundancy))


def _sliding_law(settings, redundancy, *, arm_hat, reference, **_):
    from ..control.redundant_sliding import RedundantSlidingModeController

    refuse_non_default(redundancy, PATH_KEYS, _PATH_ONLY)
    return RedundantSlidingModeController(
        arm_hat,
        reference,
        settings.sliding_gain,
        settings.disturbance_bound,
        settings.reaching_rate,
        settings.boundary_layer,
        **_null_space(redundancy),
    )


def _one_gain(value, name: str) -> float:
    """The one K_P or K_D of every joint of an n-link joint law (the key gives one number, or two equal ones)."""
    if value[0] != value[1]:
        raise FieldError(name, f"on an arm of 3 or more links give one number, for every joint, got {list(value)}")
    return value[0]


def _path_settings(settings, redundancy):
    """The inverse kinematics' settings of a joint-space law, checked."""
    from ..control.clik import ClikSettings

    refuse_non_default(
        settings,
        ("elbow",),
        "is the two-link inverse kinematics' branch; an arm of 3 or more links starts from [initial].q_deg and "
        "follows the tip path by the inverse kinematics of [controller.redundancy]",
    )
    refuse_non_default(redundancy, TORQUE_LEVEL_KEYS, _TORQUE_LEVEL_ONLY)
    try:
        return ClikSettings(
            inverse=redundancy.inverse,
            gain=redundancy.clik_gain,
            damping=redundancy.clik_damping,
            secondary=redundancy.secondary,
            k0=redundancy.k0 if redundancy.secondary is not None else 1.0,
            posture=redundancy.posture,
        )
    except ValueError as exc:  # ClikSettings names its own fields; the table names gain and damping clik_...
        first, _, rest = str(exc).partition(" ")
        raise FieldError({"gain": "clik_gain", "damping": "clik_damping"}.get(first, first), rest) from None


def _check_joint_law_path(settings, redundancy, *, arm_hat) -> None:
    """What a joint-space law's inverse kinematics would refuse, told before it runs."""
    from ..control.objectives import objective_problem

    clik = _path_settings(settings, redundancy)
    if (clik.secondary is not None) != (redundancy.k0 > 0.0):
        raise FieldError("k0", "must be > 0 exactly when a secondary objective is given (its gain, rad/s per unit)")
    problem = objective_problem(arm_hat, clik.secondary, clik.posture)
    if problem:
        raise ValueError(problem)


def _check_joint_law(settings, redundancy, *, arm_hat, reference, **_):
    _check_joint_law_path(settings, redundancy, arm_hat=arm_hat)
    for name in ("kp", "kd"):  # PD + gravity may leave them to the library's defaults
        if getattr(settings, name) is not None:
            _one_gain(getattr(settings, name), name)


def _joint_law(settings, redundancy, *, arm_hat, reference, q0, duration, step):
    from ..control.clik import closed_loop_inverse_kinematics
    from ..control.planar_joint import JointPath, PlanarJointComputedTorque

    _check_joint_law(settings, redundancy, arm_hat=arm_hat, reference=reference)
    clik = closed_loop_inverse_kinematics(
        arm_hat, reference, q0, duration, step=step, settings=_path_settings(settings, redundancy)
    )
    path = JointPath.from_clik(clik, reference)
    return PlanarJointComputedTorque(arm_hat, path, _one_gain(settings.kp, "kp"), _one_gain(settings.kd, "kd"))


def _pd_gains(settings) -> dict:
    """The n-link PD law's K_P and K_D: one number for every joint, or the library's defaults."""
    return {
        name: _one_gain(getattr(settings, name), name) for name in ("kp", "kd") if getattr(settings, name) is not None
    }


def _check_pd_law(settings, redundancy, *, arm_hat, reference, **_):
    _check_joint_law(settings, redundancy, arm_hat=arm_hat, reference=reference)
    _pd_gains(settings)


def _pd_law(settings, redundancy, *, arm_hat, reference, q0, duration, step):
    from ..control.clik import closed_loop_inverse_kinematics
    from ..control.planar_joint import PlanarJointPDGravity

    _check_pd_law(settings, redundancy, arm_hat=arm_hat, reference=reference)
    # The posture the inverse kinematics settles in on the way to the point: PD + gravity regulates to it.
    clik = closed_loop_inverse_kinematics(
        arm_hat, reference, q0, duration, step=step, settings=_path_settings(settings, redundancy)
    )
    return PlanarJointPDGravity(arm_hat, tuple(clik.q[-1]), **_pd_gains(settings))


def _adaptive_gains(settings) -> dict:
    """The n-link adaptive law's Lambda, K_D and Gamma: one number each for every joint (parameter), or defaults."""
    gains = {
        name: _one_gain(getattr(settings, name), name) for name in ("sliding_gain", "kd") if getattr(settings, name)
    }
    if settings.adaptation_gain is not None:
        if len(set(settings.adaptation_gain)) != 1:
            raise FieldError(
                "adaptation_gain",
                "on an arm of 3 or more links give one number, Gamma of every one of its 4n base parameters (J, h, "
                f"fv, fc of each link), got {list(settings.adaptation_gain)}",
            )
        gains["adaptation_gain"] = settings.adaptation_gain[0]
    return gains


def _check_adaptive_law(settings, redundancy, *, arm_hat, reference, **_):
    refuse_non_default(
        settings,
        ("projection",),
        "keeps the two-link estimates in their physical set; the n-link estimates have no closed-form set to be "
        "kept in: remove projection",
    )
    _check_joint_law_path(settings, redundancy, arm_hat=arm_hat)
    _adaptive_gains(settings)


def _adaptive_law(settings, redundancy, *, arm_hat, reference, q0, duration, step):
    from ..control.clik import closed_loop_inverse_kinematics
    from ..control.planar_adaptive import PlanarAdaptiveController
    from ..control.planar_joint import JointPath

    _check_adaptive_law(settings, redundancy, arm_hat=arm_hat, reference=reference)
    clik = closed_loop_inverse_kinematics(
        arm_hat, reference, q0, duration, step=step, settings=_path_settings(settings, redundancy)
    )
    return PlanarAdaptiveController(arm_hat, JointPath.from_clik(clik, reference), **_adaptive_gains(settings))


def _check_by_building(build):
    """A law built from its settings alone is checked by building it."""

    def check(settings, redundancy, *, arm_hat, reference):
        build(settings, redundancy, arm_hat=arm_hat, reference=reference)

    return check


#: The n-link forms of the task law, sliding mode, joint computed torque, PD + gravity and the joint-space adaptive
#: law (their rows' ``Builder.planar``).
TASK_LAW = PlanarForm(build=_task_law, check=_check_by_building(_task_law), batch=True)
SLIDING_LAW = PlanarForm(build=_sliding_law, check=_check_by_building(_sliding_law), batch=True)
JOINT_LAW = PlanarForm(build=_joint_law, check=_check_joint_law)
PD_GRAVITY_LAW = PlanarForm(build=_pd_law, check=_check_pd_law, fixed_target=True)
ADAPTIVE_JOINT_LAW = PlanarForm(build=_adaptive_law, check=_check_adaptive_law)
