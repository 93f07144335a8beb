"""Slotine-Li adaptive control, in the task space and in joint space: the estimates of the nine base
parameters are the law's state; its theory is the energy balance of V and V non-increasing, then tracking."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.adaptive import EnergyBalance, balance_applies, energy_balance
from ..analysis.verdict import Check
from ..control.adaptive import DEFAULT_ADAPTATION_GAIN, DEFAULT_ADAPTIVE_KD, DEFAULT_SLIDING_GAIN, AdaptiveController
from ..model.regressor import BASE_PARAMETERS
from ..sim.result import BATCH_SIMULATOR
from .keys import FieldError, Key
from .redundancy import ADAPTIVE_JOINT_LAW
from .registry import Backends, Builder, FileForm, KernelForm, Kind, Report, Theory
from .shared import (
    ELBOW_KEY,
    RUN_AND_BATCH,
    Findings,
    check_elbow,
    elbow_sign,
    given,
    kd_key,
    kernel_law,
    pair_text,
    positive_pair,
    set_field,
)

__all__ = [
    "AdaptiveOperationalSettings",
    "AdaptiveJointSettings",
    "ENERGY_BALANCE_TOLERANCE",
    "adaptive_checks",
    "ROWS",
]


#: How far V(t) - V(0) + dissipated(t) may stray, relative to V(0): the integrator's tolerance bounds it.
ENERGY_BALANCE_TOLERANCE = 1e-6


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
            set_field(self, "kd", positive_pair(self.kd, "kd", "N m s/rad"))
        if self.sliding_gain is not None:
            set_field(self, "sliding_gain", positive_pair(self.sliding_gain, "sliding_gain", "1/s"))
        if self.adaptation_gain is not None:
            value = self.adaptation_gain
            gain = np.atleast_1d(np.asarray(value, dtype=float)) if not isinstance(value, str) else np.array([np.nan])
            if gain.size == 1:
                gain = np.repeat(gain, len(BASE_PARAMETERS))
            if gain.shape != (len(BASE_PARAMETERS),) or not np.all(np.isfinite(gain)) or np.any(gain < 0.0):
                raise FieldError(
                    "adaptation_gain",
                    "must be one number >= 0 or nine, one per base parameter ("
                    f"{', '.join(BASE_PARAMETERS)}), got {value!r}; 0 freezes a "
                    "parameter at the model's value",
                )
            set_field(self, "adaptation_gain", tuple(float(v) for v in gain))


@dataclass(frozen=True)
class AdaptiveJointSettings(AdaptiveOperationalSettings):
    """Slotine-Li adaptive control in joint space: as the operational one, with the inverse-kinematics branch."""

    elbow: str = "up"

    def __post_init__(self):
        super().__post_init__()
        check_elbow(self.elbow)


#: Why the energy balance is not checked on a run out of the compiled batch.
BATCH_DISSIPATION_REASON = (
    "not evaluated in the batch: its compiled loop does not integrate the dissipation beside the motion, and a "
    "quadrature over the output samples is not accurate to the balance's tolerance (rrarm run of the same "
    "scenario integrates it)"
)
#: Why the balance is not checked when the plant's friction lies outside the law's regressor.
OUTSIDE_REGRESSOR = (
    "the plant's Coulomb smoothing v_c differs from the model's, so its friction is outside the regressor"
)


def adaptive_checks(result, balance: EnergyBalance | None, reason: str = OUTSIDE_REGRESSOR) -> list[Check]:
    """The adaptive law's own theory on a run: V non-increasing and the energy balance, as verdict checks.

    ``reason`` says why there is no ``balance``, or no dissipation in it (the energy balance's row is then "not
    evaluated" with it).
    """
    if balance is None:
        return [Check("energy_balance", "the energy balance of V", None, None, "", None, reason)]
    tol = ENERGY_BALANCE_TOLERANCE
    description = "max |V(t) - V(0) + integral of sigma' K_D sigma + friction + saturation| / V(0)"
    if np.isnan(balance.relative_residual):  # V without its dissipation (a run out of the batch)
        checks = [Check("energy_balance", description, None, None, "", None, reason)]
    else:
        checks = [
            Check(
                "energy_balance",
                description,
                balance.relative_residual,
                tol,
                "",
                balance.relative_residual <= tol,
            )
        ]
    description = "largest rise of V between samples, / V(0)"
    if balance.saturated or balance.frozen_mismatch:
        why = (
            "saturation changed the demand"
            if balance.saturated
            else "a frozen parameter (adaptation gain 0) differs from the plant's"
        ) + ": its work can raise V, and the energy balance accounts for it"
        checks.append(Check("lyapunov_non_increasing", description, None, None, "", None, why))
    else:
        checks.append(
            Check(
                "lyapunov_non_increasing",
                description,
                balance.max_relative_increase,
                tol,
                "",
                balance.max_relative_increase <= tol,
            )
        )
    return checks


def _adaptive_checks(record, controller, result) -> Findings:
    if not balance_applies(result, controller):
        return Findings(checks=tuple(adaptive_checks(result, None)))
    if result.integrals is None and record.simulated_by == BATCH_SIMULATOR:
        # The balance holds to 1e-6 of V(0); a quadrature of the dissipation over the output samples misses it
        # by about 7e-4 (the joint-space law's documented example, 3 s), so only V's own growth is judged here.
        energy = energy_balance(result, controller, dissipation=False)
        return Findings(checks=tuple(adaptive_checks(result, energy, BATCH_DISSIPATION_REASON)), energy=energy)
    energy = energy_balance(result, controller)
    return Findings(checks=tuple(adaptive_checks(result, energy)), energy=energy)


def _adaptive_caption(ctrl) -> str:
    return f"Lambda = {pair_text(ctrl.sliding_gain)} 1/s, K_D = {pair_text(ctrl.kd)} N m s/rad"


def _adaptive_description(ctrl) -> dict:
    out = {
        "sliding_gain_1_s": list(ctrl.sliding_gain),
        "adaptation_gain": list(ctrl.adaptation_gain),
        "projection": ctrl.projection,
    }
    return {**out, "elbow": ctrl.elbow} if ctrl.space == "joint" else out


def _initial_estimates(model_rows, y0):
    """The estimates at t = 0: the model's base parameters (the columns of ``ARM_ROW`` from ``BASE``)."""
    from ..compiled.kernel_arm import BASE

    return model_rows[:, BASE : BASE + len(BASE_PARAMETERS)]


def _adaptive_parameters(ctrl) -> tuple:
    return (*ctrl.sliding_gain, *ctrl.kd, *ctrl.adaptation_gain, 1.0 if ctrl.projection else 0.0, elbow_sign(ctrl))


#: Where the elbow sits in the adaptive laws' row (_adaptive_parameters).
_ELBOW_ENTRY = 4 + len(BASE_PARAMETERS) + 1


def _adaptive_law(name: str, *, joint: bool) -> KernelForm:
    # The estimates start at the controller's model: its base parameters.
    return kernel_law(
        name,
        _adaptive_parameters,
        states=len(BASE_PARAMETERS),
        initial_state=_initial_estimates,
        elbow=_ELBOW_ENTRY if joint else None,
        reads_coulomb_velocity=True,
    )


_ADAPTIVE_KEYS = (
    kd_key("N m s/rad", f"K_D on the sliding variable (default {DEFAULT_ADAPTIVE_KD[0]:g})"),
    Key(
        "sliding_gain",
        "pair_or_number",
        f"Lambda of q_r' (default {DEFAULT_SLIDING_GAIN[0]:g})",
        "1/s",
        what="diagonal in 1/s",
    ),
    Key(
        "adaptation_gain",
        "numbers_or_number",
        "Gamma's diagonal, one per base parameter ("
        f"{', '.join(BASE_PARAMETERS)}) or one for all, >= 0 (0 freezes it; default {DEFAULT_ADAPTATION_GAIN})",
        length=9,
        what="Gamma: one number, or one per base parameter (" + ", ".join(BASE_PARAMETERS) + ")",
    ),
    Key(
        "projection",
        "boolean",
        "keep the estimates physical: friction >= 0, B(q) positive definite",
        default=False,
        what="true or false",
    ),
)


def _adaptive_build(space):
    def build(s, *, arm_hat, reference):
        law = s.law
        return AdaptiveController(
            arm_hat,
            reference,
            space=space,
            elbow=s.elbow,
            projection=law.projection,
            **given(kd=law.kd, sliding_gain=law.sliding_gain, adaptation_gain=law.adaptation_gain),
        )

    return build


#: This family's rows, in the order the registry lists them (:mod:`rrarm.kinds.controllers`).
ROWS = (
    Kind(
        name="adaptive_operational",
        title="Slotine-Li adaptive control, operational space",
        doc="Slotine-Li adaptive control with q_r' = J^-1 (p_ref' + Lambda e): the estimates of the nine base "
        "parameters are the controller's state, integrated with the arm.",
        noun="the operational-space adaptive controller",
        file=FileForm(
            settings=AdaptiveOperationalSettings,
            keys=_ADAPTIVE_KEYS,
            example={"kd": 10.0, "sliding_gain": 5.0, "adaptation_gain": 1.0, "projection": True},
        ),
        builder=Builder(
            build=_adaptive_build("task"),
            builds=AdaptiveController,
            recognizes=lambda c: c.space == "task",
            sampled_control=False,
        ),
        theory=Theory(
            summary="the energy balance of V to 1e-6 of V(0), V non-increasing, then tracking", checks=_adaptive_checks
        ),
        report=Report(caption=_adaptive_caption, describe=_adaptive_description, gains=lambda c: (None, c.kd)),
        backends=Backends(
            run_seconds_per_second=0.27, paths=RUN_AND_BATCH, rows=_adaptive_law("adaptive_operational", joint=False)
        ),
    ),
    Kind(
        name="adaptive_joint",
        title="Slotine-Li adaptive control, joint space",
        doc="Slotine-Li adaptive control on the joint reference from inverse kinematics.",
        noun="the joint-space adaptive controller",
        file=FileForm(
            settings=AdaptiveJointSettings,
            keys=(*_ADAPTIVE_KEYS, ELBOW_KEY),
            example={
                "kd": 10.0,
                "sliding_gain": 5.0,
                "adaptation_gain": [1.0, 1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 0.5],
                "projection": False,
                "elbow": "up",
            },
        ),
        builder=Builder(
            build=_adaptive_build("joint"),
            builds=AdaptiveController,
            recognizes=lambda c: c.space == "joint",
            sampled_control=False,
            planar=ADAPTIVE_JOINT_LAW,
        ),
        theory=Theory(
            summary="the energy balance of V to 1e-6 of V(0), V non-increasing, then tracking", checks=_adaptive_checks
        ),
        report=Report(caption=_adaptive_caption, describe=_adaptive_description, gains=lambda c: (None, c.kd)),
        backends=Backends(
            run_seconds_per_second=0.22, paths=RUN_AND_BATCH, rows=_adaptive_law("adaptive_joint", joint=True)
        ),
    ),
)
