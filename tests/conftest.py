"""Shared fixtures: a seeded generator, and the exercise's and random arms."""

import numpy as np
import pytest
from helpers import random_arm

import rrarm


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


@pytest.fixture
def arms(rng):
    """The exercise's two arms and three random ones."""
    return [rrarm.RRArm(), rrarm.RRArm(g=9.81)] + [random_arm(rng) for _ in range(3)]
