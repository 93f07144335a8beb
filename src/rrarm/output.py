"""Write a run's files: time series, metrics, figures, animation; all or nothing.

Everything is written into a hidden temporary folder beside the target and
swapped in only when complete, so an interrupted or failing write never
leaves a half-overwritten result: the earlier folder stays as it was.
"""

from __future__ import annotations

import json
import math
import os
import platform
import shutil
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from .experiment import ScenarioRun

__all__ = [
    "write_run",
    "write_index",
    "write_text_atomically",
    "scenario_summary",
    "case_label",
    "atomic_directory",
    "ANIMATION_FORMATS",
    "comparison_rows",
    "comparison_markdown",
    "write_comparison",
    "write_sweep",
    "COMPARISON_COLUMNS",
]

#: Formats accepted by ``--format``, and what each writes.
ANIMATION_FORMATS = {"mp4": ("mp4",), "gif": ("gif",), "both": ("mp4", "gif")}


def _deg(values):
    return [round(math.degrees(v), 12) for v in values]


def _arm_dict(arm) -> dict:
    return {k: getattr(arm, k) for k in ("l1", "l2", "r1", "r2", "m1", "m2", "iz1", "iz2", "g")}


def _reference_dict(reference) -> dict:
    """A reference's type and parameters, JSON-ready (tuples become lists)."""
    import dataclasses

    out = {"type": type(reference).__name__}
    if dataclasses.is_dataclass(reference):
        for f in dataclasses.fields(reference):
            value = getattr(reference, f.name)
            out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


CONTROLLER_TITLES = {
    "operational_space": "operational-space feedback linearization",
    "joint_computed_torque": "joint-space computed torque",
    "operational_pd": "Jacobian-transpose PD + gravity compensation",
    "joint_pd": "joint PD + gravity compensation",
}


def scenario_summary(run: ScenarioRun) -> dict:
    """The scenario as plain JSON data: arm, plane, initial state, reference, controller, loop, settings."""
    s = run.scenario
    ctrl = run.controller
    c = s.controller
    controller = {
        "type": c.type,
        "kp": list(ctrl.kp),
        "kd": list(ctrl.kd),
        "singularity_policy": c.singularity_policy,
        "damping_m": c.damping,
        "rate_hz": c.rate,
        "torque_limit_n_m": None if c.torque_limit is None else list(c.torque_limit),
        "model": _arm_dict(s.arm_hat),
        "model_is_plant": s.arm_hat == s.plant,
    }
    if hasattr(ctrl, "natural_frequency"):
        controller.update(natural_frequency_rad_s=list(ctrl.natural_frequency), damping_ratio=list(ctrl.damping_ratio))
    if hasattr(ctrl, "elbow"):
        controller["elbow"] = ctrl.elbow
    noise = None
    if s.noise is not None:
        noise = {"q_std_rad": list(s.noise.q_std), "qd_std_rad_s": list(s.noise.qd_std), "seed": s.noise.seed}
    return {
        "name": s.name,
        "description": s.description,
        "source": s.source,
        "plane": s.plane,
        "arm": _arm_dict(s.arm),
        "arm_lumped": {"alpha": s.arm.alpha, "beta": s.arm.beta, "delta": s.arm.delta},
        "payload": {"mass_kg": s.payload_mass, "known_to_controller": s.payload_known},
        "initial": {"q_rad": list(s.q0), "q_deg": _deg(s.q0), "qd_rad_s": list(s.qd0)},
        "reference": _reference_dict(s.reference),
        "controller": controller,
        "noise": noise,
        "simulation": {"duration_s": s.simulation.duration, **s.simulation.options(),
                       "singularity_threshold": s.singularity_threshold},  # fmt: skip
    }


