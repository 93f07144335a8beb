"""rrarm.sim.trig.sincos against mpmath (50 digits) and the C library: within 1 ulp, also when compiled to SIMD."""

import math

import mpmath
import numpy as np
import pytest
from numba import njit

from rrarm.sim.trig import SINCOS_MAX_ARGUMENT, sincos


@njit
def _sincos_loop(x):
    # The loop the batch kernel relies on: vectorized by LLVM, since sincos makes no call.
    s, c = np.empty_like(x), np.empty_like(x)
    for i in range(x.shape[0]):
        s[i], c[i] = sincos(x[i])
    return s, c


def _arguments(rng):
    pio2 = math.pi / 2
    near_multiples = np.array([k * pio2 for k in range(-2000, 2001)])  # hardest for the reduction
    nudged = np.concatenate([np.nextafter(near_multiples, np.inf), np.nextafter(near_multiples, -np.inf)])
    return np.concatenate([
        rng.uniform(-4.0, 4.0, 6000), rng.uniform(-SINCOS_MAX_ARGUMENT, SINCOS_MAX_ARGUMENT, 3000),
        10.0 ** rng.uniform(-300, 0, 1000) * rng.choice([-1.0, 1.0], 1000), near_multiples[::7], nudged[::7],
        [0.0, -0.0, 5e-324, pio2, math.pi, 1e5 - 1e-11],
    ])  # fmt: skip


def _ulps(values, exact):
    """|values - exact| in units of the spacing of doubles at |exact| (the correctly rounded value)."""
    return np.abs(values - exact) / np.spacing(np.maximum(np.abs(exact), np.finfo(float).tiny))


@pytest.fixture(scope="module")
def reference():
    rng = np.random.default_rng(7)
    x = _arguments(rng)
    mpmath.mp.dps = 50
    exact_sin = np.array([float(mpmath.sin(mpmath.mpf(v))) for v in x])
    exact_cos = np.array([float(mpmath.cos(mpmath.mpf(v))) for v in x])
    return x, exact_sin, exact_cos


@pytest.mark.parametrize("compiled", [True, False], ids=["simd-loop", "plain-python"])
def test_sincos_is_within_one_ulp_of_the_correctly_rounded_value(reference, compiled):
    x, exact_sin, exact_cos = reference
    if compiled:
        s, c = _sincos_loop(x)
    else:
        pairs = [sincos.py_func(float(v)) for v in x]
        s, c = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    assert _ulps(s, exact_sin).max() <= 1.0
    assert _ulps(c, exact_cos).max() <= 1.0
    # and so within 2 ulp of the C library's (itself within 1 ulp)
    assert _ulps(s, np.sin(x)).max() <= 2.0 and _ulps(c, np.cos(x)).max() <= 2.0
    assert np.all(s[x == 0.0] == 0.0) and np.all(c[x == 0.0] == 1.0)
    assert np.array_equal(np.signbit(s[x == 0.0]), np.signbit(x[x == 0.0]))  # sin(-0) = -0


def test_sincos_of_non_finite_angles_is_nan():
    s, c = _sincos_loop(np.array([np.inf, -np.inf, np.nan]))
    assert np.all(np.isnan(s)) and np.all(np.isnan(c))
