"""A run's result from its loop states at the samples: one assembly, whichever integrator made the states.

:func:`rrarm.simulate` (every path of :mod:`rrarm.sim.simulate`) and a compiled batch's runs
(:meth:`rrarm.analysis.batch.BatchResult.run_result`) both hand their samples here, so a run read out of a
batch is the same kind of record, with the same derived arrays, as the run simulated alone, and
:func:`rrarm.verify` judges both with the same code.
"""

from __future__ import annotations

import numpy as np

from ..model.arm import RRArm
from .loop import saturate
from .result import RunSettings, SimulationResult
from .trajectory import Trajectory

__all__ = ["assembled_result", "reference_at"]


def reference_at(reference, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(p_ref, p_ref', p_ref'') at times ``t`` of any shape, each shape ``t.shape + (2,)`` [m], [m/s], [m/s^2]."""
    t = np.asarray(t, dtype=float)
    return tuple(np.asarray(a, dtype=float).reshape(*t.shape, 2) for a in reference(t.reshape(-1)))


def assembled_result(
    arm: RRArm,
    trajectory: Trajectory,
    settings: RunSettings,
    *,
    given,
    reference,
    tau_demand: np.ndarray,
    limit=None,
    state_names: tuple = (),
    n_loop: int = 4,
    integrals: np.ndarray | None = None,
    contact=None,
    kinematics: tuple | None = None,
) -> SimulationResult:
    """The :class:`SimulationResult` of a run's states at its samples.

    Parameters
    ----------
    arm : RRArm
        The plant that was simulated.
    trajectory : Trajectory
        The loop's state y = (q, q', z) at the samples ``t``, shape (N, 4 + nz), and how the run ended.
    settings : RunSettings
        How the run was made.
    given : callable
        The control law as the caller gave it (what :func:`rrarm.verify` reads the run's theory from).
    reference : callable
        ``reference(t) -> (p, p', p'')``, each shape (N, 2) [m], [m/s], [m/s^2].
    tau_demand : ndarray, shape (N, 2)
        The controller's demand at the samples [N m].
    limit : ndarray, shape (2,), or None
        The loop's saturation [N m].
    state_names : tuple of str
        A name per controller state (empty for a law without state).
    n_loop : int
        Columns of y that are the loop's (4 + nz); the rest are an integrand's.
    integrals : ndarray, shape (N, m), or None
        What an integrand integrated beside the loop.
    contact : ContactLog or None
        What the walls did.
    kinematics : tuple of ndarray, optional
        (p, p', det J, p_ref, p_ref', p_ref'') at the samples, where the caller computed them with the same
        functions for many runs at once (:meth:`rrarm.analysis.batch.BatchResult.kinematics`); default: here.

    Returns
    -------
    SimulationResult
    """
    t, y = trajectory.t, trajectory.y
    q, qd = y[:, :2], y[:, 2:4]
    if kinematics is None:
        kinematics = (arm.tip_position(q), arm.tip_velocity(q, qd), arm.jacobian_det(q), *reference_at(reference, t))
    p, pd, det_j, p_ref, pd_ref, pdd_ref = kinematics
    return SimulationResult(
        t=t,
        q=q,
        qd=qd,
        tau=saturate(tau_demand, limit),
        p=p,
        pd=pd,
        p_ref=p_ref,
        pd_ref=pd_ref,
        pdd_ref=pdd_ref,
        det_j=det_j,
        success=trajectory.status == "completed",
        status=trajectory.status,
        message=trajectory.message,
        settings=settings,
        tau_demand=tau_demand,
        control=trajectory.control,
        arm=arm,
        reference=reference,
        controller_state=y[:, 4:n_loop] if state_names else None,
        integrals=integrals,
        controller_state_names=tuple(state_names),
        contact=contact,
        controller=given,
    )