def case_label(run: ScenarioRun) -> str:
    """A one-line caption naming the case, e.g. "vertical: vertical plane, g = 9.81 m/s^2; ..., wn = 5 rad/s, zeta = 1"."""
    s = run.scenario
    gravity = f", g = {s.arm.g:g} m/s^2" if s.arm.g > 0 else ", no gravity"
    ctrl = run.controller
    if hasattr(ctrl, "natural_frequency"):
        wn, zeta = ctrl.natural_frequency, ctrl.damping_ratio
        if wn[0] == wn[1] and zeta[0] == zeta[1]:
            gains = f"wn = {wn[0]:g} rad/s, zeta = {zeta[0]:g}"
        else:
            gains = f"wn = ({wn[0]:.3g}, {wn[1]:.3g}) rad/s, zeta = ({zeta[0]:.3g}, {zeta[1]:.3g})"
    else:
        gains = f"kp = ({ctrl.kp[0]:g}, {ctrl.kp[1]:g}), kd = ({ctrl.kd[0]:g}, {ctrl.kd[1]:g})"
    loop = []
    if s.controller.rate is not None:
        loop.append(f"{s.controller.rate:g} Hz")
    if s.controller.torque_limit is not None:
        loop.append(f"|tau| <= {s.controller.torque_limit[0]:g}, {s.controller.torque_limit[1]:g} N m")
    if s.arm_hat != s.plant:
        loop.append("model mismatch")
    if s.noise is not None:
        loop.append("noisy sensors")
    extra = f" [{', '.join(loop)}]" if loop else ""
    return f"{s.name}: {s.plane} plane{gravity}; {CONTROLLER_TITLES[s.controller.type]}, {gains}{extra}"


def _metrics_document(run: ScenarioRun) -> dict:
    import matplotlib
    import numpy
    import scipy

    from . import __version__

    return {
        **run.verdict.to_dict(),
        "scenario": scenario_summary(run),
        "simulation": {
            "success": run.result.success,
            "status": run.result.status,
            "message": run.result.message,
            "samples": int(run.result.t.size),
            "function_evaluations": run.result.settings.get("nfev"),
        },
        "software": {
            "rrarm": __version__,
            "python": platform.python_version(),
            "numpy": numpy.__version__,
            "scipy": scipy.__version__,
            "matplotlib": matplotlib.__version__,
        },
    }


def _chmod_as_created(path, mode: int) -> None:
    """Give ``path`` the permissions a plain open/mkdir would: ``mode`` less the umask.

    tempfile makes its files and folders private, which suits a scratch copy
    but not the result that replaces the user's.
    """
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, mode & ~umask)


class atomic_directory:
    """Context manager yielding a temporary folder that replaces ``target`` on success.

    On an exception the temporary folder is removed and ``target`` is left
    untouched. Parent folders are created as needed.
    """

    def __init__(self, target):
        self.target = Path(target)

    def __enter__(self) -> Path:
        if self.target.exists() and not self.target.is_dir():
            # Never swap a folder in for the user's file.
            raise NotADirectoryError(f"{self.target} exists and is not a folder; choose another output folder")
        self.target.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.partial-", dir=self.target.parent))
        # mkdtemp makes the folder private (0700); it becomes the user's result folder.
        _chmod_as_created(self.tmp, 0o777)
        return self.tmp

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return False
        old = None
        if self.target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.old-", dir=self.target.parent))
            os.rmdir(old)
            os.replace(self.target, old)
        os.replace(self.tmp, self.target)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return False


