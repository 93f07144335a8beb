"""Writing an identification: estimates with uncertainties, a scenario table, figures; all or nothing.

Files: ``identification.json`` (every estimate with unit and standard error,
the checks, the true values and z-scores when the samples were simulated),
``controller_model.toml`` (a ``[controller.model]`` table to paste into a
scenario; absent when no physical arm has the estimates), and the figures
``torque_fit.png``, ``residuals.png`` and ``estimates.png``.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..analysis.identification import IdentifiedModel
from ..config.identification_input import IdentificationSamples
from ..model.arm import ARM_PARAMETERS, RRArm
from ..model.regressor import BASE_PARAMETERS, BASE_UNITS, base_parameters
from .atomic import atomic_directory
from .provenance import PROVENANCE_FILE, write_provenance

__all__ = [
    "identification_spread_table",
    "write_identification",
    "identification_summary",
    "controller_model_toml",
    "realized_arm",
    "identification_provenance",
    "excitation_provenance",
]


def realized_arm(model: IdentifiedModel, samples: IdentificationSamples) -> tuple[RRArm | None, str | None]:
    """The physical arm with the estimates (the known geometry and gravity), or None and why not."""
    try:
        return model.arm(samples.known_arm), None
    except ValueError as exc:
        return None, str(exc)


def controller_model_toml(arm: RRArm, model: IdentifiedModel, command: str) -> str:
    """A ``[controller.model]`` table of every parameter of ``arm``, with the estimates in comments."""
    lines = [f"# Identified by `{command}`.", "# Base parameters (estimate +- one standard error):"]
    for name, unit, value, se in zip(BASE_PARAMETERS, BASE_UNITS, model.estimate, model.standard_error):
        lines.append(f"#   {name:<7} = {value:.6g} +- {se:.2g} {unit}")
    lines += [
        "# The arm below has these base parameters (beta and gamma2, both m2 r2, reconciled) and the",
        "# known geometry and gravity. Paste it into a scenario to use the identified model.",
        "",
        "[controller.model]",
    ]
    lines += [f"{key} = {getattr(arm, key)!r}" for key in ARM_PARAMETERS if key != "g"]
    return "\n".join(lines) + "\n"


def _document(model: IdentifiedModel, samples: IdentificationSamples, arm, why_not) -> dict:
    out = {
        "source": samples.source,
        "zero_order_hold": samples.zero_order_hold,
        **model.as_dict(),
        "known": {k: getattr(samples.known_arm, k) for k in ("l1", "l2", "g")},
        "controller_model": None if arm is None else {k: getattr(arm, k) for k in ARM_PARAMETERS},
        "controller_model_problem": why_not,
    }
    if samples.true_arm is not None:
        truth = base_parameters(samples.true_arm)
        out["true_values"] = {
            name: {"value": float(v), "error": float(e - v), "z": float((e - v) / s) if s > 0 else None}
            for name, v, e, s in zip(BASE_PARAMETERS, truth, model.estimate, model.standard_error)
        }
    return out


def identification_spread_table(spread: dict) -> str:
    """An identification Monte Carlo's spread per parameter (:func:`rrarm.studies.identification_sweep.identification_spread`),
    as a text table: the estimates' mean and spread against the standard errors the fits report."""
    lines = [
        f"{'parameter':<10}{'true':>10}{'mean':>11}{'spread':>10}{'mean se':>10}{'spread/se':>10}"
        f"{'z mean':>8}{'z std':>7}{'|z|<2':>7}"
    ]
    for name, p in spread["parameters"].items():
        if not p["estimated"]:
            lines.append(f"{name:<10}{'':>10}  not estimated (the friction model leaves it out)")
            continue
        true = "varies" if p["true"] is None else f"{p['true']:.5g}"
        ratio = "" if p["spread_over_standard_error"] is None else f"{p['spread_over_standard_error']:.2f}"
        z_std = "" if p["z_std"] is None else f"{p['z_std']:.2f}"
        lines.append(
            f"{name:<10}{true:>10}{p['mean']:>11.5g}{p['spread']:>10.2g}{p['mean_standard_error']:>10.2g}"
            f"{ratio:>10}{p['z_mean']:>8.2f}{z_std:>7}{p['within_2_se']:>7.0%}"
        )
    return "\n".join(lines)


