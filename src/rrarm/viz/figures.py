"""Figures of a run. Each function takes results, draws, and returns the Figure.

Figures are built on ``matplotlib.figure.Figure`` directly, not pyplot, so no
global figure registry or GUI backend is involved; pass ``ax`` to draw into
an existing axes (e.g. in a notebook grid). Saving is the caller's job.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Wedge

from ..model.arm import RRArm
from ..sim.result import SimulationResult
from ..analysis.forced_error import FORCED_ERROR_CHECK
from ..analysis.verdict import COMMON_CHECKS, Verdict
from ..kinds.references import find_reference_kind

__all__ = [
    "draw_walls",
    "plot_tip_path",
    "plot_tip_coordinates",
    "plot_tracking_error",
    "plot_joint_angles",
    "plot_joint_rates",
    "plot_joint_torques",
    "plot_jacobian_determinant",
    "draw_workspace",
    "draw_plane",
    "reference_path",
    "plot_comparison_paths",
    "plot_comparison_errors",
    "plot_comparison_torques",
    "COMPARISON_FIGURES",
    "plot_sweep_heatmap",
    "plot_sweep_envelope",
    "plot_sweep_line",
    "plot_adaptation",
]

_SIZE = (7.0, 4.2)  # inches; at 100 dpi a 700 x 420 px PNG
_REF_STYLE = dict(color="tab:red", linestyle=(0, (4, 3)), linewidth=1.3)
_AXIS_COLORS = ("tab:blue", "tab:orange")


def _axes(ax, size=_SIZE, rows=1, sharex=False):
    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=size, layout="constrained")
    if rows == 1:
        return fig, fig.add_subplot()
    return fig, fig.subplots(rows, 1, sharex=sharex)


def _title(ax, result: SimulationResult, text: str):
    status = "" if result.success else f"  [{result.status}]"
    ax.set_title(text + status)


def draw_workspace(ax, arm: RRArm, *, color="0.93", edgecolor="0.7"):
    """Shade the reachable annulus |l1 - l2| <= |p| <= l1 + l2 on ``ax``."""
    inner, outer = arm.reach
    ax.add_patch(
        Wedge(
            (0.0, 0.0),
            outer,
            0.0,
            360.0,
            width=outer - inner,
            facecolor=color,
            edgecolor=edgecolor,
            linewidth=0.8,
            label="reachable workspace",
            zorder=0,
        )
    )


def reference_path(reference, duration: float):
    """Points of a reference's path to draw: a whole circle, else the path over [0, duration].

    Returns
    -------
    points : ndarray, shape (M, 2)
        [m]
    label : str
    """
    kind = find_reference_kind(reference)  # None for a user's own callable
    if kind is not None and kind.report.path is not None:
        return kind.report.path(reference)
    t = np.linspace(0.0, duration, 2001)
    return np.asarray(reference(t)[0], dtype=float).reshape(-1, 2), "reference path"


def draw_plane(ax, arm: RRArm, reference, *, duration: float, base_size=9):
    """Draw the static plane: workspace annulus, reference path, base, equal axes in m.

    Parameters
    ----------
    ax : matplotlib Axes
    arm : RRArm
    reference : callable
        ``reference(t) -> (p_ref, pd_ref, pdd_ref)``; a Circle is drawn whole.
    duration : float
        Length of the run [s], over which other references are drawn.
    base_size : float
        Marker size of the base [points].
    """
    draw_workspace(ax, arm)
    points, label = reference_path(reference, duration)
    # Above the tip's path, which covers it once tracking.
    ax.plot(points[:, 0], points[:, 1], label=label, zorder=3.5, **_REF_STYLE)
    if len(points) and np.allclose(points, points[0]):  # a fixed point draws as a marker
        ax.plot(*points[0], "x", color=_REF_STYLE["color"], markersize=9, zorder=3.5)
    ax.plot(0.0, 0.0, "k^", markersize=base_size, label="base", zorder=5)
    outer = arm.reach[1]
    ax.set_xlim(-outer * 1.08, outer * 1.08)
    ax.set_ylim(-outer * 1.08, outer * 1.08)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)


def draw_walls(ax, environment, extent: float):
    """Draw each wall as its surface line with the solid side shaded, within a square of half-width ``extent`` [m].

    Parameters
    ----------
    ax : matplotlib Axes
    environment : rrarm.model.environment.Environment or None
        Nothing is drawn for None.
    extent : float
        Half-width of the plotted square around the base [m].
    """
    if environment is None:
        return
    from matplotlib.patches import Polygon

    for i, wall in enumerate(environment.walls):
        point, normal, tangent = (np.asarray(v) for v in (wall.point, wall.normal, wall.tangent))
        span = 4.0 * extent  # long enough to cross the plotted square from any point of it
        a, b = point - span * tangent, point + span * tangent
        ax.add_patch(
            Polygon(
                [a, b, b - span * normal, a - span * normal],
                closed=True,
                facecolor="0.55",
                edgecolor="none",
                alpha=0.22,
                hatch="///",
                zorder=1.5,
                label="wall" if i == 0 else None,
            )
        )
        ax.plot([a[0], b[0]], [a[1], b[1]], color="0.25", linewidth=1.6, zorder=1.6)


def plot_tip_path(result: SimulationResult, arm: RRArm, reference, *, ax=None):
    """The tip's path in the plane against the reference circle.

    Parameters
    ----------
    result : SimulationResult
    arm : RRArm
        For the workspace annulus and the arm drawn at the start.
    reference : callable
        The reference tracked (a circle is drawn whole).
    ax : matplotlib Axes, optional

    Returns
    -------
    Figure
    """
    fig, ax = _axes(ax, size=(6.2, 6.0))
    draw_plane(ax, arm, reference, duration=float(result.t[-1]))
    if result.contact is not None:
        draw_walls(ax, result.contact.environment, arm.reach[1] * 1.08)
    elbow = arm.elbow_position(result.q[0])
    ax.plot(
        [0.0, elbow[0], result.p[0, 0]],
        [0.0, elbow[1], result.p[0, 1]],
        color="0.45",
        linewidth=3,
        solid_capstyle="round",
        label="arm at t = 0",
        zorder=2,
    )
    ax.plot(result.p[:, 0], result.p[:, 1], color="tab:blue", linewidth=1.8, label="tip path", zorder=3)
    ax.plot(*result.p[0], "o", color="tab:green", markersize=8, label="tip start", zorder=4)
    ax.plot(*result.p_ref[0], "s", color="tab:red", markersize=7, label="target at t = 0", zorder=4)
    ax.legend(loc="lower left", fontsize=8, framealpha=0.9)
    _title(ax, result, "Tip path against the reference")
    return fig


def plot_tip_coordinates(result: SimulationResult, *, ax=None):
    """x(t) and y(t) of the tip against x_ref(t) and y_ref(t)."""
    fig, ax = _axes(ax)
    for i, name in enumerate("xy"):
        ax.plot(result.t, result.p[:, i], color=_AXIS_COLORS[i], linewidth=2.4, label=f"{name}")
    # References on top, dark and dashed, so they stay visible where tracking is exact.
    for i, name in enumerate("xy"):
        ax.plot(
            result.t,
            result.p_ref[:, i],
            color="black",
            linestyle=(0, (4, 3)) if i == 0 else (0, (1, 2)),
            linewidth=1.1,
            label=f"{name}_ref",
        )
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tip position [m]")
    ax.set_xlim(result.t[0], result.t[-1])
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", ncols=2, fontsize=8)
    _title(ax, result, "Tip coordinates against the reference")
    return fig


def plot_tracking_error(result: SimulationResult, verdict: Verdict, *, axes=None):
    """Task error on a log scale with the closed-form prediction, and their difference.

    Top: |e_x|, |e_y| and |e| from the simulation, the closed-form |e| of
    e'' + K_D e' + K_P e = 0 dashed, the tolerance band and the predicted
    settling time. Bottom: |e_sim - e_pred| against the accuracy threshold.

    Parameters
    ----------
    result : SimulationResult
    verdict : Verdict
        Supplies the prediction and the thresholds.
    axes : sequence of two Axes, optional

    Returns
    -------
    Figure
    """
    if axes is None:
        fig = Figure(figsize=(7.0, 6.0), layout="constrained")
        ax, ax_dev = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1.0))
    else:
        ax, ax_dev = axes
        fig = ax.figure
    floor = 1e-16  # the log axis needs a floor below double-precision noise
    t = result.t
    tol = verdict.settings.tolerance
    for i, name in enumerate("xy"):
        ax.semilogy(
            t,
            np.maximum(np.abs(result.e[:, i]), floor),
            color=_AXIS_COLORS[i],
            linewidth=1.0,
            alpha=0.8,
            label=f"|e_{name}|",
        )
    ax.semilogy(t, np.maximum(result.error_norm, floor), color="black", linewidth=1.8, label="|e| simulated")
    task_design = verdict.design.space == "task"
    if task_design:
        pred_norm = np.linalg.norm(verdict.e_pred, axis=-1)
        ax.semilogy(
            t, np.maximum(pred_norm, floor), color="tab:red", linestyle="--", linewidth=1.6, label="|e| closed form"
        )
    ax.axhline(tol, color="tab:green", linewidth=1.0, linestyle=":", label=f"tolerance {tol:g} m")
    t_pred = verdict.design.predicted_settling_time_s
    if np.isfinite(t_pred):
        ax.axvline(t_pred, color="tab:green", linewidth=1.0, alpha=0.6)
        ax.annotate(
            f"predicted settling {t_pred:.3f} s",
            (t_pred, tol),
            xytext=(6, 8),
            textcoords="offset points",
            fontsize=8,
            color="tab:green",
        )
    ax.set_ylim(floor, max(2.0, float(np.max(result.error_norm)) * 2.0))
    ax.set_ylabel("task error [m]")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(loc="upper right", fontsize=8, ncols=2)
    title = "simulation against e'' + K_D e' + K_P e = 0" if task_design else "simulation"
    _title(ax, result, f"Tracking error: {title}  ({'PASS' if verdict.passed else 'FAIL'})")

    accuracy = verdict.settings.accuracy
    checks = {c.name: c for c in verdict.checks}
    forced = checks.get(FORCED_ERROR_CHECK)
    # The forced error equation's prediction travels in result.integrals (a task-space companion of the run).
    forced_task = (
        forced is not None and forced.passed is not None and forced.unit == "m" and result.integrals is not None
    )
    if task_design or forced_task:
        reference = verdict.e_pred if task_design else result.integrals[:, :2]
        deviation = np.linalg.norm(result.e - reference, axis=-1)
        label = "|e_sim - e_closed form|" if task_design else "|e_sim - e_pred| (forced equation)"
        ax_dev.semilogy(t, np.maximum(deviation, floor), color="tab:purple", linewidth=1.2, label=label)
        ax_dev.axhline(accuracy, color="tab:red", linestyle=":", linewidth=1.0, label=f"accuracy {accuracy:g} m")
        ax_dev.set_ylim(floor, max(accuracy * 30.0, float(np.nanmax(deviation)) * 3.0))
    else:
        ax_dev.set_yscale("log")
        ax_dev.set_ylim(floor, 1.0)
        space = verdict.design.space
        theory = [c for c in verdict.checks if c.name not in COMMON_CHECKS and c.passed is not None]
        if space == "joint" or (forced is not None and forced.unit == "rad" and forced.passed is not None):
            note = "the design's error equation is in joint space: its deviation is in metrics.json"
        elif theory:
            note = "this law's own checks:\n" + "\n".join(
                f"{c.name}: {c.status} ({c.measured:.3g} {c.unit} against {c.threshold:g})".replace(" ()", "")
                for c in theory
            )
        else:
            note = "this controller has no designed error dynamics to compare with"
        ax_dev.text(0.5, 0.5, note, transform=ax_dev.transAxes, ha="center", va="center", fontsize=9, color="0.3")
    ax_dev.set_xlabel("t [s]")
    ax_dev.set_ylabel("deviation [m]")
    ax_dev.set_xlim(t[0], t[-1])
    ax_dev.grid(True, which="major", alpha=0.3)
    if task_design or forced_task:
        ax_dev.legend(loc="best", fontsize=8, ncols=2)
    return fig


def _plot_joint_pair(result, values, ylabel, title, labels, ax):
    fig, ax = _axes(ax)
    for i in range(2):
        ax.plot(result.t, values[:, i], color=_AXIS_COLORS[i], linewidth=1.6, label=labels[i])
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_xlim(result.t[0], result.t[-1])
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    _title(ax, result, title)
    return fig


def plot_joint_angles(result: SimulationResult, *, ax=None):
    """q1(t) and q2(t) [rad]."""
    return _plot_joint_pair(result, result.q, "joint angle [rad]", "Joint angles", ("q1", "q2"), ax)


def plot_joint_rates(result: SimulationResult, *, ax=None):
    """q1'(t) and q2'(t) [rad/s]."""
    return _plot_joint_pair(result, result.qd, "joint rate [rad/s]", "Joint rates", ("q1'", "q2'"), ax)


def plot_joint_torques(result: SimulationResult, *, ax=None):
    """tau1(t) and tau2(t) [N m], with the peaks annotated."""
    fig = _plot_joint_pair(result, result.tau, "joint torque [N m]", "Joint torques", ("tau1", "tau2"), ax)
    ax = fig.axes[0] if ax is None else ax
    limit = result.settings.torque_limit_n_m
    if limit is not None and result.tau_demand is not None:
        for i in range(2):
            ax.plot(
                result.t,
                result.tau_demand[:, i],
                color=_AXIS_COLORS[i],
                linestyle=":",
                linewidth=1.0,
                label=f"tau{i + 1} demanded",
            )
            ax.axhline(limit[i], color=_AXIS_COLORS[i], linestyle="--", linewidth=0.8, alpha=0.6)
            ax.axhline(-limit[i], color=_AXIS_COLORS[i], linestyle="--", linewidth=0.8, alpha=0.6)
        ax.legend(loc="upper right", fontsize=8, ncols=2)
    peaks = np.max(np.abs(result.tau), axis=0)
    _title(ax, result, f"Joint torques (peak |tau1| = {peaks[0]:.1f} N m, |tau2| = {peaks[1]:.1f} N m)")
    return fig


def plot_jacobian_determinant(result: SimulationResult, arm: RRArm, *, ax=None):
    """|det J(q(t))| against its largest value l1 l2 and the singularity stop threshold."""
    fig, ax = _axes(ax)
    ax.plot(result.t, np.abs(result.det_j), color="tab:blue", linewidth=1.8, label="|det J| = l1 l2 |sin q2|")
    ax.axhline(arm.l1 * arm.l2, color="0.5", linestyle="--", linewidth=1.0, label="maximum l1 l2 (q2 = 90 deg)")
    threshold = result.settings.singularity_threshold_m2
    ax.axhline(threshold, color="tab:red", linestyle=":", linewidth=1.2, label=f"singularity stop {threshold:g} m^2")
    k = int(np.argmin(np.abs(result.det_j)))
    ax.plot(
        result.t[k],
        abs(result.det_j[k]),
        "v",
        color="tab:red",
        markersize=7,
        label=f"smallest {abs(result.det_j[k]):.3f} m^2 at t = {result.t[k]:.2f} s",
    )
    ax.set_ylim(0.0, arm.l1 * arm.l2 * 1.12)
    ax.set_xlim(result.t[0], result.t[-1])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|det J| [m^2]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    _title(ax, result, "Distance from singularity")
    return fig


def _run_colors(n):
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def plot_comparison_paths(runs, *, ax=None):
    """Tip paths of several runs overlaid, with the first run's reference and workspace.

    Parameters
    ----------
    runs : sequence of ScenarioRun
    ax : matplotlib Axes, optional

    Returns
    -------
    Figure
    """
    fig, ax = _axes(ax, size=(6.6, 6.2))
    first = runs[0]
    duration = first.result.settings.duration_s
    draw_plane(ax, first.scenario.arm, first.scenario.reference, duration=duration)
    for run, color in zip(runs, _run_colors(len(runs))):
        ax.plot(run.result.p[:, 0], run.result.p[:, 1], color=color, linewidth=1.5, label=run.scenario.name, zorder=3)
    ax.plot(
        *first.result.p[0],
        "o",
        markerfacecolor="white",
        markeredgecolor="black",
        markersize=8,
        label="tip start",
        zorder=6,
    )
    # Zoom on what moved (paths and reference) with a margin, keeping the base in view.
    p_ref, _ = reference_path(first.scenario.reference, duration)
    points = np.vstack([p_ref, *(run.result.p for run in runs), [[0.0, 0.0]]])
    low, high = points.min(axis=0), points.max(axis=0)
    centre, half = 0.5 * (low + high), 0.5 * float(np.max(high - low)) + 0.25
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.legend(loc="best", fontsize=8, framealpha=0.9)  # the zoom puts the base in a corner
    ax.set_title("Tip paths")
    return fig


def plot_comparison_errors(runs, *, ax=None):
    """Task error norms |e(t)| of several runs on a log scale, with the verdict's tolerance."""
    fig, ax = _axes(ax, size=(7.4, 4.4))
    floor = 1e-16
    for run, color in zip(runs, _run_colors(len(runs))):
        verdict = "PASS" if run.verdict.passed else "FAIL"
        ax.semilogy(
            run.result.t,
            np.maximum(run.result.error_norm, floor),
            color=color,
            linewidth=1.5,
            label=f"{run.scenario.name} ({verdict})",
        )
    tol = runs[0].verdict.settings.tolerance
    ax.axhline(tol, color="tab:green", linestyle=":", linewidth=1.0, label=f"tolerance {tol:g} m")
    # Down to a decade below the smallest error met (and the tolerance), so runs that stay near a millimetre
    # are not squeezed into the top of a 16-decade axis; exact runs still reach the rounding floor.
    smallest = min(float(np.min(np.maximum(run.result.error_norm, floor))) for run in runs)
    ax.set_ylim(max(floor, min(smallest, tol) / 10.0), 5.0)
    ax.set_xlim(0.0, max(run.result.t[-1] for run in runs))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|e| [m]")
    ax.grid(True, which="major", alpha=0.3)
    # Lower left stays empty: every run starts at the same large error.
    ax.legend(loc="lower left", fontsize=8, ncols=2 if len(runs) > 3 else 1)
    ax.set_title("Tracking error norm")
    return fig


