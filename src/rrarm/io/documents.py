"""The documents a run is written as: its scenario, its metrics, its caption, the comparison table's rows."""

from __future__ import annotations

import math
import platform

import numpy as np

from ..analysis.metrics import METRIC_COLUMNS
from ..config.scenario import source_file
from ..kinds.controllers import CONTROLLERS
from ..kinds.references import reference_kind
from ..model.arm import ARM_PARAMETERS
from ..studies.experiment import ScenarioRun


from .provenance import package_version


__all__ = [
    "package_version",
    "scenario_text",
    "run_provenance",
    "scenario_summary",
    "case_label",
    "scenario_label",
    "sweep_label",
    "sweep_provenance",
    "comparison_provenance",
    "metrics_document",
    "comparison_rows",
    "comparison_markdown",
    "COMPARISON_COLUMNS",
    "CONTACT_COLUMNS",
    "comparison_columns",
    "CONTROLLER_TITLES",
]


def _deg(values):
    return [round(math.degrees(v), 12) for v in values]


def _arm_dict(arm) -> dict:
    return {k: getattr(arm, k) for k in ARM_PARAMETERS}


def _reference_dict(reference) -> dict:
    """A reference as its scenario table writes it: its kind's ``type`` and keys (degrees where the file's are)."""
    kind = reference_kind(reference)
    out = {"type": kind.name}
    seen = set()
    for key in kind.keys:  # in declaration order, the first key declared per field (phase_deg, not phase_rad)
        field = key.target
        if field in seen or not hasattr(reference, field):
            continue
        seen.add(field)
        value = getattr(reference, field)
        if key.choices and isinstance(value, bool):  # a two-way choice stored as a flag ("direction")
            value = key.choices[1] if value else key.choices[0]
        elif key.scale != 1.0:
            value = round(value / key.scale, 12)
        elif isinstance(value, float) and not math.isfinite(value):
            value = None  # JSON has no infinity: an undeclared bound
        out[key.name] = [list(v) if isinstance(v, tuple) else v for v in value] if isinstance(value, tuple) else value
    return out


def _per_axis(gain) -> list[float] | None:
    """A diagonal gain per axis (an isotropic law's one number is both axes'), or None."""
    return None if gain is None else [float(v) for v in np.broadcast_to(gain, (2,))]


#: What reports call each controller kind, from the kinds' rows.
CONTROLLER_TITLES = {kind.name: kind.title for kind in CONTROLLERS}


def scenario_summary(run: ScenarioRun) -> dict:
    """The scenario as plain JSON data: arm, plane, initial state, reference, controller, loop, settings."""
    s = run.scenario
    ctrl = run.controller
    c = s.controller
    kp, kd = c.kind.report.gains(ctrl) if c.kind.report.gains is not None else (None, None)
    controller = {
        "type": c.type,
        "title": c.kind.title,
        # A diagonal gain per axis (an isotropic law's one number is both axes').
        "kp": _per_axis(kp),
        "kd": _per_axis(kd),
        "singularity_policy": c.singularity_policy,
        "damping_m": c.policy.damping if not c.policy.stops else None,
        "damping_band_m": c.policy.band if c.singularity_policy == "damped" else None,
        "rate_hz": c.rate,
        "torque_limit_n_m": None if c.torque_limit is None else list(c.torque_limit),
        "model": _arm_dict(s.arm_hat),
        "model_is_plant": s.arm_hat == s.plant,
    }
    if c.kind.report.describe is not None:
        controller.update(c.kind.report.describe(ctrl))
    if run.result.controller_state is not None:  # a law with state: its first and last values (an adaptive law's
        # estimates, a force loop's integral, an admittance's compliant frame)
        key = "estimates" if ctrl.estimates_parameters else "state"
        controller[key] = {
            name: {"initial": float(first), "final": float(last)}
            for name, first, last in zip(
                run.result.controller_state_names, run.result.controller_state[0], run.result.controller_state[-1]
            )
        }
    noise = None
    if s.noise is not None:
        noise = {"q_std_rad": list(s.noise.q_std), "qd_std_rad_s": list(s.noise.qd_std), "seed": s.noise.seed}
    return {
        "name": s.name,
        "description": s.description,
        "source": s.source,
        "plane": s.plane,
        "arm": _arm_dict(s.arm),
        "arm_lumped": {"alpha": s.arm.alpha, "beta": s.arm.beta, "delta": s.arm.delta},
        "payload": {"mass_kg": s.payload_mass, "known_to_controller": s.payload_known},
        "initial": {"q_rad": list(s.q0), "q_deg": _deg(s.q0), "qd_rad_s": list(s.qd0)},
        "reference": _reference_dict(s.reference),
        "controller": controller,
        "noise": noise,
        "simulation": {
            "duration_s": s.simulation.duration,
            **s.simulation.options(),
            "singularity_threshold": s.singularity_threshold,
        },
        "environment": None if s.environment is None else {"walls": [_wall_dict(w) for w in s.environment.walls]},
    }


