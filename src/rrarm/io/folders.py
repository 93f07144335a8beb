"""Write a run's folder, the demo's index, a comparison and a sweep: all or nothing.

Everything is written into a hidden temporary folder beside the target and
swapped in only when complete (:mod:`.atomic`), so an interrupted or failing
write never leaves a half-overwritten result: the earlier folder stays as it was.
"""

from __future__ import annotations

import json
import time
import textwrap
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from ..kinds.references import reference_kind
from ..studies.experiment import ScenarioRun
from ..viz.animation import frame_count, render_animation
from ..viz.contact_figures import plot_contact, plot_manipulability
from ..viz.figures import (
    COMPARISON_FIGURES,
    plot_adaptation,
    plot_jacobian_determinant,
    plot_joint_angles,
    plot_joint_rates,
    plot_joint_torques,
    plot_sweep_envelope,
    plot_sweep_heatmap,
    plot_sweep_line,
    plot_tip_coordinates,
    plot_tip_path,
    plot_tracking_error,
)
from .atomic import atomic_directory, write_text_atomically
from .case_time import record_animation, record_folder
from .columns import write_columns
from .documents import (
    case_label,
    comparison_columns,
    comparison_provenance,
    comparison_markdown,
    comparison_rows,
    metrics_document,
    run_provenance,
    scenario_text,
    sweep_label,
    sweep_provenance,
)
from .provenance import PROVENANCE_FILE, write_provenance

__all__ = [
    "write_run",
    "write_index",
    "write_comparison",
    "write_sweep",
    "write_runs_table",
    "animation_problem",
    "ANIMATION_FORMATS",
    "FIGURE_FUNCTIONS",
    "MAX_ANIMATION_FRAMES",
]

#: Formats accepted by ``--format``, and what each writes.
ANIMATION_FORMATS = {"mp4": ("mp4",), "gif": ("gif",), "both": ("mp4", "gif")}


#: The figures a run writes: file stem -> function(run) returning a Figure.
FIGURE_FUNCTIONS = {
    "tip_path": lambda run: plot_tip_path(run.result, run.scenario.arm, run.scenario.reference),
    "tip_coordinates": lambda run: plot_tip_coordinates(run.result),
    "tracking_error": lambda run: plot_tracking_error(run.result, run.verdict),
    "joint_angles": lambda run: plot_joint_angles(run.result),
    "joint_rates": lambda run: plot_joint_rates(run.result),
    "joint_torques": lambda run: plot_joint_torques(run.result),
    "jacobian_determinant": lambda run: plot_jacobian_determinant(run.result, run.scenario.arm),
}
#: The figures only some runs write: file stem -> (whether the run has it, function(run) returning a Figure).
OPTIONAL_FIGURE_FUNCTIONS = {
    # The adaptive laws' estimates (another law's state, a force integral or a compliant frame, is no estimate).
    "adaptation": (
        lambda run: run.controller.estimates_parameters,
        lambda run: plot_adaptation(run.result, run.energy),
    ),
    "contact": (lambda run: run.result.contact is not None, lambda run: plot_contact(run.result, _contact_theory(run))),
    "manipulability": (
        lambda run: run.result.contact is not None,
        lambda run: plot_manipulability(run.result, run.scenario.plant),
    ),
}


def _contact_theory(run: ScenarioRun):
    """The kind's theory of the contact force on this run, where it has one and the run completed."""
    theory = run.scenario.controller.kind.theory.contact_force
    if theory is None or not run.result.success:
        return None
    return theory(run.scenario, run.controller, run.result)


def _caption(fig, label: str) -> None:
    """Head ``fig`` with the case's caption, as every figure of a folder is headed."""
    # "; " splits the caption in lines, and a line longer than the figure wraps, so none is clipped.
    width = int(fig.get_figwidth() * 15)  # characters of 8.5 pt that fit across the figure
    lines = [textwrap.fill(part, width) for part in label.split("; ")]
    fig.suptitle("\n".join(lines), fontsize=8.5, color="0.35", x=0.01, ha="left")


