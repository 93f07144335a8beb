"""Every reference: derivatives against finite differences, shapes, workspace checks."""

import numpy as np
import pytest

import rrarm
from rrarm.control.references import Ellipse, FixedPoint, Lemniscate, Segment, reference_workspace_problem

REFERENCES = [
    rrarm.Circle(center=(1.0, 1.0), radius=0.5, omega=1.3, phase=0.2, clockwise=True),
    FixedPoint((1.2, 0.4)),
    Segment((1.0, 0.0), (0.2, 1.5), duration=3.0, t0=0.5),
    Ellipse(center=(1.0, 0.8), semi_axes=(0.5, 0.25), omega=0.9, phase=0.3, rotation=0.6),
    Ellipse(center=(1.0, 0.8), semi_axes=(0.5, 0.25), omega=0.9, clockwise=True),
    Lemniscate(center=(1.2, 0.6), half_width=0.5, half_height=0.6, omega=0.8, phase=0.1),
]


@pytest.mark.parametrize("reference", REFERENCES, ids=lambda r: type(r).__name__)
def test_derivatives_match_finite_differences(reference):
    h = 1e-5
    t = np.linspace(0.05, 6.0, 97)
    p, pd, pdd = reference(t)
    p_plus, pd_plus, _ = reference(t + h)
    p_minus, pd_minus, _ = reference(t - h)
    np.testing.assert_allclose(pd, (p_plus - p_minus) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(pdd, (pd_plus - pd_minus) / (2 * h), atol=1e-6)
    assert p.shape == pd.shape == pdd.shape == (97, 2)
    scalar = reference(1.0)
    assert all(a.shape == (2,) for a in scalar)
    np.testing.assert_allclose(scalar[0], reference(np.array([1.0]))[0][0])


def test_segment_is_rest_to_rest():
    seg = Segment((1.0, 0.0), (0.2, 1.5), duration=3.0, t0=0.5)
    p, pd, pdd = seg(np.array([0.0, 0.5, 3.5, 5.0]))
    np.testing.assert_allclose(p[[0, 1]], [(1.0, 0.0)] * 2)
    np.testing.assert_allclose(p[[2, 3]], [(0.2, 1.5)] * 2)
    np.testing.assert_allclose(pd, 0.0, atol=1e-15)
    np.testing.assert_allclose(pdd, 0.0, atol=1e-15)


def test_lemniscate_crosses_its_centre_twice_per_period():
    lem = Lemniscate(center=(1.2, 0.6), omega=1.0)
    p, _, _ = lem(np.array([0.0, np.pi, 2 * np.pi]))
    np.testing.assert_allclose(p, [(1.2, 0.6)] * 3, atol=1e-12)


def test_workspace_check_of_any_reference():
    arm = rrarm.RRArm()
    assert reference_workspace_problem(arm, REFERENCES[3], 10.0, 0.01) is None
    far = Segment((1.0, 0.0), (2.5, 0.0), duration=2.0)
    assert "leaves the reachable workspace at t = " in reference_workspace_problem(arm, far, 3.0, 0.01)
    edge = Segment((1.0, 0.0), (1.99999, 0.0), duration=2.0)  # |det J| = 0.0045 m^2 at the end
    assert "too near a singularity" in reference_workspace_problem(arm, edge, 3.0, 0.01)
    # Circles use the exact check.
    assert "circle leaves" in reference_workspace_problem(arm, rrarm.Circle(center=(1.5, 1.0)), 10.0, 0.01)


@pytest.mark.parametrize(
    "factory, message",
    [
        (lambda: Segment(duration=0.0), "duration must be"),
        (lambda: Ellipse(semi_axes=(0.5, -1.0)), "semi_axes must both be > 0"),
        (lambda: Lemniscate(half_width=0.0), "half_width must be"),
        (lambda: FixedPoint((1.0, float("nan"))), "point must be two finite numbers"),
    ],
)
def test_bad_reference_parameters_are_named(factory, message):
    with pytest.raises(ValueError, match=message):
        factory()


def test_a_circle_is_drawn_whole_and_any_other_reference_along_the_run():
    from rrarm.viz.figures import reference_path

    circle = rrarm.Circle(center=(1.0, 0.5), radius=0.3, omega=1.0)
    points, label = reference_path(circle, duration=1.0)  # a sixth of a turn run, the whole turn drawn
    assert label == "reference circle" and points.shape == (361, 2)
    np.testing.assert_allclose(np.hypot(points[:, 0] - 1.0, points[:, 1] - 0.5), 0.3, rtol=1e-12)
    np.testing.assert_allclose(points[0], points[-1], atol=1e-12)

    def mine(t):  # a user's own callable: no row, so the path the run covers
        t = np.asarray(t, dtype=float)
        p = np.stack([1.0 + 0.1 * t, np.full_like(t, 0.5)], axis=-1)
        return p, np.zeros_like(p), np.zeros_like(p)

    points, label = reference_path(mine, duration=2.0)
    assert label == "reference path"
    np.testing.assert_allclose(points[[0, -1], 0], [1.0, 1.2])