def plot_comparison_torques(runs, *, axes=None):
    """Joint torques of several runs, one panel per joint."""
    if axes is None:
        fig = Figure(figsize=(7.4, 5.6), layout="constrained")
        axes = fig.subplots(2, 1, sharex=True)
    fig = axes[0].figure
    for run, color in zip(runs, _run_colors(len(runs))):
        for i in range(2):
            axes[i].plot(run.result.t, run.result.tau[:, i], color=color, linewidth=1.2, label=run.scenario.name)
    for i in range(2):
        axes[i].set_ylabel(f"tau{i + 1} [N m]")
        axes[i].grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8, ncols=2 if len(runs) > 3 else 1)
    axes[1].set_xlabel("t [s]")
    axes[1].set_xlim(0.0, max(run.result.t[-1] for run in runs))
    axes[0].set_title("Joint torques (applied)")
    return fig


#: The comparison figures: file stem -> function(runs) returning a Figure.
COMPARISON_FIGURES = {
    "compare_tip_paths": plot_comparison_paths,
    "compare_error_norms": plot_comparison_errors,
    "compare_torques": plot_comparison_torques,
}


_METRIC_LABELS = {
    "settling_time_s": "settling time to the tolerance [s]",
    "final_error_m": "final |e| [m]",
    "steady_state_rms_error_m": "steady-state RMS |e| [m]",
    "peak_torque1_n_m": "peak |tau1| [N m]",
    "peak_torque2_n_m": "peak |tau2| [N m]",
    "peak_torque_n_m": "peak |tau| of either joint [N m]",
    "peak_normal_force_n": "peak normal force on the walls [N]",
    "peak_torque_any_n_m": "peak |tau| of any joint [N m]",
    "check_within_joint_limits": "smallest distance from a joint limit [rad]",
}


