"""Figures of an identification: measured against predicted torques, the residuals, the estimates.

Each function takes an :class:`rrarm.analysis.identification.IdentifiedModel`
(and, for the estimates, the true parameters when they are known) and
returns the Figure; saving is the caller's job.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..analysis.identification import IdentifiedModel
from ..model.regressor import BASE_PARAMETERS, BASE_UNITS

__all__ = ["plot_torque_fit", "plot_residuals", "plot_estimates", "plot_identification_spread"]

_COLORS = ("tab:blue", "tab:orange")


def plot_torque_fit(model: IdentifiedModel) -> Figure:
    """Per joint: the measured torque (filtered) and Y(q, q', q'') pi-hat, against time."""
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    m = model.motion
    for i, ax in enumerate(axes):
        ax.plot(m.t, m.tau[:, i], color=_COLORS[i], linewidth=2.2, alpha=0.45, label=f"tau{i + 1} measured")
        ax.plot(
            m.t,
            model.tau_predicted[:, i],
            color="black",
            linewidth=0.9,
            linestyle=(0, (4, 2)),
            label=f"Y pi-hat (RMS residual {model.residual_rms_n_m[i]:.2g} N m)",
        )
        ax.set_ylabel(f"tau{i + 1} [N m]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    axes[-1].set_xlim(m.t[0], m.t[-1])
    axes[0].set_title(f"Measured and predicted torques ({m.t.size} samples, cond(Y) = {model.condition_number:.3g})")
    return fig


def plot_residuals(model: IdentifiedModel) -> Figure:
    """Per joint: the residual tau - Y pi-hat against time, and its histogram."""
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    axes = fig.subplots(2, 2, width_ratios=(3, 1), sharey="row")
    m = model.motion
    residual = m.tau - model.tau_predicted
    for i in range(2):
        ax, hist = axes[i]
        ax.plot(m.t, residual[:, i], color=_COLORS[i], linewidth=0.9)
        ax.axhline(0.0, color="0.4", linewidth=0.8)
        ax.set_ylabel(f"tau{i + 1} - Y pi-hat [N m]")
        ax.set_xlim(m.t[0], m.t[-1])
        ax.grid(True, alpha=0.3)
        hist.hist(residual[:, i], bins=30, orientation="horizontal", color=_COLORS[i], alpha=0.7)
        hist.set_xlabel("samples")
        hist.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title(f"Residuals (RMS {model.residual_rms_n_m[0]:.2g} and {model.residual_rms_n_m[1]:.2g} N m)")
    return fig


def plot_estimates(models, truth=None, *, labels=None) -> Figure:
    """Each base parameter's estimate with ±2 standard errors, relative to the truth (or to the first model).

    Parameters
    ----------
    models : sequence of IdentifiedModel
        One or more identifications (e.g. of several noise seeds).
    truth : array_like, shape (9,), optional
        The true base parameters; without it, errors are relative to the first model's estimate.
    labels : sequence of str, optional
        A legend label per model (shown for up to eight).

    Returns
    -------
    Figure
        One row per parameter: (estimate - reference) / max(|reference|, 1e-3 x its unit), in percent.
    """
    models = list(models)
    reference = np.asarray(models[0].estimate if truth is None else truth, dtype=float)
    scale = np.maximum(np.abs(reference), 1e-3)
    fig = Figure(figsize=(7.0, 4.6), layout="constrained")
    ax = fig.add_subplot()
    y = np.arange(len(BASE_PARAMETERS))[::-1]
    spread = 0.6 / max(len(models), 1)
    for j, model in enumerate(models):
        offset = (j - (len(models) - 1) / 2.0) * spread
        error = 100.0 * (model.estimate - reference) / scale
        bar = 200.0 * model.standard_error / scale
        label = labels[j] if labels is not None and len(models) <= 8 else None
        ax.errorbar(
            error,
            y + offset,
            xerr=bar,
            fmt="o",
            markersize=3.5,
            capsize=2.5,
            linewidth=1.0,
            color=f"C{j % 10}" if len(models) <= 10 else "tab:blue",
            alpha=1.0 if len(models) <= 10 else 0.4,
            label=label,
        )
    ax.axvline(
        0.0, color="tab:red", linewidth=1.2, linestyle=(0, (4, 3)), label="true value" if truth is not None else None
    )
    ax.set_yticks(y, [f"{n} [{u}]" for n, u in zip(BASE_PARAMETERS, BASE_UNITS)])
    ax.set_xlabel("estimate - true value [% of the true value]" if truth is not None else "estimate - first [%]")
    ax.grid(True, axis="x", alpha=0.3)
    ax.set_title("Identified base parameters, bars ±2 standard errors")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="lower right", fontsize=8)
    return fig


def plot_identification_spread(result) -> Figure:
    """An identification Monte Carlo: each parameter's z-scores over the runs, and its relative errors.

    Parameters
    ----------
    result : SweepResult
        A sweep with ``[identify]`` (:mod:`rrarm.studies.identification_sweep`): ``<p>_estimate``, ``<p>_z``.

    Returns
    -------
    Figure
        Left: (estimate - true) / standard error per parameter, one dot per run, with its box and the +-2 band a
        right standard error puts 95 % of the runs in. Right: (estimate - true) / true [%], where the truth is
        not 0.
    """
    metrics = result.metrics
    ok = np.asarray(metrics["identified"], dtype=bool)
    # The truth as the sweep's summary states it (None where the plant varies over the runs: no relative errors).
    spread = result.summary()["identification"]["parameters"]
    truth = [spread[p]["true"] for p in BASE_PARAMETERS]
    names = [p for p in BASE_PARAMETERS if np.isfinite(np.asarray(metrics[f"{p}_z"], dtype=float)[ok]).any()]
    fig = Figure(figsize=(10.5, 4.8), layout="constrained")
    ax_z, ax_rel = fig.subplots(1, 2)
    rng = np.random.default_rng(0)  # a fixed jitter: the figure is the same on every run
    for i, p in enumerate(names):
        z = np.asarray(metrics[f"{p}_z"], dtype=float)[ok]
        z = z[np.isfinite(z)]
        ax_z.boxplot(z, positions=[i], widths=0.5, showfliers=False, medianprops={"color": "black"})
        ax_z.plot(i + rng.uniform(-0.18, 0.18, z.size), z, ".", color="tab:blue", alpha=0.5, markersize=4)
        j = BASE_PARAMETERS.index(p)
        if truth[j] is not None and truth[j] != 0.0:
            est = np.asarray(metrics[f"{p}_estimate"], dtype=float)[ok]
            rel = 100.0 * (est[np.isfinite(est)] - truth[j]) / truth[j]
            ax_rel.boxplot(rel, positions=[i], widths=0.5, showfliers=False, medianprops={"color": "black"})
            ax_rel.plot(i + rng.uniform(-0.18, 0.18, rel.size), rel, ".", color="tab:orange", alpha=0.5, markersize=4)
    ax_z.axhspan(-2.0, 2.0, color="tab:green", alpha=0.12, label="|z| < 2 (95 % if the standard errors are right)")
    ax_z.axhline(0.0, color="0.4", linewidth=0.8)
    ax_z.set_ylabel("(estimate - true) / standard error")
    ax_z.set_title(f"z-scores over {int(ok.sum())} identified runs")
    ax_z.legend(loc="upper right", fontsize=8)
    ax_rel.axhline(0.0, color="0.4", linewidth=0.8)
    ax_rel.set_ylabel("(estimate - true) / true [%]")
    ax_rel.set_title("relative error of each estimate")
    for ax in (ax_z, ax_rel):
        ax.set_xticks(range(len(names)), names, rotation=35, ha="right", rotation_mode="anchor")
        ax.set_xlim(-0.6, len(names) - 0.4)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(f"{result.sweep.name}: {result.n_runs} runs of {result.sweep.base.name}")
    return fig
