"""What the controller kinds share: value checks, the keys several kinds take, what a verdict's theory is, and
the premises its checks read from a run's record (:class:`rrarm.kinds.verdicts.RunRecord`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields

import numpy as np

from ..analysis.adaptive import EnergyBalance
from ..control.controllers import DEFAULT_DAMPING_RATIO, DEFAULT_NATURAL_FREQUENCY, gains_from_natural_frequency
from .keys import FieldError, Key
from .registry import BATCH_COMMAND, RUN_COMMAND, KernelForm

__all__ = [
    "DesignedGains",
    "compiled_laws",
    "positive_pair",
    "set_field",
    "check_elbow",
    "kp_key",
    "kd_key",
    "WN_KEY",
    "ZETA_KEY",
    "ELBOW_KEY",
    "law_default",
    "gain_features",
    "Findings",
    "exact_model",
    "continuous",
    "saturated",
    "pair_text",
    "given",
    "RUN_AND_BATCH",
    "elbow_sign",
    "kernel_law",
    "gains_caption",
    "pd_gains",
    "normal_gain",
]


def positive_pair(value, name, unit, *, positive=True):
    """Two finite numbers (one broadcast to both), > 0 where ``positive``; FieldError naming ``name`` else."""
    try:
        pair = np.broadcast_to(np.asarray(value, dtype=float), (2,))
    except (ValueError, TypeError):
        raise FieldError(name, f"must be a number or two numbers ({unit}), got {value!r}") from None
    if not np.all(np.isfinite(pair)) or (positive and np.any(pair <= 0.0)):
        raise FieldError(name, f"must be > 0 (a positive-definite diagonal gain), got {[float(v) for v in pair]}")
    return tuple(float(v) for v in pair)


def set_field(obj, name, value):
    object.__setattr__(obj, name, value)


def check_elbow(elbow):
    if elbow not in ("up", "down"):
        raise FieldError("elbow", f"must be one of 'up', 'down', got {elbow!r}")


def kp_key(unit, doc="diagonal of K_P"):
    return Key("kp", "pair_or_number", doc, unit, what=f"diagonal of K_P in {unit}")


def kd_key(unit, doc="diagonal of K_D"):
    return Key("kd", "pair_or_number", doc, unit, what=f"diagonal of K_D in {unit}")


WN_KEY = Key(
    "wn",
    "pair_or_number",
    "natural frequency of each error axis (instead of kp, kd)",
    "rad/s",
    default=DEFAULT_NATURAL_FREQUENCY,
    what="natural frequency in rad/s",
)


ZETA_KEY = Key(
    "zeta",
    "pair_or_number",
    "damping ratio of each error axis (with wn)",
    "",
    default=DEFAULT_DAMPING_RATIO,
    what="damping ratio",
)


ELBOW_KEY = Key(
    "elbow",
    "string",
    "inverse-kinematics branch of the joint reference",
    default="up",
    choices=("up", "down"),
    what="inverse-kinematics branch",
)


def pd_gains(ctrl) -> tuple:
    """(K_P, K_D) of a built law that has both, for :attr:`rrarm.kinds.registry.Report.gains`."""
    return ctrl.kp, ctrl.kd


def law_default(cls, name):
    return next(f.default for f in fields(cls) if f.name == name)


def gain_features(settings) -> set[str]:
    kp, kd = getattr(settings, "kp", None), getattr(settings, "kd", None)
    return {"per_axis_gains"} if kp is not None and (kp[0] != kp[1] or kd[0] != kd[1]) else set()


@dataclass(frozen=True, eq=False)
class Findings:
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


def exact_model(record) -> bool:
    return record.arm_hat == record.plant


def continuous(record) -> bool:
    return record.rate is None and record.noise is None


def saturated(record, result) -> bool:
    limit = record.torque_limit
    return limit is not None and bool(np.any(np.abs(result.tau_demand) > np.asarray(limit)))


def pair_text(values) -> str:
    """One number for both axes when they agree, "(a, b)" otherwise."""
    return f"{values[0]:g}" if values[0] == values[1] else f"({values[0]:.3g}, {values[1]:.3g})"


def given(**options):
    """The options that are set, for a law whose defaults live in its own class."""
    return {k: v for k, v in options.items() if v is not None}


RUN_AND_BATCH = frozenset({RUN_COMMAND, BATCH_COMMAND})


def elbow_sign(ctrl) -> float:
    return 1.0 if ctrl.elbow == "up" else -1.0


def compiled_laws():
    """The batch's scalar laws, :mod:`rrarm.compiled.kernel_laws` (they load Numba: imported when a batch runs)."""
    from ..compiled import kernel_laws

    return kernel_laws


def kernel_law(name: str, parameters, **options) -> KernelForm:
    """The kind's law in the compiled batch: :mod:`rrarm.compiled.kernel_laws`'s ``name`` reading ``parameters(built)``."""
    return KernelForm(lambda: getattr(compiled_laws(), name), parameters, **options)


def interaction_law(name: str, parameters, **options) -> KernelForm:
    """An interaction law in the compiled batch: :mod:`rrarm.compiled.kernel_interaction`'s ``name`` reading
    ``parameters(built)`` (run on the loop with walls, :mod:`rrarm.compiled.contact_loop`)."""

    def scalar():
        from ..compiled import kernel_interaction

        return getattr(kernel_interaction, name)

    return KernelForm(scalar, parameters, **options)


def gains_caption(ctrl) -> str:
    return f"kp = ({ctrl.kp[0]:g}, {ctrl.kp[1]:g}), kd = ({ctrl.kd[0]:g}, {ctrl.kd[1]:g})"


def normal_gain(diagonal, normal) -> float:
    """n' diag(g) n: a diagonal gain along a wall's normal."""
    return float(diagonal[0] * normal[0] ** 2 + diagonal[1] * normal[1] ** 2)


@dataclass(frozen=True)
class DesignedGains:
    """K_P and K_D of a law whose linear part is designed as e'' + K_D e' + K_P e = 0: given as the gains, or as
    wn [rad/s] and zeta (not both; default 5 rad/s, 1).

    Attributes
    ----------
    kp, kd : tuple of float, shape (2,)
        K_P [1/s^2] and K_D [1/s] after construction, whichever way they were given.
    wn, zeta : tuple of float or None
        As given (None when the gains were).
    """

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
            set_field(self, "kp", positive_pair(self.kp, "kp", "1/s^2"))
            set_field(self, "kd", positive_pair(self.kd, "kd", "1/s"))
            return
        wn = DEFAULT_NATURAL_FREQUENCY if self.wn is None else self.wn
        zeta = DEFAULT_DAMPING_RATIO if self.zeta is None else self.zeta
        for key, value in (("wn", wn), ("zeta", zeta)):
            if min(np.atleast_1d(np.asarray(value, dtype=float))) <= 0.0:
                raise FieldError(key, f"must be > 0, got {value!r}")
        kp, kd = gains_from_natural_frequency(wn, zeta)
        set_field(self, "kp", kp)
        set_field(self, "kd", kd)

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
