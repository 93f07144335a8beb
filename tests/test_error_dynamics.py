"""The closed-form solution of e'' + K_D e' + K_P e = 0 against the matrix exponential."""

import numpy as np
import pytest
from scipy.linalg import expm

import rrarm


def expm_solution(t, e0, ed0, kp, kd):
    a = np.array([[0.0, 1.0], [-kp, -kd]])
    return np.array([expm(a * ti) @ [e0, ed0] for ti in t])


@pytest.mark.parametrize(
    "kp, kd",
    [
        (25.0, 10.0),  # critically damped (the default design)
        (16.0, 2.4),  # zeta = 0.3, underdamped
        (49.0, 20.0),  # zeta = 1.43, overdamped
        (25.0, 10.0 + 1e-7),  # barely overdamped: the stable forms must not cancel
        (25.0, 10.0 - 1e-7),  # barely underdamped
        (400.0, 200.0),  # strongly overdamped, fast
    ],
)
def test_closed_form_equals_matrix_exponential(kp, kd):
    t = np.linspace(0.0, 6.0, 301)
    e, ed = rrarm.predicted_error(t, [0.5, -0.2], [0.3, 1.0], [kp, kp], [kd, kd])
    for axis, (e0, ed0) in enumerate([(0.5, 0.3), (-0.2, 1.0)]):
        reference = expm_solution(t, e0, ed0, kp, kd)
        np.testing.assert_allclose(e[:, axis], reference[:, 0], atol=1e-13)
        np.testing.assert_allclose(ed[:, axis], reference[:, 1], atol=1e-12)


def test_closed_form_satisfies_the_differential_equation():
    kp, kd = np.array([16.0, 49.0]), np.array([2.4, 20.0])
    t = np.linspace(0.0, 3.0, 30001)  # second differences err by ~h^2 e''''/6
    e, ed = rrarm.predicted_error(t, [1.0, 0.5], [0.0, -1.0], kp, kd)
    edd = np.gradient(ed, t, axis=0)
    residual = edd[5:-5] + kd * ed[5:-5] + kp * e[5:-5]
    assert np.max(np.abs(residual)) < 1e-4
    np.testing.assert_allclose(np.gradient(e, t, axis=0)[5:-5], ed[5:-5], atol=1e-4)


def test_no_overflow_over_long_horizons():
    e, ed = rrarm.predicted_error([0.0, 1e3], [1.0, 1.0], [0.0, 0.0], [1e4, 1.0], [1e3, 50.0])
    assert np.all(np.isfinite(e)) and np.all(np.isfinite(ed))


def test_sampled_settling_time_interpolates_the_last_exit():
    t = np.linspace(0.0, 5.0, 501)
    err = np.exp(-t)
    assert rrarm.settling_time(t, err, 0.1) == pytest.approx(np.log(10.0), abs=1e-9)
    assert rrarm.settling_time(t, err, 2.0) == 0.0
    assert rrarm.settling_time(t, err, 1e-6) is None
    # A late excursion out of the band resets the settling time.
    bumped = err.copy()
    bumped[400] = 0.5
    assert rrarm.settling_time(t, bumped, 0.1) > 4.0


def test_predicted_settling_time_of_critical_damping_solves_the_band_equation():
    # e(t) = (1 + wn t) exp(-wn t) from e0 = 1 at rest; find where it equals the tolerance.
    ts = rrarm.predicted_settling_time([1.0, 0.0], [0.0, 0.0], [25.0, 25.0], [10.0, 10.0], 1e-3, 10.0)
    assert (1 + 5 * ts) * np.exp(-5 * ts) == pytest.approx(1e-3, rel=1e-10)