def write_text_atomically(path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file, so ``path`` is never half-written."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.partial-", dir=path.parent if str(path.parent) else ".")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        _chmod_as_created(tmp, 0o666)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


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
    only: the controller's grid), ``metrics.json``, one PNG per entry of
    :data:`rrarm.plotting.FIGURE_FUNCTIONS`, ``animation.<fmt>`` for each of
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
    from .animation import render_animation
    from .plotting import FIGURE_FUNCTIONS
    from .report import render_report

    out_dir = Path(out_dir)
    names = []
    with atomic_directory(out_dir) as tmp:
        run.result.to_csv(tmp / "timeseries.csv")
        names.append("timeseries.csv")
        if run.result.control is not None:
            run.result.control.to_csv(tmp / "control_log.csv")
            names.append("control_log.csv")
        document = _metrics_document(run)
        with open(tmp / "metrics.json", "w") as f:
            json.dump(document, f, indent=2, allow_nan=False)
            f.write("\n")
        names.append("metrics.json")
        label = case_label(run)
        for stem, make_figure in FIGURE_FUNCTIONS.items():
            fig = make_figure(run)
            # "; " splits the caption in two lines so long ones are not clipped.
            fig.suptitle(label.replace("; ", "\n"), fontsize=8.5, color="0.35", x=0.01, ha="left")
            fig.savefig(tmp / f"{stem}.png", dpi=100)
            names.append(f"{stem}.png")
        if animation_formats:
            a = run.scenario.animation
            outputs = [(fmt, tmp / f"animation.{fmt}") for fmt in animation_formats]
            title = label
            render_animation(
                run.result, run.scenario.arm, run.scenario.reference, outputs, fps=a.fps, speed=a.speed,
                width_px=a.width_px, height_px=a.height_px, trace=a.trace, title=title, progress=progress,
            )  # fmt: skip
            names.extend(f"animation.{fmt}" for fmt in animation_formats)
        # json round trip: the report shows exactly what metrics.json says.
        report = render_report(run, tmp, command=command, document=json.loads(json.dumps(document)))
        (tmp / "report.html").write_text(report, encoding="utf-8")
        names.append("report.html")
    return [out_dir / name for name in names]


def write_index(root, runs) -> Path:
    """Write ``root/index.html`` linking the reports of runs written to ``root/<name>/``.

    Parameters
    ----------
    root : str or Path
    runs : sequence of ScenarioRun

    Returns
    -------
    Path
    """
    from .report import render_index

    root = Path(root)
    entries = [{"name": run.scenario.name, "href": f"{run.scenario.name}/report.html",
                "verdict": "PASS" if run.verdict.passed else "FAIL", "description": run.scenario.description,
                "thumbnail": root / run.scenario.name / "tracking_error.png"} for run in runs]  # fmt: skip
    path = root / "index.html"
    write_text_atomically(path, render_index(entries))
    return path


#: Columns of the comparison table, with their headers.
COMPARISON_COLUMNS = (
    ("name", "scenario"),
    ("controller", "controller"),
    ("verdict", "verdict"),
    ("failed_checks", "failed checks"),
    ("settling_time_s", "settling time [s]"),
    ("steady_state_rms_error_m", "steady RMS |e| [m]"),
    ("final_error_m", "final |e| [m]"),
    ("max_error_m", "max |e| [m]"),
    ("peak_torque1_n_m", "peak |tau1| [N m]"),
    ("peak_torque2_n_m", "peak |tau2| [N m]"),
    ("steady_peak_torque1_n_m", "steady peak |tau1| [N m]"),
    ("steady_peak_torque2_n_m", "steady peak |tau2| [N m]"),
    ("saturation1", "saturated tau1 [%]"),
    ("saturation2", "saturated tau2 [%]"),
    ("min_abs_det_j_m2", "min |det J| [m^2]"),
    ("damping_active", "damping active [%]"),
    ("status", "status"),
)


def comparison_rows(runs) -> list[dict]:
    """One row of :data:`COMPARISON_COLUMNS` per run (numbers in SI units, saturation in %)."""
    rows = []
    for run in runs:
        m = run.verdict.metrics
        saturation = m["saturation_fraction"] or (0.0, 0.0)
        rows.append({
            "name": run.scenario.name,
            "controller": run.scenario.controller.type,
            "verdict": "PASS" if run.verdict.passed else "FAIL",
            "failed_checks": " ".join(run.verdict.failed_checks),
            "settling_time_s": m["measured_settling_time_s"],
            "steady_state_rms_error_m": m["steady_state_rms_error_m"],
            "final_error_m": m["final_error_m"],
            "max_error_m": m["max_error_m"],
            "peak_torque1_n_m": m["peak_torque_n_m"][0],
            "peak_torque2_n_m": m["peak_torque_n_m"][1],
            "steady_peak_torque1_n_m": m["steady_state_peak_torque_n_m"][0],
            "steady_peak_torque2_n_m": m["steady_state_peak_torque_n_m"][1],
            "saturation1": 100.0 * saturation[0],
            "saturation2": 100.0 * saturation[1],
            "min_abs_det_j_m2": m["min_abs_det_j_m2"],
            "damping_active": "-" if m.get("damping_active_fraction") is None else 100.0 * m["damping_active_fraction"],
            "status": m["status"],
        })  # fmt: skip
    return rows


