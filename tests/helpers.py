"""Helpers shared by the tests (importable thanks to pytest's ``pythonpath = tests``)."""

import contextlib
import io
import os
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import rrarm
from rrarm.cli import main as rrarm_main

#: The repository's root (the tests run from a checkout).
REPO = Path(__file__).resolve().parents[1]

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


@dataclass(frozen=True)
class CommandResult:
    """What one ``rrarm`` command left behind: its exit status and what it printed."""

    returncode: int
    stdout: str
    stderr: str


def _too_slow(signum, frame):
    raise TimeoutError("the rrarm command ran past its test's time limit")


def rrarm_cli(*args, cwd=None, timeout=300):
    """Run ``rrarm ARGS`` in this process, as the console script does (``rrarm.cli.main``).

    In-process because a fresh interpreter costs about a second of imports per command, and the
    suite runs a hundred of them; the console script and ``python -m rrarm`` themselves are
    covered by `rrarm_subprocess` in tests/test_cli.py and tests/test_install.py. An exception
    that escapes ``main`` (what would be a traceback on the command line) fails the test, and so
    does a command still running after `timeout` seconds (SIGALRM, as a hang must not hang the suite).
    """
    stdout, stderr = io.StringIO(), io.StringIO()
    here = os.getcwd()
    previous = signal.signal(signal.SIGALRM, _too_slow)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            try:
                code = rrarm_main([str(a) for a in args])
            except SystemExit as stop:  # argparse: --help, --version and usage errors
                code = 0 if stop.code is None else stop.code if isinstance(stop.code, int) else 2
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        os.chdir(here)
    return CommandResult(code, stdout.getvalue(), stderr.getvalue())


def rrarm_subprocess(*args, cwd=None, timeout=300):
    """Run ``python -m rrarm ARGS`` in a fresh interpreter (for what only a real process shows)."""
    return subprocess.run([sys.executable, "-m", "rrarm", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)  # fmt: skip
