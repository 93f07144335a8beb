"""Figures of a redundant planar arm's run (:func:`rrarm.simulate_planar` under an n-link law: the task law, sliding
mode, joint computed torque): the arm with every link drawn, the tip error against its closed form, the joints
and their limits, the self-motion, the manipulability and the secondary objective."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..analysis.planar_adaptive import PLANAR_BALANCE_TOLERANCE, outside_regressor, planar_energy_balance
from ..analysis.planar_reference import secondary_objective_of, tip_reference_of
from ..analysis.redundant import RedundancyProfile, redundancy_profile
from ..analysis.verdict import Verdict
from ..control.planar_adaptive import PlanarAdaptiveController
from ..model.planar_regressor import planar_base_parameter_names, planar_base_parameters
from .figures import reference_path

__all__ = ["plot_redundant_run", "draw_planar_arm", "plot_redundancy_comparison", "plot_planar_comparison"]

_REF_STYLE = dict(color="tab:red", linestyle=(0, (4, 3)), linewidth=1.3)
# The log axes' floor, below double-precision noise.
_FLOOR = 1e-16
_SNAPSHOTS = 6


def draw_planar_arm(ax, arm, q, *, color="tab:blue", alpha=1.0, label=None):
    """Draw the arm at joint angles ``q``: every link as a line from joint to joint, the joints as dots.

    Parameters
    ----------
    ax : matplotlib Axes
    arm : rrarm.PlanarArm
    q : array_like, shape (n,)
        Joint angles [rad].
    color : str
    alpha : float
    label : str, optional
        Legend label of the links.
    """
    points = arm.joint_positions(np.asarray(q, dtype=float))  # (n + 1, 2): the base, each joint, the tip
    ax.plot(points[:, 0], points[:, 1], "-", color=color, alpha=alpha, linewidth=2.2, label=label, zorder=4)
    ax.plot(points[:-1, 0], points[:-1, 1], "o", color=color, alpha=alpha, markersize=4, zorder=4.2)


def _plot_plane(ax, run, verdict: Verdict):
    arm, law = run.arm, run.controller
    points, label = reference_path(tip_reference_of(run), run.t[-1] if run.t.size else run.duration)
    reach = arm.reach
    circle = np.linspace(0.0, 2.0 * np.pi, 361)
    ax.plot(reach * np.cos(circle), reach * np.sin(circle), color="0.75", linewidth=0.8, label=f"reach {reach:g} m")
    ax.plot(points[:, 0], points[:, 1], label=label, zorder=3.5, **_REF_STYLE)
    if len(points) and np.allclose(points, points[0]):
        ax.plot(*points[0], "x", color=_REF_STYLE["color"], markersize=9, zorder=3.5)
    tip = run.tip
    ax.plot(tip[:, 0], tip[:, 1], color="black", linewidth=1.0, label="tip path", zorder=3)
    picks = np.unique(np.linspace(0, run.t.size - 1, _SNAPSHOTS).round().astype(int))
    for rank, k in enumerate(picks):
        last = rank == len(picks) - 1
        fade = 0.25 + 0.75 * rank / max(len(picks) - 1, 1)
        draw_planar_arm(ax, arm, run.q[k], alpha=fade, label="the arm (paler: earlier)" if last else None)
    ax.plot(0.0, 0.0, "k^", markersize=9, label="base", zorder=5)
    # Framed on what moved (the arm's joints, the path, the base), square, within the reach.
    seen = np.concatenate([arm.joint_positions(run.q[picks]).reshape(-1, 2), points, tip, np.zeros((1, 2))])
    low, high = seen.min(axis=0), seen.max(axis=0)
    middle, half = 0.5 * (low + high), min(0.58 * float(np.max(high - low)) + 0.05 * reach, 1.08 * reach)
    ax.set_xlim(middle[0] - half, middle[0] + half)
    ax.set_ylim(middle[1] - half, middle[1] + half)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    times = ", ".join(f"{run.t[k]:.3g}" for k in picks)
    resolution = getattr(law, "compensation", "joint space")
    ax.set_title(f"{arm.n} links, {resolution}: the arm at t = {times} s", fontsize=9)


def _plot_error(ax, run, verdict: Verdict, profile: RedundancyProfile):
    norm = np.linalg.norm(profile.error, axis=-1)
    ax.semilogy(run.t, np.maximum(norm, _FLOOR), color="black", linewidth=1.6, label="|e| simulated")
    design = verdict.design.design
    task_form = design is not None and design.space == "task"  # a joint law's closed form is the joints'
    if task_form:
        predicted = np.linalg.norm(verdict.e_pred, axis=-1)
        ax.semilogy(run.t, np.maximum(predicted, _FLOOR), color="tab:red", linestyle="--", label="|e| closed form")
        deviation = np.linalg.norm(profile.error - verdict.e_pred, axis=-1)
        ax.semilogy(
            run.t, np.maximum(deviation, _FLOOR), color="tab:purple", linewidth=0.9, label="|e - e closed form|"
        )
    tolerance = verdict.settings.tolerance
    ax.axhline(tolerance, color="tab:green", linestyle=":", label=f"tolerance {tolerance:g} m")
    # Down to round-off where a closed form is compared; else a decade under the error's least (and the band).
    seen = norm[norm > 0.0]
    floor = _FLOOR if task_form or not seen.size else max(_FLOOR, 0.1 * min(float(np.min(seen)), tolerance))
    ax.set_ylim(floor, max(2.0, 2.0 * float(np.max(norm))))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tip error [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)
    against = "against e'' + K_D e' + K_P e = 0 " if task_form else ""
    ax.set_title(f"tip error {against}({verdict.label})", fontsize=9)


def _plot_joints(ax, run):
    colors = [f"C{j}" for j in range(run.arm.n)]
    for j, color in enumerate(colors):
        ax.plot(run.t, run.q[:, j], color=color, linewidth=1.2, label=f"q{j + 1}")
    if run.arm.joint_limits is not None:
        for j, (low, high) in enumerate(run.arm.joint_limits):
            for bound in (low, high):
                ax.axhline(bound, color=colors[j], linestyle=":", linewidth=1.0)
        ax.plot([], [], color="0.4", linestyle=":", label="joint limits")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("joint angle [rad]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7, ncols=2)
    ax.set_title("joint angles", fontsize=9)


def _plot_self_motion(ax, run, profile: RedundancyProfile):
    ax.plot(run.t, profile.self_motion_energy, color="tab:brown", linewidth=1.2)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("self-motion kinetic energy [J]")
    ax.grid(True, alpha=0.3)
    ax.set_title(r"self-motion: $\dot q^T B \dot q / 2 - \dot p^T \Lambda \dot p / 2$", fontsize=9)


def _plot_manipulability(ax, run, profile: RedundancyProfile):
    ax.plot(run.t, profile.manipulability, color="tab:cyan", linewidth=1.2, label=r"$\sqrt{\det J J^T}$")
    ax.axhline(run.singularity_threshold, color="tab:red", linestyle=":", label="stop threshold")
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("manipulability [m^2]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    ax.set_title("manipulability along the path", fontsize=9)


def _plot_objective(ax, run, profile: RedundancyProfile):
    secondary, _, k0, where = secondary_objective_of(run.controller)
    if secondary is None:
        ax.text(0.5, 0.5, "no secondary objective", ha="center", va="center", transform=ax.transAxes, color="0.4")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title("secondary objective", fontsize=9)
        return
    ax.plot(run.t, profile.objective, color="tab:olive", linewidth=1.2)
    ax.set_xlabel("t [s]")
    ax.set_ylabel({"manipulability": "w [m^2]", "posture": "w [rad^2]"}.get(secondary, "w"))
    ax.grid(True, alpha=0.3)
    of = "" if where == "the law" else " of the joint path"
    ax.set_title(f"secondary objective w{of}: {secondary} (k0 = {k0:g})", fontsize=9)


def _plot_lyapunov(ax, balance):
    v0 = float(balance.lyapunov_j[0])
    ax.plot(balance.t, balance.lyapunov_j, color="tab:blue", linewidth=1.6, label="V(t) simulated")
    ax.plot(
        balance.t, v0 - balance.dissipated_j, color="tab:red", linestyle="--", linewidth=1.2, label="V(0) - dissipated"
    )
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("V [J]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title(r"$V = \sigma^T B \sigma / 2 + \tilde\pi^T \Gamma^{-1} \tilde\pi / 2$ never grows", fontsize=9)


def _plot_balance(ax, balance):
    v0 = max(float(balance.lyapunov_j[0]), 1e-300)
    residual = np.abs(balance.lyapunov_j - balance.lyapunov_j[0] + balance.dissipated_j) / v0
    ax.semilogy(balance.t, np.maximum(residual, _FLOOR), color="black", linewidth=1.2, label="|V - V(0) + D| / V(0)")
    ax.axhline(PLANAR_BALANCE_TOLERANCE, color="tab:green", linestyle=":", label=f"bound {PLANAR_BALANCE_TOLERANCE:g}")
    ax.set_ylim(_FLOOR, 1.0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("relative residual")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title("energy balance of V: the law, the regressor and the plant agree", fontsize=9)


def _plot_estimates(ax, run):
    truth = planar_base_parameters(run.arm)
    names = planar_base_parameter_names(run.arm.n)
    n = run.arm.n
    for group, style in (("J", "-"), ("h", "--")):  # the rigid-body parameters; friction is the plant's 0 or not
        for a in range(n):
            k = names.index(f"{group}{a + 1}")
            if truth[k] != 0.0:
                ratio = run.controller_state[:, k] / truth[k]
                ax.plot(run.t, ratio, linestyle=style, color=f"C{a}", linewidth=1.1, label=f"{group}{a + 1}")
    ax.axhline(1.0, color="0.3", linewidth=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("estimate / plant's value")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7, ncols=2)
    ax.set_title("estimates J (solid), h (dashed) over the plant's", fontsize=9)


def plot_redundant_run(
    run, verdict: Verdict, *, profile: RedundancyProfile | None = None, title: str = "Redundant task law"
) -> Figure:
    """Six panels of a redundant arm's run: the plane with the arm drawn at six instants (every link), the tip
    error on a log scale against its closed form, the joint angles with their limits, the self-motion's
    kinetic energy, the manipulability with the stop threshold, the secondary objective; for the adaptive law
    three more: V against V(0) less the dissipation, the balance's residual against its bound, the estimates.

    Parameters
    ----------
    run : rrarm.PlanarRun
        Made with a :class:`rrarm.RedundantTaskController` (or another n-link law with a tip path).
    verdict : Verdict
        Its :func:`rrarm.verify_planar`: the closed form and the tolerance.
    profile : RedundancyProfile, optional
        Its :func:`rrarm.redundancy_profile`, if already computed.
    title : str
        The law, as the figure's title names it.

    Returns
    -------
    Figure
    """
    profile = redundancy_profile(run) if profile is None else profile
    adaptive = isinstance(run.controller, PlanarAdaptiveController) and not outside_regressor(run)
    fig = Figure(figsize=(13.0, 11.5 if adaptive else 8.0), layout="constrained")
    axes = fig.subplots(3 if adaptive else 2, 3)
    _plot_plane(axes[0, 0], run, verdict)
    _plot_error(axes[0, 1], run, verdict, profile)
    _plot_joints(axes[0, 2], run)
    _plot_self_motion(axes[1, 0], run, profile)
    _plot_manipulability(axes[1, 1], run, profile)
    _plot_objective(axes[1, 2], run, profile)
    if adaptive:  # the law's own theory: V, its balance, and what it learnt
        balance = planar_energy_balance(run)
        _plot_lyapunov(axes[2, 0], balance)
        _plot_balance(axes[2, 1], balance)
        _plot_estimates(axes[2, 2], run)
    status = "" if run.completed else f"  [{run.status}]"
    fig.suptitle(f"{title} on {run.arm.n} links: {verdict.label}{status}", fontsize=11)
    return fig


def plot_redundancy_comparison(study_runs) -> Figure:
    """Four panels comparing strategies on one task (:func:`plot_planar_comparison`), one line per strategy.

    Parameters
    ----------
    study_runs : sequence of rrarm.studies.redundancy.StudyRun
        The runs of one task (one ``case``).

    Returns
    -------
    Figure
    """
    case = study_runs[0].case
    entries = [(item.strategy.name, item.run, item.verdict, item.profile) for item in study_runs]
    return plot_planar_comparison(entries, f"Redundancy strategies, {case.name}: {case.description}")


def plot_planar_comparison(entries, title: str) -> Figure:
    """Four panels comparing n-link runs: the tip error, the self-motion's kinetic energy, the manipulability,
    and the joints' smallest distance from their limits (or, on an arm without limits, the largest joint torque),
    one line per run, its verdict in the legend.

    Parameters
    ----------
    entries : sequence of (str, rrarm.PlanarRun, Verdict, RedundancyProfile)
        Each run's name, the run, its verdict and its :func:`rrarm.redundancy_profile`.
    title : str
        The figure's title.

    Returns
    -------
    Figure
    """
    fig = Figure(figsize=(12.0, 8.0), layout="constrained")
    (error, energy), (manipulability, last) = fig.subplots(2, 2, sharex=True)
    limited = any(run.arm.joint_limits is not None for _, run, _, _ in entries)
    for k, (name, run, verdict, profile) in enumerate(entries):
        color = f"C{k}"
        label = f"{name}: {verdict.label}" + ("" if run.completed else f" (stopped, {run.status})")
        norm = np.linalg.norm(profile.error, axis=-1)
        error.semilogy(run.t, np.maximum(norm, _FLOOR), color=color, linewidth=1.1, label=label)
        energy.semilogy(run.t, np.maximum(profile.self_motion_energy, 1e-5), color=color, linewidth=1.1)
        manipulability.plot(run.t, profile.manipulability, color=color, linewidth=1.1)
        if limited:
            last.plot(run.t, profile.limit_margin, color=color, linewidth=1.1)
        else:
            last.semilogy(run.t, np.max(np.abs(run.tau), axis=-1), color=color, linewidth=1.1)
    first_run, first_verdict = entries[0][1], entries[0][2]
    error.axhline(first_verdict.settings.tolerance, color="0.3", linestyle=":", label="tolerance")
    error.set_ylabel("tip error |e| [m]")
    error.set_ylim(_FLOOR, None)
    error.legend(loc="upper right", fontsize=7)
    error.set_title("tip error (the same closed form under every resolution, with the exact model)", fontsize=9)
    energy.set_ylabel("self-motion kinetic energy [J]")
    energy.set_ylim(1e-4, None)  # its dips to 0 where the self-motion turns would hide the levels
    energy.set_title(r"self-motion: $\dot q^T B \dot q / 2 - \dot p^T \Lambda \dot p / 2$", fontsize=9)
    manipulability.axhline(first_run.singularity_threshold, color="tab:red", linestyle=":", label="stop")
    manipulability.set_ylabel(r"manipulability $\sqrt{\det J J^T}$ [m$^2$]")
    manipulability.set_ylim(bottom=0.0)
    manipulability.legend(loc="best", fontsize=7)
    manipulability.set_title("distance from the singularity", fontsize=9)
    if limited:
        last.axhline(0.0, color="tab:red", linestyle=":", label="a joint at its limit")
        last.set_ylabel("smallest joint-limit margin [rad]")
        last.legend(loc="best", fontsize=7)
        last.set_title("joints' distance from their limits (< 0: beyond one)", fontsize=9)
    else:
        last.set_ylabel("largest joint torque [N m]")
        last.set_title("largest |tau_i|", fontsize=9)
    for ax in (error, energy, manipulability, last):
        ax.grid(True, alpha=0.3)
    for ax in (manipulability, last):
        ax.set_xlabel("t [s]")
    fig.suptitle(title, fontsize=11)
    return fig
