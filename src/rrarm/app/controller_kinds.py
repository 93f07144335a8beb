"""The controller kinds of ``[controller]``: one row each, in :data:`CONTROLLERS`.

Each row carries the kind's settings (a frozen dataclass that validates
itself, so Python construction obeys the rules a scenario file does), its
keys, its builder, the features it implies, the paths that run it, and
``checks``: the verdict rows its theory supports on a run, as a
:class:`Theory`. The loop's own options, shared by every kind (``rate``,
``torque_limit``, ``[controller.model]``), are :class:`ControllerSettings`.

A kind's theory, in brief (each check says when it applies):

- feedback linearization (``operational_space``, ``joint_computed_torque``): with the exact model under
  continuous control, the closed form of e'' + K_D e' + K_P e = 0; with a model mismatch, the forced equation
  (:mod:`rrarm.analysis.forced_error`) integrated with the run, and tracking decides; under sampled-data
  control or noisy measurements neither holds sample by sample, and tracking decides;
- the PD laws: tracking only (no error dynamics in closed form);
- the adaptive laws: the energy balance of V and tracking;
- sliding mode: the reaching condition outside the boundary layer and the error bound inside it;
- interaction control against ``[environment]``'s walls: compliance control's steady state on the walls
  (x_inf, h_inf in closed form), impedance control's equation M_d x~'' + K_D x~' + K_P x~ = h_e (or
  M_d B_A^-1 h_e without force measurement) at every sample, admittance control's inner loop at every sample and
  its rest, direct force control's Routh-Hurwitz limit and rest, hybrid control's force and motion error equations
  at every sample and its release from the wall (:mod:`rrarm.analysis.interaction`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields

import numpy as np

from ..analysis.adaptive import EnergyBalance, balance_applies, energy_balance
from ..analysis.forced_error import FORCED_ERROR_CHECK, forced_error_check
from ..analysis.interaction import (compliance_checks, compliance_steady_state, controlled_wall, force_control_checks,
                                   admittance_checks, hybrid_checks, hybrid_force_in_closed_form, impedance_checks,
                                   impedance_residual)  # fmt: skip
from ..analysis.sliding_mode import sliding_mode_checks
from ..analysis.verdict import Check
from ..control.interaction import (INNER_LOOPS, AdmittanceController, ComplianceController, ForceController,
                                   HybridController,
                                   ImpedanceController, force_loop_routh)  # fmt: skip
from ..control.adaptive import AdaptiveController, DEFAULT_ADAPTATION_GAIN, DEFAULT_ADAPTIVE_KD, DEFAULT_SLIDING_GAIN
from ..control.controllers import (DEFAULT_DAMPING_RATIO, DEFAULT_NATURAL_FREQUENCY, JointComputedTorqueController,
                                   JointPDController, OperationalSpaceController, OperationalSpacePDController,
                                   forced_premise, gains_from_natural_frequency, wrap_angle)  # fmt: skip
from ..control.singularity import DEFAULT_DAMPING_BAND, SINGULARITY_POLICIES, SingularityPolicy
from ..control.sliding_mode import (DEFAULT_BOUNDARY_LAYER, DEFAULT_DISTURBANCE_BOUND, DEFAULT_REACHING_RATE,
                                    DEFAULT_SLIDING_MODE_GAIN, SlidingModeController)  # fmt: skip
from ..model.arm import RRArm
from ..model.regressor import BASE_PARAMETERS
from .config import FieldError, Key
from .kinds import ALL_PATHS, BATCH_COMMAND, RUN_COMMAND, KernelForm, Kind, Registry

__all__ = ["CONTROLLERS", "ControllerSettings", "Theory", "LOOP_KEYS", "OperationalSpaceSettings",
           "JointComputedTorqueSettings", "OperationalPDSettings", "JointPDSettings", "AdaptiveOperationalSettings",
           "AdaptiveJointSettings", "SlidingModeSettings", "ComplianceSettings", "ImpedanceSettings", "ForceSettings",
           "HybridSettings", "AdmittanceSettings",
           "ENERGY_BALANCE_TOLERANCE", "adaptive_checks"]  # fmt: skip

#: The controller kinds, by ``[controller].type``; a table without ``type`` is the exercise's law.
CONTROLLERS = Registry("controller", default="operational_space")

#: How far V(t) - V(0) + dissipated(t) may stray, relative to V(0): the integrator's tolerance bounds it.
ENERGY_BALANCE_TOLERANCE = 1e-6


def _pair(value, name, unit, *, positive=True):
    """Two finite numbers (one broadcast to both), > 0 where ``positive``; FieldError naming ``name`` else."""
    try:
        pair = np.broadcast_to(np.asarray(value, dtype=float), (2,))
    except (ValueError, TypeError):
        raise FieldError(name, f"must be a number or two numbers ({unit}), got {value!r}") from None
    if not np.all(np.isfinite(pair)) or (positive and np.any(pair <= 0.0)):
        raise FieldError(name, f"must be > 0 (a positive-definite diagonal gain), got {[float(v) for v in pair]}")
    return tuple(float(v) for v in pair)


def _set(obj, name, value):
    object.__setattr__(obj, name, value)


def _check_elbow(elbow):
    if elbow not in ("up", "down"):
        raise FieldError("elbow", f"must be one of 'up', 'down', got {elbow!r}")


# ---------------------------------------------------------------- settings of each kind


@dataclass(frozen=True)
class _LinearizingGains:
    """K_P and K_D of a feedback-linearizing law, given as gains or as wn and zeta (not both)."""

    kp: tuple | None = None
    kd: tuple | None = None
    wn: tuple | None = None
    zeta: tuple | None = None

    def __post_init__(self):
        uses_gains = self.kp is not None or self.kd is not None
        uses_design = self.wn is not None or self.zeta is not None
        if uses_gains and uses_design:
            raise FieldError("kp" if self.kp is not None else "kd", "give either kp and kd, or wn and zeta, not both")
        if uses_gains:
            for key, other in (("kp", "kd"), ("kd", "kp")):
                if getattr(self, key) is None:
                    raise FieldError(None, f"missing value: {other} is given, so give {key} too")
            _set(self, "kp", _pair(self.kp, "kp", "1/s^2"))
            _set(self, "kd", _pair(self.kd, "kd", "1/s"))
            return
        wn = DEFAULT_NATURAL_FREQUENCY if self.wn is None else self.wn
        zeta = DEFAULT_DAMPING_RATIO if self.zeta is None else self.zeta
        for key, value in (("wn", wn), ("zeta", zeta)):
            if min(np.atleast_1d(np.asarray(value, dtype=float))) <= 0.0:
                raise FieldError(key, f"must be > 0, got {value!r}")
        kp, kd = gains_from_natural_frequency(wn, zeta)
        _set(self, "kp", kp)
        _set(self, "kd", kd)

    def varied(self, **changes):
        """These gains with some fields changed, as a sweep varies them.

        A varied ``wn`` or ``zeta`` sets both axes and keeps each axis's value of the other (from K_P, K_D
        however the gains were given); a varied ``kp`` or ``kd`` keeps the other gain.
        """
        kp, kd = np.asarray(self.kp), np.asarray(self.kd)
        if "wn" in changes or "zeta" in changes:
            wn = changes.pop("wn", tuple(np.sqrt(kp)))
            zeta = changes.pop("zeta", tuple(kd / (2.0 * np.sqrt(kp))))
            return dataclasses.replace(self, kp=None, kd=None, wn=wn, zeta=zeta, **changes)
        return dataclasses.replace(self, wn=None, zeta=None, **{"kp": self.kp, "kd": self.kd, **changes})


@dataclass(frozen=True)
class OperationalSpaceSettings(_LinearizingGains):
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
            raise FieldError("singularity_policy", f"must be one of {', '.join(map(repr, SINGULARITY_POLICIES))}, "
                                                   f"got {policy!r}")  # fmt: skip
        if policy == "stop":
            if self.damping is not None:
                raise FieldError("damping", "is used only with singularity_policy = 'damped' or 'damped_constant'")
        elif self.damping is None:
            raise FieldError(None, f"missing value: singularity_policy = {policy!r} needs damping (lambda, m)")
        elif not (math.isfinite(self.damping) and self.damping > 0.0):
            raise FieldError("damping", f"must be > 0 m, got {self.damping!r}")
        if self.damping_band is not None:
            if policy != "damped":
                raise FieldError("damping_band", "is used only with singularity_policy = 'damped' (the band where "
                                                 "damping acts)")  # fmt: skip
            if not (math.isfinite(self.damping_band) and self.damping_band > 0.0):
                raise FieldError("damping_band", f"must be > 0 m, got {self.damping_band!r}")

    def varied(self, **changes):
        """As :meth:`_LinearizingGains.varied`; a varied ``damping`` on the "stop" policy means the damped one."""
        if "damping" in changes and self.singularity_policy == "stop":
            changes.setdefault("singularity_policy", "damped")
        return super().varied(**changes)

    @property
    def policy(self) -> SingularityPolicy:
        """The singularity policy with its parameters."""
        if self.singularity_policy == "damped":
            return SingularityPolicy.damped(self.damping, DEFAULT_DAMPING_BAND if self.damping_band is None
                                            else self.damping_band)  # fmt: skip
        if self.singularity_policy == "damped_constant":
            return SingularityPolicy.constant(self.damping)
        return SingularityPolicy()


@dataclass(frozen=True)
class JointComputedTorqueSettings(_LinearizingGains):
    """Joint computed torque: joint gains (or wn, zeta) and the inverse-kinematics branch."""

    elbow: str = "up"

    def __post_init__(self):
        super().__post_init__()
        _check_elbow(self.elbow)


@dataclass(frozen=True)
class OperationalPDSettings:
    """Jacobian-transpose PD: task stiffness kp [N/m] and damping kd [N s/m]; None: the law's defaults."""

    kp: tuple | None = None
    kd: tuple | None = None

    def __post_init__(self):
        for name, unit in (("kp", self._units[0]), ("kd", self._units[1])):
            if getattr(self, name) is not None:
                _set(self, name, _pair(getattr(self, name), name, unit))

    _units = ("N/m", "N s/m")