#: Most frames one animation may have: 12 minutes of video at 25 fps (rendered at about 100 frames/s).
MAX_ANIMATION_FRAMES = 18_000


def animation_problem(scenario) -> str | None:
    """Why a scenario's animation would be too long to render, naming the key, or None.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    str or None
    """
    a = scenario.animation
    frames = frame_count(scenario.simulation.duration, fps=a.fps, speed=a.speed)
    if frames <= MAX_ANIMATION_FRAMES:
        return None
    return (
        f"{scenario.source or scenario.name}: [animation].speed: {scenario.simulation.duration:g} s at {a.fps} fps "
        f"and speed {a.speed:g} is {frames:,} frames (about {frames / 100 / 60:.0f} min to render); an animation "
        f"has at most {MAX_ANIMATION_FRAMES:,}: raise speed (simulated s per video s), or run with --no-animation"
    )


def write_run(
    run: ScenarioRun,
    out_dir,
    *,
    animation_formats: Sequence[str] = ("mp4", "gif"),
    progress: Callable[[int, int], None] | None = None,
    command: str = "",
) -> list[Path]:
    """Write every file of a run into ``out_dir``, replacing it only when all are written.

    Files: ``timeseries.csv``, ``control_log.csv`` (sampled-data control
    only: the controller's grid), each with its data dictionary
    (``timeseries.columns.json``), ``metrics.json``, ``result.npz`` (every
    array bit for bit), ``scenario.toml`` (the scenario as it ran, where it
    was read from a file), ``provenance.json``, one PNG per entry of
    :data:`FIGURE_FUNCTIONS`, ``animation.<fmt>`` for each of
    ``animation_formats`` (none if empty), and ``report.html``, which
    embeds all of them.

    Parameters
    ----------
    run : ScenarioRun
    out_dir : str or Path
    animation_formats : sequence of {"mp4", "gif"}
    progress : callable, optional
        ``progress(frames_done, frames_total)`` while the animation renders.
    command : str
        The command line that produced the run, quoted in the report.

    Returns
    -------
    list of Path
        The files written, under their final folder.
    """
    from .report import render_report

    out_dir = Path(out_dir)
    names = []
    clock, animating = time.perf_counter(), 0.0
    with atomic_directory(out_dir) as tmp:
        run.result.to_csv(tmp / "timeseries.csv")
        names.append("timeseries.csv")
        if run.result.control is not None:
            run.result.control.to_csv(tmp / "control_log.csv")
            names.append("control_log.csv")
        document = metrics_document(run)
        with open(tmp / "metrics.json", "w") as f:
            json.dump(document, f, indent=2, allow_nan=False)
            f.write("\n")
        names.append("metrics.json")
        names.append(write_columns(tmp, "timeseries.csv", run.result.columns))
        if run.result.control is not None:
            names.append(write_columns(tmp, "control_log.csv", run.result.control.columns))
        # Every array bit for bit, and the scenario that ran: what rrarm.load_run reads the run back from.
        run.result.to_npz(tmp / "result.npz")
        names.append("result.npz")
        text = scenario_text(run.scenario)
        if text is not None:
            (tmp / "scenario.toml").write_text(text, encoding="utf-8")
            names.append("scenario.toml")
        write_provenance(tmp, run_provenance(run, command=command or None, scenario_toml=text))
        names.append(PROVENANCE_FILE)
        label = case_label(run)
        figures = {
            **FIGURE_FUNCTIONS,
            **{stem: make for stem, (applies, make) in OPTIONAL_FIGURE_FUNCTIONS.items() if applies(run)},
        }
        for stem, make_figure in figures.items():
            fig = make_figure(run)
            _caption(fig, label)
            fig.savefig(tmp / f"{stem}.png", dpi=100)
            names.append(f"{stem}.png")
        if animation_formats:
            a = run.scenario.animation
            animation_clock = time.perf_counter()
            outputs = [(fmt, tmp / f"animation.{fmt}") for fmt in animation_formats]
            title = label
            render_animation(
                run.result,
                run.scenario.arm,
                run.scenario.reference,
                outputs,
                fps=a.fps,
                speed=a.speed,
                width_px=a.width_px,
                height_px=a.height_px,
                trace=a.trace,
                ellipses=a.ellipses,
                title=title,
                progress=progress,
            )
            animating = time.perf_counter() - animation_clock
            frames = frame_count(run.scenario.simulation.duration, fps=a.fps, speed=a.speed)
            record_animation(animation_formats, frames, animating)  # for the next quoted time
            names.extend(f"animation.{fmt}" for fmt in animation_formats)
        # json round trip: the report shows exactly what metrics.json says.
        report = render_report(run, tmp, command=command, document=json.loads(json.dumps(document)))
        (tmp / "report.html").write_text(report, encoding="utf-8")
        names.append("report.html")
    record_folder(time.perf_counter() - clock - animating)
    return [out_dir / name for name in names]


