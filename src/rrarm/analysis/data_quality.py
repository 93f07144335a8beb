"""An identification data run judged as data: is it fit for ``rrarm identify``?

An excitation run (:class:`rrarm.control.excitation.FourierExcitation`) is not
a tracking task: its specification is the data it records. It is fit when

- the regressor of the run's own motion is as well conditioned as the design
  promised: cond(Y) of Y(q, q', q'') stacked over the run's samples, with q''
  the plant's acceleration at each sample, at most the design's cond(Y) (of
  the reference over one period) plus :data:`CONDITION_ALLOWANCE`;
- the arm kept the joint-rate bound the design kept (|q_i'| <= its
  ``rate_limit``), where the design declares one;
- the torque never saturated, where the run has a torque limit (a saturated
  joint no longer follows the designed excitation).
"""

from __future__ import annotations

import numpy as np

from ..control.excitation import FourierExcitation, regressor_condition_number
from ..model.arm import RRArm
from ..model.regressor import regressor
from ..sim.result import SimulationResult
from .verdict import Check, not_evaluated

__all__ = ["excitation_checks", "data_condition_number", "CONDITION_ALLOWANCE"]

#: How far the run's cond(Y) may exceed the design's: the arm follows the designed trajectory only as closely
#: as its controller tracks it (with noise, a wrong model, sampled control), and cond(Y) moves with it. The
#: shipped excitation, tracked to about 2 cm by its 20 % wrong model, records cond(Y) = 3.44 against the design's
#: 3.08 (+12 %) and still identifies every parameter within 1.2 %; 25 % more would widen the bound on the
#: estimates' relative error by as much.
CONDITION_ALLOWANCE = 0.25


def data_condition_number(result: SimulationResult, plant: RRArm) -> float:
    """cond(Y) of the regressor over every sample of the run, q'' the plant's acceleration there."""
    qdd = plant.forward_dynamics(result.q, result.qd, result.tau)
    y = regressor(result.q, result.qd, qdd, coulomb_velocity=plant.coulomb_velocity).reshape(-1, 9)
    return float(np.linalg.cond(y))


def excitation_checks(result: SimulationResult, excitation: FourierExcitation, plant: RRArm) -> list[Check]:
    """The data rows of an excitation run's verdict.

    Parameters
    ----------
    result : SimulationResult
    excitation : FourierExcitation
        The run's reference, with its design's rate bound.
    plant : RRArm

    Returns
    -------
    list of Check
        ``data_condition``, ``rates_within_limit`` and ``no_saturation``.
    """
    design = regressor_condition_number(plant, excitation)
    bound = design * (1.0 + CONDITION_ALLOWANCE)
    measured = data_condition_number(result, plant)
    checks = [
        Check(
            "data_condition",
            f"cond(Y) of the run's motion, at most the design's {design:.3g} plus {CONDITION_ALLOWANCE:.0%}",
            measured,
            bound,
            "",
            measured <= bound,
        )
    ]
    peak_rate = float(np.max(np.abs(result.qd)))
    if np.isfinite(excitation.rate_limit):
        checks.append(
            Check(
                "rates_within_limit",
                "largest |q_i'|, within the design's rate bound",
                peak_rate,
                excitation.rate_limit,
                "rad/s",
                peak_rate <= excitation.rate_limit,
            )
        )
    else:
        checks.append(
            not_evaluated(
                "rates_within_limit",
                "largest |q_i'|, within the design's rate bound",
                "the excitation declares no rate_limit_rad_s",
                "rad/s",
            )
        )
    limit = result.settings.torque_limit_n_m
    description = "share of samples at which the demanded torque exceeded the limit"
    if limit is None:
        checks.append(not_evaluated("no_saturation", description, "the run has no torque limit"))
    else:
        demand = result.tau_demand if result.tau_demand is not None else result.tau
        fraction = float(np.mean(np.any(np.abs(demand) > np.asarray(limit), axis=-1)))
        checks.append(Check("no_saturation", description, fraction, 0.0, "", fraction == 0.0))
    return checks
