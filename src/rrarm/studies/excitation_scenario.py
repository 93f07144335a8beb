"""A scenario that runs a designed excitation: the base scenario with its reference and start replaced.

``rrarm excitation BASE.toml`` designs a Fourier excitation for the base's
controller model (:func:`rrarm.control.excitation.design_excitation`) and
writes the base scenario with ``[reference]`` the excitation, ``[initial]``
its start (at rest, on the trajectory) and a duration of whole periods. Run
it (``rrarm run``), then identify from the run's folder (``rrarm identify``).
"""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

from ..control.excitation import ExcitationDesign, design_excitation
from ..config.scenario import ScenarioError, load_scenario, parse_scenario

__all__ = ["excitation_scenario", "DEFAULT_PERIODS"]

#: Periods of the excitation a designed scenario runs.
DEFAULT_PERIODS = 3


def excitation_scenario(
    base_path, *, torque_limit=None, periods: int = DEFAULT_PERIODS, **design_options
) -> tuple[dict, ExcitationDesign]:
    """The scenario document running an excitation designed for ``base_path``'s controller model.

    Parameters
    ----------
    base_path : str or Path
        A scenario file: its arm, controller, noise and loop are kept.
    torque_limit : float or tuple of float, optional
        [N m]; by default 80 % of the scenario's torque limit (headroom for feedback), else the design's default.
    periods : int
        Whole periods to run, >= 1.
    **design_options
        ``period``, ``harmonics``, ``rate_limit``, ``min_abs_sin_q2``, ``seed``, ``starts``:
        as :func:`rrarm.control.excitation.design_excitation`, whose defaults they keep.

    Returns
    -------
    document : dict
        The new scenario as TOML-ready data (it parses as a scenario).
    design : ExcitationDesign

    Raises
    ------
    ScenarioError
        A bad base scenario, bad design settings, or no design within the limits.
    """
    base = load_scenario(base_path)
    if not (isinstance(periods, int) and periods >= 1):
        raise ScenarioError(f"periods must be a whole number >= 1, got {periods!r}")
    if torque_limit is None and base.controller.torque_limit is not None:
        torque_limit = tuple(0.8 * v for v in base.controller.torque_limit)
    if torque_limit is not None:
        design_options["torque_limit"] = torque_limit
    try:
        design = design_excitation(base.arm_hat, **design_options)
    except (ValueError, TypeError) as exc:
        raise ScenarioError(f"{base_path}: {exc}") from None
    with open(base_path, "rb") as f:
        document = copy.deepcopy(tomllib.load(f))
    document.pop("variants", None)
    e = design.excitation
    document["name"] = f"{base.name}-excitation"
    document["description"] = (
        f"Excitation for identification designed from {Path(base_path).name}: {e.harmonics} "
        f"harmonics of {e.period:g} s, cond(Y) = {design.condition_number:.3g}"
    )
    document["initial"] = {"q_rad": list(e.start())}
    document["reference"] = {
        "type": "excitation",
        "period": e.period,
        "offset_rad": list(e.offset),
        "sine_rad_s": [list(r) for r in e.sine],
        "cosine_rad_s": [list(r) for r in e.cosine],
        "rate_limit_rad_s": e.rate_limit,
    }
    document.setdefault("simulation", {})["duration"] = periods * e.period
    parse_scenario(document, origin=f"{base_path} (with the excitation)")  # what we write must load
    return document, design
