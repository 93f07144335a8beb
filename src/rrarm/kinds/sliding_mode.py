"""Sliding-mode control with a boundary layer (sec. 8.5.3): the reaching condition outside the layer and the
error bound inside it, then tracking."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.sliding_mode import sliding_mode_checks
from ..control.sliding_mode import (
    DEFAULT_BOUNDARY_LAYER,
    DEFAULT_DISTURBANCE_BOUND,
    DEFAULT_REACHING_RATE,
    DEFAULT_SLIDING_MODE_GAIN,
    SlidingModeController,
)
from .keys import Key
from .registry import Backends, Builder, FileForm, Kind, Report, Theory
from .shared import RUN_AND_BATCH, Findings, continuous, kernel_law, pair_text, positive_pair, set_field
from .redundancy import SLIDING_LAW

__all__ = ["SlidingModeSettings", "ROWS"]


@dataclass(frozen=True)
class SlidingModeSettings:
    """Sliding-mode control: Lambda [1/s], rho and eta [m/s^2], phi [m/s] (:mod:`rrarm.control.sliding_mode`)."""

    sliding_gain: tuple = DEFAULT_SLIDING_MODE_GAIN
    disturbance_bound: tuple = DEFAULT_DISTURBANCE_BOUND
    reaching_rate: tuple = DEFAULT_REACHING_RATE
    boundary_layer: tuple = DEFAULT_BOUNDARY_LAYER

    def __post_init__(self):
        for name, unit in (
            ("sliding_gain", "1/s"),
            ("disturbance_bound", "m/s^2"),
            ("reaching_rate", "m/s^2"),
            ("boundary_layer", "m/s"),
        ):
            set_field(self, name, positive_pair(getattr(self, name), name, unit))


def _sliding_checks(record, controller, result) -> Findings:
    return Findings(
        checks=tuple(
            sliding_mode_checks(
                result, record.plant, controller, record.verification.accuracy, continuous=continuous(record)
            )
        )
    )


#: This family's rows, in the order the registry lists them (:mod:`rrarm.kinds.controllers`).
ROWS = (
    Kind(
        name="sliding_mode",
        title="sliding-mode control (boundary layer)",
        doc="Robust control (sec. 8.5.3) on s = e' + Lambda e: tau = B_hat J^-1 (p_ref'' + Lambda e' + (rho + eta) "
        "sat(s / phi) - J' q') + n_hat, for model errors at the tip within rho.",
        noun="the sliding-mode controller",
        file=FileForm(
            settings=SlidingModeSettings,
            keys=(
                Key(
                    "sliding_gain",
                    "pair_or_number",
                    "Lambda of the surface s = e' + Lambda e",
                    "1/s",
                    default=DEFAULT_SLIDING_MODE_GAIN[0],
                    what="Lambda in 1/s",
                ),
                Key(
                    "disturbance_bound",
                    "pair_or_number",
                    "rho, the model error at the tip the law overcomes",
                    "m/s^2",
                    default=DEFAULT_DISTURBANCE_BOUND[0],
                    what="rho in m/s^2",
                ),
                Key(
                    "reaching_rate",
                    "pair_or_number",
                    "eta, the reaching condition's rate",
                    "m/s^2",
                    default=DEFAULT_REACHING_RATE[0],
                    what="eta in m/s^2",
                ),
                Key(
                    "boundary_layer",
                    "pair_or_number",
                    "phi, the boundary layer's half-width",
                    "m/s",
                    default=DEFAULT_BOUNDARY_LAYER[0],
                    what="phi in m/s",
                ),
            ),
            example={"sliding_gain": 5.0, "disturbance_bound": 3.0, "reaching_rate": 0.5, "boundary_layer": 0.05},
        ),
        builder=Builder(
            build=lambda s, *, arm_hat, reference: SlidingModeController(
                arm_hat,
                reference,
                s.law.sliding_gain,
                s.law.disturbance_bound,
                s.law.reaching_rate,
                s.law.boundary_layer,
            ),
            builds=SlidingModeController,
            planar=SLIDING_LAW,
        ),
        theory=Theory(
            summary="outside the boundary layer the reaching condition s s' <= -eta |s| at every sample; inside it "
            "|e_i| within the bound phi / Lambda implies; then tracking",
            checks=_sliding_checks,
        ),
        report=Report(
            caption=lambda c: (
                f"Lambda = {pair_text(c.sliding_gain)} 1/s, rho + eta = {pair_text(c.switching_gain)} "
                f"m/s^2, phi = {pair_text(c.boundary_layer)} m/s"
            ),
            describe=lambda c: {
                "sliding_gain_1_s": list(c.sliding_gain),
                "disturbance_bound_m_s2": list(c.disturbance_bound),
                "reaching_rate_m_s2": list(c.reaching_rate),
                "boundary_layer_m_s": list(c.boundary_layer),
                "error_bound_m": list(c.error_bound_m),
            },
        ),
        backends=Backends(
            run_seconds_per_second=0.18,
            paths=RUN_AND_BATCH,
            rows=kernel_law(
                "sliding_mode",
                # 1 / phi, not phi: the compiled law multiplies (a division is a vector unit's slowest instruction).
                lambda c: (*c.sliding_gain, *c.switching_gain, *(1.0 / np.asarray(c.boundary_layer, dtype=float))),
            ),
        ),
    ),
)
