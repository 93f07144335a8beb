"""Joint-space robust control by Lyapunov redesign (sec. 8.5.3): the robustness condition |eta| <= rho at every
sample and V within its envelope down to the ultimate bound, then tracking."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.robust import robust_checks
from ..control.robust import DEFAULT_ROBUST_GAIN, DEFAULT_ROBUST_LAYER, JointRobustController
from .keys import FieldError, Key
from .registry import Backends, Builder, FileForm, Kind, Report, Theory
from .shared import (
    ELBOW_KEY,
    RUN_AND_BATCH,
    WN_KEY,
    ZETA_KEY,
    DesignedGains,
    Findings,
    check_elbow,
    continuous,
    elbow_sign,
    gain_features,
    kd_key,
    kernel_law,
    kp_key,
    pair_text,
    pd_gains,
)

__all__ = ["JointRobustSettings", "ROWS"]


@dataclass(frozen=True)
class JointRobustSettings(DesignedGains):
    """Joint-space robust control: joint gains (or wn, zeta), rho [rad/s^2], epsilon [rad] and the elbow."""

    robust_gain: float = DEFAULT_ROBUST_GAIN
    boundary_layer: float = DEFAULT_ROBUST_LAYER
    elbow: str = "up"

    def __post_init__(self):
        super().__post_init__()
        check_elbow(self.elbow)
        for key, unit in (("robust_gain", "rad/s^2"), ("boundary_layer", "rad")):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0.0):
                raise FieldError(key, f"must be a number > 0 {unit}, got {value!r}")


def _robust_checks(record, controller, result) -> Findings:
    return Findings(checks=tuple(robust_checks(result, record.plant, controller, continuous=continuous(record))))


def _caption(ctrl) -> str:
    return (
        f"K_P = {pair_text(ctrl.kp)} 1/s^2, K_D = {pair_text(ctrl.kd)} 1/s, rho = {ctrl.robust_gain:g} rad/s^2, "
        f"epsilon = {ctrl.boundary_layer:g} rad"
    )


def _description(ctrl) -> dict:
    return {
        "robust_gain_rad_s2": ctrl.robust_gain,
        "boundary_layer_rad": ctrl.boundary_layer,
        "decay_rate_1_s": ctrl.decay_rate,
        "ultimate_bound_rad2_s": ctrl.ultimate_bound,
        "error_bound_rad": ctrl.error_bound_rad,
        "elbow": ctrl.elbow,
    }


#: This family's rows, in the order the registry lists them (:mod:`rrarm.kinds.controllers`).
ROWS = (
    Kind(
        name="joint_robust",
        title="joint-space robust control (Lyapunov redesign)",
        doc="Robust control in joint space (sec. 8.5.3): tau = B_hat (q_d'' + K_D q~' + K_P q~ + w) + n_hat, "
        "w = rho z / max(|z|, epsilon), z = q~ / 2 + q~' / K_D, for model errors within rho as a joint "
        "acceleration: the error then decays into the ultimate bound sqrt(rho epsilon / (2 mu s)).",
        noun="the joint-space robust controller",
        file=FileForm(
            settings=JointRobustSettings,
            keys=(
                WN_KEY,
                ZETA_KEY,
                kp_key("1/s^2"),
                kd_key("1/s"),
                Key(
                    "robust_gain",
                    "number",
                    "rho, the model error as a joint acceleration the law overcomes",
                    "rad/s^2",
                    default=DEFAULT_ROBUST_GAIN,
                    what="rho in rad/s^2, > 0",
                ),
                Key(
                    "boundary_layer",
                    "number",
                    "epsilon, the half-width of the layer in z = q~ / 2 + q~' / K_D inside which w is linear",
                    "rad",
                    default=DEFAULT_ROBUST_LAYER,
                    what="epsilon in rad, > 0",
                ),
                ELBOW_KEY,
            ),
            example={"wn": 5.0, "zeta": 1.0, "robust_gain": 10.0, "boundary_layer": 0.05, "elbow": "up"},
            vary=JointRobustSettings.varied,
        ),
        builder=Builder(
            build=lambda s, *, arm_hat, reference: JointRobustController(
                arm_hat,
                reference,
                s.law.kp,
                s.law.kd,
                robust_gain=s.law.robust_gain,
                boundary_layer=s.law.boundary_layer,
                elbow=s.law.elbow,
            ),
            builds=JointRobustController,
            features=gain_features,
        ),
        theory=Theory(
            summary="the robustness condition |eta| <= rho at every sample (eta the model error as a joint "
            "acceleration, from the plant's accelerations) and V = xi^T Q xi within V(0) exp(-mu t) + "
            "rho epsilon / (2 mu) (1 - exp(-mu t)); then tracking",
            checks=_robust_checks,
        ),
        report=Report(caption=_caption, describe=_description, gains=pd_gains),
        backends=Backends(
            run_seconds_per_second=0.26,
            paths=RUN_AND_BATCH,
            rows=kernel_law(
                "joint_robust",
                # 1 / K_D after the elbow: the compiled law multiplies by it rather than divide.
                lambda c: (
                    *c.kp,
                    *c.kd,
                    c.robust_gain,
                    c.boundary_layer,
                    elbow_sign(c),
                    *(1.0 / np.asarray(c.kd, dtype=float)),
                ),
                elbow=6,
            ),
        ),
    ),
)