def _swept_key_label(result, key: str) -> str:
    """A swept key with its unit, as the file states it: "wall_stiffness [N/m]", "model_m2 (relative error)"."""
    if key.startswith(("model_", "plant_")):
        return f"{key} (relative error)"
    unit = result.sweep.unit_of(key)
    return f"{key} [{unit}]" if unit else key


def plot_sweep_heatmap(result, metric: str = "settling_time_s", *, ax=None):
    """A metric over a 2-D grid sweep, one cell per run; runs that never settle are hatched grey.

    Parameters
    ----------
    result : SweepResult
        A grid sweep over exactly two keys.
    metric : str
        A key of ``result.metrics``.

    Returns
    -------
    Figure
    """
    keys = list(result.sweep.grid)
    if len(keys) != 2:
        raise ValueError(f"a heat map needs a grid over two keys, this one has {len(keys)}: {keys}")
    xs, ys = result.sweep.grid[keys[0]], result.sweep.grid[keys[1]]
    from matplotlib.colors import LogNorm

    status = np.asarray(result.metrics["status"]).reshape(len(xs), len(ys)).T
    values = np.asarray(result.metrics[metric], dtype=float).reshape(len(xs), len(ys)).T
    values = np.where(status == "completed", values, np.nan)  # a stopped run has no meaningful metric
    fig, ax = _axes(ax, size=(7.0, 5.2))
    masked = np.ma.masked_invalid(values)
    # Errors [m] span many decades: a log colour scale; times and torques [N m]: linear.
    norm = (
        LogNorm(vmin=max(float(masked.min()), 1e-16), vmax=float(masked.max()))
        if metric.endswith("_m") and not metric.endswith("_n_m") and masked.count() and masked.max() > 0
        else None
    )
    same = masked.count() and float(masked.max() - masked.min()) <= 1e-9 * max(float(abs(masked).max()), 1e-300)
    if same:  # one value everywhere (a key the metric does not depend on): one colour, not a scale of round-off
        from matplotlib.colors import Normalize

        middle = float(masked.mean())
        norm = Normalize(vmin=middle - max(abs(middle), 1.0), vmax=middle + max(abs(middle), 1.0))
    mesh = ax.pcolormesh(
        np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5, masked, cmap="viridis", shading="flat", norm=norm
    )
    ax.set_facecolor("0.85")
    stopped_text = {"singularity": "singular", "diverged": "diverged"}
    for i in range(len(xs)):
        for j in range(len(ys)):
            v = values[j, i]
            text = stopped_text.get(str(status[j, i])) or ("never" if not np.isfinite(v) else f"{v:.3g}")
            light = np.isfinite(v) and (mesh.norm(v) < 0.6)
            ax.text(i, j, text, ha="center", va="center", fontsize=7, color="white" if light else "black")
    ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
    ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys])
    ax.set_xlabel(_swept_key_label(result, keys[0]))
    ax.set_ylabel(_swept_key_label(result, keys[1]))
    if same:
        note = f"every run the same, {float(masked.mean()):.6g}: this metric does not depend on the keys varied"
    elif masked.count():
        bar = fig.colorbar(mesh, ax=ax, label=_METRIC_LABELS.get(metric, metric))
        if norm is None:
            bar.formatter.set_useOffset(False)  # the values themselves, not an offset and their differences
        note = "grey: never settled, or the run stopped (singular or diverged)"
    else:  # a colour scale of nothing would only mislead
        note = (
            f"no run has a value: none settled to {result.sweep.base.verification.tolerance:g} m, or every run stopped"
        )
    ax.set_title(f"{_METRIC_LABELS.get(metric, metric)}, {result.n_runs} runs\n{note}")
    return fig


