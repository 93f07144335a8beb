"""What an integrator returns: one trajectory object, whichever path integrated the loop."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Trajectory"]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """The loop's state at the output samples and how the integration ended.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times [s] (a run that stopped at a singularity ends with a sample at the stop).
    y : ndarray, shape (N, n)
        The loop's state (q, q', the controller's state, an integrand's integrals) at ``t``.
    status : str
        One of :data:`rrarm.sim.loop.STATUSES`.
    message : str
        How the run ended, in a line.
    tau_demand : ndarray, shape (N, 2), or None
        The demand at the samples, where the integrator recorded it (the held torque of sampled control);
        None where the controller is evaluated again at the samples.
    control : ControlLog or None
        The controller's log at its ticks (sampled-data control).
    evaluations : int or None
        Right-hand side evaluations (adaptive integration).
    events : tuple of (float, int, str)
        Contact onsets and losses, (t [s], wall, "onset" or "loss"), in time order (a run with walls).
    """

    t: np.ndarray
    y: np.ndarray
    status: str
    message: str
    tau_demand: np.ndarray | None = None
    control: object = None
    evaluations: int | None = None
    events: tuple = ()
