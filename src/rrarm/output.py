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
    "write_text_atomically",
    "scenario_summary",
    "case_label",
    "atomic_directory",
    "ANIMATION_FORMATS",
]

#: Formats accepted by ``--format``, and what each writes.
ANIMATION_FORMATS = {"mp4": ("mp4",), "gif": ("gif",), "both": ("mp4", "gif")}


def _deg(values):
    return [round(math.degrees(v), 12) for v in values]


def scenario_summary(run: ScenarioRun) -> dict:
    """The scenario as plain JSON data: arm, plane, initial state, reference, gains, settings."""
    s = run.scenario
    ctrl = run.controller
    return {
        "name": s.name,
        "description": s.description,
        "source": s.source,
        "plane": s.plane,
        "arm": {k: getattr(s.arm, k) for k in ("l1", "l2", "r1", "r2", "m1", "m2", "iz1", "iz2", "g")},
        "arm_lumped": {"alpha": s.arm.alpha, "beta": s.arm.beta, "delta": s.arm.delta},
        "initial": {"q_rad": list(s.q0), "q_deg": _deg(s.q0), "qd_rad_s": list(s.qd0)},
        "reference": {
            "type": "circle",
            "center_m": list(s.reference.center),
            "radius_m": s.reference.radius,
            "omega_rad_s": s.reference.omega,
            "phase_rad": s.reference.phase,
            "direction": "clockwise" if s.reference.clockwise else "counterclockwise",
        },
        "controller": {
            "type": "operational_space",
            "kp_1_s2": list(ctrl.kp),
            "kd_1_s": list(ctrl.kd),
            "natural_frequency_rad_s": list(ctrl.natural_frequency),
            "damping_ratio": list(ctrl.damping_ratio),
        },
        "simulation": {"duration_s": s.simulation.duration, **s.simulation.options()},
    }


def case_label(run: ScenarioRun) -> str:
    """A one-line caption naming the case, e.g. "vertical: vertical plane, g = 9.81 m/s^2, wn = 5 rad/s, zeta = 1"."""
    s = run.scenario
    gravity = f", g = {s.arm.g:g} m/s^2" if s.arm.g > 0 else ", no gravity"
    wn, zeta = run.controller.natural_frequency, run.controller.damping_ratio
    if wn[0] == wn[1] and zeta[0] == zeta[1]:
        gains = f"wn = {wn[0]:g} rad/s, zeta = {zeta[0]:g}"
    else:
        gains = f"wn = ({wn[0]:.3g}, {wn[1]:.3g}) rad/s, zeta = ({zeta[0]:.3g}, {zeta[1]:.3g})"
    return f"{s.name}: {s.plane} plane{gravity}; operational-space control, {gains}"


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


class atomic_directory:
    """Context manager yielding a temporary folder that replaces ``target`` on success.

    On an exception the temporary folder is removed and ``target`` is left
    untouched. Parent folders are created as needed.
    """

    def __init__(self, target):
        self.target = Path(target)

    def __enter__(self) -> Path:
        self.target.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.partial-", dir=self.target.parent))
        # mkdtemp makes the folder private (0700); give it the permissions a
        # plain mkdir would, since it becomes the user's result folder.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.tmp, 0o777 & ~umask)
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
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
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
) -> list[Path]:
    """Write every file of a run into ``out_dir``, replacing it only when all are written.

    Files: ``timeseries.csv``, ``metrics.json``, one PNG per entry of
    :data:`rrarm.plotting.FIGURE_FUNCTIONS`, and ``animation.<fmt>`` for
    each of ``animation_formats`` (none if empty).

    Parameters
    ----------
    run : ScenarioRun
    out_dir : str or Path
    animation_formats : sequence of {"mp4", "gif"}
    progress : callable, optional
        ``progress(frames_done, frames_total)`` while the animation renders.

    Returns
    -------
    list of Path
        The files written, under their final folder.
    """
    from .animation import render_animation
    from .plotting import FIGURE_FUNCTIONS

    out_dir = Path(out_dir)
    names = []
    with atomic_directory(out_dir) as tmp:
        run.result.to_csv(tmp / "timeseries.csv")
        names.append("timeseries.csv")
        with open(tmp / "metrics.json", "w") as f:
            json.dump(_metrics_document(run), f, indent=2, allow_nan=False)
            f.write("\n")
        names.append("metrics.json")
        label = case_label(run)
        for stem, make_figure in FIGURE_FUNCTIONS.items():
            fig = make_figure(run)
            fig.suptitle(label, fontsize=9, color="0.35", x=0.01, ha="left")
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
    return [out_dir / name for name in names]
