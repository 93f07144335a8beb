"""What every interaction law's check on a run shares: when the law's equation applies to the run, and the
plant's own task acceleration that the equations' residuals are measured with.
"""

from __future__ import annotations

import numpy as np

from ..model.arm import RRArm
from ..sim.result import SimulationResult

__all__ = [
    "IMPEDANCE_RESIDUAL_TOLERANCE",
    "SAMPLED_REASON",
    "stopped_early",
    "equation_premise",
    "plant_task_acceleration",
]

#: Largest residual of the impedance equation relative to its largest term.
IMPEDANCE_RESIDUAL_TOLERANCE = 1e-9
#: Why a continuous law's equation is not held to a run under sampled-data control or on noisy sensors.
SAMPLED_REASON = (
    "sampled-data control or noisy sensors: the equation is the continuous law's, which a held torque only approaches"
)


def stopped_early(result: SimulationResult) -> str:
    """Why no check applies to a run that stopped before its end ("" for one that ran to it)."""
    return "" if result.success else f"the run stopped early ({result.status})"


def equation_premise(result: SimulationResult, exact_model: bool, saturated: bool, continuous: bool = True) -> str:
    """Why a law's equation along the run does not apply to it ("" when it does): it stopped early, the model is
    wrong (the decoupling's premise), it ran sampled or on noisy sensors, or saturation clipped its torque."""
    return stopped_early(result) or (
        "the controller's model is not the plant (an exact-model check)"
        if not exact_model
        else SAMPLED_REASON
        if not continuous
        else "saturation clipped the law's torque"
        if saturated
        else ""
    )


def plant_task_acceleration(result: SimulationResult, plant: RRArm) -> np.ndarray:
    """x'' = J q'' + J' q' [m/s^2], shape (N, 2), q'' the plant's forward dynamics under tau and the walls' force."""
    q, qd, tau = result.q, result.qd, result.tau
    h_e = result.contact.exerted_force if result.contact is not None else np.zeros_like(tau)
    jac = plant.jacobian(q)
    qdd = plant.forward_dynamics(q, qd, tau - np.einsum("nji,nj->ni", jac, h_e))
    return np.einsum("nij,nj->ni", jac, qdd) + np.einsum("nij,nj->ni", plant.jacobian_dot(q, qd), qd)