@dataclass(frozen=True)
class JointPDSettings(OperationalPDSettings):
    """Joint PD: joint stiffness kp [N m/rad], damping kd [N m s/rad], the inverse-kinematics branch."""

    elbow: str = "up"
    _units = ("N m/rad", "N m s/rad")

    def __post_init__(self):
        super().__post_init__()
        _check_elbow(self.elbow)


@dataclass(frozen=True)
class AdaptiveOperationalSettings:
    """Slotine-Li adaptive control: K_D [N m s/rad], Lambda [1/s], Gamma (9 numbers or one); None: defaults.

    ``projection`` keeps the estimates physical (:func:`rrarm.control.adaptive.project_rate`).
    """

    kd: tuple | None = None
    sliding_gain: tuple | None = None
    adaptation_gain: tuple | None = None
    projection: bool = False

    def __post_init__(self):
        if not isinstance(self.projection, bool):
            raise FieldError("projection", f"must be true or false, got {self.projection!r}")
        if self.kd is not None:
            _set(self, "kd", _pair(self.kd, "kd", "N m s/rad"))
        if self.sliding_gain is not None:
            _set(self, "sliding_gain", _pair(self.sliding_gain, "sliding_gain", "1/s"))
        if self.adaptation_gain is not None:
            value = self.adaptation_gain
            gain = np.atleast_1d(np.asarray(value, dtype=float)) if not isinstance(value, str) else np.array([np.nan])
            if gain.size == 1:
                gain = np.repeat(gain, len(BASE_PARAMETERS))
            if gain.shape != (len(BASE_PARAMETERS),) or not np.all(np.isfinite(gain)) or np.any(gain < 0.0):
                raise FieldError("adaptation_gain", "must be one number >= 0 or nine, one per base parameter ("
                                                    f"{', '.join(BASE_PARAMETERS)}), got {value!r}; 0 freezes a "
                                                    "parameter at the model's value")  # fmt: skip
            _set(self, "adaptation_gain", tuple(float(v) for v in gain))


@dataclass(frozen=True)
class AdaptiveJointSettings(AdaptiveOperationalSettings):
    """Slotine-Li adaptive control in joint space: as the operational one, with the inverse-kinematics branch."""

    elbow: str = "up"

    def __post_init__(self):
        super().__post_init__()
        _check_elbow(self.elbow)


@dataclass(frozen=True)
class SlidingModeSettings:
    """Sliding-mode control: Lambda [1/s], rho and eta [m/s^2], phi [m/s] (:mod:`rrarm.control.sliding_mode`)."""

    sliding_gain: tuple = DEFAULT_SLIDING_MODE_GAIN
    disturbance_bound: tuple = DEFAULT_DISTURBANCE_BOUND
    reaching_rate: tuple = DEFAULT_REACHING_RATE
    boundary_layer: tuple = DEFAULT_BOUNDARY_LAYER

    def __post_init__(self):
        for name, unit in (("sliding_gain", "1/s"), ("disturbance_bound", "m/s^2"), ("reaching_rate", "m/s^2"),
                           ("boundary_layer", "m/s")):  # fmt: skip
            _set(self, name, _pair(getattr(self, name), name, unit))


# ---------------------------------------------------------------- the loop's settings, shared by every kind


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
            _set(self, name, _pair(getattr(self, name), name, unit))
        if not isinstance(self.force_measurement, bool):
            raise FieldError("force_measurement", f"must be true or false, got {self.force_measurement!r}")


def _check_normal_and_force(settings):
    """A force law's ``normal`` (normalized in place) and ``force`` f_d >= 0 (pressing, never pulling)."""
    normal = _pair(settings.normal, "normal", "", positive=False)
    if not math.hypot(*normal) > 0.0:
        raise FieldError("normal", f"must be a non-zero direction, got {list(settings.normal)}")
    _set(settings, "normal", tuple(v / math.hypot(*normal) for v in normal))
    if not (math.isfinite(settings.force) and settings.force >= 0.0):
        raise FieldError("force", f"must be >= 0 N: the tip presses on the wall, it cannot pull it (got "
                                  f"{settings.force!r})")  # fmt: skip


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
        for name, unit, strict in (("md", "kg", True), ("kd", "N s/m", True), ("kp", "N/m", True),
                                   ("kf", "m/N", False), ("ki", "m/(N s)", False)):
            value = getattr(self, name)
            if not (math.isfinite(value) and (value > 0.0 if strict else value >= 0.0)):
                raise FieldError(name, f"must be {'>' if strict else '>='} 0 {unit}, got {value!r}")
            _set(self, name, float(value))
        if self.inner_loop not in INNER_LOOPS:
            raise FieldError("inner_loop", f"must be one of {', '.join(repr(v) for v in INNER_LOOPS)}, got "
                                           f"{self.inner_loop!r}")  # fmt: skip
        if self.inner_loop == "velocity" and self.kf == 0.0:
            raise FieldError("kf", "must be > 0 m/N with the inner velocity loop: without position feedback only k_F "
                                   "holds the force (k_D k_F > m_d k_I)")  # fmt: skip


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
            _set(self, name, _pair(getattr(self, name), name, unit))
        for name, unit in (("wn", "rad/s"), ("zeta", "")):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise FieldError(name, f"must be > 0{' ' + unit if unit else ''}, got {value!r}")
            _set(self, name, float(value))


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
            _set(self, name, float(value))


