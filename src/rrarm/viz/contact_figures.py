"""A run against walls: the contact force against its theory, the penetration, the contact phases; manipulability."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..sim.result import SimulationResult

__all__ = ["plot_contact", "plot_manipulability"]

_THEORY_STYLE = dict(color="tab:red", linestyle=(0, (4, 3)), linewidth=1.4)


#: One colour per wall, none of them the theory's red.
_WALL_COLORS = ("tab:green", "tab:blue", "tab:purple", "tab:brown", "tab:olive", "tab:cyan", "tab:pink", "tab:gray")


def _wall_color(w: int) -> str:
    return _WALL_COLORS[w % len(_WALL_COLORS)]


def _theory_parts(theory):
    """(label, values, set-point) of a ContactForce, of the older (label, values) pair, or of None."""
    if theory is None:
        return None, None, None
    if isinstance(theory, tuple):
        return theory[0], theory[1], None
    return theory.label, theory.values, theory.set_point


def _shade_contact(ax, t, in_contact, color):
    """Shade the spans where a wall is in contact."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], in_contact.astype(int), [0]])))
    for start, stop in zip(edges[::2], edges[1::2]):
        ax.axvspan(t[start], t[min(stop, t.size) - 1], color=color, alpha=0.08, linewidth=0)


def plot_contact(result: SimulationResult, theory=None, *, axes=None):
    """Each wall's normal force against the law's theory and its set-point, its friction against mu f_n, each
    wall's penetration, and the contact phases.

    Parameters
    ----------
    result : SimulationResult
        A run with walls (``result.contact``).
    theory : ContactForce or tuple (label, values), optional
        What the law's theory says the force on the walls is (:class:`rrarm.kinds.registry.ContactForce`):
        ``values`` shape (N, 2) [N] (h_inf repeated, the impedance equation's left side, ...), drawn dashed
        along each wall's normal against the measured force, and its ``set_point`` f_d [N] where the law has one.
    axes : sequence of two Axes, optional

    Returns
    -------
    Figure
    """
    log = result.contact
    if axes is None:
        fig = Figure(figsize=(7.0, 5.8), layout="constrained")
        axes = fig.subplots(2, 1, sharex=True, height_ratios=(1.6, 1.0))
    fig = axes[0].figure
    t = result.t
    ax = axes[0]
    label, values, set_point = _theory_parts(theory)
    walls = log.environment.walls
    touched = [w for w in range(len(walls)) if log.contact[:, w].any()]
    # The theory is of the total force: along one wall's normal it is that wall's only when no other touches.
    alone = len(touched) == 1
    friction = log.friction_force(result.pd)
    for w in touched:
        wall, color = walls[w], _wall_color(w)
        name = f"wall {w + 1}" if len(walls) > 1 else "wall"
        ax.plot(t, log.normal_force[:, w], color=color, linewidth=1.8, label=f"{name}: normal force f_n")
        if values is not None and alone:
            along = -np.asarray(values) @ np.asarray(wall.normal)
            ax.plot(t, along, **_THEORY_STYLE, label=f"{name}: f_n as {label}")
        if wall.friction > 0.0:
            ax.plot(
                t,
                np.abs(friction[:, w]),
                color=color,
                linewidth=1.1,
                alpha=0.8,
                label=f"{name}: friction |f_t| along it",
            )
            ax.plot(
                t,
                wall.friction * log.normal_force[:, w],
                color=color,
                linewidth=1.0,
                linestyle=":",
                label=f"{name}: mu f_n = {wall.friction:g} f_n, friction's bound",
            )
    if values is not None and not alone and touched:
        ax.plot(t, np.hypot(*log.exerted_force.T), color="black", linewidth=1.2, label="|h_e|, all walls together")
        ax.plot(t, np.hypot(*np.asarray(values).T), **_THEORY_STYLE, label=f"|h_e| as {label}")
    if set_point is not None:
        ax.axhline(
            set_point, color="black", linewidth=1.0, linestyle="-.", label=f"f_d = {set_point:g} N, the set-point"
        )
    for event in log.events:
        ax.axvline(event.t, color="0.5", linewidth=0.8, linestyle=":")
    for w in range(log.contact.shape[1]):
        _shade_contact(ax, t, log.contact[:, w], _wall_color(w))
    ax.set_ylabel("force on the wall [N]")
    ax.grid(True, alpha=0.3)
    if touched or set_point is not None:
        # Headroom above the largest force for the legend, which then covers no curve's peak.
        low, high = ax.get_ylim()
        ax.set_ylim(low, high + 0.45 * (high - low))
        ax.legend(loc="upper right", fontsize=8)
    onsets = sum(e.kind == "onset" for e in log.events)
    ax.set_title(
        f"Force on each wall vs the law's theory ({onsets} onset{'s' if onsets != 1 else ''}; "
        "shaded: contact, dotted: events)",
        fontsize=10,
    )
    ax = axes[1]
    for w in range(log.contact.shape[1]):
        ax.plot(t, 1e3 * log.penetration[:, w], color=_wall_color(w), linewidth=1.4, label=f"wall {w + 1}")
        _shade_contact(ax, t, log.contact[:, w], _wall_color(w))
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
