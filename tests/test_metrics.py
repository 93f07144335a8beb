"""The one definition of every metric (rrarm.analysis.metrics) against values worked out by hand or by brute force."""

import dataclasses
import math

import numpy as np
import pytest

import rrarm
from rrarm.analysis.metrics import LoopMetrics, sample_metrics

# Five samples over a 2 s run: the error falls through the 1 mm band between t = 1.0 and 1.5.
T = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
E = np.array([1.0, 0.1, 1e-2, 1e-4, 1e-5])
DEMAND = np.array([[10.0, -30.0, 5.0, 2.0, 1.0], [1.0, -1.0, 1.0, 1.0, 1.0]])  # N m, per joint
Q2 = np.array([2.0, 1.5, 0.3, 1.0, 2.5])  # rad


def jacobian(q2, l1, l2, q1=0.3):
    """The arm's J, written out here (q1 does not change its singular values)."""
    return np.array([[-l1 * math.sin(q1) - l2 * math.sin(q1 + q2), -l2 * math.sin(q1 + q2)],
                     [l1 * math.cos(q1) + l2 * math.cos(q1 + q2), l2 * math.cos(q1 + q2)]])  # fmt: skip


def one_run(t=T, e=E, demand=DEMAND, q2=Q2, lengths=(1.0, 1.0), **kwargs):
    return sample_metrics(t[None], e[None], demand[:, None, :], np.sin(q2)[None], np.cos(q2)[None],
                          plant_lengths=np.array([lengths]), duration=2.0, **kwargs).run(0)  # fmt: skip


def test_each_error_metric_is_what_the_table_says():
    m = one_run()
    assert m.final_error_m == 1e-5 and m.max_error_m == 1.0 and m.simulated_until_s == 2.0
    # Last sample outside 1 mm: t = 1.0 (1e-2); the next, 1e-4, is inside. In log |e| the band is half-way.
    assert m.settling_time_s == pytest.approx(1.25, abs=1e-15)
    # Window min(5 s, 2 s / 2) = 1 s: the samples at t >= 1.0.
    assert m.steady_state_window_s == 1.0
    assert m.steady_state_rms_error_m == pytest.approx(math.sqrt((1e-4 + 1e-8 + 1e-10) / 3), rel=1e-15)
    assert one_run(e=np.full(5, 1e-4)).settling_time_s == 0.0  # never outside
    assert math.isinf(one_run(e=E[::-1]).settling_time_s) and not one_run(e=E[::-1]).settled  # ends outside


def test_torque_metrics_saturate_the_demand_at_the_limit():
    free = one_run()
    assert free.peak_torque_n_m == (30.0, 1.0) and free.steady_state_peak_torque_n_m == (5.0, 1.0)
    assert free.torque_limit_n_m is None and free.saturation_fraction is None and free.max_torque_excess_n_m is None
    capped = one_run(torque_limit=np.array([[20.0, 0.5]]))
    assert capped.peak_torque_n_m == (20.0, 0.5)  # what was applied, not what was asked
    assert capped.steady_state_peak_torque_n_m == (5.0, 0.5)
    assert capped.saturation_fraction == (1 / 5, 1.0) and capped.max_torque_excess_n_m == (10.0, 0.5)
    assert capped.torque_limit_n_m == (20.0, 0.5)


@pytest.mark.parametrize("lengths", [(1.0, 1.0), (1.3, 0.4), (0.5, 2.0)])
def test_closest_approach_equals_the_brute_force_minimum(rng, lengths):
    # The metric evaluates sigma_min at the least and greatest cos q2 only; an SVD at every sample must agree.
    for _ in range(20):
        q2 = rng.uniform(-np.pi, np.pi, 7)
        m = one_run(e=np.full(7, 1e-4), t=np.linspace(0, 2, 7), demand=np.ones((2, 7)), q2=q2, lengths=lengths)
        sigmas = [np.linalg.svd(jacobian(a, *lengths), compute_uv=False)[-1] for a in q2]
        dets = [abs(np.linalg.det(jacobian(a, *lengths))) for a in q2]
        assert m.min_singular_value_m == pytest.approx(min(sigmas), rel=1e-12, abs=1e-15)
        assert m.min_abs_det_j_m2 == pytest.approx(min(dets), rel=1e-12, abs=1e-15)


def test_damping_is_active_where_lambda_reaches_sigma_min():
    q2 = np.array([0.02, 0.05, 0.1, 0.3, 1.0])
    lengths = (1.0, 1.0)
    sigmas = np.array([np.linalg.svd(jacobian(a, *lengths), compute_uv=False)[-1] for a in q2])
    lambda_max, band = 0.1, 0.2
    lambda2 = np.where(sigmas < band, lambda_max**2 * (1 - (sigmas / band) ** 2), 0.0)  # Nakamura-Hanafusa band
    expected = np.mean(lambda2 >= sigmas**2)
    assert 0.0 < expected < 1.0  # the samples straddle the edge
    m = one_run(q2=q2, damping=np.array([lambda_max]), damping_band=np.array([band]))
    assert m.damping_active_fraction == expected
    assert one_run(q2=q2).damping_active_fraction is None  # "stop": no damping to report
    constant = one_run(q2=q2, damping=np.array([lambda_max]), damping_band=np.array([np.inf]))
    assert constant.damping_active_fraction == np.mean(lambda_max**2 >= sigmas**2)


def test_a_padded_batch_gives_each_run_its_own_metrics():
    # Two runs, the second stopped after three samples: NaN padding must change none of its numbers.
    t = np.array([T, [0.0, 0.5, 0.8, np.nan, np.nan]])
    e = np.array([E, [1.0, 0.2, 0.05, np.nan, np.nan]])
    demand = np.stack([DEMAND, np.where(np.isnan(t[1]), np.nan, DEMAND)], axis=1)
    q2 = np.array([Q2, Q2])
    batch = sample_metrics(t, e, demand, np.sin(q2), np.cos(q2), plant_lengths=np.ones((2, 2)), duration=2.0)
    assert batch.run(0) == one_run()
    alone = one_run(t=t[1, :3], e=e[1, :3], demand=DEMAND[:, :3], q2=Q2[:3])
    assert batch.run(1) == alone and math.isinf(alone.settling_time_s) and alone.simulated_until_s == 0.8
    # Its window is still 1 s (half the 2 s it was meant to run), back from its last sample: all three.
    assert alone.steady_state_rms_error_m == pytest.approx(math.sqrt((1.0 + 0.2**2 + 0.05**2) / 3), rel=1e-15)


def test_settling_time_of_plain_samples_agrees_with_the_metric():
    assert rrarm.settling_time(T, E, 1e-3) == one_run().settling_time_s
    assert rrarm.settling_time(T, E[::-1], 1e-3) is None


def test_metrics_are_frozen_with_units_in_their_names():
    m = one_run()
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.final_error_m = 0.0
    units = ("_m", "_s", "_n_m", "_m2", "_fraction")
    names = [f.name for f in dataclasses.fields(LoopMetrics)]
    assert all(name.endswith(units) for name in names), names