@dataclass(frozen=True)
class ControllerSettings:
    """Which controller, its law's settings, and the loop it runs in.

    Parameters
    ----------
    type : str
        A kind of :data:`CONTROLLERS`.
    law : settings of that kind, optional
        E.g. :class:`OperationalSpaceSettings`; None: the kind's defaults.
    rate : float or None
        Controller rate [Hz] with zero-order hold; None for continuous control.
    torque_limit : float or tuple of float, shape (2,), or None
        Saturation per joint [N m].
    model : RRArm or None
        The controller's model of the arm; None means the plant's nominal arm.
        An adaptive controller's initial estimates.

    Raises
    ------
    FieldError
        An unknown type, settings of another kind, a rate for a law that runs continuously, a limit or rate <= 0.
    """

    type: str = CONTROLLERS.default
    law: object = None
    rate: float | None = None
    torque_limit: tuple | None = None
    model: RRArm | None = None

    def __post_init__(self):
        if self.type not in CONTROLLERS:
            raise FieldError("type", f"must be one of {', '.join(repr(n) for n in CONTROLLERS.names)}, "
                                     f"got {self.type!r}")  # fmt: skip
        kind = CONTROLLERS[self.type]
        if self.law is None:
            _set(self, "law", kind.settings())
        elif type(self.law) is not kind.settings:
            raise TypeError(f"law must be {kind.settings.__name__} for a {self.type} controller, "
                            f"got {type(self.law).__name__}")  # fmt: skip
        if self.rate is not None:
            if not kind.sampled_control:
                noun = kind.noun or f"the {kind.title}"
                raise FieldError("rate", f"{noun} runs under continuous control only (its state, an adaptive law's "
                                         "estimates or a force loop's integral, is integrated with the arm, or its law "
                                         "switches where the integrator restarts); remove rate")  # fmt: skip
            if not (math.isfinite(self.rate) and self.rate > 0.0):
                raise FieldError("rate", f"must be > 0 Hz, got {self.rate!r}")
            _set(self, "rate", float(self.rate))
        if self.torque_limit is not None:
            limit = np.broadcast_to(np.asarray(self.torque_limit, dtype=float), (2,))
            if not np.all(limit > 0.0):
                raise FieldError("torque_limit", f"must be > 0 N m, got {[float(v) for v in limit]}")
            _set(self, "torque_limit", tuple(float(v) for v in limit))
        if self.model is not None and not isinstance(self.model, RRArm):
            raise TypeError(f"model must be an RRArm or None, got {type(self.model).__name__}")

    @property
    def kind(self) -> Kind:
        """The kind's row."""
        return CONTROLLERS[self.type]

    @property
    def kp(self):
        """K_P's diagonal (None: the law's own default, or a law without one)."""
        return getattr(self.law, "kp", None)

    @property
    def kd(self):
        """K_D's diagonal (None: the law's own default)."""
        return getattr(self.law, "kd", None)

    @property
    def elbow(self) -> str:
        """The inverse-kinematics branch of a joint-space law ("up" for the others)."""
        return getattr(self.law, "elbow", "up")

    @property
    def sliding_gain(self):
        """Lambda of the adaptive and sliding-mode laws [1/s] (None: default or not used)."""
        return getattr(self.law, "sliding_gain", None)

    @property
    def adaptation_gain(self):
        """Gamma of the adaptive laws (None: default or not used)."""
        return getattr(self.law, "adaptation_gain", None)

    @property
    def singularity_policy(self) -> str:
        """"stop", "damped" or "damped_constant" (only the operational-space law damps)."""
        return getattr(self.law, "singularity_policy", "stop")

    @property
    def damping(self) -> float:
        """lambda_max of a damped policy [m]; 0 for "stop"."""
        return self.policy.damping

    @property
    def damping_band(self) -> float:
        """The band eps of "damped" [m]."""
        return self.policy.band if self.singularity_policy == "damped" else DEFAULT_DAMPING_BAND

    @property
    def policy(self) -> SingularityPolicy:
        """The singularity policy with its parameters."""
        return getattr(self.law, "policy", SingularityPolicy())


#: The keys of ``[controller]`` shared by every kind (the kind's own keys follow its row).
LOOP_KEYS = (
    Key("type", "string", "the control law", default=CONTROLLERS.default, what="the controller"),
    Key("rate", "number", "controller rate, sampled-data control with zero-order hold (default: continuous)", "Hz",
        what="controller rate in Hz, sampled-data control"),
    Key("torque_limit", "pair_or_number", "saturation per joint (default: none)", "N m", what="N m per joint"),
    Key("model", "table", "the controller's model of the arm: [controller.model] (default: the plant's nominal arm)"),
)  # fmt: skip


# ---------------------------------------------------------------- keys the kinds share

def _kp(unit, doc="diagonal of K_P"):
    return Key("kp", "pair_or_number", doc, unit, what=f"diagonal of K_P in {unit}")


def _kd(unit, doc="diagonal of K_D"):
    return Key("kd", "pair_or_number", doc, unit, what=f"diagonal of K_D in {unit}")


_WN = Key("wn", "pair_or_number", "natural frequency of each error axis (instead of kp, kd)", "rad/s",
          default=DEFAULT_NATURAL_FREQUENCY, what="natural frequency in rad/s")  # fmt: skip
_ZETA = Key("zeta", "pair_or_number", "damping ratio of each error axis (with wn)", "", default=DEFAULT_DAMPING_RATIO,
            what="damping ratio")  # fmt: skip
_ELBOW = Key("elbow", "string", "inverse-kinematics branch of the joint reference", default="up", choices=("up", "down"),
             what="inverse-kinematics branch")  # fmt: skip


def _law_default(cls, name):
    return next(f.default for f in fields(cls) if f.name == name)


def _gain_features(settings) -> set[str]:
    kp, kd = getattr(settings, "kp", None), getattr(settings, "kd", None)
    return {"per_axis_gains"} if kp is not None and (kp[0] != kp[1] or kd[0] != kd[1]) else set()


# ---------------------------------------------------------------- what each kind's theory supports


@dataclass(frozen=True, eq=False)
class Theory:
    """What a kind's theory says of one run, for :func:`rrarm.analysis.verdict.verify`.

    Attributes
    ----------
    kp, kd : tuple of float or None
        The gains of a closed form e'' + K_D e' + K_P e = 0 to check (exact model only).
    joint_error : tuple of ndarray, shape (N, 2), or None
        (e_q, e_q') for a joint-space closed form.
    checks : tuple of Check
        The kind's own rows.
    design_reason : str
        Why the closed form is not checked, when a law has one but this run does not meet its premise.
    energy : EnergyBalance or None
        The adaptive law's balance, for the report.
    """

    kp: tuple | None = None
    kd: tuple | None = None
    joint_error: tuple | None = None
    checks: tuple = ()
    design_reason: str = ""
    energy: EnergyBalance | None = None


def _exact_model(record) -> bool:
    return record.arm_hat == record.plant


