"""A Monte Carlo of a base with walls: where each run's contact force ended, and how hard the tip struck."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from ..model.environment import WALL_LAW_ROWS

__all__ = ["plot_wall_monte_carlo", "draws_wall_monte_carlo"]

#: The varied keys the horizontal axis prefers, first found first, and their labels.
_AXIS_LABELS = {
    "wall_stiffness": "wall stiffness k [N/m]",
    "wall_damping": "wall damping c [{damping_unit}]",
    "wall_friction": "wall friction coefficient mu",
}


def draws_wall_monte_carlo(result) -> bool:
    """Whether a sweep is one :func:`plot_wall_monte_carlo` draws: a Monte Carlo of a base with walls."""
    return result.sweep.kind == "monte_carlo" and result.sweep.base.environment is not None


def _axis_key(parameters: dict) -> str:
    return next((k for k in _AXIS_LABELS if k in parameters), next(iter(parameters)))


def plot_wall_monte_carlo(result, *, axes=None):
    """Each run's final normal force against the varied wall's stiffness (coloured by the next varied key, a
    FAIL marked), and the spread of the peak normal force, PASS and FAIL stacked.

    Parameters
    ----------
    result : SweepResult
        A Monte Carlo of a base with walls (:func:`draws_wall_monte_carlo`).
    axes : sequence of two Axes, optional

    Returns
    -------
    Figure
    """
    if axes is None:
        fig = Figure(figsize=(12.0, 5.2), layout="constrained")
        axes = fig.subplots(1, 2, width_ratios=(1.3, 1.0))
    fig = axes[0].figure
    parameters, metrics = result.parameters, result.metrics
    key = _axis_key(parameters)
    walls = result.sweep.base.environment.walls
    unit = WALL_LAW_ROWS[walls[0].law].damping_unit

    def label(name: str) -> str:
        return _AXIS_LABELS.get(name, name).format(damping_unit=unit)

    x = np.asarray(parameters[key], dtype=float)
    final = np.asarray(metrics["final_normal_force_n"], dtype=float)
    peak = np.asarray(metrics["peak_normal_force_n"], dtype=float)
    passed = np.asarray(metrics["verdict"]).astype(str) == "PASS"
    n = x.size

    ax = axes[0]
    force = getattr(result.sweep.base.controller.law, "force", None)
    if force is not None:  # a force law: how far from f_d the force ended, which a linear axis of f would hide
        final = final - force
    colour_key = next((k for k in parameters if k != key), None)
    if colour_key is not None:
        points = ax.scatter(
            x[passed],
            final[passed],
            c=np.asarray(parameters[colour_key], dtype=float)[passed],
            s=6,
            cmap="viridis",
            label=f"PASS ({int(passed.sum()):,})",
        )
        bar = fig.colorbar(points, ax=ax, pad=0.01)
        bar.set_label(label(colour_key))
    else:
        ax.scatter(x[passed], final[passed], s=6, color="tab:blue", label=f"PASS ({int(passed.sum()):,})")
    if np.any(~passed):
        ax.scatter(
            x[~passed],
            final[~passed],
            s=40,
            marker="x",
            color="tab:red",
            linewidths=1.5,
            label=f"FAIL ({int((~passed).sum()):,})",
        )
    if force is not None:
        ax.axhline(0.0, color="k", linestyle="--", linewidth=1.0, label=f"f = f_d = {force:g} N")
    ax.set_xlabel(label(key))
    ax.set_ylabel(
        "f(T) - f_d, the force error at the run's end [N]" if force is not None else "normal force at the run's end [N]"
    )
    # Each tick its own value: an offset ("1e-10 + 1e1") drawn above the axes would collide with the title.
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.3g}"))
    ax.set_title(f"Where the contact force ended ({n:,} runs)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)

    ax = axes[1]
    finite = np.isfinite(peak)
    bins = np.histogram_bin_edges(peak[finite], bins=40) if finite.any() else 10
    ax.hist(
        [peak[finite & passed], peak[finite & ~passed]],
        bins=bins,
        stacked=True,
        color=["tab:blue", "tab:red"],
        label=["PASS", "FAIL"],
    )
    ax.set_xlabel("peak normal force over the run [N]")
    ax.set_ylabel("runs")
    ax.set_title("How hard the tip struck the wall")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return fig
