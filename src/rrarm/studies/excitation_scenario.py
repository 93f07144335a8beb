"""A scenario that runs a designed excitation: the base scenario with its reference and start replaced.

``rrarm excitation BASE.toml`` designs a Fourier excitation for the base's
controller model (:func:`rrarm.control.excitation.design_excitation`) and
writes the base scenario with ``[reference]`` the excitation, ``[initial]``
its start (at rest, on the trajectory) and a duration of whole periods. Run
it (``rrarm run``), then identify from the run's folder (``rrarm identify``).

The design is only as good as the run that tracks it: a controller whose
model is wrong follows the excitation as closely as its gains allow, and the
run's data are judged against the design (:mod:`rrarm.analysis.data_quality`).
:func:`choose_tracking_gains` runs one period of the written scenario with the
base's gains and, where its data would not pass, raises the controller's
natural frequency step by step until they do with room to spare, so the
scenario written is one whose run passes; where no gain can (saturation), it
says in one line what to change instead.
"""

from __future__ import annotations

import copy
import inspect
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..control.excitation import SECONDS_PER_START, ExcitationDesign, design_excitation
from ..config.run_time import run_seconds
from ..sim.measured_rates import rate_or, timed
from ..config.scenario import ScenarioError, load_two_link_scenario, parse_scenario

__all__ = [
    "excitation_scenario",
    "choose_tracking_gains",
    "GainChoice",
    "DEFAULT_PERIODS",
    "GAIN_STEP",
    "MAX_GAIN_STEPS",
    "DATA_MARGIN",
    "excitation_seconds",
    "design_option",
    "trial_seconds",
]

#: Periods of the excitation a designed scenario runs.
DEFAULT_PERIODS = 3
#: Factor on the natural frequency (K_P by its square, K_D by it) between trials of :func:`choose_tracking_gains`.
GAIN_STEP = 1.5
#: Most trials past the base's own gains (5 rad/s becomes at most 5 x 1.5^5 = 38 rad/s).
MAX_GAIN_STEPS = 5
#: Share of the data check's allowance a one-period trial may use: the written run is longer, and its cond(Y)
#: moves with the noise and the motion's start, so the trial keeps half the allowance in hand.
DATA_MARGIN = 0.5
#: The data rows of an excitation run's verdict (:func:`rrarm.analysis.data_quality.excitation_checks`).
DATA_CHECKS = ("data_condition", "rates_within_limit", "no_saturation")


@dataclass(frozen=True)
class GainChoice:
    """What :func:`choose_tracking_gains` did to the written scenario's controller, and why.

    Attributes
    ----------
    changed : dict
        The controller keys it set (``{"wn": 11.25}``); empty where the base's gains already pass.
    passes : bool
        Whether the last trial's data passed with the margin (False: ``note`` says what to change).
    note : str
        One line for the user.
    trials : int
        One-period runs it took.
    """

    changed: dict
    passes: bool
    note: str
    trials: int


def design_option(options: dict, name: str):
    """``options[name]``, else :func:`rrarm.control.excitation.design_excitation`'s default for it.

    Examples
    --------
    >>> design_option({"starts": 3}, "starts"), design_option({}, "starts")
    (3, 8)
    """
    return options.get(name, inspect.signature(design_excitation).parameters[name].default)


def _design_key(options: dict) -> str:
    """The measured rate's key of a design: its random starts' cost grows with the harmonics and the samples."""
    return (
        f"excitation start/{design_option(options, 'harmonics')} harmonics/"
        f"{design_option(options, 'n_samples')} samples"
    )


def excitation_seconds(base_path, **design_options) -> float:
    """About how long :func:`excitation_scenario` and the first trial of :func:`choose_tracking_gains` take [s].

    The random starts at this machine's last rate for a design of as many harmonics and samples, else at the
    project machine's (:data:`rrarm.control.excitation.SECONDS_PER_START` for the default design, scaled with the
    harmonics squared and the samples: each L-BFGS-B iteration differences every coefficient over every sample);
    the trial run of one period at this machine's rate for runs like the base's (:mod:`rrarm.config.run_time`).
    Further trials, where the base's gains do not pass, are said when they start.

    Parameters
    ----------
    base_path : str or Path
        The base scenario (already read without error: :func:`load_scenario` is not guarded here).
    **design_options
        As :func:`excitation_scenario`'s.

    Returns
    -------
    float
    """
    harmonics, samples = design_option(design_options, "harmonics"), design_option(design_options, "n_samples")
    default_harmonics, default_samples = design_option({}, "harmonics"), design_option({}, "n_samples")
    per_start = SECONDS_PER_START * (harmonics / default_harmonics) ** 2 * samples / default_samples
    design = design_option(design_options, "starts") / rate_or(_design_key(design_options), 1.0 / per_start)
    return design + trial_seconds(base_path, design_option(design_options, "period"))


