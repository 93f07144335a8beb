"""Many closed-loop runs in one call: fixed-step RK4 over a batch, compiled with Numba when present.

Each run is the exercise's loop, the plant ``B q'' + C q' + N = tau`` under
the operational-space feedback-linearizing controller with its own model of
the arm, tracking a circle, from its own initial state, with optional torque
limits and an optional zero-order hold. Every parameter may differ per run:
pass arrays of length N, or scalars that apply to all.

The integration is classical RK4 with a fixed step ``step``; the controller
is evaluated at every RK4 stage (continuous control) or, with
``control_rate``, at the ticks only, its output held between them (the ticks
must fall on steps). The same scheme is available for one run as
``rrarm.simulate(..., method="RK4", max_step=step)``, which the tests compare
with the batch run by run.

This module checks the arguments, packs them into the kernel's parameter
matrix and turns its output into metrics; the loop itself is
:mod:`rrarm.batch_kernel`, compiled by Numba (SIMD across runs, parallel
over blocks of runs, cached on disk so later processes do not recompile).
Without Numba the same code runs in plain Python: correct, and much slower.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.arm import ARM_PARAMETERS, RRArm
from .kernel import KERNEL_ROWS, STATUS_NAMES, run_kernel
from .jit import NUMBA_AVAILABLE
from .trig import SINCOS_MAX_ARGUMENT

__all__ = ["simulate_batch", "BatchResult", "NUMBA_AVAILABLE", "ARM_FIELDS"]

#: The arm's parameters that ``plant`` and ``model`` may override per run.
ARM_FIELDS = ARM_PARAMETERS


@dataclass(frozen=True, eq=False)
class BatchResult:
    """N runs: final states, per-run metrics, and the samples if asked for.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Output times [s].
    q_final, qd_final : ndarray, shape (N, 2)
        State at the end of each run (or where it stopped) [rad], [rad/s].
    error_norm : ndarray, shape (N, K)
        |e| at the output times [m]; NaN after a run stopped.
    q, qd : ndarray, shape (N, K, 2) or None
        Joint trajectories, when ``keep_samples`` was set.
    success : ndarray of bool, shape (N,)
    status : ndarray of str, shape (N,)
        "completed", "singularity" or "diverged" (a non-finite state, or a
        joint angle past 1e5 rad).
    final_error, steady_state_rms_error : ndarray, shape (N,)
        |e| at the end, RMS of |e| over the second half [m].
    settling_time : ndarray, shape (N,)
        Time after which |e| stays below ``tolerance`` [s]; inf if never.
    peak_torque : ndarray, shape (N, 2)
        Largest |tau| applied per joint [N m].
    settings : dict
    """

    t: np.ndarray
    q_final: np.ndarray
    qd_final: np.ndarray
    error_norm: np.ndarray
    q: np.ndarray | None
    qd: np.ndarray | None
    success: np.ndarray
    status: np.ndarray
    final_error: np.ndarray
    steady_state_rms_error: np.ndarray
    settling_time: np.ndarray
    peak_torque: np.ndarray
    settings: dict


def _param_rows(arm: RRArm, overrides: dict, n: int, what: str) -> np.ndarray:
    rows = np.empty((n, len(ARM_FIELDS)))
    for j, name in enumerate(ARM_FIELDS):
        value = np.asarray(overrides.get(name, getattr(arm, name)), dtype=float)
        if value.ndim > 1 or (value.ndim == 1 and value.shape[0] not in (1, n)):
            raise ValueError(f"{what}[{name!r}] must be a number or an array of length {n}, got shape {value.shape}")
        rows[:, j] = value
    if not np.all(np.isfinite(rows)) or np.any(rows[:, [0, 1, 4, 5]] <= 0) or np.any(rows[:, [6, 7, 8]] < 0):
        raise ValueError(f"{what}: lengths and masses must be > 0, inertias and g >= 0 (some run breaks this)")
    if np.any(rows[:, 2] > rows[:, 0]) or np.any(rows[:, 3] > rows[:, 1]) or np.any(rows[:, 2:4] < 0):
        raise ValueError(f"{what}: every centre of mass must lie on its link, 0 <= r_i <= l_i")
    return rows


def _column(value, n, name, width=None):
    """``value`` as shape (n,) or, with ``width`` 2, (n, 2).

    For a per-axis quantity (width 2) a 1-D array of length 2 is always the
    two axes, (x, y) or (joint 1, joint 2); another 1-D length is one value
    per run for both axes; give shape (N, 2) for both per run and per axis.
    """
    a = np.asarray(value, dtype=float)
    if width is None:
        target = (n,)
    else:
        target = (n, width)
        if a.ndim == 1 and a.shape[0] != width:
            a = a[:, None]
    try:
        return np.broadcast_to(a, target).astype(float).copy()
    except ValueError:
        raise ValueError(f"{name} must broadcast to shape {target}, got shape {np.shape(value)}") from None


def _lumped(rows: np.ndarray) -> np.ndarray:
    """alpha, beta, delta, (m1 r1 + m2 l1) g, m2 r2 g of parameter rows (N, 9) -> shape (5, N)."""
    l1, _, r1, r2, m1, m2, iz1, iz2, g = rows.T  # the order of ARM_FIELDS
    return np.stack([iz1 + iz2 + m1 * r1 * r1 + m2 * (l1 * l1 + r2 * r2), m2 * l1 * r2, iz2 + m2 * r2 * r2,
                     (m1 * r1 + m2 * l1) * g, m2 * r2 * g])  # fmt: skip


def _kernel_parameters(P, M, G, R, L, step):
    """The kernel's parameter matrix, shape (len(KERNEL_ROWS), N), from the checked per-run arrays."""
    omega = R[:, 3]
    columns = [P[:, 0], P[:, 1], *_lumped(P), M[:, 0], M[:, 1], *_lumped(M), *G.T, *R.T, *L.T,
               np.cos(0.5 * step * omega), np.sin(0.5 * step * omega)]  # fmt: skip
    assert len(columns) == len(KERNEL_ROWS)
    return np.ascontiguousarray(np.stack(columns))


