"""Every reference kind on scalars, for the compiled loop of every kind (:mod:`rrarm.compiled.row_kernel`).

Each reference is ``reference(t, r) -> (p_x, p_y, p_x', p_y', p_x'', p_y'')``: the task reference at time
``t`` [s] [m, m/s, m/s^2], from its kind's parameter row ``r`` (:attr:`rrarm.kinds.registry.KernelForm.parameters`).
They are the references of :mod:`rrarm.control.references` and
:class:`rrarm.control.excitation.FourierExcitation` written out, with no branch and no library call (angles
through :func:`rrarm.sim.trig.sincos`), so the loop over runs evaluates them vectorized. Not imported by
``import rrarm``.
"""

from __future__ import annotations

from ..sim.jit import njit
from ..sim.trig import sincos

__all__ = ["circle", "point", "segment", "ellipse", "lemniscate", "excitation"]


@njit(forceinline=True, error_model="numpy")
def circle(t, r):
    """``r``: centre x, y [m], radius [m], signed omega [rad/s] (< 0 clockwise), phase [rad]."""
    w, radius = r[3], r[2]
    sin, cos = sincos(w * t + r[4])
    return (
        r[0] + radius * cos,
        r[1] + radius * sin,
        -radius * w * sin,
        radius * w * cos,
        -radius * w * w * cos,
        -radius * w * w * sin,
    )


@njit(forceinline=True, error_model="numpy")
def point(t, r):
    """``r``: the point x, y [m]."""
    return r[0], r[1], 0.0, 0.0, 0.0, 0.0


@njit(forceinline=True, error_model="numpy")
def segment(t, r):
    """``r``: start x, y, end x, y [m], travel time T [s], start time t0 [s], 1 / T [1/s]; a quintic time law
    (1 / T from the row: products, where three divisions cost more than the rest of the reference)."""
    T, t0, per_T = r[4], r[5], r[6]
    tau = min(max((t - t0) * per_T, 0.0), 1.0)
    moving = t > t0 and t < t0 + T
    tau2, rest = tau * tau, 1.0 - tau  # products, not **: a power is a library call
    s = tau2 * tau * (10.0 - 15.0 * tau + 6.0 * tau2)
    sd = 30.0 * tau2 * (rest * rest) * per_T if moving else 0.0
    sdd = 60.0 * tau * rest * (1.0 - 2.0 * tau) * (per_T * per_T) if moving else 0.0
    dx, dy = r[2] - r[0], r[3] - r[1]
    return r[0] + s * dx, r[1] + s * dy, sd * dx, sd * dy, sdd * dx, sdd * dy


@njit(forceinline=True, error_model="numpy")
def ellipse(t, r):
    """``r``: centre x, y [m], semi-axes a, b [m], signed omega [rad/s], phase [rad], rotation [rad]."""
    a, b, w = r[2], r[3], r[4]
    th = w * t + r[5]
    sr, cr = sincos(r[6])
    sth, cth = sincos(th)
    u0, v0 = a * cth, b * sth
    u1, v1 = -a * w * sth, b * w * cth
    u2, v2 = -a * w * w * cth, -b * w * w * sth
    return (
        cr * u0 - sr * v0 + r[0],
        sr * u0 + cr * v0 + r[1],
        cr * u1 - sr * v1,
        sr * u1 + cr * v1,
        cr * u2 - sr * v2,
        sr * u2 + cr * v2,
    )


@njit(forceinline=True, error_model="numpy")
def lemniscate(t, r):
    """``r``: centre x, y [m], half-width a [m], half-height b [m], omega [rad/s], phase [rad]."""
    a, b, w = r[2], r[3], r[4]
    th = w * t + r[5]
    s, c = sincos(th)
    s2, c2 = sincos(2.0 * th)
    return r[0] + a * s, r[1] + 0.5 * b * s2, a * w * c, b * w * c2, -a * w * w * s, -2.0 * b * w * w * s2


@njit(forceinline=True, error_model="numpy")
def excitation(t, r):
    """``r``: l1, l2 [m], w = 2 pi / T [rad/s], offsets q10, q20 [rad], 1 / w [s], then the harmonics k = 1..K,
    each as a_1k, a_2k, b_1k, b_2k [rad/s].

    q_i = q_i0 + sum_k a_ik / (k w) sin(k w t) - b_ik / (k w) cos(k w t), followed by the tip.

    K is the row's length, known when compiling (every run of a batch has the same), so the loop over the
    harmonics is unrolled and the loop over runs around it stays vectorized (a count read from the row left it
    scalar). sin and cos of k w t come from those of w t by angle addition, one sincos in all (each step of the
    recurrence rounds once more: K ulp after K harmonics), and 1 / (k w) from 1 / w: no division.
    """
    l1, l2, w, inverse_w = r[0], r[1], r[2], r[5]
    harmonics = (len(r) - 6) // 4
    q1, q2, v1, v2, acc1, acc2 = r[3], r[4], 0.0, 0.0, 0.0, 0.0
    sin_1, cos_1 = sincos(w * t)
    sin, cos = sin_1, cos_1
    for k in range(harmonics):
        kw, inverse_kw = (k + 1) * w, inverse_w * (1.0 / (k + 1))
        a1, a2, b1, b2 = r[6 + 4 * k], r[7 + 4 * k], r[8 + 4 * k], r[9 + 4 * k]
        q1 += (a1 * sin - b1 * cos) * inverse_kw
        q2 += (a2 * sin - b2 * cos) * inverse_kw
        v1 += cos * a1 + sin * b1
        v2 += cos * a2 + sin * b2
        acc1 += (-sin * a1 + cos * b1) * kw
        acc2 += (-sin * a2 + cos * b2) * kw
        sin, cos = sin * cos_1 + cos * sin_1, cos * cos_1 - sin * sin_1  # the next harmonic's angle
    s1, c1 = sincos(q1)
    s12, c12 = sincos(q1 + q2)
    j11, j12, j21, j22 = -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12
    w12 = v1 + v2
    d1 = (-l1 * c1 * v1 - l2 * c12 * w12) * v1 + (-l2 * c12 * w12) * v2
    d2 = (-l1 * s1 * v1 - l2 * s12 * w12) * v1 + (-l2 * s12 * w12) * v2
    return (
        l1 * c1 + l2 * c12,
        l1 * s1 + l2 * s12,
        j11 * v1 + j12 * v2,
        j21 * v1 + j22 * v2,
        j11 * acc1 + j12 * acc2 + d1,
        j21 * acc1 + j22 * acc2 + d2,
    )