def _continuous(record) -> bool:
    return record.rate is None and record.noise is None


def _forced_premise(record, space: str) -> str:
    """"" when the forced error equation applies to a mismatched run, else why not."""
    if not _continuous(record):
        return "sampled-data control or noisy measurements: the forced equation is the continuous law's"
    if not record.theory_integrals:
        return ("the run's integrals are not the law's forced error equation (simulate was given another "
                "integrand)")  # fmt: skip
    return forced_premise(record.arm_hat, record.plant, space)


def _joint_errors(controller, result):
    q_ref, qd_ref, _ = controller.joint_reference(result.t)
    return wrap_angle(q_ref - result.q), np.asarray(qd_ref) - result.qd


def _linearizing_checks(space: str):
    def checks(record, controller, result) -> Theory:
        joint_error = _joint_errors(controller, result) if space == "joint" else None
        if _exact_model(record):
            if not _continuous(record):
                return Theory(design_reason="sampled-data control or noisy measurements: the closed form is the "
                                            "continuous law's on the exact state")  # fmt: skip
            return Theory(kp=controller.kp, kd=controller.kd, joint_error=joint_error)
        reason = "the controller's model is not the plant (an exact-model check); the forced equation applies"
        premise = _forced_premise(record, space)
        description = "largest |e_sim - e_pred| against the forced error equation (the model is not the plant)"
        if premise:
            row = Check(FORCED_ERROR_CHECK, description, None, None, "m" if space == "task" else "rad", None, premise)
        else:
            errors = (result.e, result.ed) if space == "task" else joint_error
            row = forced_error_check(result, errors, record.verification.accuracy, space)
        return Theory(checks=(row,), design_reason=reason)

    return checks


def adaptive_checks(result, balance: EnergyBalance | None) -> list[Check]:
    """The adaptive law's own theory on a run: V non-increasing and the energy balance, as verdict checks."""
    if balance is None:
        return [Check("energy_balance", "the energy balance of V", None, None, "", None,
                      "the plant's Coulomb smoothing v_c differs from the model's, so its friction is outside the "
                      "regressor")]  # fmt: skip
    tol = ENERGY_BALANCE_TOLERANCE
    checks = [Check("energy_balance", "max |V(t) - V(0) + integral of sigma' K_D sigma + friction + saturation| / V(0)",
                    balance.relative_residual, tol, "", balance.relative_residual <= tol)]  # fmt: skip
    description = "largest rise of V between samples, / V(0)"
    if balance.saturated or balance.frozen_mismatch:
        why = ("saturation changed the demand" if balance.saturated else "a frozen parameter (adaptation gain 0) "
               "differs from the plant's") + ": its work can raise V, and the energy balance accounts for it"
        checks.append(Check("lyapunov_non_increasing", description, None, None, "", None, why))
    else:
        checks.append(Check("lyapunov_non_increasing", description, balance.max_relative_increase, tol, "",
                            balance.max_relative_increase <= tol))  # fmt: skip
    return checks


def _adaptive_checks(record, controller, result) -> Theory:
    energy = energy_balance(result, controller) if balance_applies(result, controller) else None
    return Theory(checks=tuple(adaptive_checks(result, energy)), energy=energy)


def _tracking_only(record, controller, result) -> Theory:
    return Theory()


def _sliding_checks(record, controller, result) -> Theory:
    return Theory(checks=tuple(sliding_mode_checks(result, record.plant, controller, record.verification.accuracy,
                                                   continuous=_continuous(record))))  # fmt: skip


def _saturated(record, result) -> bool:
    limit = record.torque_limit
    return limit is not None and bool(np.any(np.abs(result.tau_demand) > np.asarray(limit)))


def _compliance_checks(record, controller, result) -> Theory:
    # The law reads the joints only: the force sensor's noise leaves its rest where it was.
    noise = record.noise
    noisy = noise is not None and (any(noise.q_std) or any(noise.qd_std))
    return Theory(checks=tuple(compliance_checks(result, controller, exact_model=_exact_model(record),
                                                 noisy=noisy)))  # fmt: skip


def _impedance_checks(record, controller, result) -> Theory:
    return Theory(checks=tuple(impedance_checks(result, record.plant, controller, exact_model=_exact_model(record),
                                                saturated=_saturated(record, result),
                                                continuous=_continuous(record))))  # fmt: skip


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


def _force_checks(record, controller, result) -> Theory:
    return Theory(checks=tuple(force_control_checks(result, controller, exact_model=_exact_model(record))))


def _force_theory(record, controller, result):
    """f_inf along -n (h_e = f_inf (-n) at rest): what the force loop brings the pressing force to."""
    wall = controlled_wall(result.contact.environment, controller.normal)
    if wall is None:
        return None
    _, force = controller.steady_state(wall)
    return "f_inf in closed form", np.tile(-force * np.asarray(controller.normal), (result.t.size, 1))


def _normal_gain(diagonal, normal) -> float:
    """n' diag(g) n: a diagonal gain along a wall's normal."""
    return float(diagonal[0] * normal[0] ** 2 + diagonal[1] * normal[1] ** 2)


def _impedance_design(ctrl, wall) -> dict:
    """Along the wall's normal in contact: m_d x'' + (k_D + c) x' + (k_P + k) x = ..., with the sensor."""
    if not ctrl.force_measurement:
        return {"note": "without force measurement the apparent mass is M_d B_A^-1(q)'s: it depends on the "
                        "configuration, so the contact's frequency does too"}  # fmt: skip
    md, kd, kp = (_normal_gain(g, wall.normal) for g in (ctrl.md, ctrl.kd, ctrl.kp))
    stiffness = kp + wall.stiffness
    return {"wn_contact_rad_s": math.sqrt(stiffness / md), "zeta_contact": kd / (2.0 * math.sqrt(md * stiffness)),
            "zeta_contact_with_wall_damping": (kd + wall.damping) / (2.0 * math.sqrt(md * stiffness))}  # fmt: skip


def _force_design(ctrl, wall) -> dict:
    """The force loop on the wall: its Routh-Hurwitz ratio, the largest stable k_I, the rest it comes to."""
    if not np.allclose(wall.normal, ctrl.normal, rtol=0.0, atol=1e-12):
        return {"note": "not the wall the force is controlled on"}
    stable, unstable = force_loop_routh(ctrl.md, ctrl.kd, ctrl.kf, ctrl.ki, wall.stiffness, ctrl.inner_loop)
    x_inf, f_inf = ctrl.steady_state(wall)
    return {"routh_ratio": unstable / stable, "ki_limit_m_n_s": stable / (ctrl.md * wall.stiffness),
            "dominant_rate_1_s": ctrl.dominant_rate(wall),
            "steady_force_n": f_inf, "steady_position_m": [float(v) for v in x_inf]}  # fmt: skip


def _wall_premise(law, environment):
    """A force law needs a wall with its normal."""
    if controlled_wall(environment, law.normal) is None:
        return "normal", (f"no wall of [[environment.walls]] has the normal {list(law.normal)} the force is "
                          "controlled along: give the pressed wall's outward normal")  # fmt: skip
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
        return "ki", (f"the force loop is beyond its stability limit on the wall (k = {wall.stiffness:g} N/m): "
                      f"Routh-Hurwitz needs {side} = {stable:.4g} > m_d k_I k = {unstable:.4g}; lower ki below "
                      f"{limit:.3g} m/(N s), or set allow_unstable = true to run it anyway")  # fmt: skip
    return None


