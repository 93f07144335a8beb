"""The comparison of n-link runs (``rrarm compare`` of scenarios of 3 to 7 links): one table, one figure.

Beside each run's own folder (:mod:`rrarm.io.planar_folder`), the comparison's ``metrics.csv`` (with its data
dictionary), ``metrics.md`` and ``runs.json`` hold one row per run: its verdict and the checks it failed, the tip's
settling and errors, the largest torque, what the spare joints did (the self-motion's largest kinetic energy, the
smallest manipulability, the joints' smallest distance from their limits); ``compare_redundancy.png`` overlays
the runs (:func:`rrarm.viz.planar_figures.plot_planar_comparison`).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from .columns import write_columns
from .planar_folder import planar_metrics_document
from .provenance import PROVENANCE_FILE, input_file, provenance_document, write_provenance

__all__ = [
    "PLANAR_COMPARISON_COLUMNS",
    "planar_comparison_rows",
    "planar_comparison_markdown",
    "write_planar_comparison_files",
]

#: The comparison's columns: name -> (header, unit, meaning).
PLANAR_COMPARISON_COLUMNS = {
    "name": ("scenario", "", "the scenario's name"),
    "controller": ("controller", "", "its controller kind"),
    "compensation": ("compensation", "", "the task's resolution on the joints ([controller.redundancy])"),
    "verdict": ("verdict", "", "PASS when every check the law's theory supports passed"),
    "failed_checks": ("failed checks", "", "the checks that failed, space-separated"),
    "settling_time_s": ("settling time [s]", "s", "when |e| entered the tolerance for good (inf: never)"),
    "steady_state_rms_error_m": ("steady RMS |e| [m]", "m", "RMS of |e| over the steady-state window"),
    "final_error_m": ("final |e| [m]", "m", "|e| at the end of the run"),
    "peak_torque_any_n_m": ("peak |tau| [N m]", "N m", "the largest torque of any joint"),
    "peak_self_motion_energy_j": ("peak self-motion [J]", "J", "largest q'^T B q'/2 - p'^T Lambda p'/2"),
    "min_manipulability_m2": ("min sqrt(det J J^T) [m^2]", "m^2", "the smallest manipulability met"),
    "min_joint_limit_margin_rad": (
        "min limit margin [rad]",
        "rad",
        "the joints' smallest distance from their limits (< 0: beyond one; empty: no limits)",
    ),
    "status": ("status", "", "completed, or why the run stopped"),
}


def planar_comparison_rows(runs) -> list[dict]:
    """One row of :data:`PLANAR_COMPARISON_COLUMNS` per run, SI units, None where a figure does not apply.

    Parameters
    ----------
    runs : sequence of PlanarScenarioRun

    Returns
    -------
    list of dict
    """
    rows = []
    for run in runs:
        profile, m = run.profile, run.verdict.loop
        limited = run.result.arm.joint_limits is not None
        rows.append(
            {
                "name": run.scenario.name,
                "controller": run.scenario.controller.type,
                "compensation": getattr(run.controller, "compensation", "joint path"),
                "verdict": run.verdict.label,
                "failed_checks": " ".join(run.verdict.failed_checks),
                "settling_time_s": m.settling_time_s,
                "steady_state_rms_error_m": m.steady_state_rms_error_m,
                "final_error_m": m.final_error_m,
                "peak_torque_any_n_m": float(max(m.peak_torque_n_m)),
                "peak_self_motion_energy_j": float(np.max(profile.self_motion_energy)),
                "min_manipulability_m2": float(np.min(profile.manipulability)),
                "min_joint_limit_margin_rad": float(np.min(profile.limit_margin)) if limited else None,
                "status": run.result.status,
            }
        )
    return rows


def _cell(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return "never" if math.isinf(value) else f"{value:.3g}"
    return str(value).replace("|", "\\|")


def planar_comparison_markdown(runs) -> str:
    """The comparison table as GitHub-flavoured Markdown.

    Parameters
    ----------
    runs : sequence of PlanarScenarioRun

    Returns
    -------
    str
    """
    headers = [header.replace("|", "\\|") for header, _, _ in PLANAR_COMPARISON_COLUMNS.values()]
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    for row in planar_comparison_rows(runs):
        lines.append("| " + " | ".join(_cell(row[key]) for key in PLANAR_COMPARISON_COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def write_planar_comparison_files(runs, folder) -> list[str]:
    """Write the comparison's table (CSV with its data dictionary, Markdown, JSON), provenance and figure.

    Parameters
    ----------
    runs : sequence of PlanarScenarioRun
    folder : str or Path
        Inside the comparison's folder being written whole.

    Returns
    -------
    list of str
        The names written.
    """
    from ..config.scenario import source_file
    from ..viz.planar_figures import plot_planar_comparison

    folder = Path(folder)
    rows = planar_comparison_rows(runs)
    with open(folder / "metrics.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(list(PLANAR_COMPARISON_COLUMNS))
        writer.writerows([[repr(v) if isinstance(v, float) else v for v in row.values()] for row in rows])
    (folder / "metrics.md").write_text(planar_comparison_markdown(runs))
    with open(folder / "runs.json", "w") as f:
        json.dump([planar_metrics_document(run) for run in runs], f, indent=2, allow_nan=False)
        f.write("\n")
    descriptions = {key: (unit, meaning) for key, (_, unit, meaning) in PLANAR_COMPARISON_COLUMNS.items()}
    names = ["metrics.csv", "metrics.md", "runs.json"]
    names.append(write_columns(folder, "metrics.csv", list(PLANAR_COMPARISON_COLUMNS), descriptions=descriptions))
    files = dict.fromkeys(p for p in (source_file(r.scenario.source) for r in runs) if p is not None)
    starts = [r.started for r in runs if r.started is not None]
    document = provenance_document(
        "compare", inputs=[input_file("scenario file", p) for p in files], seeds={}, started=min(starts, default=None)
    )
    write_provenance(folder, document)
    names.append(PROVENANCE_FILE)
    entries = [(run.scenario.name, run.result, run.verdict, run.profile) for run in runs]
    arms = {run.scenario.arm.n for run in runs}
    title = f"rrarm compare: {len(runs)} runs of {'/'.join(map(str, sorted(arms)))} links"
    plot_planar_comparison(entries, title).savefig(folder / "compare_redundancy.png", dpi=100)
    names.append("compare_redundancy.png")
    return names