def _thumbnail(folder: Path) -> Path:
    """A run folder's figure for an index: a two-link run's tracking error, else an n-link run's figure."""
    tracking = folder / "tracking_error.png"
    return tracking if tracking.exists() else folder / "redundant_run.png"


def write_index(root, runs, *, title: str | None = None) -> Path:
    """Write ``root/index.html`` linking the reports of runs written to ``root/<name>/``.

    Parameters
    ----------
    root : str or Path
    runs : sequence of ScenarioRun
    title : str, optional
        The page's title (default: the demo's).

    Returns
    -------
    Path
    """
    from .report import render_index

    root = Path(root)
    entries = [
        {
            "name": run.scenario.name,
            "href": f"{run.scenario.name}/report.html",
            "verdict": "PASS" if run.verdict.passed else "FAIL",
            "description": run.scenario.description,
            "thumbnail": _thumbnail(root / run.scenario.name),
        }
        for run in runs
    ]
    path = root / "index.html"
    write_text_atomically(path, render_index(entries) if title is None else render_index(entries, title=title))
    return path


def write_comparison_files(runs, folder) -> list[str]:
    """Write the overlaid figures and the metrics table (CSV, Markdown, JSON) of several runs into ``folder``.

    Returns
    -------
    list of str
        The names written.
    """
    import csv

    folder = Path(folder)
    rows = comparison_rows(runs)
    with open(folder / "metrics.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow([k for k, _ in comparison_columns(runs)])
        writer.writerows([[repr(v) if isinstance(v, float) else v for v in row.values()] for row in rows])
    (folder / "metrics.md").write_text(comparison_markdown(runs))
    with open(folder / "runs.json", "w") as f:
        json.dump([metrics_document(run) for run in runs], f, indent=2, allow_nan=False)
        f.write("\n")
    names = ["metrics.csv", "metrics.md", "runs.json"]
    names.append(write_columns(folder, "metrics.csv", [k for k, _ in comparison_columns(runs)]))
    write_provenance(folder, comparison_provenance(runs))
    names.append(PROVENANCE_FILE)
    for stem, make_figure in COMPARISON_FIGURES.items():
        make_figure(runs).savefig(folder / f"{stem}.png", dpi=100)
        names.append(f"{stem}.png")
    return names


def write_comparison(runs, out_dir) -> list[Path]:
    """Write the overlaid figures and the metrics table (CSV, Markdown) of several runs, all or nothing.

    Parameters
    ----------
    runs : sequence of ScenarioRun
    out_dir : str or Path

    Returns
    -------
    list of Path
    """
    out_dir = Path(out_dir)
    with atomic_directory(out_dir) as tmp:
        names = write_comparison_files(runs, tmp)
    return [out_dir / name for name in names]


def _write_parquet(header, rows, path) -> bool:
    """The table as Parquet, one typed column per header entry; False (nothing written) without pyarrow."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return False
    pq.write_table(pa.table({name: [row[k] for row in rows] for k, name in enumerate(header)}), path)
    return True


def _wall_sweep_figures(result) -> dict:
    """A sweep of a base with walls: the force loop's stability map where it applies, a Monte Carlo's contact
    forces, else the peak force over the grid."""
    from ..viz.force_sweep_figures import draws_force_stability, plot_force_stability_map
    from ..viz.wall_sweep_figures import draws_wall_monte_carlo, plot_wall_monte_carlo

    if draws_force_stability(result):
        return {"force_loop_stability": plot_force_stability_map(result)}
    if draws_wall_monte_carlo(result):
        return {"contact_forces": plot_wall_monte_carlo(result)}
    if len(result.sweep.grid) == 2:
        return {"heatmap_peak_normal_force": plot_sweep_heatmap(result, "peak_normal_force_n")}
    if len(result.sweep.grid) == 1:
        return {"peak_normal_force": plot_sweep_line(result, "peak_normal_force_n")}
    return {}


def write_runs_table(path, header, rows) -> None:
    """Write a table of runs as CSV: the header, then each row, floats as their repr (they read back exactly).

    Parameters
    ----------
    path : str or Path
    header : sequence of str
    rows : sequence of sequence
        One per run, in the header's order.
    """
    import csv

    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows([[repr(v) if isinstance(v, float) else v for v in row] for row in rows])


def write_sweep(result, out_dir) -> list[Path]:
    """Write a sweep's per-run table (runs.csv), summary.json and figures, all or nothing.

    The table is also written as runs.parquet (typed columns, a fraction of
    the CSV's size for large sweeps) when pyarrow is installed
    (``pip install 'rrarm[parquet]'``). Figures: a heat map of the settling
    time and of the steady-state RMS error for a 2-D grid, the metric against
    the key for a 1-D grid, the error-norm envelope for Monte Carlo.
    """
    import csv

    out_dir = Path(out_dir)
    names = ["runs.csv", "summary.json"]
    with atomic_directory(out_dir) as tmp:
        header, rows = result.table()
        write_runs_table(tmp / "runs.csv", header, rows)
        names.append(write_columns(tmp, "runs.csv", header, check_units=result.check_units))
        write_provenance(tmp, sweep_provenance(result))
        names.append(PROVENANCE_FILE)
        if _draws_envelope(result):  # its quantile curves as data, beside the figure that draws them
            envelope = result.error_envelope()
            with open(tmp / "error_envelope.csv", "w", newline="") as f:
                writer = csv.writer(f)
                writer.writerow(list(envelope))
                writer.writerows([[repr(v) for v in row] for row in np.column_stack(list(envelope.values())).tolist()])
            names += ["error_envelope.csv", write_columns(tmp, "error_envelope.csv", list(envelope))]
        if _write_parquet(header, rows, tmp / "runs.parquet"):
            names.append("runs.parquet")
        with open(tmp / "summary.json", "w") as f:
            json.dump(result.summary(), f, indent=2, allow_nan=False)
            f.write("\n")
        figures = {}
        if result.sweep.identify is not None:
            from ..viz.identification_figures import plot_identification_spread

            figures["identification"] = plot_identification_spread(result)
        if result.sweep.base.environment is not None:  # a base with walls: no tracking metrics, the contact's
            figures = _wall_sweep_figures(result)
        elif _draws_envelope(result):
            figures["error_envelope"] = plot_sweep_envelope(result)
        elif len(result.sweep.grid) == 2:
            figures["heatmap_settling_time"] = plot_sweep_heatmap(result, "settling_time_s")
            figures["heatmap_steady_state_rms"] = plot_sweep_heatmap(result, "steady_state_rms_error_m")
            figures["heatmap_peak_torque"] = plot_sweep_heatmap(result, "peak_torque_n_m")
        elif len(result.sweep.grid) == 1:
            figures["settling_time"] = plot_sweep_line(result, "settling_time_s")
        label = sweep_label(result)
        for stem, fig in figures.items():
            _caption(fig, label)
            fig.savefig(tmp / f"{stem}.png", dpi=100)
            names.append(f"{stem}.png")
    return [out_dir / name for name in names]


def _draws_envelope(result) -> bool:
    """Whether a sweep has an error envelope: a batch Monte Carlo of a reference that is a tracking task."""
    return (
        result.sweep.base.environment is None
        and result.sweep.kind == "monte_carlo"
        and reference_kind(result.sweep.base.reference).theory.tracking
    )