def _admittance_checks(record, controller, result) -> Theory:
    return Theory(checks=tuple(admittance_checks(result, record.plant, controller, exact_model=_exact_model(record),
                                                 saturated=_saturated(record, result))))  # fmt: skip


def _admittance_design(ctrl, wall) -> dict:
    """Along the wall's normal in contact the tip follows the frame, M_t x'' + K_Dt x' + (K_Pt + k) x = ...:
    its natural frequency and damping ratio in contact, and the inner loop's."""
    mt, kdt, kpt = (_normal_gain(g, wall.normal) for g in (ctrl.mt, ctrl.kdt, ctrl.kpt))
    stiffness = kpt + wall.stiffness
    return {"wn_contact_rad_s": math.sqrt(stiffness / mt), "zeta_contact": kdt / (2.0 * math.sqrt(mt * stiffness)),
            "inner_loop": {"wn_rad_s": ctrl.wn, "zeta": ctrl.zeta}}  # fmt: skip


def _bound_hybrid(controller, result):
    """The hybrid law bound to the run's wall with its normal, as the simulation bound it."""
    return controller.with_environment(result.contact.environment) if result.contact is not None else controller


def _hybrid_checks(record, controller, result) -> Theory:
    return Theory(checks=tuple(hybrid_checks(result, record.plant, _bound_hybrid(controller, result),
                                             exact_model=_exact_model(record),
                                             saturated=_saturated(record, result))))  # fmt: skip


def _hybrid_theory(record, controller, result):
    """The force the two loops' closed forms give, segment by segment (exact model: the decoupling's premise)."""
    law = _bound_hybrid(controller, result)
    if law.wall is None or not _exact_model(record):
        return None
    return "closed form of e_f / e_n", hybrid_force_in_closed_form(result, law)


def _hybrid_design(ctrl, wall) -> dict:
    """Both loops' characteristic polynomials, and the force loop's premise: the law's model of k is the wall's."""
    if not np.allclose(wall.normal, ctrl.normal, rtol=0.0, atol=1e-12):
        return {"note": "not the wall the force is controlled on"}
    kpf, kdf = ctrl.force_gains
    kp, kd = ctrl.motion_gains
    return {"force_loop": {"k_pf_1_s2": kpf, "k_df_1_s": kdf, "wn_rad_s": ctrl.force_wn, "zeta": ctrl.force_zeta},
            "motion_loop": {"kp_1_s2": kp, "kd_1_s": kd, "wn_rad_s": ctrl.wn, "zeta": ctrl.zeta},
            "wipe_penetration_m": ctrl.force / wall.stiffness, "wipe_force_n": ctrl.force}  # fmt: skip


def _pair_text(values) -> str:
    """One number for both axes when they agree, "(a, b)" otherwise."""
    return f"{values[0]:g}" if values[0] == values[1] else f"({values[0]:.3g}, {values[1]:.3g})"


def _design_caption(ctrl) -> str:
    # Through the law's ErrorDesign, which every feedback-linearizing law declares (task or joint space).
    design = ctrl.design
    return f"wn = {_pair_text(design.natural_frequency)} rad/s, zeta = {_pair_text(design.damping_ratio)}"


def _gains_caption(ctrl) -> str:
    return f"kp = ({ctrl.kp[0]:g}, {ctrl.kp[1]:g}), kd = ({ctrl.kd[0]:g}, {ctrl.kd[1]:g})"


def _design_description(ctrl) -> dict:
    design = ctrl.design
    out = {"natural_frequency_rad_s": list(design.natural_frequency), "damping_ratio": list(design.damping_ratio)}
    return {**out, "elbow": ctrl.elbow} if design.space == "joint" else out


def _adaptive_caption(ctrl) -> str:
    return f"Lambda = {_pair_text(ctrl.sliding_gain)} 1/s, K_D = {_pair_text(ctrl.kd)} N m s/rad"


def _adaptive_description(ctrl) -> dict:
    out = {"sliding_gain_1_s": list(ctrl.sliding_gain), "adaptation_gain": list(ctrl.adaptation_gain),
           "projection": ctrl.projection}
    return {**out, "elbow": ctrl.elbow} if ctrl.space == "joint" else out


def _given(**options):
    """The options that are set, for a law whose defaults live in its own class."""
    return {k: v for k, v in options.items() if v is not None}


# ---------------------------------------------------------------- each kind in the compiled batch

_RUN_AND_BATCH = frozenset({RUN_COMMAND, BATCH_COMMAND})


def _elbow_sign(ctrl) -> float:
    return 1.0 if ctrl.elbow == "up" else -1.0


def _law(name: str, parameters, **options) -> KernelForm:
    """The kind's law in the compiled batch: :mod:`rrarm.sim.kernel_laws`'s ``name`` reading ``parameters(built)``."""
    return KernelForm(f"rrarm.sim.kernel_laws:{name}", parameters, **options)


def _adaptive_parameters(ctrl) -> tuple:
    return (*ctrl.sliding_gain, *ctrl.kd, *ctrl.adaptation_gain, 1.0 if ctrl.projection else 0.0, _elbow_sign(ctrl))


def _adaptive_law(name: str) -> KernelForm:
    # The estimates start at the controller's model: its base parameters.
    return _law(name, _adaptive_parameters, states=len(BASE_PARAMETERS), initial_state=lambda base: base)


# ---------------------------------------------------------------- the rows

