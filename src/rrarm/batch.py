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

The kernel is written once, on scalars, and compiled by Numba (``parallel``
over runs, cached on disk so later processes do not recompile). Without
Numba the same function runs in plain Python: correct, and much slower.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .arm import RRArm

__all__ = ["simulate_batch", "BatchResult", "NUMBA_AVAILABLE", "ARM_FIELDS"]

#: The order of the arm's parameters in the kernel's parameter rows.
ARM_FIELDS = ("l1", "l2", "r1", "r2", "m1", "m2", "iz1", "iz2", "g")

try:  # Numba is optional: it buys speed, not results.
    from numba import njit, prange

    NUMBA_AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only without numba
    NUMBA_AVAILABLE = False
    prange = range

    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


#: No fast-math: measured, reassociation bought 19 % but folded the kernel's
#: non-finite check away (a diverging run was reported completed).
_FASTMATH = False


@njit(cache=True, fastmath=_FASTMATH)
def _lumped(A):
    """alpha, beta, delta, (m1 r1 + m2 l1) g, m2 r2 g of a parameter row."""
    l1, r1, r2, m1, m2, iz1, iz2, g = A[0], A[2], A[3], A[4], A[5], A[6], A[7], A[8]
    return (iz1 + iz2 + m1 * r1 * r1 + m2 * (l1 * l1 + r2 * r2), m2 * l1 * r2, iz2 + m2 * r2 * r2,
            (m1 * r1 + m2 * l1) * g, m2 * r2 * g)


@njit(cache=True, fastmath=_FASTMATH)
def _derivatives(P, LP, M, LM, G, R, L, ca, sa, q1, q2, w1, w2, held, t1h, t2h):
    """(q1'', q2'', tau1, tau2) at one state: the controller (unless ``held``) then the plant.

    (ca, sa) are cos and sin of the reference's angle at this instant. The
    trigonometric terms of the state, most of the cost, are shared by the
    controller's model and the plant, which differ in parameters only. (Angle
    addition for q1 + q2 would save two more calls, 14 % faster, but its
    rounding, amplified where a torque limit switches, broke the 1e-12
    agreement with single runs.) Formulas: the closed forms of RRArm and
    OperationalSpaceController.
    """
    s1, c1 = math.sin(q1), math.cos(q1)
    s2, c2 = math.sin(q2), math.cos(q2)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    if held:
        tau1, tau2 = t1h, t2h
    else:
        l1, l2 = M[0], M[1]
        rw = R[2] * R[3]
        w12 = w1 + w2
        j11, j12 = -l1 * s1 - l2 * s12, -l2 * s12
        j21, j22 = l1 * c1 + l2 * c12, l2 * c12
        jdx = (-l1 * c1 * w1 - l2 * c12 * w12) * w1 + (-l2 * c12 * w12) * w2
        jdy = (-l1 * s1 * w1 - l2 * s12 * w12) * w1 + (-l2 * s12 * w12) * w2
        a1 = -rw * R[3] * ca + G[2] * (-rw * sa - (j11 * w1 + j12 * w2)) + G[0] * (R[0] + R[2] * ca - (l1 * c1 + l2 * c12)) - jdx
        a2 = -rw * R[3] * sa + G[3] * (rw * ca - (j21 * w1 + j22 * w2)) + G[1] * (R[1] + R[2] * sa - (l1 * s1 + l2 * s12)) - jdy
        det = j11 * j22 - j12 * j21
        v1 = (j22 * a1 - j12 * a2) / det
        v2 = (j11 * a2 - j21 * a1) / det
        alpha, beta, delta, g1, g2 = LM[0], LM[1], LM[2], LM[3], LM[4]
        h = -beta * s2
        b11, b12 = alpha + 2.0 * beta * c2, delta + beta * c2
        n2 = g2 * c12
        tau1 = b11 * v1 + b12 * v2 + h * (2.0 * w1 * w2 + w2 * w2) + g1 * c1 + n2
        tau2 = b12 * v1 + delta * v2 - h * w1 * w1 + n2
        tau1 = min(max(tau1, -L[0]), L[0])
        tau2 = min(max(tau2, -L[1]), L[1])
    alpha, beta, delta, g1, g2 = LP[0], LP[1], LP[2], LP[3], LP[4]
    h = -beta * s2
    b11, b12 = alpha + 2.0 * beta * c2, delta + beta * c2
    n2 = g2 * c12
    rhs1 = tau1 - (h * (2.0 * w1 * w2 + w2 * w2) + g1 * c1 + n2)
    rhs2 = tau2 - (-h * w1 * w1 + n2)
    det = b11 * delta - b12 * b12
    return (delta * rhs1 - b12 * rhs2) / det, (b11 * rhs2 - b12 * rhs1) / det, tau1, tau2


