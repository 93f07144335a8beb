"""A sweep of direct force control over its integral gain and the wall's stiffness, against Routh-Hurwitz."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure

from ..control.interaction import force_loop_routh

__all__ = ["plot_force_stability_map", "draws_force_stability"]

_GROWTH = "force_error_growth_rate_1_s"
_PREDICTED = "design_dominant_rate_1_s"


def draws_force_stability(result) -> bool:
    """Whether a sweep is one :func:`plot_force_stability_map` draws: a grid over k_I and the wall's stiffness
    of a force law, with the measured growth rates."""
    grid = result.sweep.grid
    return {"ki", "wall_stiffness"} <= set(grid) and len(grid) == 2 and _GROWTH in result.metrics


def plot_force_stability_map(result, *, axes=None):
    """Where the force loop is stable: the runs over (k, k_I) against the Routh-Hurwitz boundary, and each run's
    measured growth rate of the force error against the rate its dominant root predicts.

    Parameters
    ----------
    result : SweepResult
        A grid over ``wall_stiffness`` and ``ki`` of a force-control base (:func:`draws_force_stability`).
    axes : sequence of two Axes, optional

    Returns
    -------
    Figure
    """
    if axes is None:
        fig = Figure(figsize=(12.0, 5.8), layout="constrained")
        axes = fig.subplots(1, 2, width_ratios=(1.25, 1.0))
    fig = axes[0].figure
    law = result.sweep.base.controller.law
    stiffness = np.asarray(result.parameters["wall_stiffness"], dtype=float)
    ki = np.asarray(result.parameters["ki"], dtype=float)
    growth = np.asarray(result.metrics[_GROWTH], dtype=float)
    predicted = np.asarray(result.metrics[_PREDICTED], dtype=float)
    verdicts = np.asarray(result.metrics["verdict"]).astype(str)

    ax = axes[0]
    finite = growth[np.isfinite(growth)]  # the colour scale: symmetric about 0 (grows red, decays blue)
    span = max(float(np.max(np.abs(finite))), 1e-3) if finite.size else 1.0
    norm = TwoSlopeNorm(vcenter=0.0, vmin=-span, vmax=span)
    measured = np.isfinite(growth)
    bouncing = ~measured & (np.asarray(result.metrics["late_contact_losses"], dtype=float) > 0)
    unmeasured = ~measured & ~bouncing
    points = ax.scatter(
        stiffness[measured],
        ki[measured],
        c=growth[measured],
        cmap="RdBu_r",
        norm=norm,
        s=150,
        edgecolors="black",
        linewidths=0.6,
        zorder=3,
        label="on the wall: the error's measured rate",
    )
    if np.any(bouncing):
        ax.scatter(
            stiffness[bouncing],
            ki[bouncing],
            marker="X",
            s=170,
            color="tab:red",
            edgecolors="black",
            linewidths=0.6,
            zorder=3,
            label="still bouncing off the wall in the run's second half",
        )
    if np.any(unmeasured):
        ax.scatter(
            stiffness[unmeasured],
            ki[unmeasured],
            marker="o",
            s=150,
            color="0.75",
            edgecolors="black",
            linewidths=0.6,
            zorder=3,
            label="no rate measurable (settled below 1e-9 f_d, or no contact)",
        )
    for x, y, v in zip(stiffness, ki, verdicts):
        if v != "PASS":
            ax.annotate(v.lower(), (x, y), xytext=(0, -15), textcoords="offset points", ha="center", fontsize=7)
    k = np.geomspace(stiffness.min() / 1.5, stiffness.max() * 1.5, 200)
    stable_side, _ = force_loop_routh(law.md, law.kd, law.kf, 0.0, k, law.inner_loop)  # the k_I where the sides meet
    ax.plot(
        k,
        stable_side / (law.md * k),
        color="black",
        linewidth=1.8,
        label="Routh-Hurwitz: k_I = k_D (1 + k_F k) / (m_d k)"
        if law.inner_loop == "position"
        else "Routh-Hurwitz: k_I = k_D k_F / m_d",
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(k[0], k[-1])
    ax.set_ylim(ki.min() / 1.6, ki.max() * 1.6)
    # The grid's own values as ticks (a log axis's minor labels crowd each other).
    ax.set_xticks(sorted(set(stiffness)), [f"{v:g}" for v in sorted(set(stiffness))], minor=False)
    ax.set_yticks(sorted(set(ki)), [f"{v:g}" for v in sorted(set(ki))], minor=False)
    ax.xaxis.set_minor_formatter("")
    ax.yaxis.set_minor_formatter("")
    ax.set_xlabel("wall stiffness k [N/m]")
    ax.set_ylabel("force loop's integral gain k_I [m/(N s)]")
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=2, fontsize=7.5)  # below: the runs fill it
    fig.colorbar(points, ax=ax, label="measured growth rate of |f_d - f| [1/s]")
    ax.set_title(
        f"Force loop over k_I and the wall's stiffness ({result.n_runs} runs): unstable above the line\n"
        "labels: the run's verdict where not PASS",
        fontsize=10,
    )

    ax = axes[1]
    both = np.isfinite(growth) & np.isfinite(predicted)
    ax.scatter(
        predicted[both],
        growth[both],
        c=growth[both],
        cmap="RdBu_r",
        norm=norm,
        s=50,
        edgecolors="black",
        linewidths=0.5,
        zorder=3,
    )
    if np.any(both):
        low = min(float(np.min(predicted[both])), float(np.min(growth[both])))
        high = max(float(np.max(predicted[both])), float(np.max(growth[both])))
        pad = 0.05 * (high - low or 1.0)
        ax.plot(
            [low - pad, high + pad],
            [low - pad, high + pad],
            color="0.4",
            linestyle="--",
            linewidth=1.0,
            label="measured = predicted",
        )
    ax.axhline(0.0, color="0.6", linewidth=0.8)
    ax.axvline(0.0, color="0.6", linewidth=0.8)
    ax.set_xlabel("dominant root's real part [1/s]")
    ax.set_ylabel("measured growth rate of |f_d - f| [1/s]")
    # On the right: on the left it stood beside the map's colour bar, whose label is the same words.
    ax.yaxis.set_label_position("right")
    ax.yaxis.tick_right()
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"Measured against closed form ({int(np.sum(both))} runs)", fontsize=10)
    return fig
