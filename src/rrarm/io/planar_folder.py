"""The folder of an n-link run (:class:`rrarm.studies.planar_experiment.PlanarScenarioRun`), written whole or not.

Its files are the two-link run's where they mean the same: ``timeseries.csv`` (every RK4 step: t, the joints, their
rates and torques, the tip, the works) with its data dictionary, ``metrics.json`` (the verdict, every check, the
scenario, how it ran, the software), ``scenario.toml``, ``provenance.json``, ``redundant_run.png`` (the arm, the
tip error against its closed form, the joints, the self-motion, the manipulability, the objective), the
animation and ``report.html``, which embeds them.
"""

from __future__ import annotations

import dataclasses
import html
import json
import math
import platform
from pathlib import Path

import numpy as np

from ..model.planar_regressor import planar_base_parameter_names, planar_base_parameter_units
from .atomic import atomic_directory
from .columns import write_columns
from .documents import _reference_dict, package_version, scenario_text
from .provenance import PROVENANCE_FILE, input_file, input_text, provenance_document, write_provenance
from .report import _STYLE, _data_uri, _e, _num, _provenance_table, _table, _verdict_section

__all__ = ["write_planar_run", "planar_metrics_document", "planar_report", "planar_columns", "PLANAR_FIGURE"]

#: The figure of an n-link run, and its caption in the report.
PLANAR_FIGURE = (
    "redundant_run",
    "The arm at six instants (every link), the tip error against its closed form, the joints with their limits, "
    "the self-motion's kinetic energy, the manipulability and the secondary objective",
)


def _deg(angles) -> list[float]:
    return [round(math.degrees(v), 12) for v in angles]


def planar_columns(n: int, *, estimates: bool = False) -> dict:
    """``name -> (unit, meaning)`` of every column of an n-link run's ``timeseries.csv``, for its data dictionary.

    Parameters
    ----------
    n : int
        The arm's joints.
    estimates : bool
        Whether the run's law is adaptive: its estimates of the 4n base parameters and the dissipation's integral
        follow the works (:class:`rrarm.PlanarAdaptiveController`).
    """
    described = {"t": ("s", "time of the sample (every RK4 step)")}
    for symbol, unit, meaning in (
        ("q", "rad", "angle of joint {j} (relative to link {i}; joint 1 from x)"),
        ("qd", "rad/s", "rate of joint {j}"),
        ("tau", "N m", "the law's torque at joint {j}"),
    ):
        described |= {f"{symbol}{j}": (unit, meaning.format(j=j, i=j - 1)) for j in range(1, n + 1)}
    return (
        described
        | {
            "x": ("m", "tip position, x"),
            "y": ("m", "tip position, y"),
            "work": ("J", "int q'^T tau dt from the start: the work of the joint torques"),
            "friction_work": ("J", "int q'^T F(q') dt from the start: the work friction takes"),
            "absolute_work": ("J", "int |q'^T tau| dt from the start: the energy balance's scale"),
        }
        | (_estimate_columns(n) if estimates else {})
    )


def _estimate_columns(n: int) -> dict:
    """The adaptive law's columns: pi_hat, one per base parameter, and the integral of its dissipation."""
    names, units = planar_base_parameter_names(n), planar_base_parameter_units(n)
    described = {
        f"{name}_hat": (unit, f"the adaptive law's estimate of the base parameter {name}")
        for name, unit in zip(names, units)
    }
    return described | {
        "dissipated": (
            "J",
            "int sigma^T K_D sigma + sigma^T (F(q_r') - F(q')) + frozen parameters' work dt from the start: what V "
            "has lost, by the theory",
        )
    }


def _law_summary(run) -> dict:
    """The law's kind, gains and null-space settings, JSON-ready with units in the keys."""
    s = run.scenario
    law, kind = run.controller, s.controller.kind
    out = {"type": kind.name, "title": kind.title}
    for name, key in (("kp", "kp"), ("kd", "kd")):
        value = getattr(law, name, None)
        if value is not None:
            out[key] = [float(v) for v in np.atleast_1d(value)]
    for name, unit in (
        ("sliding_gain", "1_s"),
        ("disturbance_bound", "m_s2"),
        ("reaching_rate", "m_s2"),
        ("boundary_layer", "m_s"),
        ("adaptation_gain", ""),
    ):
        if hasattr(law, name):
            out[f"{name}_{unit}" if unit else name] = list(getattr(law, name))
    redundancy = dataclasses.asdict(s.redundancy)
    redundancy["posture_deg"] = None if s.redundancy.posture is None else _deg(s.redundancy.posture)
    redundancy.pop("posture")
    out["redundancy"] = redundancy
    out["model_is_plant"] = s.model is None
    if s.model is not None:  # [controller.model.relative_error]: the model's links as the law used them
        out["model_links"] = [dataclasses.asdict(link) for link in s.model.links]
    return out