def _wall_dict(wall) -> dict:
    return {
        "type": wall.law,
        "point_m": list(wall.point),
        "normal": list(wall.normal),
        "stiffness_n_m": wall.stiffness,
        "damping": wall.damping,
        "friction": wall.friction,
        "friction_velocity_m_s": wall.friction_velocity,
    }


def contact_summary(run: ScenarioRun) -> dict | None:
    """A run's contact for ``metrics.json``: every onset and loss with its time, the forces, and per wall what the
    law's gains make of it (None: no walls)."""
    log = run.result.contact
    if log is None:
        return None
    design = run.scenario.controller.kind.theory.contact_design
    return {
        "design_per_wall": None if design is None else [design(run.controller, w) for w in log.environment.walls],
        "events": [e.to_dict() for e in log.events],
        "in_contact_at_start": [bool(c) for c in log.contact[0]],
        "in_contact_at_end": [bool(c) for c in log.contact[-1]],
        "peak_normal_force_n": [float(v) for v in log.normal_force.max(axis=0)],
        "final_exerted_force_n": [float(v) for v in log.exerted_force[-1]],
        "peak_penetration_m": [float(v) for v in log.penetration.max(axis=0)],
    }


def scenario_text(scenario) -> str | None:
    """The scenario as a TOML file that reads back as the same scenario, or None where there is none.

    The document it was parsed from (a variant merged over its base), written again; None for a scenario built
    in Python, or one changed after it was read (``dataclasses.replace``), whose document no longer says what
    runs.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    str or None
    """
    import dataclasses
    import tomllib

    from ..config.scenario import ScenarioError, parse_scenario
    from .toml_text import toml_text

    if scenario.document is None:
        return None
    header = f"The scenario as it ran{f', read from {scenario.source}' if scenario.source else ''}."
    try:
        text = toml_text(scenario.document, header=header)
        again = parse_scenario(tomllib.loads(text), origin=scenario.source or "scenario")
    except (ValueError, TypeError, ScenarioError):
        return None
    return text if dataclasses.replace(again, source=scenario.source) == scenario else None


def run_provenance(run: ScenarioRun, *, command: str | None = None, scenario_toml=None) -> dict:
    """A run folder's ``provenance.json``: the scenario's file and the document that ran, the seeds, the times.

    Parameters
    ----------
    run : ScenarioRun
    command : str, optional
        The command line (default: the one this process records, :func:`rrarm.io.provenance.begin_command`).
    scenario_toml : str, optional
        The scenario as the folder keeps it (:func:`scenario_text`).

    Returns
    -------
    dict
    """

    from .provenance import input_file, input_text, provenance_document

    s = run.scenario
    path = source_file(s.source)
    inputs = [] if path is None else [input_file("scenario file", path)]
    if scenario_toml is not None:
        inputs.append(input_text("scenario as run", scenario_toml, path="scenario.toml"))
    seeds = {} if s.noise is None else {"noise": s.noise.seed}
    return provenance_document(
        "run", inputs=inputs, seeds=seeds, started=run.started, finished=run.finished, command=command or None
    )