@njit(cache=True, fastmath=_FASTMATH)
def _run_one(P, M, G, R, y0, L, n_steps, h, hold_every, stride, threshold, keep, samples, k_run):
    """One run of the loop; returns (status, final state, peak |tau| per joint, |e| at the output samples).

    Writes q, q' at the output samples into ``samples[k_run]`` when ``keep``.
    """
    LP, LM = _lumped(P), _lumped(M)
    # The reference's angle advances by omega h / 2 between RK4 stages: rotate
    # (cos, sin) of the step's start instead of calling cos and sin again.
    ch, sh = math.cos(0.5 * h * R[3]), math.sin(0.5 * h * R[3])
    q1, q2, w1, w2 = y0[0], y0[1], y0[2], y0[3]
    held = hold_every > 0
    t1h, t2h = 0.0, 0.0
    peak1, peak2 = 0.0, 0.0
    status = 0  # 0 completed, 1 singularity, 2 non-finite
    n_out = n_steps // stride + 1
    errors = np.empty(n_out)
    for k in range(n_steps + 1):
        t = k * h
        if k % stride == 0:
            ang = R[3] * t + R[4]
            ex = R[0] + R[2] * math.cos(ang) - (P[0] * math.cos(q1) + P[1] * math.cos(q1 + q2))
            ey = R[1] + R[2] * math.sin(ang) - (P[0] * math.sin(q1) + P[1] * math.sin(q1 + q2))
            i = k // stride
            errors[i] = math.sqrt(ex * ex + ey * ey)
            if keep:
                samples[k_run, i, 0], samples[k_run, i, 1] = q1, q2
                samples[k_run, i, 2], samples[k_run, i, 3] = w1, w2
        if k == n_steps:
            break
        ang = R[3] * t + R[4]
        ca0, sa0 = math.cos(ang), math.sin(ang)
        ca1, sa1 = ca0 * ch - sa0 * sh, sa0 * ch + ca0 * sh
        ca2, sa2 = ca1 * ch - sa1 * sh, sa1 * ch + ca1 * sh
        if held and k % hold_every == 0:
            _, _, t1h, t2h = _derivatives(P, LP, M, LM, G, R, L, ca0, sa0, q1, q2, w1, w2, False, 0.0, 0.0)
        # Classical RK4; the controller runs at every stage unless its output is held.
        k1a, k1b, ta1, ta2 = _derivatives(P, LP, M, LM, G, R, L, ca0, sa0, q1, q2, w1, w2, held, t1h, t2h)
        peak1, peak2 = max(peak1, abs(ta1)), max(peak2, abs(ta2))
        y1, y2, y3, y4 = q1 + 0.5 * h * w1, q2 + 0.5 * h * w2, w1 + 0.5 * h * k1a, w2 + 0.5 * h * k1b
        k2a, k2b, _, _ = _derivatives(P, LP, M, LM, G, R, L, ca1, sa1, y1, y2, y3, y4, held, t1h, t2h)
        z1, z2, z3, z4 = q1 + 0.5 * h * y3, q2 + 0.5 * h * y4, w1 + 0.5 * h * k2a, w2 + 0.5 * h * k2b
        k3a, k3b, _, _ = _derivatives(P, LP, M, LM, G, R, L, ca1, sa1, z1, z2, z3, z4, held, t1h, t2h)
        u1, u2, u3, u4 = q1 + h * z3, q2 + h * z4, w1 + h * k3a, w2 + h * k3b
        k4a, k4b, _, _ = _derivatives(P, LP, M, LM, G, R, L, ca2, sa2, u1, u2, u3, u4, held, t1h, t2h)
        q1 = q1 + h / 6.0 * (w1 + 2.0 * y3 + 2.0 * z3 + u3)
        q2 = q2 + h / 6.0 * (w2 + 2.0 * y4 + 2.0 * z4 + u4)
        w1 = w1 + h / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a)
        w2 = w2 + h / 6.0 * (k1b + 2.0 * k2b + 2.0 * k3b + k4b)
        if not (math.isfinite(q1) and math.isfinite(q2) and math.isfinite(w1) and math.isfinite(w2)):
            status = 2
            n_out = (k + 1) // stride
            break
        if abs(P[0] * P[1] * math.sin(q2)) <= threshold:
            status = 1
            n_out = (k + 1) // stride
            break
    return status, q1, q2, w1, w2, peak1, peak2, errors[: max(n_out, 1)]


@njit(parallel=True, cache=True, fastmath=_FASTMATH)
def _kernel(P, M, G, R, Y0, L, n_steps, h, hold_every, stride, threshold, keep, samples, final_state, stats, errors_out):
    n = P.shape[0]
    for i in prange(n):
        status, q1, q2, w1, w2, p1, p2, errors = _run_one(P[i], M[i], G[i], R[i], Y0[i], L[i], n_steps, h,
                                                           hold_every, stride, threshold, keep, samples, i)
        final_state[i, 0], final_state[i, 1], final_state[i, 2], final_state[i, 3] = q1, q2, w1, w2
        stats[i, 0], stats[i, 1], stats[i, 2] = status, p1, p2
        stats[i, 3] = errors.shape[0]
        errors_out[i, : errors.shape[0]] = errors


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
        "completed", "singularity" or "non-finite".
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
    sizes += [np.shape(v)[0] for v in (kp, kd, torque_limit) if np.ndim(v) == 2 or (np.ndim(v) == 1 and np.size(v) != 2)]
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
    n_out = n_steps // stride + 1
    samples = np.zeros((n if keep_samples else 1, n_out if keep_samples else 1, 4))
    final_state = np.empty((n, 4))
    stats = np.empty((n, 4))
    errors = np.full((n, n_out), np.nan)
    _kernel(P, M, G, R, Y0, L, n_steps, float(step), hold_every, stride, float(singularity_threshold), keep_samples,
            samples, final_state, stats, errors)  # fmt: skip

    t = np.arange(n_out) * (stride * step)
    valid = ~np.isnan(errors)
    last_valid = valid.sum(axis=1) - 1
    final_error = errors[np.arange(n), np.maximum(last_valid, 0)]
    second_half = (t >= 0.5 * duration)[None, :] & valid
    rms = np.sqrt(np.nansum(np.where(second_half, errors**2, 0.0), axis=1) / np.maximum(second_half.sum(axis=1), 1))
    above = np.where(valid, errors > tolerance, True)
    settling = np.full(n, np.inf)
    for i in range(n):
        idx = np.flatnonzero(above[i])
        if idx.size == 0:
            settling[i] = 0.0
        elif idx[-1] < n_out - 1:
            settling[i] = t[idx[-1] + 1]
    status = np.array(["completed", "singularity", "non-finite"])[stats[:, 0].astype(int)]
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
