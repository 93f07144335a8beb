"""The n-link sliding-mode law's theory, checked on its run (:mod:`rrarm.control.redundant_sliding`).

The verdict is :func:`rrarm.analysis.planar_verdict.verify_planar_run`'s (the common rows on the tip, the plant's
energy balance, the joint limits) with the two-link law's own rows (:func:`rrarm.analysis.sliding_mode.sliding_rows`):
``reaching_condition`` (outside the layer s_i s_i' <= -eta_i |s_i|) and ``boundary_layer_bound`` (inside it,
|e_i| within the decay to phi_i / Lambda_i), s and s' from the plant's true tip error and accelerations (a
simulation knows them), so a model error the law's rho does not cover shows as a broken reaching condition.
"""

from __future__ import annotations

import numpy as np

from ..control.redundant_sliding import RedundantSlidingModeController
from .planar_verdict import joint_limits_row, plant_energy_row, verify_planar_run
from .sliding_mode import sliding_rows
from .verdict import VerificationSettings, Verdict

__all__ = ["verify_redundant_sliding", "planar_sliding_surface"]


def planar_sliding_surface(run):
    """The tip error e, e' and s = e' + Lambda e, s' along an n-link sliding-mode run, from the plant's dynamics.

    Parameters
    ----------
    run : rrarm.PlanarRun

    Returns
    -------
    e, ed, s, sd : ndarray, shape (K, 2)
        [m], [m/s], [m/s], [m/s^2].
    """
    arm, law = run.arm, run.controller
    p_d, pd_d, pdd_d = (np.asarray(part, dtype=float) for part in law.reference(run.t))
    qdd = arm.forward_dynamics(run.q, run.qd, run.tau)
    tip_acceleration = np.einsum("...ij,...j->...i", arm.jacobian(run.q), qdd) + arm.jacobian_dot_times_qd(
        run.q, run.qd
    )
    lam = np.asarray(law.sliding_gain)
    e, ed = p_d - run.tip, pd_d - run.tip_velocity
    return e, ed, ed + lam * e, (pdd_d - tip_acceleration) + lam * ed


def verify_redundant_sliding(run, settings: VerificationSettings = VerificationSettings()) -> Verdict:
    """The verdict of a run of a :class:`rrarm.RedundantSlidingModeController`.

    Parameters
    ----------
    run : rrarm.PlanarRun
    settings : VerificationSettings
        Thresholds; ``accuracy`` bounds the error's excess over the layer's bound [m].

    Returns
    -------
    Verdict

    Raises
    ------
    TypeError
        A run of another controller.
    """
    law = run.controller
    if not isinstance(law, RedundantSlidingModeController):
        raise TypeError(
            f"verify_redundant_sliding judges runs of a RedundantSlidingModeController, got {type(law).__name__}'s"
        )
    e, ed, s, sd = planar_sliding_surface(run)
    return verify_planar_run(
        run,
        e,
        ed,
        design_reason="sliding mode designs no linear error dynamics: its rows are the reaching condition and the "
        "boundary layer's bound",
        extra_checks=[
            *sliding_rows(run.t, e, s, sd, law, settings.accuracy),
            plant_energy_row(run),
            joint_limits_row(run),
        ],
        settings=settings,
    )