CONTROLLERS.add(Kind(
    example={"wn": 5.0, "zeta": 1.0, "singularity_policy": "damped", "damping": 0.05, "damping_band": 0.1},
    builds=OperationalSpaceController,
    name="operational_space", title="operational-space feedback linearization",
    doc="The exercise's law (Siciliano et al., sec. 8.6.2): tau = B J^-1 (p_ref'' + K_D e' + K_P e - J' q') + "
        "C q' + N, so that e'' + K_D e' + K_P e = 0 with the exact model.",
    settings=OperationalSpaceSettings,
    keys=(_WN, _ZETA, _kp("1/s^2"), _kd("1/s"),
          Key("singularity_policy", "string", "what to do near det J = 0: stop, damp J^-1 in a band or everywhere",
              default="stop", choices=SINGULARITY_POLICIES, what="what to do near det J = 0"),
          Key("damping", "number", "damped least-squares lambda_max (a damped policy)", "m",
              what="damped least-squares lambda in m"),
          Key("damping_band", "number", "smallest singular value of J below which \"damped\" acts", "m",
              default=DEFAULT_DAMPING_BAND, what="m, the smallest singular value below which damping acts")),
    build=lambda s, *, arm_hat, reference: OperationalSpaceController(
        arm_hat, reference, s.law.kp, s.law.kd, damping=s.policy.damping, damping_band=s.policy.band),
    paths=ALL_PATHS,
    features=lambda law: _gain_features(law) | ({f"singularity:{law.singularity_policy}"}
                                                if law.singularity_policy != "stop" else set()),
    theory="exact model: the closed form of e'' + K_D e' + K_P e = 0 to the accuracy; a model mismatch: the forced "
           "equation e'' + K_D e' + K_P e = J B^-1 [(B - B_hat) y + (n - n_hat)] to the accuracy; then tracking",
    checks=_linearizing_checks("task"),
    caption=_design_caption, describe=_design_description,
    noun="the operational-space controller",
    kernel=_law("operational_space", lambda c: (*c.kp, *c.kd, c.damping, c.damping_band)),
    # The exercise's own law also has the vectorized kernel (rrarm.sim.kernel): its arguments.
    batch=lambda s: {"kp": s.law.kp, "kd": s.law.kd, "damping": s.policy.damping, "damping_band": s.policy.band},
))  # fmt: skip
CONTROLLERS.add(Kind(
    example={"kp": [25.0, 36.0], "kd": [10.0, 12.0], "elbow": "up"},
    builds=JointComputedTorqueController,
    name="joint_computed_torque", title="joint-space computed torque",
    doc="Feedback linearization in joint space on the joint reference from inverse kinematics (sec. 8.5.2): "
        "e_q'' + K_D e_q' + K_P e_q = 0 with the exact model.",
    settings=JointComputedTorqueSettings,
    keys=(_WN, _ZETA, _kp("1/s^2"), _kd("1/s"), _ELBOW),
    build=lambda s, *, arm_hat, reference: JointComputedTorqueController(arm_hat, reference, s.law.kp, s.law.kd,
                                                                         elbow=s.law.elbow),
    paths=_RUN_AND_BATCH, features=_gain_features,
    theory="exact model: the joint closed form; a model mismatch: the joint forced equation, then tracking",
    checks=_linearizing_checks("joint"),
    caption=_design_caption, describe=_design_description,
    noun="the joint computed-torque controller",
    kernel=_law("joint_computed_torque", lambda c: (*c.kp, *c.kd, _elbow_sign(c))),
))  # fmt: skip
CONTROLLERS.add(Kind(
    example={"kp": [400.0, 400.0], "kd": [80.0, 80.0]},
    builds=OperationalSpacePDController,
    name="operational_pd", title="Jacobian-transpose PD + gravity compensation",
    doc="tau = N + J^T (K_P e + K_D e') (sec. 8.6.1): no dynamics cancelled, so no closed-form error dynamics.",
    settings=OperationalPDSettings,
    keys=(_kp("N/m", f"task stiffness (default {_law_default(OperationalSpacePDController, 'kp')[0]:g})"),
          _kd("N s/m", f"task damping (default {_law_default(OperationalSpacePDController, 'kd')[0]:g})")),
    build=lambda s, *, arm_hat, reference: OperationalSpacePDController(arm_hat, reference,
                                                                        **_given(kp=s.law.kp, kd=s.law.kd)),
    paths=_RUN_AND_BATCH, features=_gain_features,
    theory="tracking only", checks=_tracking_only,
    caption=_gains_caption, describe=None,
    noun="the Jacobian-transpose PD controller",
    kernel=_law("operational_pd", lambda c: (*c.kp, *c.kd)),
))  # fmt: skip
CONTROLLERS.add(Kind(
    example={"kp": [200.0, 100.0], "kd": [40.0, 20.0], "elbow": "up"},
    builds=JointPDController,
    name="joint_pd", title="joint PD + gravity compensation",
    doc="tau = N + K_P e_q + K_D e_q' on the joint reference (sec. 8.4): no closed-form error dynamics.",
    settings=JointPDSettings,
    keys=(_kp("N m/rad", f"joint stiffness (default {_pair_text(_law_default(JointPDController, 'kp'))})"),
          _kd("N m s/rad", f"joint damping (default {_pair_text(_law_default(JointPDController, 'kd'))})"),
          _ELBOW),
    build=lambda s, *, arm_hat, reference: JointPDController(arm_hat, reference, elbow=s.law.elbow,
                                                             **_given(kp=s.law.kp, kd=s.law.kd)),
    paths=_RUN_AND_BATCH, features=_gain_features,
    theory="tracking only", checks=_tracking_only,
    caption=_gains_caption, describe=lambda ctrl: {"elbow": ctrl.elbow},
    noun="the joint PD controller",
    kernel=_law("joint_pd", lambda c: (*c.kp, *c.kd, _elbow_sign(c))),
))  # fmt: skip

_ADAPTIVE_KEYS = (
    _kd("N m s/rad", f"K_D on the sliding variable (default {DEFAULT_ADAPTIVE_KD[0]:g})"),
    Key("sliding_gain", "pair_or_number", f"Lambda of q_r' (default {DEFAULT_SLIDING_GAIN[0]:g})", "1/s",
        what="diagonal in 1/s"),
    Key("adaptation_gain", "numbers_or_number", "Gamma's diagonal, one per base parameter ("
        f"{', '.join(BASE_PARAMETERS)}) or one for all, >= 0 (0 freezes it; default {DEFAULT_ADAPTATION_GAIN})",
        length=9,
        what="Gamma: one number, or one per base parameter (" + ", ".join(BASE_PARAMETERS) + ")"),
    Key("projection", "boolean", "keep the estimates physical: friction >= 0, B(q) positive definite", default=False,
        what="true or false"),
)  # fmt: skip


def _adaptive_build(space):
    def build(s, *, arm_hat, reference):
        law = s.law
        return AdaptiveController(arm_hat, reference, space=space, elbow=s.elbow, projection=law.projection,
                                  **_given(kd=law.kd, sliding_gain=law.sliding_gain,
                                           adaptation_gain=law.adaptation_gain))  # fmt: skip

    return build


CONTROLLERS.add(Kind(
    example={"kd": 10.0, "sliding_gain": 5.0, "adaptation_gain": 1.0, "projection": True},
    builds=AdaptiveController, recognizes=lambda c: c.space == "task",
    name="adaptive_operational", title="Slotine-Li adaptive control, operational space",
    doc="Slotine-Li adaptive control with q_r' = J^-1 (p_ref' + Lambda e): the estimates of the nine base "
        "parameters are the controller's state, integrated with the arm.",
    settings=AdaptiveOperationalSettings, keys=_ADAPTIVE_KEYS, build=_adaptive_build("task"),
    paths=_RUN_AND_BATCH, kernel=_adaptive_law("adaptive_operational"),
    theory="the energy balance of V to 1e-6 of V(0), V non-increasing, then tracking", checks=_adaptive_checks,
    caption=_adaptive_caption, describe=_adaptive_description,
    noun="the operational-space adaptive controller", sampled_control=False,
))  # fmt: skip
CONTROLLERS.add(Kind(
    example={"kd": 10.0, "sliding_gain": 5.0, "adaptation_gain": [1.0, 1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 0.5], "projection": False, "elbow": "up"},
    builds=AdaptiveController, recognizes=lambda c: c.space == "joint",
    name="adaptive_joint", title="Slotine-Li adaptive control, joint space",
    doc="Slotine-Li adaptive control on the joint reference from inverse kinematics.",
    settings=AdaptiveJointSettings, keys=(*_ADAPTIVE_KEYS, _ELBOW), build=_adaptive_build("joint"),
    paths=_RUN_AND_BATCH, kernel=_adaptive_law("adaptive_joint"),
    theory="the energy balance of V to 1e-6 of V(0), V non-increasing, then tracking", checks=_adaptive_checks,
    caption=_adaptive_caption, describe=_adaptive_description,
    noun="the joint-space adaptive controller", sampled_control=False,
))  # fmt: skip
CONTROLLERS.add(Kind(
    example={"sliding_gain": 5.0, "disturbance_bound": 3.0, "reaching_rate": 0.5, "boundary_layer": 0.05},
    builds=SlidingModeController,
    name="sliding_mode", title="sliding-mode control (boundary layer)",
    doc="Robust control (sec. 8.5.3) on s = e' + Lambda e: tau = B_hat J^-1 (p_ref'' + Lambda e' + (rho + eta) "
        "sat(s / phi) - J' q') + n_hat, for model errors at the tip within rho.",
    settings=SlidingModeSettings,
    keys=(Key("sliding_gain", "pair_or_number", "Lambda of the surface s = e' + Lambda e", "1/s",
              default=DEFAULT_SLIDING_MODE_GAIN[0], what="Lambda in 1/s"),
          Key("disturbance_bound", "pair_or_number", "rho, the model error at the tip the law overcomes", "m/s^2",
              default=DEFAULT_DISTURBANCE_BOUND[0], what="rho in m/s^2"),
          Key("reaching_rate", "pair_or_number", "eta, the reaching condition's rate", "m/s^2",
              default=DEFAULT_REACHING_RATE[0], what="eta in m/s^2"),
          Key("boundary_layer", "pair_or_number", "phi, the boundary layer's half-width", "m/s",
              default=DEFAULT_BOUNDARY_LAYER[0], what="phi in m/s")),
    build=lambda s, *, arm_hat, reference: SlidingModeController(
        arm_hat, reference, s.law.sliding_gain, s.law.disturbance_bound, s.law.reaching_rate, s.law.boundary_layer),
    paths=_RUN_AND_BATCH,
    kernel=_law("sliding_mode", lambda c: (*c.sliding_gain, *c.switching_gain, *c.boundary_layer)),
    theory="outside the boundary layer the reaching condition s s' <= -eta |s| at every sample; inside it "
           "|e_i| within the bound phi / Lambda implies; then tracking",
    checks=_sliding_checks,
    caption=lambda c: (f"Lambda = {_pair_text(c.sliding_gain)} 1/s, rho + eta = {_pair_text(c.switching_gain)} "
                       f"m/s^2, phi = {_pair_text(c.boundary_layer)} m/s"),
    describe=lambda c: {"sliding_gain_1_s": list(c.sliding_gain), "disturbance_bound_m_s2": list(c.disturbance_bound),
                        "reaching_rate_m_s2": list(c.reaching_rate), "boundary_layer_m_s": list(c.boundary_layer),
                        "error_bound_m": list(c.error_bound_m)},
    noun="the sliding-mode controller",
))  # fmt: skip