def simulate_batch(
    arm: RRArm,
    q0,
    qd0,
    duration: float,
    *,
    n_runs: int | None = None,
    plant: dict | None = None,
    model: dict | None = None,
    kp=25.0,
    kd=10.0,
    center=(1.0, 1.0),
    radius=0.5,
    omega=1.0,
    phase=0.0,
    torque_limit=np.inf,
    step: float = 1e-3,
    control_rate: float | None = None,
    output_rate: float = 100.0,
    tolerance: float = 1e-3,
    singularity_threshold: float = 1e-2,
    keep_samples: bool = False,
) -> BatchResult:
    """Simulate N runs of the operational-space loop on a circle, each with its own parameters.

    Parameters
    ----------
    arm : RRArm
        Nominal arm: the plant's and the controller's parameters not overridden.
    q0, qd0 : array_like, shape (2,) or (N, 2)
        Initial joint angles [rad] and rates [rad/s].
    duration : float
        Length of each run [s], a whole number of steps.
    n_runs : int, optional
        N, when no argument already has length N.
    plant, model : dict of str to float or array, shape (N,), optional
        Per-run values of the plant's and the controller's model parameters
        (keys of :data:`ARM_FIELDS`); the controller's model defaults to the
        plant's nominal ``arm`` (not to the overridden plant).
    kp, kd : float or array_like, shape (N,) or (N, 2)
        Gain diagonals [1/s^2], [1/s].
    center : array_like, shape (2,) or (N, 2)
        Circle centre [m].
    radius, omega, phase : float or array_like, shape (N,)
        Circle radius [m], signed angular velocity [rad/s] (> 0
        counterclockwise), phase [rad].
    torque_limit : float or array_like, shape (N,) or (N, 2)
        Saturation per joint [N m]; inf for none.
    step : float
        RK4 step [s].
    control_rate : float, optional
        Zero-order hold at this rate [Hz]; its period must be a whole number of steps.
    output_rate : float
        Rate of the recorded error norm [Hz]; its period must be a whole number of steps.
    tolerance : float
        Band for the settling time [m].
    singularity_threshold : float
        A run stops where |det J| falls to this [m^2].
    keep_samples : bool
        Also return q, qd of every run at the output rate.

    Returns
    -------
    BatchResult
    """
    sizes = [np.shape(v)[0] for v in (q0, qd0, center) if np.ndim(v) == 2]
    sizes += [np.size(v) for v in (radius, omega, phase) if np.ndim(v) == 1]
    per_axis = (kp, kd, torque_limit)  # a 1-D array of length 2 is the two axes, not two runs
    sizes += [np.shape(v)[0] for v in per_axis if np.ndim(v) == 2 or (np.ndim(v) == 1 and np.size(v) != 2)]
    sizes += [np.size(v) for d in (plant or {}, model or {}) for v in d.values() if np.ndim(v) == 1]
    if n_runs is not None:
        sizes.append(int(n_runs))
    n = max(sizes) if sizes else 1
    if any(s not in (1, n) for s in sizes):
        raise ValueError(f"per-run arguments have different lengths {sorted(set(sizes))}; give them all length N")
    n_steps = int(round(duration / step))
    if not (duration > 0 and step > 0 and abs(n_steps * step - duration) < 1e-9 * max(1.0, duration)):
        raise ValueError(f"duration ({duration!r} s) must be a positive whole number of steps of {step!r} s")
    stride = int(round(1.0 / (output_rate * step)))
    if stride < 1 or abs(stride * step * output_rate - 1.0) > 1e-9:
        raise ValueError(f"the output period 1/{output_rate:g} s must be a whole number of steps of {step:g} s")
    hold_every = 0
    if control_rate is not None:
        hold_every = int(round(1.0 / (control_rate * step)))
        if hold_every < 1 or abs(hold_every * step * control_rate - 1.0) > 1e-9:
            raise ValueError(f"the control period 1/{control_rate:g} s must be a whole number of steps of {step:g} s")

    P = _param_rows(arm, plant or {}, n, "plant")
    M = _param_rows(arm, model or {}, n, "model")
    G = np.column_stack([_column(kp, n, "kp", 2), _column(kd, n, "kd", 2)])
    if np.any(G <= 0) or not np.all(np.isfinite(G)):
        raise ValueError("kp and kd must be finite and > 0 for every run")
    R = np.column_stack([_column(center, n, "center", 2), _column(radius, n, "radius"), _column(omega, n, "omega"),
                         _column(phase, n, "phase")])  # fmt: skip
    Y0 = np.column_stack([_column(q0, n, "q0", 2), _column(qd0, n, "qd0", 2)])
    L = _column(torque_limit, n, "torque_limit", 2)
    if np.any(L <= 0):
        raise ValueError("torque_limit must be > 0 N m (inf for none)")
    if np.any(np.abs(R[:, 3]) * duration + np.abs(R[:, 4]) >= SINCOS_MAX_ARGUMENT) or np.any(np.abs(Y0[:, :2]) >= 1e3):
        raise ValueError(f"|omega| * duration + |phase| must stay below {SINCOS_MAX_ARGUMENT:g} rad and |q0| below"
                         " 1000 rad (the kernel's sine and cosine are accurate to 1 ulp only there)")  # fmt: skip
    K = _kernel_parameters(P, M, G, R, L, step)
    samples, final_state, stats, errors = run_kernel(K, np.ascontiguousarray(Y0.T), n_steps, float(step), hold_every,
                                                     stride, float(singularity_threshold), keep_samples)  # fmt: skip

    n_out = errors.shape[1]
    t = np.arange(n_out) * (stride * step)
    valid = ~np.isnan(errors)
    last_valid = valid.sum(axis=1) - 1
    final_error = errors[np.arange(n), np.maximum(last_valid, 0)]
    second_half = (t >= 0.5 * duration)[None, :] & valid
    rms = np.sqrt(np.nansum(np.where(second_half, errors**2, 0.0), axis=1) / np.maximum(second_half.sum(axis=1), 1))
    # Settled from the sample after the last one outside the band; never, if the last sample is outside
    # (or missing, after a stop).
    above = np.where(valid, errors > tolerance, True)
    last_above = n_out - 1 - np.argmax(above[:, ::-1], axis=1)
    settled_at = t[np.minimum(last_above + 1, n_out - 1)]
    settling = np.where(~above.any(axis=1), 0.0, np.where(last_above < n_out - 1, settled_at, np.inf))
    status = np.array(STATUS_NAMES)[stats[:, 0].astype(int)]
    return BatchResult(
        t=t,
        q_final=final_state[:, :2],
        qd_final=final_state[:, 2:],
        error_norm=errors,
        q=samples[..., :2] if keep_samples else None,
        qd=samples[..., 2:] if keep_samples else None,
        success=status == "completed",
        status=status,
        final_error=final_error,
        steady_state_rms_error=rms,
        settling_time=settling,
        peak_torque=stats[:, 1:3].copy(),
        settings={"n_runs": n, "step": step, "duration": duration, "control_rate": control_rate,
                  "output_rate": output_rate, "compiled": NUMBA_AVAILABLE},  # fmt: skip
    )