def _scenario_summary(run) -> dict:
    s = run.scenario
    links = [dataclasses.asdict(link) for link in s.arm.links]
    limits = None if s.arm.joint_limits is None else [_deg(pair) for pair in s.arm.joint_limits]
    return {
        "name": s.name,
        "description": s.description,
        "source": s.source,
        "plane": s.plane,
        "arm": {"links": links, "g": s.arm.g, "coulomb_velocity": s.arm.coulomb_velocity, "joint_limits_deg": limits},
        "initial": {"q_rad": list(s.q0), "q_deg": _deg(s.q0), "qd_rad_s": list(s.qd0)},
        "reference": _reference_dict(s.reference),
        "controller": _law_summary(run),
        "simulation": {
            "duration_s": s.simulation.duration,
            "method": "RK4",
            "step_s": s.step,
            "singularity_threshold": s.singularity_threshold,
        },
    }


def planar_metrics_document(run) -> dict:
    """The n-link run's ``metrics.json``: verdict, checks, metrics, scenario, how it ran, software versions.

    Parameters
    ----------
    run : PlanarScenarioRun

    Returns
    -------
    dict
        JSON-ready.
    """
    import matplotlib
    import scipy

    result = run.result
    return {
        **run.verdict.to_dict(),
        "scenario": _scenario_summary(run),
        "simulation": {
            "success": result.completed,
            "status": result.status,
            "message": result.message,
            "samples": int(result.t.size),
            "links": result.arm.n,
        },
        "software": {
            "rrarm": package_version(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "matplotlib": matplotlib.__version__,
        },
    }


def _provenance(run, command: str | None, scenario_toml: str | None) -> dict:
    from ..config.scenario import source_file

    path = source_file(run.scenario.source)
    inputs = [] if path is None else [input_file("scenario file", path)]
    if scenario_toml is not None:
        inputs.append(input_text("scenario as run", scenario_toml, path="scenario.toml"))
    return provenance_document(
        "run", inputs=inputs, seeds={}, started=run.started, finished=run.finished, command=command
    )


def planar_report(run, folder, document: dict, *, command: str = "") -> str:
    """The n-link run's report as one self-contained HTML page: verdict, scenario, figure, animation, provenance.

    Parameters
    ----------
    run : PlanarScenarioRun
    folder : str or Path
        Where its figure and animation were written (embedded).
    document : dict
        Its ``metrics.json``.
    command : str
        The command line that produced it.

    Returns
    -------
    str
    """
    folder, s = Path(folder), run.scenario
    passed = document["verdict"] == "PASS"
    stem, caption = PLANAR_FIGURE
    figure = (
        f'<figure><img src="{_data_uri(folder / f"{stem}.png", "image/png")}" alt="{_e(caption)}">'
        f"<figcaption>{_e(caption)}</figcaption></figure>"
    )
    if (folder / "animation.mp4").exists():
        media = (
            f'<video id="animation" controls muted loop playsinline preload="auto" '
            f'src="{_data_uri(folder / "animation.mp4", "video/mp4")}"></video>'
        )
    elif (folder / "animation.gif").exists():
        media = f'<img id="animation" src="{_data_uri(folder / "animation.gif", "image/gif")}" alt="animation">'
    else:
        media = '<p class="muted">No animation was rendered for this run (--no-animation).</p>'
    summary = document["scenario"]
    link_rows = [
        [str(i + 1)]
        + [f'<span class="num">{_num(link[k])}</span>' for k in ("length", "com", "mass", "inertia", "fv", "fc")]
        + [_num(summary["arm"]["joint_limits_deg"][i]) if summary["arm"]["joint_limits_deg"] else "none"]
        for i, link in enumerate(summary["arm"]["links"])
    ]
    link_table = _table(
        link_rows,
        [
            "link",
            "length [m]",
            "com [m]",
            "mass [kg]",
            "inertia [kg m^2]",
            "fv [N m s/rad]",
            "fc [N m]",
            "limits [deg]",
        ],
    )
    law = summary["controller"]
    law_rows = [
        [_e(f"{key} {sub}" if sub else key), _num(v)]
        for key, value in law.items()
        for sub, v in (value.items() if isinstance(value, dict) else [("", value)])
    ]
    run_rows = [
        ["plane", _e(summary["plane"]) + (f", g = {_num(s.arm.g)} m/s^2" if s.arm.g else "")],
        ["initial q [deg]", _num(summary["initial"]["q_deg"])],
        ["initial q' [rad/s]", _num(summary["initial"]["qd_rad_s"])],
        ["reference", _e(json.dumps(summary["reference"]))],
        ["duration [s]", _num(s.simulation.duration)],
        ["integrator", f"RK4 at {_num(s.step)} s, the law at every stage"],
    ]
    versions = [[_e(k), _e(v)] for k, v in document["software"].items()]
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>rrarm report: {_e(s.name)}</title>
<style>{_STYLE}</style></head>
<body>
<header>
<h1>{_e(s.name)} <span id="overall-verdict" class="badge {"pass" if passed else "fail"}">{document["verdict"]}</span></h1>
<p class="caption">{html.escape(s.description or s.name)}</p>
<p class="muted">{_e(s.controller.kind.title[0].upper() + s.controller.kind.title[1:])} of a planar arm of {s.arm.n}
links, judged by rrarm.verify_planar: its law's theory, the plant's energy balance, the joint limits and the tip's
tracking. Simulation: {_e(document["simulation"]["message"])}.</p>
</header>
{_verdict_section(run.verdict)}
<h2 id="scenario">Scenario</h2>
<div class="grid"><div><h3>Links (SI units)</h3>{link_table}</div>
<div><h3>Controller</h3>{_table(law_rows)}</div><div><h3>Run</h3>{_table(run_rows)}</div></div>
<h2 id="figures">Figures</h2>
{figure}
<h2 id="animation-section">Animation</h2>
{media}
<h2 id="provenance">Software and command</h2>
{_table(versions, ["package", "version"])}
<pre>{_e(command)}</pre>
{_provenance_table(folder)}
</body></html>
"""


def write_planar_run(run, out_dir, *, animation_formats=("mp4", "gif"), progress=None, command: str = "") -> list[Path]:
    """Write every file of an n-link run into ``out_dir``, replacing it only when all are written.

    Parameters
    ----------
    run : PlanarScenarioRun
    out_dir : str or Path
    animation_formats : sequence of {"mp4", "gif"}
    progress : callable, optional
        ``progress(frames_done, frames_total)`` while the animation renders.
    command : str
        The command line that produced the run.

    Returns
    -------
    list of Path
        The files written, under their final folder.
    """
    from ..viz.planar_animation import render_planar_animation
    from ..viz.planar_figures import plot_redundant_run

    out_dir, names = Path(out_dir), []
    with atomic_directory(out_dir) as tmp:
        run.result.to_csv(tmp / "timeseries.csv")
        columns = planar_columns(run.result.arm.n, estimates=run.result.controller_state is not None)
        names += [
            "timeseries.csv",
            write_columns(tmp, "timeseries.csv", run.result.columns, descriptions=columns),
        ]
        document = planar_metrics_document(run)
        with open(tmp / "metrics.json", "w") as f:
            json.dump(document, f, indent=2, allow_nan=False)
            f.write("\n")
        names.append("metrics.json")
        text = scenario_text(run.scenario)
        if text is not None:
            (tmp / "scenario.toml").write_text(text, encoding="utf-8")
            names.append("scenario.toml")
        write_provenance(tmp, _provenance(run, command or None, text))
        names.append(PROVENANCE_FILE)
        title = f"{run.scenario.name}: {run.scenario.controller.kind.title}"
        fig = plot_redundant_run(run.result, run.verdict, profile=run.profile, title=title)
        fig.savefig(tmp / f"{PLANAR_FIGURE[0]}.png", dpi=100)
        names.append(f"{PLANAR_FIGURE[0]}.png")
        if animation_formats:
            a = run.scenario.animation
            render_planar_animation(
                run.result,
                [(fmt, tmp / f"animation.{fmt}") for fmt in animation_formats],
                fps=a.fps,
                speed=a.speed,
                width_px=a.width_px,
                height_px=a.height_px,
                title=title,
                trace=a.trace,
                progress=progress,
            )
            names += [f"animation.{fmt}" for fmt in animation_formats]
        (tmp / "report.html").write_text(
            planar_report(run, tmp, json.loads(json.dumps(document)), command=command), encoding="utf-8"
        )
        names.append("report.html")
    return [out_dir / name for name in names]
