"""Helpers shared by the tests (importable thanks to pytest's ``pythonpath = tests``)."""

import numpy as np

import rrarm

#: The exercise's initial configuration q_I = (-pi/3, 2pi/3) [rad].
EXERCISE_Q0 = np.array([-np.pi / 3, 2 * np.pi / 3])


def random_arm(rng, g=None):
    """An arm with random, physical, non-default parameters."""
    l1, l2 = rng.uniform(0.3, 2.0, size=2)
    return rrarm.RRArm(
        l1=l1,
        l2=l2,
        r1=rng.uniform(0.1, 0.9) * l1,
        r2=rng.uniform(0.1, 0.9) * l2,
        m1=rng.uniform(0.2, 5.0),
        m2=rng.uniform(0.2, 5.0),
        iz1=rng.uniform(0.01, 2.0),
        iz2=rng.uniform(0.01, 2.0),
        g=rng.uniform(0.0, 15.0) if g is None else g,
    )


#: A short vertical-plane run (2.5 s, small animation) for end-to-end tests.
SHORT_SCENARIO = """
name = "short"
description = "a short vertical run"
[arm]
plane = "vertical"
[initial]
q_deg = [-60.0, 120.0]
[simulation]
duration = 2.5
[verification]
steady_state_window = 0.3
[animation]
fps = 10
width_px = 320
height_px = 320
"""
