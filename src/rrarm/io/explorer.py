"""The interactive explorer: one self-contained web page that simulates in the browser.

Sliders set the natural frequency, the damping ratio, the mass error of the
controller's model and the controller's rate; each change re-simulates the
closed loop in the page's JavaScript and redraws the arm, the tip path and
the error in a few milliseconds. The page runs the scenario as the library
does, feature for feature (:data:`rrarm.studies.paths.EXPLORER`): the plant with
its payload and the controller with its own model, torque limits, the
singularity policy, the stop rules, sampled-data control with zero-order
hold; and it measures the run with a mirror of :mod:`rrarm.analysis.metrics`.
A scenario that names what the page does not run (measurement noise, gains
that differ per axis, other controllers or references) is refused naming
the key. ``tests/test_explorer.py`` and ``tests/test_conformance.py`` hold
the page to the library in headless Chromium.

Why in the browser rather than a local server: a 10 s run takes the page
about 60-100 ms (measured in headless Chromium), against about 0.5 s for
SciPy's DOP853 in Python, so the page answers a slider at once; it needs no
process left running, no port, nothing but the file, which can be mailed or
put on a course page. The price is a second implementation of the loop in
JavaScript, which the tests check against the library.
"""

from __future__ import annotations

import json
import math
from importlib.resources import files

from ..config.scenario import Scenario, ScenarioError
from ..kinds.references import reference_kind
from ..model.arm import RIGID_BODY_PARAMETERS
from ..studies.paths import EXPLORER, require_path

__all__ = ["explorer_html", "explorer_config", "ExplorerError", "EXPLORER_RATES", "MAX_EXPLORER_STEPS"]

#: Controller rates the rate slider offers [Hz] (0: continuous); a scenario's own rate is added.
EXPLORER_RATES = (0.0, 1000.0, 500.0, 200.0, 100.0, 50.0, 20.0)
#: RK4 steps of 1 ms the page may take per slider move: about two seconds in a browser.
MAX_EXPLORER_STEPS = 120_000


class ExplorerError(ScenarioError):
    """A scenario the explorer cannot show; the message says why, naming the key."""


def _arm(arm) -> dict:
    return {k: getattr(arm, k) for k in RIGID_BODY_PARAMETERS}  # friction is refused (app.paths)


def explorer_config(scenario: Scenario) -> dict:
    """The page's configuration: everything the page needs to run the scenario, as JSON-ready data.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    dict

    Raises
    ------
    ExplorerError
        For a feature the page does not run, or a run too long to re-simulate on every slider move.
    """
    try:
        require_path(scenario, EXPLORER)
    except ScenarioError as exc:
        raise ExplorerError(str(exc)) from None
    origin = scenario.source or scenario.name
    steps = scenario.simulation.duration / 1e-3
    if steps > MAX_EXPLORER_STEPS:
        raise ExplorerError(
            f"{origin}: [simulation].duration: {scenario.simulation.duration:g} s is "
            f"{steps:,.0f} RK4 steps of 1 ms on every slider move; the page takes at most "
            f"{MAX_EXPLORER_STEPS:,} ({MAX_EXPLORER_STEPS / 1000:g} s): shorten the run"
        )
    # The kind's row says how the page takes it (require_path has refused the kinds the page does not run).
    ref = reference_kind(scenario.reference).backends.explorer(scenario.reference)
    kp, kd = scenario.kp[0], scenario.kd[0]
    wn = math.sqrt(kp)
    c = scenario.controller
    policy = c.policy
    return {
        "title": f"{scenario.name}: {scenario.description or scenario.plane + ' plane'}",
        "plant": _arm(scenario.plant),
        "model": _arm(scenario.arm_hat),
        "q0": list(scenario.q0),
        "qd0": list(scenario.qd0),
        "reference": ref,
        "wn": wn,
        "zeta": kd / (2.0 * wn),
        "rate": c.rate or 0.0,
        "rates": sorted({*EXPLORER_RATES, c.rate or 0.0}, key=lambda r: (r != 0.0, -r)),
        # JSON has no infinity: no limit is null, an infinite band (constant damping) is null.
        "torque_limit": None if c.torque_limit is None else list(c.torque_limit),
        "damping": policy.damping,
        "damping_band": None if math.isinf(policy.band) else policy.band,
        "singularity_policy": policy.name,
        "duration": scenario.simulation.duration,
        "output_rate": scenario.simulation.output_rate,
        "tolerance": scenario.verification.tolerance,
        "steady_state_window": scenario.verification.steady_state_window,
        "singularity_threshold": scenario.singularity_threshold,
    }


def explorer_html(scenario: Scenario) -> str:
    """The explorer page for a scenario, as one HTML string.

    Parameters
    ----------
    scenario : Scenario
        The page starts from it (gains as wn and zeta, the same on both axes)
        and its sliders vary it.

    Returns
    -------
    str

    Raises
    ------
    ExplorerError
        As :func:`explorer_config`.
    """
    page = (files("rrarm.io") / "explorer_page.html").read_text(encoding="utf-8")
    return page.replace("/*CONFIG*/null/*END*/", json.dumps(explorer_config(scenario)))