def comparison_provenance(runs) -> dict:
    """A comparison folder's ``provenance.json``: every scenario file once, each run's noise seed, the times.

    Parameters
    ----------
    runs : sequence of ScenarioRun

    Returns
    -------
    dict
    """

    from .provenance import input_file, provenance_document

    files = dict.fromkeys(p for p in (source_file(r.scenario.source) for r in runs) if p is not None)
    seeds = {r.scenario.name: {"noise": r.scenario.noise.seed} for r in runs if r.scenario.noise is not None}
    starts = [r.started for r in runs if r.started is not None]
    return provenance_document(
        "compare",
        inputs=[input_file("scenario file", path) for path in files],
        seeds=seeds,
        started=min(starts) if starts else None,
    )


def sweep_provenance(result) -> dict:
    """A sweep folder's ``provenance.json``: the sweep file and its base, the seeds, the times.

    Parameters
    ----------
    result : SweepResult

    Returns
    -------
    dict
    """

    from .provenance import input_file, provenance_document

    sweep = result.sweep
    inputs = []
    for role, source in (("sweep file", sweep.source), ("base scenario file", sweep.base.source)):
        path = source_file(source)
        if path is not None:
            inputs.append(input_file(role, path))
    seeds = {}
    if sweep.kind == "monte_carlo":
        seeds["draws"] = sweep.seed
    if sweep.base.noise is not None:
        seeds["noise"] = (
            f"{sweep.base.noise.seed} + the draw's index" if sweep.noise_seed_per_draw else sweep.base.noise.seed
        )
    return provenance_document("sweep", inputs=inputs, seeds=seeds, started=result.started, finished=result.finished)


def case_label(run: ScenarioRun) -> str:
    """A one-line caption naming the case, e.g. "vertical: vertical plane, g = 9.81 m/s^2; ..., wn = 5 rad/s, zeta = 1"."""
    return scenario_label(run.scenario, run.controller)


def sweep_label(result) -> str:
    """A sweep's figure caption: its name, runs and kind, then its base's caption (as a single run's figures).

    Parameters
    ----------
    result : SweepResult

    Returns
    -------
    str
    """
    from ..studies.experiment import build_controller

    sweep = result.sweep
    varied = ", ".join(result.parameters) or "nothing"
    return (
        f"sweep {sweep.name}: {result.n_runs:,} runs ({sweep.kind.replace('_', ' ')}) varying {varied}; base "
        + scenario_label(sweep.base, build_controller(sweep.base))
    )


def scenario_label(s, controller) -> str:
    """:func:`case_label` of a scenario and the controller built for it."""
    gravity = f", g = {s.arm.g:g} m/s^2" if s.arm.g > 0 else ", no gravity"
    kind = s.controller.kind
    gains = kind.report.caption(controller) if kind.report.caption is not None else ""
    loop = []
    if s.controller.rate is not None:
        loop.append(f"{s.controller.rate:g} Hz")
    if s.controller.torque_limit is not None:
        loop.append(f"|tau| <= {s.controller.torque_limit[0]:g}, {s.controller.torque_limit[1]:g} N m")
    if s.arm_hat != s.plant:
        loop.append("model mismatch")
    if s.noise is not None:
        loop.append("noisy sensors")
    if s.environment is not None:
        n = len(s.environment.walls)
        loop.append(f"{n} wall{'s' if n > 1 else ''}")
    extra = f" [{', '.join(loop)}]" if loop else ""
    return f"{s.name}: {s.plane} plane{gravity}; {kind.title}{', ' + gains if gains else ''}{extra}"


def metrics_document(run: ScenarioRun) -> dict:
    """The run's ``metrics.json``: verdict, checks, metrics, scenario, how it was simulated, software versions."""
    import matplotlib
    import numpy
    import scipy

    return {
        **run.verdict.to_dict(),
        "scenario": scenario_summary(run),
        "simulation": {
            "success": run.result.success,
            "status": run.result.status,
            "message": run.result.message,
            "samples": int(run.result.t.size),
            "function_evaluations": run.result.settings.function_evaluations,
        },
        "contact": contact_summary(run),
        "software": {
            "rrarm": package_version(),
            "python": platform.python_version(),
            "numpy": numpy.__version__,
            "scipy": scipy.__version__,
            "matplotlib": matplotlib.__version__,
        },
    }