def plot_sweep_envelope(result, *, ax=None):
    """Error-norm envelope of a Monte Carlo sweep: median and 5-95 % and 25-75 % bands over time."""
    fig, ax = _axes(ax, size=(7.4, 4.4))
    envelope = result.error_envelope()  # what the sweep's error_envelope.csv holds
    bands = [envelope[name] for name in ("p05_m", "p25_m", "median_m", "p75_m", "p95_m")]
    ax.fill_between(result.t, bands[0], bands[4], color="tab:blue", alpha=0.2, label="5-95 %")
    ax.fill_between(result.t, bands[1], bands[3], color="tab:blue", alpha=0.4, label="25-75 %")
    ax.semilogy(result.t, bands[2], color="tab:blue", linewidth=1.8, label="median")
    tol = result.sweep.base.verification.tolerance
    ax.axhline(tol, color="tab:green", linestyle=":", linewidth=1.0, label=f"tolerance {tol:g} m")
    # Down to a decade below the lowest band (and the tolerance), not to double-precision noise.
    # (its 1st percentile over time: a run that starts on the reference has |e(0)| = 0, which is no level).
    ax.set_ylim(max(1e-16, min(float(np.nanpercentile(bands[0], 1.0)), tol) / 10.0), 5.0)
    ax.set_xlim(result.t[0], result.t[-1])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|e| [m]")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    runs = "Monte Carlo runs" if result.sweep.kind == "monte_carlo" else "runs of the grid"
    ax.set_title(f"Tracking error over {result.n_runs} {runs}")
    return fig


