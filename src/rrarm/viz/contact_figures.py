"""A run against walls: the contact force against its theory, the penetration, the contact phases; manipulability."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..sim.result import SimulationResult

__all__ = ["plot_contact", "plot_manipulability"]

_THEORY_STYLE = dict(color="tab:red", linestyle=(0, (4, 3)), linewidth=1.4)


def _shade_contact(ax, t, in_contact, color):
    """Shade the spans where a wall is in contact."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], in_contact.astype(int), [0]])))
    for start, stop in zip(edges[::2], edges[1::2]):
        ax.axvspan(t[start], t[min(stop, t.size) - 1], color=color, alpha=0.08, linewidth=0)


def plot_contact(result: SimulationResult, theory=None, *, axes=None):
    """The tip's force on the walls against the law's theory, each wall's penetration, and the contact phases.

    Parameters
    ----------
    result : SimulationResult
        A run with walls (``result.contact``).
    theory : tuple (label, values), optional
        What the law's theory says the force is: ``values`` shape (N, 2) [N] (the impedance equation's left side,
        or h_inf repeated), drawn dashed against the measured h_e, with ``label`` in the legend.
    axes : sequence of two Axes, optional

    Returns
    -------
    Figure
    """
    log = result.contact
    if axes is None:
        fig = Figure(figsize=(7.0, 5.6), layout="constrained")
        axes = fig.subplots(2, 1, sharex=True, height_ratios=(1.6, 1.0))
    fig = axes[0].figure
    t = result.t
    ax = axes[0]
    for i, name in enumerate(("x", "y")):
        ax.plot(t, log.exerted_force[:, i], color=f"C{i}", linewidth=1.6, label=f"h_{name} measured")
        if theory is not None:
            ax.plot(
                t,
                theory[1][:, i],
                **{**_THEORY_STYLE, "color": ("tab:red", "tab:purple")[i]},
                label=f"h_{name}: {theory[0]}",
            )
    for event in log.events:
        ax.axvline(event.t, color="0.5", linewidth=0.8, linestyle=":")
    for w in range(log.contact.shape[1]):
        _shade_contact(ax, t, log.contact[:, w], f"C{w + 2}")
    ax.set_ylabel("force on the walls h_e [N]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    onsets = sum(e.kind == "onset" for e in log.events)
    ax.set_title(
        f"Contact force against the law's theory ({onsets} onset{'s' if onsets != 1 else ''}; "
        "shaded: in contact, dotted: events)",
        fontsize=10,
    )
    ax = axes[1]
    for w in range(log.contact.shape[1]):
        ax.plot(t, 1e3 * log.penetration[:, w], color=f"C{w + 2}", linewidth=1.4, label=f"wall {w + 1}")
        _shade_contact(ax, t, log.contact[:, w], f"C{w + 2}")
    ax.axhline(0.0, color="0.3", linewidth=0.8)
    deepest = float(np.max(log.penetration)) * 1e3
    ax.set_ylim(min(-0.5 * deepest, -1e-3) if deepest > 0 else None, 1.3 * deepest if deepest > 0 else None)
    ax.set_ylabel("penetration delta [mm]\n(< 0: free space)")
    ax.set_xlabel("t [s]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return fig


def plot_manipulability(result: SimulationResult, arm, *, ax=None):
    """Yoshikawa's index and the ellipses' semi-axes along a run: how fast the tip can move, and how hard push.

    Parameters
    ----------
    result : SimulationResult
    arm : RRArm
        The plant (its J).
    ax : matplotlib Axes, optional

    Returns
    -------
    Figure
    """
    if ax is None:
        fig = Figure(figsize=(7.0, 4.6), layout="constrained")
        ax = fig.add_subplot()
    fig = ax.figure
    semi, _ = arm.velocity_ellipse(result.q)
    ax.plot(result.t, arm.manipulability(result.q), color="black", linewidth=1.8, label="w = l1 l2 |sin q2| [m^2]")
    ax.plot(result.t, semi[:, 0], color="tab:green", linewidth=1.4, label="sigma_1: velocity ellipse's major [m/rad]")
    ax.plot(
        result.t,
        semi[:, 1],
        color="tab:green",
        linewidth=1.4,
        linestyle="--",
        label="sigma_2: its minor; the force ellipse's major is 1 / sigma_2",
    )
    ax.set_ylim(0.0, 1.1 * float(np.max(semi[:, 0])))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("manipulability")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncols=2, fontsize=8)  # below: the curves fill the axes
    ax.set_title(
        "Manipulability along the run: velocity ellipse semi-axes sigma_i, force ellipse 1 / sigma_i", fontsize=10
    )
    return fig