def trial_seconds(base_path, period: float) -> float:
    """About how long one trial of :func:`choose_tracking_gains` takes [s]: a run like the base's of ``period`` s."""
    base = load_two_link_scenario(base_path, "rrarm excitation")
    return run_seconds(base) * period / base.simulation.duration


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
    base = load_two_link_scenario(base_path, "rrarm excitation")
    if not (isinstance(periods, int) and periods >= 1):
        raise ScenarioError(f"periods must be a whole number >= 1, got {periods!r}")
    if torque_limit is None and base.controller.torque_limit is not None:
        torque_limit = tuple(0.8 * v for v in base.controller.torque_limit)
    if torque_limit is not None:
        design_options["torque_limit"] = torque_limit
    try:
        with timed(_design_key(design_options), design_option(design_options, "starts")):  # for the next quote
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


def _data_rows(document: dict, period: float):
    """The data rows of one period of ``document``'s run: {name: Check}."""
    from .experiment import run_scenario

    trial = copy.deepcopy(document)
    trial.setdefault("simulation", {})["duration"] = period
    trial.pop("animation", None)
    run = run_scenario(parse_scenario(trial, origin="the excitation's trial run"))
    return {c.name: c for c in run.verdict.checks if c.name in DATA_CHECKS}


def _passes(rows: dict) -> bool:
    """Every data row PASSes, cond(Y) with :data:`DATA_MARGIN` of its allowance in hand."""
    from ..analysis.data_quality import CONDITION_ALLOWANCE

    if any(c.passed is False for c in rows.values()):
        return False
    condition = rows.get("data_condition")
    if condition is None or condition.passed is None:
        return True
    design = condition.threshold / (1.0 + CONDITION_ALLOWANCE)
    return condition.measured <= design * (1.0 + DATA_MARGIN * CONDITION_ALLOWANCE)


def _gain_keys(kind, controller: dict):
    """How a kind's gains scale with the natural frequency: ``(key, power, current)`` per key, or None."""
    names = set(kind.key_names)
    if "wn" in names:
        return [("wn", 1, controller.get("wn", kind.key("wn").default))]
    if {"kp", "kd"} <= names and "kp" in controller and "kd" in controller:
        return [("kp", 2, controller["kp"]), ("kd", 1, controller["kd"])]
    return None


def _scaled(value, factor: float):
    return [v * factor for v in value] if isinstance(value, list) else value * factor


def choose_tracking_gains(document: dict, period: float, *, progress=None) -> tuple[dict, GainChoice]:
    """The scenario with its controller's gains raised until one period's data pass the data check with room.

    Parameters
    ----------
    document : dict
        The excitation scenario (:func:`excitation_scenario`).
    period : float
        The excitation's period [s]: each trial runs one.
    progress : callable, optional
        ``progress(trials_done, most_trials)``.

    Returns
    -------
    document : dict
        With the gains that pass (or, where none does, the base's).
    choice : GainChoice
    """
    from ..kinds.controllers import CONTROLLERS

    controller = document.setdefault("controller", {})
    kind = CONTROLLERS[controller.get("type", CONTROLLERS.default)]
    rows, trials = _data_rows(document, period), 1
    if progress is not None:
        progress(1, MAX_GAIN_STEPS + 1)
    if _passes(rows):
        return document, GainChoice({}, True, "the base's gains track the design closely enough", trials)
    saturated = rows.get("no_saturation")
    keys = _gain_keys(kind, controller)
    if (saturated is not None and saturated.passed is False) or keys is None:
        why = (
            "the torque saturates"
            if saturated is not None and saturated.passed is False
            else f"the {controller.get('type')} law's gains are not scaled here"
        )
        return document, GainChoice({}, False, _advice(rows, why), trials)
    for step in range(1, MAX_GAIN_STEPS + 1):
        factor = GAIN_STEP**step
        changed = {key: _scaled(current, factor**power) for key, power, current in keys}
        candidate = copy.deepcopy(document)
        candidate["controller"].update(changed)
        rows, trials = _data_rows(candidate, period), trials + 1
        if progress is not None:
            progress(trials, MAX_GAIN_STEPS + 1)
        if _passes(rows):
            raised = ", ".join(
                f"{key} from {_text(current)} to {_text(changed[key])}{_unit(kind, key)}" for key, _, current in keys
            )
            condition = rows.get("data_condition")
            measured = (
                ""
                if condition is None
                else f" (one period's cond(Y) {condition.measured:.3g} against at most {condition.threshold:.3g})"
            )
            note = f"raised the controller's {raised} so that it tracks the design closely enough for the data check"
            return candidate, GainChoice(changed, True, note + measured, trials)
        if rows.get("no_saturation") is not None and rows["no_saturation"].passed is False:
            break  # stiffer gains only saturate more
    return document, GainChoice({}, False, _advice(rows, "no gain up to 1.5^5 times the base's passes"), trials)


def _unit(kind, key: str) -> str:
    unit = kind.key(key).unit
    return f" {unit}" if unit else ""


def _text(value) -> str:
    return ", ".join(f"{v:.4g}" for v in value) if isinstance(value, list) else f"{value:.4g}"


def _advice(rows: dict, why: str) -> str:
    """One line: the data check that fails and what to change."""
    failing = [c.summary for c in rows.values() if c.passed is False] or ["the data check has no room to spare"]
    return (
        f"the written scenario's data would not pass ({'; '.join(failing)}): {why}; lower the design's torque "
        "(--torque-limit), lengthen --period, or give the controller stiffer gains in the written file"
    )
