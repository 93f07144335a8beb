"""tanh and atan2 in plain arithmetic, so that a Numba loop over runs that needs them still compiles to SIMD code.

The companions of :func:`rrarm.sim.trig.sincos`: a call to the C library's
``tanh`` (the Coulomb friction's smoothing, the adaptive law's regressor) or
``atan2`` (the inverse kinematics of a joint-space law's reference) stops
LLVM's loop vectorizer, so the compiled batch's loop over runs
(:mod:`rrarm.compiled.lane_loop`) uses these instead. Each is the Cephes
library's rational approximation (``tanh.c``, ``atan.c``, ``exp.c``, S. L.
Moshier) with every branch written as a select, both sides computed.

Accuracy (``tests/test_branchless.py``, against mpmath at 50 digits): within
2 ulp of the correctly rounded value, signed zeros as the C library's.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import COMPILING, njit

__all__ = ["tanh", "atan2", "TANH_SATURATION"]

#: |x| above which tanh(x) rounds to +-1 in double precision (tanh(19.07) = 1 - 5.4e-17).
TANH_SATURATION = 20.0

# exp(r) on |r| <= ln 2 / 2 as 1 + 2 r P(r^2) / (Q(r^2) - r P(r^2)) (Cephes exp.c).
_EXP_P = (1.26177193074810590878e-4, 3.02994407707441961300e-2, 9.99999999999999999910e-1)
_EXP_Q = (3.00198505138664455042e-6, 2.52448340349684104192e-3, 2.27265548208155028766e-1, 2.00000000000000000009e0)
_LN2_HI, _LN2_LO = 6.93145751953125e-1, 1.42860682030941723212e-6
_LOG2E = 1.4426950408889634073599
# tanh(x) on |x| < 0.625 as x + x^3 P(x^2) / Q(x^2) (Cephes tanh.c).
_TANH_P = (-9.64399179425052238628e-1, -9.92877231001918586564e1, -1.61468768441708447952e3)
_TANH_Q = (1.12811678491632931402e2, 2.23548839060100448583e3, 4.84406305325125486048e3)
# atan(x) on 0 <= x <= 0.66 as x + x^3 P(x^2) / Q(x^2) (Cephes atan.c).
_ATAN_P = (
    -8.750608600031904122785e-1,
    -1.615753718733365076637e1,
    -7.500855792314704667340e1,
    -1.228866684490136173410e2,
    -6.485021904942025371773e1,
)
_ATAN_Q = (
    2.485846490142306297962e1,
    1.650270098316988542046e2,
    4.328810604912902668951e2,
    4.853903996359136964868e2,
    1.945506571482613964425e2,
)
_PIO4 = 7.85398163397448309616e-1
_PIO2 = 1.57079632679489661923
_PI = 3.14159265358979323846
_MOREBITS = 6.123233995736765886130e-17  # pi/2 - _PIO2


# 2^n for a whole n (a float64), built in the exponent's bits: n + 2^52 + 1023 holds n + 1023 in its mantissa's
# low bits, which a shift by 52 moves into the exponent's. Three vector instructions, exact, where six floors,
# compares and selects built it from n's bits: the adaptive laws' loops (two tanh per stage) ran 9-11 % faster.
_EXPONENT_MAGIC = 4503599627370496.0 + 1023.0  # 2^52 + the exponent's bias


def _power_of_two_python(n):
    """2^n for a whole ``n`` in [-1022, 1023] given as a float: the plain-Python stand-in."""
    return math.ldexp(1.0, int(n))


if COMPILING:
    from llvmlite import ir
    from numba.core import types
    from numba.extending import intrinsic

    @intrinsic
    def _power_of_two(typingctx, n):
        """2^n for a whole ``n`` in [-1022, 1023] given as a float64, by its bits: no library call, no branch."""
        if n != types.float64:
            return None

        def codegen(context, builder, signature, arguments):
            biased = builder.fadd(arguments[0], ir.Constant(ir.DoubleType(), _EXPONENT_MAGIC))
            bits = builder.bitcast(biased, ir.IntType(64))
            return builder.bitcast(builder.shl(bits, ir.Constant(ir.IntType(64), 52)), ir.DoubleType())

        return types.float64(types.float64), codegen

else:  # pragma: no cover - exercised only without Numba or with NUMBA_DISABLE_JIT
    _power_of_two = _power_of_two_python


@njit(forceinline=True, error_model="numpy")
def _exp_parts(x):
    """exp(x) for 0 <= x <= 2 * TANH_SATURATION as (q + p) / (q - p) * 2^n: the three parts, undivided.

    Cephes's exp(r) = 1 + 2 r P / (Q - r P) on the reduced argument |r| <= ln 2 / 2 is (Q + r P) / (Q - r P);
    the caller folds that quotient into its own, so tanh costs one division (a vector unit's slowest
    instruction) instead of three. The power of two is built in its bits (no ldexp call).
    """
    n = np.floor(_LOG2E * x + 0.5)
    r = x - n * _LN2_HI
    r = r - n * _LN2_LO
    rr = r * r
    p = r * ((_EXP_P[0] * rr + _EXP_P[1]) * rr + _EXP_P[2])
    q = ((_EXP_Q[0] * rr + _EXP_Q[1]) * rr + _EXP_Q[2]) * rr + _EXP_Q[3]
    return q + p, q - p, _power_of_two(n)


@njit(forceinline=True, error_model="numpy")
def tanh(x):
    """tanh(x) of one float, with no library call, no branch and one division.

    Parameters
    ----------
    x : float

    Returns
    -------
    float
        Within 2 ulp of tanh(x); +-1 for |x| >= :data:`TANH_SATURATION`, NaN for NaN.
    """
    a = abs(x)
    a = TANH_SATURATION if TANH_SATURATION < a else a  # min(|x|, S) as a select (Numba's min is not one)
    z = a * a
    small = a < 0.625
    # Below 0.625: a + a z P(z) / Q(z). Above: 1 - 2 / (exp(2a) + 1), exp(2a) = (q + p) / (q - p) 2^n, i.e.
    # 1 - 2 (q - p) / ((q + p) 2^n + (q - p)). Both numerators and denominators are computed, one is chosen,
    # and the one quotient taken.
    plus, minus, scale = _exp_parts(2.0 * a)
    numerator = a * z * ((_TANH_P[0] * z + _TANH_P[1]) * z + _TANH_P[2]) if small else 2.0 * minus
    denominator = (((z + _TANH_Q[0]) * z + _TANH_Q[1]) * z + _TANH_Q[2]) if small else plus * scale + minus
    quotient = numerator / denominator
    t = a + quotient if small else 1.0 - quotient
    t = x if x != x else t  # NaN stays NaN (min would drop it)
    return math.copysign(t, x)


@njit(forceinline=True, error_model="numpy")
def atan2(y, x):
    """The angle of (x, y) in [-pi, pi] [rad], as the C library's ``atan2``, with no library call and no branch.

    Parameters
    ----------
    y, x : float
        Finite; (0, 0) gives +-0 or +-pi by the signs of the zeros, as C's.

    Returns
    -------
    float
        Within 2 ulp of atan2(y, x). Two divisions.
    """
    ax, ay = abs(x), abs(y)
    steep = ay > ax
    low, high = min(ax, ay), max(ax, ay)
    # atan(t) of t = low / high in [0, 1], reduced to u = (t - 1) / (t + 1), |u| <= 0.2, around pi/4 where
    # t > 0.66 (Cephes's middle range); u is taken as (low - high) / (low + high), one division, not two.
    middle = low > 0.66 * high
    numerator = low - high if middle else low
    denominator = (low + high if middle else high) if high > 0.0 else 1.0  # (0, 0): u = 0
    u = numerator / denominator
    zz = u * u
    num = (((_ATAN_P[0] * zz + _ATAN_P[1]) * zz + _ATAN_P[2]) * zz + _ATAN_P[3]) * zz + _ATAN_P[4]
    den = ((((zz + _ATAN_Q[0]) * zz + _ATAN_Q[1]) * zz + _ATAN_Q[2]) * zz + _ATAN_Q[3]) * zz + _ATAN_Q[4]
    w = u + u * zz * (num / den)
    a = (_PIO4 + (w + 0.5 * _MOREBITS)) if middle else w
    a = (_PIO2 - a) + _MOREBITS if steep else a  # atan(1/t) = pi/2 - atan(t)
    a = (_PI - a) + 2.0 * _MOREBITS if math.copysign(1.0, x) < 0.0 else a  # the left half-plane, -0 included
    return math.copysign(a, y)