def plot_sweep_line(result, metric: str = "settling_time_s", *, ax=None):
    """A metric against the single swept key of a 1-D grid sweep."""
    (key,) = list(result.sweep.grid)
    fig, ax = _axes(ax)
    ax.plot(result.parameters[key], result.metrics[metric], "o-", color="tab:blue")
    ax.set_xlabel(_swept_key_label(result, key))
    ax.set_ylabel(_METRIC_LABELS.get(metric, metric))
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{_METRIC_LABELS.get(metric, metric)} against {key}")
    return fig


def plot_adaptation(result: SimulationResult, energy=None, *, axes=None):
    """An adaptive run: each estimate relative to the plant's value, and V with V(0) minus the dissipated energy.

    Parameters
    ----------
    result : SimulationResult
        With ``controller_state`` (the estimates pi_hat) and ``arm`` (the plant).
    energy : rrarm.analysis.adaptive.EnergyBalance, optional
        V(t) and the dissipated energy; the lower panel is left out without it.
    axes : sequence of two Axes, optional

    Returns
    -------
    Figure
    """
    from ..model.regressor import BASE_PARAMETERS, base_parameters

    if axes is None:
        fig = Figure(figsize=(7.0, 6.0), layout="constrained")
        axes = fig.subplots(2 if energy is not None else 1, 1, sharex=True, squeeze=False)[:, 0]
    fig = axes[0].figure
    truth = base_parameters(result.arm)
    scale = np.where(np.abs(truth) > 0, np.abs(truth), 1.0)
    relative = 100.0 * (result.controller_state - truth) / scale
    ax = axes[0]
    for j, name in enumerate(BASE_PARAMETERS):
        ax.plot(result.t, relative[:, j], linewidth=1.2, color=f"C{j}", label=name + ("" if truth[j] else " (true 0)"))
    ax.axhline(0.0, **_REF_STYLE, label="plant's value")
    # The first instants can swing far (a large initial error); the limits follow the rest of the run.
    settled = relative[result.t >= 0.05 * result.t[-1]]
    low, high = (min(-20.0, float(settled.min())), max(20.0, float(settled.max()))) if settled.size else (-100.0, 100.0)
    ax.set_ylim(low - 0.05 * (high - low), high + 0.05 * (high - low))
    ax.set_ylabel("estimate - plant [% of plant]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7, ncols=5)
    note = " (a true 0: the estimate itself, in SI units x 100)" if np.any(truth == 0) else ""
    _title(ax, result, "Parameter estimates against the plant's" + note)
    if energy is not None:
        ax = axes[1]
        ax.plot(energy.t, energy.lyapunov_j, color="tab:blue", linewidth=2.2, alpha=0.6, label="V(t)")
        ax.plot(
            energy.t,
            energy.lyapunov_j[0] - energy.dissipated_j,
            color="black",
            linewidth=0.9,
            linestyle=(0, (4, 2)),
            label="V(0) - dissipated energy",
        )
        ax.set_yscale("log")
        ax.set_ylabel("V [J]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
        ax.set_title(f"Lyapunov function and energy balance (largest mismatch {energy.relative_residual:.1e} V(0))")
    axes[-1].set_xlabel("t [s]")
    axes[-1].set_xlim(result.t[0], result.t[-1])
    return fig