# ---------------------------------------------------------------- interaction control (Siciliano et al., ch. 9)

CONTROLLERS.add(Kind(
    example={"kp": 400.0, "kd": 80.0},
    builds=ComplianceController,
    name="compliance", title="compliance control (PD + gravity compensation)",
    doc="tau = N + J^T (K_P x~ - K_D x') on a fixed x_d (sec. 9.2.1): against elastic walls it rests at "
        "x_inf = (K_P + K)^-1 (K_P x_d + K x_r), exerting h_inf = K (K_P + K)^-1 K_P (x_d - x_r).",
    settings=ComplianceSettings,
    keys=(_kp("N/m", f"task stiffness K_P (default {_law_default(OperationalSpacePDController, 'kp')[0]:g})"),
          _kd("N s/m", f"task damping K_D (default {_law_default(OperationalSpacePDController, 'kd')[0]:g})")),
    build=lambda s, *, arm_hat, reference: ComplianceController(arm_hat, reference,
                                                                **_given(kp=s.law.kp, kd=s.law.kd)),
    paths=frozenset({RUN_COMMAND}), features=_gain_features,
    theory="at rest on the walls: x(T) = x_inf to 1 um and h(T) = h_inf to 1e-6, in closed form",
    checks=_compliance_checks, caption=_gains_caption, describe=None, tracking=False,
    noun="the compliance controller", contact_theory=_compliance_theory,
))  # fmt: skip
CONTROLLERS.add(Kind(
    example={"md": 1.0, "kd": 40.0, "kp": 400.0, "force_measurement": True},
    builds=ImpedanceController,
    name="impedance", title="impedance control",
    doc="tau = B y + n (+ J^T h_e with force measurement), y = J^-1 M_d^-1 (M_d x_d'' + K_D x~' + K_P x~ - "
        "M_d J' q' (- h_e)) (sec. 9.3): M_d x~'' + K_D x~' + K_P x~ = M_d B_A^-1 h_e, or = h_e with the sensor.",
    settings=ImpedanceSettings,
    keys=(Key("md", "pair_or_number", "diagonal of the apparent mass M_d", "kg", default=1.0, what="kg"),
          _kd("N s/m", "diagonal of the damping K_D (default 40)"),
          _kp("N/m", "diagonal of the stiffness K_P (default 400)"),
          Key("force_measurement", "boolean", "whether the law reads the force sensor at the tip", default=False,
              what="true or false")),
    build=lambda s, *, arm_hat, reference: ImpedanceController(arm_hat, reference, s.law.md, s.law.kd, s.law.kp,
                                                               force_measurement=s.law.force_measurement),
    paths=frozenset({RUN_COMMAND}),
    features=lambda law: {"per_axis_gains"} if len({*law.md}) > 1 or len({*law.kd}) > 1 or len({*law.kp}) > 1
    else set(),
    theory="the impedance equation's residual at every sample to 1e-9 of its largest term (exact model)",
    checks=_impedance_checks,
    caption=lambda c: (f"M_d = {_pair_text(c.md)} kg, K_D = {_pair_text(c.kd)} N s/m, K_P = {_pair_text(c.kp)} N/m, "
                       f"{'with' if c.force_measurement else 'without'} force measurement"),
    describe=lambda c: {"md_kg": list(c.md), "kd_n_s_m": list(c.kd), "kp_n_m": list(c.kp),
                        "force_measurement": c.force_measurement},
    tracking=False, noun="the impedance controller", contact_theory=_impedance_theory, contact_design=_impedance_design,
))  # fmt: skip
CONTROLLERS.add(Kind(
    example={"mt": 1.0, "kdt": 100.0, "kpt": 500.0, "wn": 30.0, "zeta": 1.0},
    builds=AdmittanceController,
    name="admittance", title="admittance control (compliant frame + inner motion loop)",
    doc="M_t x~'' + K_Dt x~' + K_Pt x~ = h_e, x~ = x_d - x_t, moves a compliant frame x_t; tau = B J^-1 (a - "
        "J' q') + C q' + N + J^T h_e with a = x_t'' + K_D (x_t' - x') + K_P (x_t - x) tracks it (sec. 9.3): "
        "e = x_t - x obeys e'' + K_D e' + K_P e = 0, and on elastic walls the tip rests at "
        "(K_Pt + K)^-1 (K_Pt x_d + K x_r).",
    settings=AdmittanceSettings,
    keys=(Key("mt", "pair_or_number", "diagonal of the compliant frame's mass M_t", "kg", default=1.0, what="kg"),
          Key("kdt", "pair_or_number", "diagonal of the compliant frame's damping K_Dt", "N s/m", default=100.0,
              what="N s/m"),
          Key("kpt", "pair_or_number", "diagonal of the compliant frame's stiffness K_Pt", "N/m", default=500.0,
              what="N/m"),
          Key("wn", "number", "the inner motion loop's natural frequency (K_P = wn^2)", "rad/s", default=30.0,
              what="rad/s, > 0"),
          Key("zeta", "number", "the inner motion loop's damping ratio (K_D = 2 zeta wn)", "", default=1.0,
              what="> 0")),
    build=lambda s, *, arm_hat, reference: AdmittanceController(arm_hat, reference, s.law.mt, s.law.kdt, s.law.kpt,
                                                                s.law.wn, s.law.zeta),
    paths=frozenset({RUN_COMMAND}),
    features=lambda law: {"per_axis_gains"} if len({*law.mt}) > 1 or len({*law.kdt}) > 1 or len({*law.kpt}) > 1
    else set(),
    theory="the inner loop's equation at every sample to 1e-9 of its largest term (exact model); at rest on the walls "
           "x(T) = x_inf to 1 um and h(T) = h_inf to 1e-6, compliance control's closed form with K_Pt",
    checks=_admittance_checks,
    caption=lambda c: (f"M_t = {_pair_text(c.mt)} kg, K_Dt = {_pair_text(c.kdt)} N s/m, K_Pt = {_pair_text(c.kpt)} "
                       f"N/m; inner loop wn = {c.wn:g} rad/s, zeta = {c.zeta:g}"),
    describe=lambda c: {"mt_kg": list(c.mt), "kdt_n_s_m": list(c.kdt), "kpt_n_m": list(c.kpt), "wn_rad_s": c.wn,
                        "zeta": c.zeta},
    tracking=False, sampled_control=False, noun="the admittance controller", contact_theory=_compliance_theory,
    contact_design=_admittance_design,
))  # fmt: skip
CONTROLLERS.add(Kind(
    example={"normal": [-1.0, 0.0], "force": 10.0, "md": 1.0, "kd": 60.0, "kp": 900.0, "kf": 0.0, "ki": 1e-3, "allow_unstable": False, "inner_loop": "position"},
    builds=ForceController,
    name="force_control", title="direct force control (inner position loop, PI on the force)",
    doc="x_F = x_d - (k_F e_f + k_I integral e_f) n, e_f = f_d - f; tau = B y + n + J^T h_e, y = J^-1 (x_d'' + "
        "M_d^-1 (K_D (x_d' - x') + K_P (x_F - x)) - J' q') (sec. 9.4.1): at rest f = f_d, the tip f_d / k inside "
        "the wall; stable iff k_D (1 + k_F k) > m_d k_I k.",
    settings=ForceSettings,
    keys=(Key("normal", "pair", "the pressed wall's outward normal, along which the force is controlled", "",
              default=(-1.0, 0.0), what="a direction (x, y)"),
          Key("force", "number", "f_d, the normal force to press with (>= 0: pressing, never pulling)", "N",
              default=10.0, what="N, >= 0"),
          Key("md", "number", "the inner loop's apparent mass M_d", "kg", default=1.0, what="kg, > 0"),
          Key("kd", "number", "the inner loop's damping K_D", "N s/m", default=60.0, what="N s/m, > 0"),
          Key("kp", "number", "the inner loop's stiffness K_P", "N/m", default=900.0, what="N/m, > 0"),
          Key("kf", "number", "k_F, the force loop's proportional gain", "m/N", default=0.0, what="m/N, >= 0"),
          Key("ki", "number", "k_I, the force loop's integral gain (0: P only)", "m/(N s)", default=1e-3,
              what="m/(N s), >= 0"),
          Key("allow_unstable", "boolean", "run a force loop beyond its Routh-Hurwitz limit anyway", default=False,
              what="true or false"),
          Key("inner_loop", "string", "the inner loop along the normal: a position loop the force moves the target "
              "of (sec. 9.4.1), or a velocity loop, the position feedback removed (sec. 9.4.2)", default="position",
              choices=INNER_LOOPS, what="the inner loop")),
    build=lambda s, *, arm_hat, reference: ForceController(arm_hat, reference, s.law.normal, s.law.force,
                                                           s.law.md, s.law.kd, s.law.kp, s.law.kf, s.law.ki,
                                                           inner_loop=s.law.inner_loop),
    paths=frozenset({RUN_COMMAND}),
    theory="the force loop's Routh-Hurwitz ratio below 1; at rest f(T) = f_inf (f_d with an integral) to 1e-6 "
           "and x(T) = x_inf to 1 um",
    checks=_force_checks,
    caption=lambda c: (f"f_d = {c.force:g} N, k_F = {c.kf:g} m/N, k_I = {c.ki:g} m/(N s); inner {c.inner_loop} loop "
                       f"M_d = {c.md:g} kg, "
                       f"K_D = {c.kd:g} N s/m, K_P = {c.kp:g} N/m"),
    describe=lambda c: {"normal": list(c.normal), "force_n": c.force, "md_kg": c.md, "kd_n_s_m": c.kd,
                        "kp_n_m": c.kp, "kf_m_n": c.kf, "ki_m_n_s": c.ki, "inner_loop": c.inner_loop},
    tracking=False, sampled_control=False, noun="the force controller", contact_theory=_force_theory,
    premise=_force_premise, contact_design=_force_design,
))  # fmt: skip
CONTROLLERS.add(Kind(
    example={"normal": [-1.0, 0.0], "force": 10.0, "wn": 5.0, "zeta": 1.0, "force_wn": 30.0, "force_zeta": 1.0},
    builds=HybridController,
    name="hybrid", title="hybrid force/motion control",
    doc="tau = B J^-1 (a - J' q') + C q' + N + J^T h_e; where the reference lies beyond the wall, t'a tracks it "
        "along the wall and n'a = (k_Df f' - k_Pf (f_d - f)) / k drives the elastic force f = k delta to f_d, "
        "elsewhere a = x_d'' + K_D e' + K_P e (sec. 9.7): e_f'' + k_Df e_f' + k_Pf e_f = 0 on the wall, "
        "e_t'' + K_D e_t' + K_P e_t = 0 along it, e'' + K_D e' + K_P e = 0 off it.",
    settings=HybridSettings,
    keys=(Key("normal", "pair", "the wiped wall's outward normal: force control along it, motion along the wall",
              "", default=(-1.0, 0.0), what="a direction (x, y)"),
          Key("force", "number", "f_d, the normal force to wipe with (>= 0: pressing, never pulling)", "N",
              default=10.0, what="N, >= 0"),
          Key("wn", "number", "the motion loop's natural frequency (K_P = wn^2)", "rad/s",
              default=DEFAULT_NATURAL_FREQUENCY, what="rad/s, > 0"),
          Key("zeta", "number", "the motion loop's damping ratio (K_D = 2 zeta wn)", "", default=DEFAULT_DAMPING_RATIO,
              what="> 0"),
          Key("force_wn", "number", "the force loop's natural frequency (k_Pf = force_wn^2)", "rad/s", default=30.0,
              what="rad/s, > 0"),
          Key("force_zeta", "number", "the force loop's damping ratio (k_Df = 2 force_zeta force_wn)", "",
              default=1.0, what="> 0")),
    build=lambda s, *, arm_hat, reference: HybridController(arm_hat, reference, s.law.normal, s.law.force, s.law.wn,
                                                            s.law.zeta, s.law.force_wn, s.law.force_zeta),
    paths=frozenset({RUN_COMMAND}),
    theory="the force error's and the motion error's equations at every sample to 1e-9 of their largest term, and "
           "each release from the wall at its closed-form instant to 1 us (exact model)",
    checks=_hybrid_checks,
    caption=lambda c: (f"f_d = {c.force:g} N; force loop wn = {c.force_wn:g} rad/s, zeta = {c.force_zeta:g}; "
                       f"motion loop wn = {c.wn:g} rad/s, zeta = {c.zeta:g}"),
    describe=lambda c: {"normal": list(c.normal), "force_n": c.force, "wn_rad_s": c.wn, "zeta": c.zeta,
                        "force_wn_rad_s": c.force_wn, "force_zeta": c.force_zeta},
    tracking=False, sampled_control=False, noun="the hybrid controller", contact_theory=_hybrid_theory,
    premise=_wall_premise, contact_design=_hybrid_design,
))  # fmt: skip