#: The metrics the comparison table shows, by their one definition (:data:`rrarm.analysis.metrics.METRIC_COLUMNS`).
_COMPARED_METRICS = (
    "settling_time_s",
    "steady_state_rms_error_m",
    "final_error_m",
    "max_error_m",
    "peak_torque1_n_m",
    "peak_torque2_n_m",
    "steady_peak_torque1_n_m",
    "steady_peak_torque2_n_m",
    "saturation1",
    "saturation2",
    "min_abs_det_j_m2",
    "damping_active_fraction",
)

#: Columns of the comparison table, with their headers.
COMPARISON_COLUMNS = (
    ("name", "scenario"),
    ("controller", "controller"),
    ("verdict", "verdict"),
    ("failed_checks", "failed checks"),
    *((name, METRIC_COLUMNS[name].header) for name in _COMPARED_METRICS),
    ("status", "status"),
)


#: A comparison of runs with walls adds the contact's force (interaction laws are judged by it, not by tracking).
CONTACT_COLUMNS = (
    ("peak_normal_force_n", "peak normal force [N]"),
    ("final_normal_force_n", "final normal force [N]"),
)


def comparison_columns(runs) -> tuple:
    """The comparison's columns for ``runs``: :data:`COMPARISON_COLUMNS`, and :data:`CONTACT_COLUMNS` before
    ``status`` when any run has walls."""
    if not any(run.result.contact is not None for run in runs):
        return COMPARISON_COLUMNS
    return (*COMPARISON_COLUMNS[:-1], *CONTACT_COLUMNS, COMPARISON_COLUMNS[-1])


def comparison_rows(runs) -> list[dict]:
    """One row of :func:`comparison_columns` per run: numbers in SI units, fractions as fractions, None where a
    metric does not apply (no torque limit, no damped policy, no walls), as a sweep's ``runs.csv`` has them."""
    contact = comparison_columns(runs) is not COMPARISON_COLUMNS
    rows = []
    for run in runs:
        row = {
            "name": run.scenario.name,
            "controller": run.scenario.controller.type,
            "verdict": run.verdict.label,
            "failed_checks": " ".join(run.verdict.failed_checks),
        }
        row.update({name: METRIC_COLUMNS[name].of(run.verdict.loop) for name in _COMPARED_METRICS})
        if contact:
            log = run.result.contact
            row["peak_normal_force_n"] = None if log is None else float(np.max(np.sum(log.normal_force, axis=1)))
            row["final_normal_force_n"] = None if log is None else float(np.sum(log.normal_force[-1]))
        row["status"] = run.result.status
        rows.append(row)
    return rows


def _cell(value) -> str:
    if isinstance(value, float):
        if not math.isfinite(value):
            return "never" if value > 0 else "-"
        return f"{value:.3g}" if abs(value) >= 1e-3 or value == 0.0 else f"{value:.2e}"
    return str(value)


def comparison_markdown(runs) -> str:
    """The comparison table as GitHub-flavoured Markdown."""
    rows, columns = comparison_rows(runs), comparison_columns(runs)
    # Pipes inside a cell (|e|) are escaped so they do not split the column.
    lines = [
        "| " + " | ".join(h.replace("|", "\\|") for _, h in columns) + " |",
        "|" + "|".join("---" for _ in columns) + "|",
    ]
    for row in rows:
        cells = []
        for key, _ in columns:
            value = row[key]
            if value is None and key in dict(CONTACT_COLUMNS):
                cells.append("-")  # a run without walls in a comparison of runs with them
                continue
            column = METRIC_COLUMNS.get(key)
            if column is not None and column.percent:  # for people, a fraction in %; "-" where it does not apply
                value = "-" if value is None else 100.0 * value
            cells.append(_cell(value))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
