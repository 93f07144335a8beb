"""Sliding-mode control of a redundant arm's tip (rrarm.RedundantSlidingModeController) against its theory: on
two links the exercise's sliding-mode law; on the 3R arm the reaching condition and the boundary layer's bound hold
with the exact model and with a 20 % heavier plant (the error then within phi / Lambda), and a rho too small for
the model error breaks the reaching condition, which the verdict names."""

import numpy as np
import pytest

import rrarm
from rrarm.model.planar import Link, PlanarArm, preset

CIRCLE = rrarm.Circle(center=(0.9, 0.3), radius=0.3, omega=1.0)
Q0 = np.array([0.2, 0.6, 0.4])
ARM = preset("siciliano_3r", g=9.81)
HEAVIER = PlanarArm(tuple(Link(k.length, k.com, 1.2 * k.mass, k.inertia) for k in ARM.links), g=9.81)


def _rows(plant, **settings):
    law = rrarm.RedundantSlidingModeController(ARM, CIRCLE, null_damping=1.0, **settings)
    run = rrarm.simulate_planar(plant, law, Q0, np.zeros(3), 6.0, step=2e-3)
    # The tracking rows at the layer's own bound, phi / Lambda = 2 mm (plus rounding), not the exercise's 1 mm.
    verdict = rrarm.verify_planar(run, rrarm.VerificationSettings(tolerance=2.5e-3))
    return verdict, {c.name: c for c in verdict.checks}


def test_on_two_links_it_is_the_exercises_sliding_mode_law():
    two = rrarm.RRArm(g=9.81)
    rng = np.random.default_rng(1)
    t, q, qd = rng.uniform(0, 6, 20), rng.uniform(0.3, 2.8, (20, 2)), rng.uniform(-2, 2, (20, 2))
    exercise = rrarm.SlidingModeController(two, rrarm.Circle())
    assert np.max(np.abs(rrarm.RedundantSlidingModeController(two, rrarm.Circle())(t, q, qd) - exercise(t, q, qd))) < 1e-9


@pytest.mark.parametrize(
    "plant", [ARM, pytest.param(HEAVIER, marks=pytest.mark.slow)], ids=["exact", "20 % heavier"]
)  # the mismatched plant's 5 s in the slow tier; the fast tier's rho below the model error holds a mismatch too
def test_the_reaching_condition_and_the_layers_bound_hold_within_rho(plant):
    verdict, rows = _rows(plant)
    assert verdict.passed, verdict.reason
    assert rows["reaching_condition"].measured <= -0.8  # d|s|/dt <= -eta + (|d| - rho): measured -2.0 and -1.8
    assert rows["boundary_layer_bound"].passed and rows["final_error"].measured < 2e-3
    assert rows["matches_error_dynamics"].passed is None


def test_a_rho_below_the_model_error_breaks_the_reaching_condition_and_the_verdict_says_so():
    verdict, rows = _rows(HEAVIER, disturbance_bound=0.05)
    assert verdict.reason.startswith("reaching_condition: FAIL")  # measured 2.4 m/s^2 against 0
    assert rows["reaching_condition"].measured > 1.0
