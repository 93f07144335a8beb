"""What a redundant task law's theory says about its run (:mod:`rrarm.control.redundant`), checked on the run.

The verdict is :func:`rrarm.analysis.verdict.verify`'s, the one every run gets (completed, the closed form of
e'' + K_D e' + K_P e = 0, settling, final and steady-state error, clear of the singularity), with the rows of
the redundant law's own theory appended:

* ``null_space_inert``: the null-space torque gives the tip no acceleration, J B^-1 tau_null = 0 at every
  sample, as a fraction of |J B^-1| times the secondary command before projection (as a torque); dynamic
  consistency, with the exact model only;
* ``plant_energy_balance``: T + U - (T + U)(0) = int q'^T tau dt - int q'^T F(q') dt along the run, relative to
  int |q'^T tau| dt: the plant's B, C and N agree (B' - 2C skew-symmetric, N = dU/dq) and the integrator is
  accurate;
* ``self_motion_lyapunov``: once the tip has settled on a fixed target, the self-motion's V never grows:
  V = q'^T B q' / 2 + U(q) - k0 w(q) under Khatib's law, V = |q'|^2 / 2 - k0 w(q) under the pseudo-inverse
  resolution (V' = -k_N |q'|^2 in both: the spare joints settle and their motion dies out with damping);
* ``within_joint_limits``: every joint stays inside the arm's limits.

Each says "not evaluated" with the reason where its premise fails (no null-space motion, a model that is not the
plant, a moving target, the joint-space compensation, which has no such V, no joint limits).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..control.objectives import objective_value
from ..control.redundant import RedundantTaskController
from .planar_reference import secondary_objective_of, tip_reference_of
from .planar_verdict import energy_residual, joint_limits_row, limit_margin, plant_energy_row, verify_planar_run
from .verdict import Check, VerificationSettings, Verdict, not_evaluated

__all__ = ["RedundancyProfile", "redundancy_profile", "verify_redundant", "REDUNDANT_CHECKS"]

#: The rows a redundant task law's verdict adds to the common ones, in order.
REDUNDANT_CHECKS = ("null_space_inert", "plant_energy_balance", "self_motion_lyapunov", "within_joint_limits")
# J B^-1 tau_null vanishes to round-off (measured 2e-16 to 4e-16 relative).
_NULL_SPACE_BOUND = 1e-9
# |e| below which the tip counts as settled on its target for the self-motion's Lyapunov row [m]: there the task's
# residue in V' (about q'^T J^+ K_P e) is far below the round-off of V's differences.
_SETTLED_ERROR = 1e-9
# A rise of V between samples that is round-off, relative to V's largest magnitude.
_LYAPUNOV_ROUNDOFF = 1e-9


@dataclass(frozen=True, eq=False)
class RedundancyProfile:
    """What the spare joints did along a run, at every sample.

    Attributes
    ----------
    t : ndarray, shape (K,)
        [s].
    error, error_rate : ndarray, shape (K, 2)
        e = p_d - p [m] and e' [m/s].
    tau_null : ndarray, shape (K, n)
        The law's null-space torque [N m].
    null_space_leak : ndarray, shape (K,)
        |J B^-1 tau_null| / (|J B^-1| |u_tau|) with the plant's J and B, u_tau the law's secondary command as a
        torque before projection (u, or B u for an acceleration; 0 where it is 0).
    self_motion_energy : ndarray, shape (K,)
        q'^T B q' / 2 - p'^T Lambda p' / 2 [J], >= 0: the kinetic energy of the joints' motion beyond the least
        (in kinetic energy) that moves the tip as it moves, the self-motion whatever the resolution.
    objective : ndarray, shape (K,)
        The secondary objective w(q) (NaN without one).
    energy_residual : ndarray, shape (K,)
        T + U - (T + U)(0) - (W - W_friction) [J].
    limit_margin : ndarray, shape (K,)
        The smallest distance of any joint from its nearest limit [rad] (NaN without limits; < 0 beyond one).
    manipulability : ndarray, shape (K,)
        sqrt(det J J^T) [m^2].
    """

    t: np.ndarray
    error: np.ndarray = field(repr=False)
    error_rate: np.ndarray = field(repr=False)
    tau_null: np.ndarray = field(repr=False)
    null_space_leak: np.ndarray = field(repr=False)
    self_motion_energy: np.ndarray = field(repr=False)
    objective: np.ndarray = field(repr=False)
    energy_residual: np.ndarray = field(repr=False)
    limit_margin: np.ndarray = field(repr=False)
    manipulability: np.ndarray = field(repr=False)


def redundancy_profile(run) -> RedundancyProfile:
    """What the spare joints did along an n-link run, at every sample.

    Parameters
    ----------
    run : rrarm.PlanarRun
        Of a :class:`rrarm.RedundantTaskController` (``run.controller``), an n-link sliding-mode law or joint
        computed torque (their null-space torque is none: ``tau_null`` and ``null_space_leak`` are 0, and a
        joint law's objective is its path's, not the law's: NaN).

    Returns
    -------
    RedundancyProfile

    Raises
    ------
    TypeError
        A law of one's own, whose tip path is unknown.
    """
    arm, law = run.arm, run.controller
    reference = tip_reference_of(run)
    if reference is None:
        raise TypeError(f"a run of {type(law).__name__} has no tip path to profile against")
    p_d, pd_d, _ = (np.asarray(part, dtype=float) for part in reference(run.t))
    jac, mass = arm.jacobian(run.q), arm.mass_matrix(run.q)
    if hasattr(law, "torques"):  # the task-level laws, whose null-space torque is their own
        _, tau_null = law.torques(run.t, run.q, run.qd)
        mobility = np.swapaxes(np.linalg.solve(mass, np.swapaxes(jac, -1, -2)), -1, -2)  # J B^-1
        leak = np.linalg.norm(np.einsum("...ij,...j->...i", mobility, tau_null), axis=-1)
        # Relative to the torque before projection (u, or B u for an acceleration), whose size sets the round-off.
        commanded = law.secondary_command(run.q, run.qd)
        if law.resolves_accelerations:
            commanded = np.einsum("...ij,...j->...i", mass, commanded)
        scale = np.linalg.norm(mobility, axis=(-2, -1)) * np.linalg.norm(commanded, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            leak = np.where(scale > 0.0, leak / scale, 0.0)
    else:
        tau_null, leak = np.zeros_like(run.q), np.zeros(run.t.shape)
    secondary, posture, _, _ = secondary_objective_of(law)
    tip_velocity = arm.tip_velocity(run.q, run.qd)
    task_energy = 0.5 * np.einsum("...i,...ij,...j->...", tip_velocity, arm.task_inertia(run.q), tip_velocity)
    return RedundancyProfile(
        t=run.t,
        error=p_d - run.tip,
        error_rate=pd_d - tip_velocity,
        tau_null=tau_null,
        null_space_leak=leak,
        self_motion_energy=np.maximum(arm.kinetic_energy(run.q, run.qd) - task_energy, 0.0),
        objective=objective_value(getattr(law, "arm_hat", arm), run.q, secondary, posture),
        energy_residual=energy_residual(run),
        limit_margin=limit_margin(arm, run.q),
        manipulability=arm.manipulability(run.q),
    )


def _null_space_row(run, profile: RedundancyProfile, exact: bool) -> Check:
    description = (
        "largest |J B^-1 tau_null| / (|J B^-1| |u as a torque|): the null-space torque gives the tip no acceleration"
    )
    if not run.controller.acts_in_null_space:
        return not_evaluated("null_space_inert", description, "the law commands no null-space motion")
    if not exact:
        return not_evaluated(
            "null_space_inert", description, "the law's model is not the plant, whose B and J its projection misses"
        )
    leak = float(np.max(profile.null_space_leak))
    return Check("null_space_inert", description, leak, _NULL_SPACE_BOUND, "", leak <= _NULL_SPACE_BOUND)


def _lyapunov_row(run, profile: RedundancyProfile) -> Check:
    law = run.controller
    description = "largest rise of the self-motion's V between samples once the tip has settled, relative to |V|"
    if law.compensation == "joint_space":
        return not_evaluated(
            "self_motion_lyapunov",
            description,
            "the joint-space compensation cancels C q' too, so no V is known to decrease (q'^T B' q' / 2 remains)",
        )
    if not law.acts_in_null_space:
        return not_evaluated("self_motion_lyapunov", description, "the law commands no null-space motion")
    if law.arm_hat != run.arm:
        return not_evaluated("self_motion_lyapunov", description, "the law's model is not the plant")
    p_d, pd_d, pdd_d = (np.asarray(part, dtype=float) for part in law.reference(run.t))
    if np.any(p_d != p_d[0]) or np.any(pd_d != 0.0) or np.any(pdd_d != 0.0):
        return not_evaluated("self_motion_lyapunov", description, "the target moves: V' has the task's share then")
    settled = np.flatnonzero(
        (np.linalg.norm(profile.error, axis=-1) <= _SETTLED_ERROR)
        & (np.linalg.norm(profile.error_rate, axis=-1) <= _SETTLED_ERROR)
    )
    if settled.size < 2:
        return not_evaluated(
            "self_motion_lyapunov", description, f"the tip never settled within {_SETTLED_ERROR:g} m of the target"
        )
    objective = 0.0 if law.secondary is None else law.k0 * profile.objective
    if law.resolves_accelerations:
        lyapunov = 0.5 * np.sum(run.qd**2, axis=-1) - objective
    else:
        lyapunov = run.energy - objective  # T + U - k0 w
    lyapunov = lyapunov[settled[0] :]
    rise = float(max(np.max(np.diff(lyapunov)), 0.0)) / max(float(np.max(np.abs(lyapunov))), 1e-300)
    return Check("self_motion_lyapunov", description, rise, _LYAPUNOV_ROUNDOFF, "", rise <= _LYAPUNOV_ROUNDOFF)


def verify_redundant(run, settings: VerificationSettings = VerificationSettings()) -> Verdict:
    """The verdict of a run of a :class:`rrarm.RedundantTaskController`: the common rows and its theory's.

    Parameters
    ----------
    run : rrarm.PlanarRun
        Made by :func:`rrarm.simulate_planar` with a :class:`rrarm.RedundantTaskController`.
    settings : VerificationSettings
        Thresholds of the common rows.

    Returns
    -------
    Verdict
        The closed-form row is evaluated with the exact model only (the law's ``arm_hat`` the plant), and reads
        "not evaluated" otherwise.

    Raises
    ------
    TypeError
        A run of another controller.
    """
    law = run.controller
    if not isinstance(law, RedundantTaskController):
        raise TypeError(f"verify_redundant judges runs of a RedundantTaskController, got {type(law).__name__}'s")
    profile = redundancy_profile(run)
    exact = law.arm_hat == run.arm
    return verify_planar_run(
        run,
        profile.error,
        profile.error_rate,
        kp=law.kp if exact else None,
        kd=law.kd if exact else None,
        design_reason="" if exact else "the law's model is not the plant, so the closed form does not describe it",
        extra_checks=[
            _null_space_row(run, profile, exact),
            plant_energy_row(run),
            _lyapunov_row(run, profile),
            joint_limits_row(run),
        ],
        settings=settings,
    )