def identification_summary(model: IdentifiedModel, samples: IdentificationSamples) -> str:
    """The estimates as a text table (with the truth when simulated) and the checks, for the terminal."""
    truth = None if samples.true_arm is None else base_parameters(samples.true_arm)
    head = f"{'parameter':<10}{'estimate':>12}{'std error':>11}  unit"
    head += f"{'':<6}{'true':>11}{'error/se':>9}" if truth is not None else ""
    motion = model.motion
    friction = f"friction: {model.friction}" + (
        " (chosen from the data: smallest BIC)" if model.friction_chosen else ""
    )
    if model.at_bound:
        friction += f"; held at 0 by the bound: {', '.join(model.at_bound)}"
    lines = [
        f"identified from {samples.source}: {motion.t.size} samples fitted, decimated 1 in {motion.decimation} "
        f"from {motion.source_samples:,} (filtered at the cut-off, the ends trimmed); "
        f"cond(Y) = {model.condition_number:.3g}",
        friction,
        head,
    ]
    for j, (name, unit) in enumerate(zip(BASE_PARAMETERS, BASE_UNITS)):
        row = f"{name:<10}{model.estimate[j]:>12.5g}{model.standard_error[j]:>11.2g}  {unit:<10}"
        if truth is not None:
            se = model.standard_error[j]  # 0 for a term the friction model leaves out (fixed at 0, not estimated)
            z = f"{(model.estimate[j] - truth[j]) / se:>9.2f}" if se > 0 else f"{'fixed':>9}"
            row += f"{truth[j]:>11.5g}{z}"
        lines.append(row)
    lines.append(
        f"residual RMS {model.residual_rms_n_m[0]:.3g}, {model.residual_rms_n_m[1]:.3g} N m; "
        f"B(q) least eigenvalue {model.mass_matrix_margin_kg_m2:.3g} kg m^2"
    )
    if model.gravity_mismatch_sigma is not None:
        lines.append(f"gamma2 - g beta / l1 = {model.gravity_mismatch_sigma:+.2f} standard errors (a real arm: 0)")
    lines += [f"inconsistent: {p}" for p in model.problems()] or ["physically consistent: yes"]
    return "\n".join(lines)


def identification_provenance(samples_path, scenario_path=None) -> dict:
    """An identification folder's ``provenance.json``: the files the samples and the known arm came from.

    Parameters
    ----------
    samples_path : str or Path
        A run's folder (its ``metrics.json`` and the log identified from) or a CSV.
    scenario_path : str or Path, optional
        The scenario naming the known arm (``--scenario``).

    Returns
    -------
    dict
    """
    from .provenance import input_file, provenance_document

    samples_path = Path(samples_path)
    inputs = []
    if samples_path.is_dir():
        for name in ("metrics.json", "control_log.csv", "timeseries.csv", "provenance.json"):
            if (samples_path / name).is_file():
                inputs.append(input_file(f"run folder: {name}", samples_path / name))
                if name == "control_log.csv":  # identified from the controller's grid, not the time series
                    break
    else:
        inputs.append(input_file("samples", samples_path))
    if scenario_path is not None:
        inputs.append(input_file("scenario file (the known arm)", scenario_path))
    return provenance_document("identify", inputs=inputs)


def write_identification(
    model: IdentifiedModel, samples: IdentificationSamples, out_dir, *, command: str, provenance: dict | None = None
) -> list[Path]:
    """Write every file of an identification into ``out_dir``, replacing it only when all are written.

    Parameters
    ----------
    model : IdentifiedModel
    samples : IdentificationSamples
    out_dir : str or Path
    command : str
        The command line, quoted in the files.
    provenance : dict, optional
        The folder's ``provenance.json`` (:func:`identification_provenance`); None writes none.

    Returns
    -------
    list of Path
        The files written, under their final folder.
    """
    from ..viz.identification_figures import plot_estimates, plot_residuals, plot_torque_fit

    out_dir = Path(out_dir)
    arm, why_not = realized_arm(model, samples)
    names = ["identification.json"]
    with atomic_directory(out_dir) as tmp:
        document = {"command": command, **_document(model, samples, arm, why_not)}
        (tmp / "identification.json").write_text(json.dumps(document, indent=2, allow_nan=False) + "\n")
        if provenance is not None:
            write_provenance(tmp, provenance)
            names.append(PROVENANCE_FILE)
        if arm is not None:
            (tmp / "controller_model.toml").write_text(controller_model_toml(arm, model, command))
            names.append("controller_model.toml")
        truth = None if samples.true_arm is None else base_parameters(samples.true_arm)
        figures = {
            "torque_fit": plot_torque_fit(model),
            "residuals": plot_residuals(model),
            "estimates": plot_estimates([model], truth, labels=["estimate"]),
        }
        for stem, fig in figures.items():
            fig.savefig(tmp / f"{stem}.png", dpi=100)
            names.append(f"{stem}.png")
    return [out_dir / n for n in names]


def excitation_provenance(base_path, out, text: str, *, seed=None) -> dict:
    """The provenance written beside an excitation's scenario (``NAME.provenance.json``).

    Parameters
    ----------
    base_path : str or Path
        The base scenario the design is for.
    out : str or Path
        Where the scenario is written.
    text : str
        The scenario written.
    seed : int, optional
        The design's seed (default: :func:`rrarm.control.excitation.design_excitation`'s).

    Returns
    -------
    dict
    """
    import inspect

    from ..control.excitation import design_excitation
    from .provenance import input_file, input_text, provenance_document

    if seed is None:
        seed = inspect.signature(design_excitation).parameters["seed"].default
    return provenance_document(
        "excitation",
        inputs=[input_file("base scenario file", base_path), input_text("scenario written", text, path=str(out))],
        seeds={"design": seed},
    )
