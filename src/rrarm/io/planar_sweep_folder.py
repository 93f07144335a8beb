"""The folder of a grid over an n-link base (:class:`rrarm.studies.planar_sweep.PlanarSweepResult`), all or nothing.

``runs.csv`` (one row per point: its values, ``verdict``, ``failed_checks``, one ``check_<name>`` column per check
of the law, the tracking metrics) with its data dictionary, ``summary.json`` (how many runs passed each check,
the metrics' quantiles), ``provenance.json``, ``error_envelope.png`` (|e| over the runs) and, for a grid of one
or two keys, the settling time against the key or as a heat map.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .atomic import atomic_directory
from .columns import write_columns
from .folders import _caption, write_runs_table
from .provenance import PROVENANCE_FILE, input_file, provenance_document, write_provenance

__all__ = ["write_planar_sweep"]


def _provenance(result) -> dict:
    from ..config.scenario import source_file

    inputs = []
    for role, source in (("sweep file", result.sweep.source), ("base scenario file", result.sweep.base.source)):
        path = source_file(source)
        if path is not None:
            inputs.append(input_file(role, path))
    return provenance_document("sweep", inputs=inputs, seeds={}, started=result.started, finished=result.finished)


def write_planar_sweep(result, out_dir) -> list[Path]:
    """Write an n-link grid's table, summary, provenance and figures into ``out_dir``, replacing it only whole.

    Parameters
    ----------
    result : PlanarSweepResult
    out_dir : str or Path

    Returns
    -------
    list of Path
        The files written, under their final folder.
    """
    from ..viz.figures import plot_sweep_envelope, plot_sweep_heatmap, plot_sweep_line

    out_dir = Path(out_dir)
    names = ["runs.csv", "summary.json"]
    with atomic_directory(out_dir) as tmp:
        header, rows = result.table()
        write_runs_table(tmp / "runs.csv", header, rows)
        names.append(write_columns(tmp, "runs.csv", header, check_units=result.tally.units))
        with open(tmp / "summary.json", "w") as f:
            json.dump(result.summary(), f, indent=2, allow_nan=False)
            f.write("\n")
        write_provenance(tmp, _provenance(result))
        names.append(PROVENANCE_FILE)
        figures = {"error_envelope": plot_sweep_envelope(result)}
        grid = list(result.sweep.grid)
        # What a redundant arm's keys change: the tip's settling (the task's gains), the torque the spare joints
        # cost, and how near a joint comes to its limit (an arm with limits).
        metrics = ["settling_time_s", "peak_torque_any_n_m"]
        if np.any(np.isfinite(np.asarray(result.metrics.get("check_within_joint_limits", []), dtype=float))):
            metrics.append("check_within_joint_limits")
        for metric in metrics:
            stem = metric.removeprefix("check_").removesuffix("_s").removesuffix("_any_n_m")
            if len(grid) == 2:
                figures[f"heatmap_{stem}"] = plot_sweep_heatmap(result, metric)
            elif len(grid) == 1:
                figures[stem] = plot_sweep_line(result, metric)
        base = result.sweep.base
        drawn = result.sweep.draws
        varying = (
            f"{result.n_runs} runs varying {', '.join(grid)}"
            if drawn is None
            else f"{result.n_runs} Monte Carlo draws (seed {result.sweep.seed}) of "
            + ", ".join(sorted({k.rsplit("_", 1)[0] if k.startswith("model_") else k for k in drawn}))
        )
        label = (
            f"sweep {result.sweep.name}: {varying}; base {base.name}: {base.arm.n} links, {base.plane} plane, "
            f"{base.controller.kind.title}"
        )
        for stem, fig in figures.items():
            _caption(fig, label)
            fig.savefig(tmp / f"{stem}.png", dpi=100)
            names.append(f"{stem}.png")
    return [out_dir / name for name in names]
