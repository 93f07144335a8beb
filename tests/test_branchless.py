"""rrarm.sim.branchless (tanh, atan2) against mpmath at 50 digits: within 2 ulp, also when compiled to SIMD."""

import math
import re

import mpmath
import numpy as np
import pytest
from numba import njit

from rrarm.sim.branchless import TANH_SATURATION, _power_of_two, _power_of_two_python, atan2, tanh


@njit
def _tanh_loop(x):
    out = np.empty_like(x)
    for i in range(x.shape[0]):  # the loop the batch relies on: vectorized, since tanh makes no call
        out[i] = tanh(x[i])
    return out


@njit
def _atan2_loop(y, x):
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = atan2(y[i], x[i])
    return out


def _ulps(values, exact):
    """|values - exact| in units of the spacing of doubles at |exact|."""
    return np.abs(values - exact) / np.spacing(np.maximum(np.abs(exact), np.finfo(float).tiny))


@pytest.fixture(scope="module")
def tanh_cases():
    rng = np.random.default_rng(11)
    x = np.concatenate([
        rng.uniform(-3.0, 3.0, 4000), rng.uniform(-25.0, 25.0, 1000),
        10.0 ** rng.uniform(-300, 1.5, 1000) * rng.choice([-1.0, 1.0], 1000),
        [0.625, -0.625, np.nextafter(0.625, 0.0), 19.0, TANH_SATURATION, 1e300, -1e300, 5e-324],
    ])  # fmt: skip
    mpmath.mp.dps = 50
    return x, np.array([float(mpmath.tanh(mpmath.mpf(v))) for v in x])


@pytest.fixture(scope="module")
def atan2_cases():
    rng = np.random.default_rng(12)
    y = np.concatenate([rng.normal(size=4000), 10.0 ** rng.uniform(-8, 8, 1000) * rng.choice([-1.0, 1.0], 1000)])
    x = np.concatenate([rng.normal(size=4000), 10.0 ** rng.uniform(-8, 8, 1000) * rng.choice([-1.0, 1.0], 1000)])
    y = np.concatenate([y, [1.0, 1.0, -1.0, 1.0, 2.0, -3.0]])  # on the axes and the diagonals
    x = np.concatenate([x, [0.0, 1.0, 1.0, -1.0, 0.0, 0.0]])
    mpmath.mp.dps = 50
    return y, x, np.array([float(mpmath.atan2(mpmath.mpf(a), mpmath.mpf(b))) for a, b in zip(y, x)])


@pytest.mark.parametrize("compiled", [True, False], ids=["simd-loop", "plain-python"])
def test_tanh_is_within_two_ulp_and_saturates_with_its_sign(tanh_cases, compiled):
    x, exact = tanh_cases
    values = _tanh_loop(x) if compiled else np.array([tanh.py_func(float(v)) for v in x])
    assert _ulps(values, exact).max() <= 2.0
    assert math.copysign(1.0, _tanh_loop(np.array([-0.0]))[0]) == -1.0
    assert np.isnan(_tanh_loop(np.array([np.nan]))[0])


@pytest.mark.parametrize("compiled", [True, False], ids=["simd-loop", "plain-python"])
def test_atan2_is_within_two_ulp_in_every_quadrant_and_keeps_c_s_signed_zeros(atan2_cases, compiled):
    y, x, exact = atan2_cases
    values = _atan2_loop(y, x) if compiled else np.array([atan2.py_func(float(a), float(b)) for a, b in zip(y, x)])
    assert _ulps(values, exact).max() <= 2.0
    zeros = np.array([0.0, -0.0, 0.0, -0.0])
    signs = np.array([1.0, 1.0, -1.0, -1.0])
    np.testing.assert_array_equal(_atan2_loop(zeros, signs), np.arctan2(zeros, signs))  # +-0 and +-pi as C's
    assert np.array_equal(np.signbit(_atan2_loop(zeros, signs)), np.signbit(np.arctan2(zeros, signs)))


@njit
def _powers_loop(n):
    out = np.empty_like(n)
    for i in range(n.shape[0]):
        out[i] = _power_of_two(n[i])
    return out


def test_the_power_of_two_built_in_the_exponent_bits_is_exact_for_every_normal_exponent():
    n = np.arange(-1022.0, 1024.0)
    exact = np.array([math.ldexp(1.0, int(k)) for k in n])
    np.testing.assert_array_equal(_powers_loop(n), exact)
    np.testing.assert_array_equal([_power_of_two_python(k) for k in n], exact)


def test_tanh_in_a_loop_over_runs_compiles_to_packed_instructions_with_no_call():
    asm = next(iter(_tanh_loop.inspect_asm().values()))
    assert re.search(r"\bvpsllq\b[^\n]*[yz]mm", asm), "the power of two is no longer built in packed registers"
    assert re.search(r"\bvdivpd\b", asm), "tanh's loop over runs is no longer vectorized"
    assert not re.search(r"call\w*\s+\w*(exp|ldexp|tanh|floor)", asm), "tanh calls a library function again"
