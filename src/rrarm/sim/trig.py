"""Sine and cosine in plain arithmetic, so that a Numba loop over runs compiles to SIMD code.

A call to the C library's ``sin`` or ``cos`` stops LLVM's loop vectorizer
(Numba's llvmlite has no vector math library), and the batch kernel spends
most of its time in them. :func:`sincos` computes both from one argument with
no call and no branch: Cody-Waite reduction by pi/2 in three rounds, then the
minimax polynomials of fdlibm / FreeBSD msun (``k_sin.c``, ``k_cos.c``), then
the quadrant chosen by selects. Over a loop of runs LLVM turns it into packed
AVX instructions: one sine-cosine pair costs about 4 ns on this machine, the
C library's ``sin`` plus ``cos`` about 37 ns.

Accuracy: within 1 ulp of the correctly rounded value for |x| < 1e5 rad
(``tests/test_trig.py`` compares with mpmath at 50 digits and with the C
library); the reduction stays that accurate to about 2^19 pi/2 = 8.2e5 rad.
Callers keep their angles inside 1e5 rad.

Numba caches the batch kernel keyed on ``batch_kernel.py``'s timestamp, not
on this file's: after editing it in place, touch ``batch_kernel.py`` (a
``pip install`` rewrites both).
"""

from __future__ import annotations

import numpy as np

from .jit import njit

__all__ = ["sincos", "SINCOS_MAX_ARGUMENT"]

#: |x| [rad] below which :func:`sincos` is tested to be within 1 ulp.
SINCOS_MAX_ARGUMENT = 1e5

_INVPIO2 = 6.36619772367581382433e-01  # 2 / pi
# pi/2 = _PIO2_1 + _PIO2_2 + _PIO2_2T = _PIO2_1 + _PIO2_2 + _PIO2_3 + _PIO2_3T (fdlibm e_rem_pio2.c):
# the leading parts have 33 bits, so n * part is exact for |n| < 2^20.
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_2T = 2.02226624879595063154e-21
_PIO2_3 = 2.02226624871116645580e-21
_PIO2_3T = 8.47842766036889956997e-32
# Minimax coefficients on [-pi/4, pi/4] (fdlibm k_sin.c, k_cos.c).
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


# Inlined by Numba, not forceinline as the laws are (rrarm.compiled.kernel_laws): inlined by LLVM instead, it left
# the lane loop's end of step scalar (its packed instructions 729 -> 623), though it costs little to inline.
@njit(inline="always", error_model="numpy")
def sincos(x):
    """sin(x) and cos(x) of one float, with no library call and no branch.

    Parameters
    ----------
    x : float
        Angle [rad]; within 1 ulp for |x| < :data:`SINCOS_MAX_ARGUMENT`. An
        infinite or NaN angle gives NaN for both.

    Returns
    -------
    (float, float)
        sin(x), cos(x).
    """
    n = np.floor(x * _INVPIO2 + 0.5)  # nearest multiple of pi/2
    # x - n pi/2 as a double-double y0 + y1, all three rounds always taken
    # (fdlibm skips rounds when no cancellation can occur; a branch here
    # would stop the vectorizer, and the extra rounds cost a few flops).
    r = x - n * _PIO2_1
    t = r
    w = n * _PIO2_2
    r = t - w
    w = n * _PIO2_2T - ((t - r) - w)
    t = r
    w = n * _PIO2_3
    r = t - w
    w = n * _PIO2_3T - ((t - r) - w)
    y0 = r - w
    y1 = (r - y0) - w
    z = y0 * y0
    zz = z * z
    v = z * y0
    poly_s = _S2 + z * (_S3 + z * _S4) + z * zz * (_S5 + z * _S6)
    sin_y = y0 - ((z * (0.5 * y1 - v * poly_s) - y1) - v * _S1)
    poly_c = z * (_C1 + z * (_C2 + z * _C3)) + zz * zz * (_C4 + z * (_C5 + z * _C6))
    half_z = 0.5 * z
    one_minus = 1.0 - half_z
    cos_y = one_minus + (((1.0 - one_minus) - half_z) + (z * poly_c - y0 * y1))
    quadrant = n - 4.0 * np.floor(0.25 * n)  # n mod 4, as a float
    odd = quadrant == 1.0 or quadrant == 3.0
    s = cos_y if odd else sin_y
    c = sin_y if odd else cos_y
    s = -s if quadrant >= 2.0 else s
    c = -c if (quadrant == 1.0 or quadrant == 2.0) else c
    return s, c
