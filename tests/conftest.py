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


@pytest.fixture(scope="session")
def browser():
    """A headless Chromium (see tests/browser.py)."""
    from browser import Browser, chromium_path
    from playwright.sync_api import sync_playwright

    executable = chromium_path()
    with sync_playwright() as playwright:
        b = Browser(playwright, executable)
        yield b
        b.close()