def _cell(value) -> str:
    if isinstance(value, float):
        if not math.isfinite(value):
            return "never" if value > 0 else "-"
        return f"{value:.3g}" if abs(value) >= 1e-3 or value == 0.0 else f"{value:.2e}"
    return str(value)


def comparison_markdown(runs) -> str:
    """The comparison table as GitHub-flavoured Markdown."""
    rows = comparison_rows(runs)
    # Pipes inside a cell (|e|) are escaped so they do not split the column.
    lines = ["| " + " | ".join(h.replace("|", "\\|") for _, h in COMPARISON_COLUMNS) + " |",
             "|" + "|".join("---" for _ in COMPARISON_COLUMNS) + "|"]  # fmt: skip
    for row in rows:
        lines.append("| " + " | ".join(_cell(row[k]) for k, _ in COMPARISON_COLUMNS) + " |")
    return "\n".join(lines) + "\n"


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
    import csv

    from .plotting import COMPARISON_FIGURES

    out_dir = Path(out_dir)
    names = []
    with atomic_directory(out_dir) as tmp:
        rows = comparison_rows(runs)
        with open(tmp / "metrics.csv", "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow([k for k, _ in COMPARISON_COLUMNS])
            writer.writerows([[repr(v) if isinstance(v, float) else v for v in row.values()] for row in rows])
        (tmp / "metrics.md").write_text(comparison_markdown(runs))
        with open(tmp / "runs.json", "w") as f:
            json.dump([_metrics_document(run) for run in runs], f, indent=2, allow_nan=False)
            f.write("\n")
        names += ["metrics.csv", "metrics.md", "runs.json"]
        for stem, make_figure in COMPARISON_FIGURES.items():
            make_figure(runs).savefig(tmp / f"{stem}.png", dpi=100)
            names.append(f"{stem}.png")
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


def write_sweep(result, out_dir) -> list[Path]:
    """Write a sweep's per-run table (runs.csv), summary.json and figures, all or nothing.

    The table is also written as runs.parquet (typed columns, a fraction of
    the CSV's size for large sweeps) when pyarrow is installed
    (``pip install 'rrarm[parquet]'``). Figures: a heat map of the settling
    time and of the steady-state RMS error for a 2-D grid, the metric against
    the key for a 1-D grid, the error-norm envelope for Monte Carlo.
    """
    import csv

    from .plotting import plot_sweep_envelope, plot_sweep_heatmap, plot_sweep_line

    out_dir = Path(out_dir)
    names = ["runs.csv", "summary.json"]
    with atomic_directory(out_dir) as tmp:
        header, rows = result.table()
        with open(tmp / "runs.csv", "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(header)
            writer.writerows([[repr(v) if isinstance(v, float) else v for v in row] for row in rows])
        if _write_parquet(header, rows, tmp / "runs.parquet"):
            names.append("runs.parquet")
        with open(tmp / "summary.json", "w") as f:
            json.dump(result.summary(), f, indent=2, allow_nan=False)
            f.write("\n")
        figures = {}
        if result.sweep.kind == "monte_carlo":
            figures["error_envelope"] = plot_sweep_envelope(result)
        elif len(result.sweep.grid) == 2:
            figures["heatmap_settling_time"] = plot_sweep_heatmap(result, "settling_time_s")
            figures["heatmap_steady_state_rms"] = plot_sweep_heatmap(result, "steady_state_rms_error_m")
        elif len(result.sweep.grid) == 1:
            figures["settling_time"] = plot_sweep_line(result, "settling_time_s")
        for stem, fig in figures.items():
            fig.savefig(tmp / f"{stem}.png", dpi=100)
            names.append(f"{stem}.png")
    return [out_dir / name for name in names]
