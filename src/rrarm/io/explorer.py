"""The interactive explorer: one self-contained web page that simulates in the browser.

Sliders set the natural frequency, the damping ratio, the mass error of the
controller's model and the controller's rate; each change re-simulates the
closed loop in the page's JavaScript (the same closed-form model, controller
and integration scheme as :func:`rrarm.simulate` in sampled mode: RK4 steps
of at most 1 ms restarted at every output sample and controller tick) and
redraws the arm, the tip path and the error in a few milliseconds.

Why in the browser rather than a local server: a 10 s run takes the page
about 60-100 ms (measured in headless Chromium), against about 0.5 s for
SciPy's DOP853 in Python, so the page answers a slider at once; it needs no process left running, no port,
nothing but the file, which can be mailed or put on a course page. The price
is a second implementation of the model in JavaScript, which the test suite
checks against the library (tests/test_explorer.py).
"""

from __future__ import annotations

import json
from importlib.resources import files

from ..control.references import Circle, FixedPoint
from ..app.scenario import Scenario

__all__ = ["explorer_html", "ExplorerError"]


class ExplorerError(ValueError):
    """A scenario the explorer cannot show; the message says why."""


def explorer_html(scenario: Scenario) -> str:
    """The explorer page for a scenario, as one HTML string.

    Parameters
    ----------
    scenario : Scenario
        Its arm, initial state, reference (a circle or a fixed point), gains
        (as wn and zeta: the first axis's), duration, output rate and
        tolerance seed the page; the controller is the operational-space one.

    Returns
    -------
    str

    Raises
    ------
    ExplorerError
        For a reference other than a circle or a point, or a controller
        other than the operational-space one.
    """
    if scenario.controller.type != "operational_space":
        raise ExplorerError(f"the explorer shows the operational_space controller, not {scenario.controller.type!r}")
    reference = scenario.reference
    if isinstance(reference, Circle):
        ref = {"type": "circle", "center": list(reference.center), "radius": reference.radius,
               "omega": reference.omega, "phase": reference.phase, "clockwise": reference.clockwise}  # fmt: skip
    elif isinstance(reference, FixedPoint):
        ref = {"type": "point", "point": list(reference.point)}
    else:
        raise ExplorerError(f"the explorer shows circle and point references, not {type(reference).__name__}")
    kp, kd = scenario.kp[0], scenario.kd[0]
    wn = kp**0.5
    arm = scenario.plant
    config = {
        "title": f"{scenario.name}: {scenario.description or scenario.plane + ' plane'}",
        "arm": {k: getattr(arm, k) for k in ("l1", "l2", "r1", "r2", "m1", "m2", "iz1", "iz2", "g")},
        "q0": list(scenario.q0),
        "qd0": list(scenario.qd0),
        "reference": ref,
        "wn": wn,
        "zeta": kd / (2.0 * wn),
        "duration": scenario.simulation.duration,
        "output_rate": scenario.simulation.output_rate,
        "tolerance": scenario.verification.tolerance,
        "singularity_threshold": scenario.simulation.singularity_threshold,
    }
    page = (files("rrarm.io") / "explorer_page.html").read_text(encoding="utf-8")
    return page.replace("/*CONFIG*/null/*END*/", json.dumps(config))
