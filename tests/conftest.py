"""Shared fixtures: a seeded generator, the exercise's and random arms, a browser, and one run of `rrarm demo`."""

import os
import subprocess
import sys
import tempfile

import numpy as np
import pytest
from helpers import random_arm

import rrarm
from rrarm.sim.measured_rates import RATES_FILE_VARIABLE

# The rates the suite's runs reach (odd variants, cold imports) stay out of this machine's table, which the
# commands' quoted times read: each test process, and the commands it starts, records into a file of its own.
os.environ[RATES_FILE_VARIABLE] = os.path.join(tempfile.mkdtemp(prefix="rrarm-test-rates-"), "rates.json")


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


@pytest.fixture(scope="session")
def demo_run(tmp_path_factory):
    """`rrarm demo` run once for the whole session (it is the slowest command): (process, output folder)."""
    out = tmp_path_factory.mktemp("demo") / "demo"
    proc = subprocess.run([sys.executable, "-m", "rrarm", "demo", "--out", str(out)], capture_output=True, text=True,
                          timeout=600)  # fmt: skip
    return proc, out
