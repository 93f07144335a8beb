"""Many n-link runs under the redundant task law or sliding mode at once: :mod:`rrarm.compiled.planar_kernel`'s loop, its rows
packed from the library's objects and its samples returned as the :class:`rrarm.PlanarRun` each run would be.

A run here is :func:`rrarm.simulate_planar`'s of the same arm, law and start, to round-off (the loop writes the
arm in its base parameters and solves by Cholesky where the library sums constant tensors and calls LAPACK):
``tests/test_planar_batch.py`` holds every sample to it, and the verdict of each run is the library's own
(:func:`rrarm.verify_planar` of the run returned). Not imported by ``import rrarm`` (it loads Numba).
"""

from __future__ import annotations

import math

import numpy as np

from ..control.objectives import _joint_ranges
from ..control.redundant_sliding import RedundantSlidingModeController
from ..model.planar_regressor import planar_base_parameters
from ..sim.planar_run import (
    DIVERGED_MESSAGE,
    MAX_PLANAR_STEPS,
    PlanarRun,
    completed_message,
    singular_message,
    stopped_message,
)
from .planar_kernel import (
    COMPENSATION_CODES,
    COMPLETED,
    FORM_CODES,
    OBJECTIVE_CODES,
    REFERENCE_CODES,
    SINGULAR,
    planar_task_loop,
)

__all__ = ["simulate_planar_task_batch", "arm_row", "law_row"]


def arm_row(arm) -> np.ndarray:
    """The loop's row of a :class:`rrarm.PlanarArm`: lengths, J, h, fv, fc (n each), g, v_c; shape (5n + 2,)."""
    n = arm.n
    base = planar_base_parameters(arm)  # J (n), h (n), fv (n), fc (n)
    lengths = [link.length for link in arm.links]
    return np.concatenate([lengths, base[:n], base[n : 2 * n], base[2 * n :], [arm.g, arm.coulomb_velocity]])


def law_row(law) -> np.ndarray:
    """The loop's row of a redundant task law or of sliding mode on n links: kp, kd, the resolution's codes, k0,
    k_N, the posture, the joints' ranges, then the tip law's form and sliding mode's Lambda, K and phi."""
    if isinstance(law, RedundantSlidingModeController):
        resolver = law.resolver  # the task law whose resolution and null space sliding mode uses
        form = [FORM_CODES["sliding_mode"], *law.sliding_gain, *law.switching_gain, *law.boundary_layer]
    else:
        resolver, form = law, [FORM_CODES["task"], 0.0, 0.0, 0.0, 0.0, 1.0, 1.0]
    arm, n = resolver.arm_hat, resolver.arm_hat.n
    posture = np.zeros(n) if resolver.posture is None else np.asarray(resolver.posture, dtype=float)
    middle, span = _joint_ranges(arm) if arm.joint_limits is not None else (np.zeros(n), np.ones(n))
    head = [*resolver.kp, *resolver.kd, COMPENSATION_CODES[resolver.compensation], OBJECTIVE_CODES[resolver.secondary]]
    return np.concatenate([head, [resolver.k0, resolver.null_damping], posture, middle, span, form])


def _message(record, step: float, duration: float, n_steps: int, threshold: float) -> tuple[str, str]:
    """The run's status and message, as :func:`rrarm.simulate_planar` words them."""
    status, where, value = int(record[0]), float(record[2]), float(record[3])
    if status == COMPLETED:
        return "completed", completed_message(duration, n_steps, step)
    reason = singular_message(value, threshold) if status == SINGULAR else DIVERGED_MESSAGE
    k = math.floor(where)
    at_stage = where != k
    t = k * step if at_stage else (k + 1) * step
    return ("singular" if status == SINGULAR else "diverged"), stopped_message(t, reason, at_stage=at_stage)


def simulate_planar_task_batch(
    plants, laws, references, q0, qd0, duration: float, *, step: float = 1e-3, singularity_threshold: float = 1e-2
) -> list[PlanarRun]:
    """Run each plant under its redundant task law (or sliding mode) from its start, all at once on Numba's threads.

    Parameters
    ----------
    plants : sequence of rrarm.PlanarArm
        One per run, all of n links.
    laws : sequence of rrarm.RedundantTaskController or rrarm.RedundantSlidingModeController
        One per run (its ``arm_hat`` the law's model).
    references : sequence of (str, sequence of float)
        Each law's reference as the loop's: the name of its scalar function in
        :mod:`rrarm.compiled.kernel_references` and its parameter row (the reference kind's ``KernelForm``).
    q0, qd0 : array_like, shape (N, n)
        The starts [rad], [rad/s].
    duration, step : float
        [s]; every run is sampled at every step, as ``simulate_planar``'s.
    singularity_threshold : float
        sqrt(det J J^T) [m^2] below which a run stops.

    Returns
    -------
    list of rrarm.PlanarRun
        What :func:`rrarm.simulate_planar` returns for each, to round-off.

    Raises
    ------
    ValueError
        Runs of different link counts, a reference the loop does not run, more than ``MAX_PLANAR_STEPS`` steps.
    """
    n = plants[0].n
    if any(arm.n != n for arm in (*plants, *(law.arm_hat for law in laws))):
        raise ValueError("every run of one batch must have the same number of links")
    unknown = sorted({name for name, _ in references} - set(REFERENCE_CODES))
    if unknown:
        raise ValueError(f"the n-link batch runs the references {', '.join(REFERENCE_CODES)}, not {unknown}")
    n_steps = int(round(duration / step))
    if n_steps > MAX_PLANAR_STEPS:
        raise ValueError(f"duration / step = {n_steps:,} RK4 steps, more than {MAX_PLANAR_STEPS:,}")
    count = len(plants)
    width = max(len(row) for _, row in references)
    reference_rows = np.zeros((count, width))
    for r, (_, row) in enumerate(references):
        reference_rows[r, : len(row)] = row
    codes = np.array([REFERENCE_CODES[name] for name, _ in references], dtype=np.int64)
    y0 = np.zeros((count, 2 * n + 3))
    y0[:, :n], y0[:, n : 2 * n] = np.asarray(q0, dtype=float), np.asarray(qd0, dtype=float)
    states = np.empty((count, n_steps + 1, 2 * n + 3))
    torques = np.empty((count, n_steps + 1, n))
    records = np.empty((count, 4))
    planar_task_loop(
        y0,
        np.array([arm_row(arm) for arm in plants]),
        np.array([arm_row(law.arm_hat) for law in laws]),
        np.array([law_row(law) for law in laws]),
        codes,
        reference_rows,
        n,
        float(step),
        n_steps,
        float(singularity_threshold),
        states,
        torques,
        records,
    )
    runs = []
    for r in range(count):
        kept = int(records[r, 1])
        status, message = _message(records[r], step, duration, n_steps, singularity_threshold)
        samples = states[r, :kept]
        runs.append(
            PlanarRun(
                t=np.arange(kept) * step,
                q=samples[:, :n],
                qd=samples[:, n : 2 * n],
                tau=torques[r, :kept],
                work=samples[:, 2 * n],
                friction_work=samples[:, 2 * n + 1],
                absolute_work=samples[:, 2 * n + 2],
                arm=plants[r],
                controller=laws[r],
                step=float(step),
                singularity_threshold=float(singularity_threshold),
                duration=float(duration),
                status=status,
                message=message,
            )
        )
    return runs
