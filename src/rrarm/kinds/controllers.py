"""The controller kinds of ``[controller]``: one row each, in :data:`CONTROLLERS`, gathered from their families.

Each family is a module of its own beside this one (:mod:`.linearizing`, :mod:`.pd`, :mod:`.adaptive`,
:mod:`.sliding_mode`, :mod:`.robust`, :mod:`.compliance`, :mod:`.force`) holding its kinds' settings, their theory on a run and their rows
(``ROWS``); this module lists the families in the registry's order, and holds what every kind shares: the
loop's own settings and keys. A new law is its own module in ``rrarm.control``, its family module here (or a row
in one) and one entry in :data:`FAMILIES`.


Each row carries the kind's settings (a frozen dataclass that validates
itself, so Python construction obeys the rules a scenario file does), its
keys, its builder, the features it implies, the paths that run it, and
``checks``: the verdict rows its theory supports on a run, as a
:class:`Findings`. The loop's own options, shared by every kind (``rate``,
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

import math
from dataclasses import dataclass

import numpy as np

from ..control.singularity import DEFAULT_DAMPING_BAND, SingularityPolicy
from ..model.arm import RRArm
from . import adaptive, compliance, force, linearizing, pd, robust, sliding_mode
from .adaptive import ENERGY_BALANCE_TOLERANCE, AdaptiveJointSettings, AdaptiveOperationalSettings, adaptive_checks
from .compliance import AdmittanceSettings, ComplianceSettings, ImpedanceSettings
from .force import ForceSettings, HybridSettings
from .keys import FieldError, Key
from .linearizing import JointComputedTorqueSettings, OperationalSpaceSettings
from .pd import JointPDSettings, OperationalPDSettings
from .registry import Kind, Registry
from .shared import Findings, set_field
from .sliding_mode import SlidingModeSettings

__all__ = [
    "CONTROLLERS",
    "FAMILIES",
    "ControllerSettings",
    "Findings",
    "LOOP_KEYS",
    "OperationalSpaceSettings",
    "JointComputedTorqueSettings",
    "OperationalPDSettings",
    "JointPDSettings",
    "AdaptiveOperationalSettings",
    "AdaptiveJointSettings",
    "SlidingModeSettings",
    "ComplianceSettings",
    "ImpedanceSettings",
    "ForceSettings",
    "HybridSettings",
    "AdmittanceSettings",
    "ENERGY_BALANCE_TOLERANCE",
    "adaptive_checks",
]

#: The families of controller kinds, in the order their rows are listed (help, the manual, the schema).
FAMILIES = (linearizing, pd, adaptive, sliding_mode, robust, compliance, force)

#: The controller kinds, by ``[controller].type``; a table without ``type`` is the exercise's law.
CONTROLLERS = Registry("controller", default="operational_space")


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
            raise FieldError(
                "type", f"must be one of {', '.join(repr(n) for n in CONTROLLERS.names)}, got {self.type!r}"
            )
        kind = CONTROLLERS[self.type]
        if self.law is None:
            set_field(self, "law", kind.file.settings())
        elif type(self.law) is not kind.file.settings:
            raise TypeError(
                f"law must be {kind.file.settings.__name__} for a {self.type} controller, got {type(self.law).__name__}"
            )
        if self.rate is not None:
            if not kind.builder.sampled_control:
                noun = kind.noun or f"the {kind.title}"
                raise FieldError(
                    "rate",
                    f"{noun} runs under continuous control only (its state, an adaptive law's "
                    "estimates or a force loop's integral, is integrated with the arm, or its law "
                    "switches where the integrator restarts); remove rate",
                )
            if not (math.isfinite(self.rate) and self.rate > 0.0):
                raise FieldError("rate", f"must be > 0 Hz, got {self.rate!r}")
            set_field(self, "rate", float(self.rate))
        if self.torque_limit is not None:
            limit = np.broadcast_to(np.asarray(self.torque_limit, dtype=float), (2,))
            if not np.all(limit > 0.0):
                raise FieldError("torque_limit", f"must be > 0 N m, got {[float(v) for v in limit]}")
            set_field(self, "torque_limit", tuple(float(v) for v in limit))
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
        """ "stop", "damped" or "damped_constant" (only the operational-space law damps)."""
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
    Key(
        "rate",
        "number",
        "controller rate, sampled-data control with zero-order hold (default: continuous)",
        "Hz",
        what="controller rate in Hz, sampled-data control",
    ),
    Key("torque_limit", "pair_or_number", "saturation per joint (default: none)", "N m", what="N m per joint"),
    Key("model", "table", "the controller's model of the arm: [controller.model] (default: the plant's nominal arm)"),
    Key("redundancy", "table", "an arm of 3 to 7 links: what its spare joints do, [controller.redundancy]"),
)


for _family in FAMILIES:
    for _row in _family.ROWS:
        CONTROLLERS.add(_row)
