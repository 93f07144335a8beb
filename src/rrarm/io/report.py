"""Self-contained HTML reports: one page per run, and an index of several.

A report is a single file with no external references: figures are inline
PNG data, the animation an inline MP4 ``<video>`` (or GIF), the styles in the
page. It states the scenario (arm, gains and what they imply, reference,
initial state, loop conditions), the verdict table (each check, its
threshold, the measured value, pass or fail), the figures, the animation, the
closed-form error prediction against the simulation at a few instants, and
the software versions and command that produced it. Print styles keep tables
and figures whole on paper (the video is replaced by a note).
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

import numpy as np

from ..kinds.references import reference_kind

__all__ = ["render_report", "render_index", "FIGURE_CAPTIONS"]

#: Figure file stem -> caption, in the report's order.
FIGURE_CAPTIONS = {
    "tip_path": "Tip path against the reference, in the reachable workspace (walls hatched)",
    "contact": "Contact: the tip's force on the walls against the law's theory, the penetration and the contact phases",
    "manipulability": "Manipulability along the run: Yoshikawa's index and the velocity and force ellipses' semi-axes",
    "tracking_error": "Tracking error on a log scale, with the closed-form prediction and their difference",
    "tip_coordinates": "Tip coordinates against the reference",
    "joint_angles": "Joint angles",
    "joint_rates": "Joint rates",
    "joint_torques": "Joint torques",
    "jacobian_determinant": "Distance from a singularity, |det J|",
    "adaptation": "Adaptive control: the estimates against the plant's values, and V against the energy dissipated",
}

_STYLE = """
:root { --pass: #1a7f37; --fail: #c62828; --ink: #1f2328; --muted: #57606a; --rule: #d0d7de; }
* { box-sizing: border-box; }
body { font: 15px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: var(--ink);
       max-width: 1100px; margin: 2rem auto; padding: 0 1.2rem; }
h1 { font-size: 1.6rem; margin-bottom: .2rem; }
h2 { font-size: 1.2rem; border-bottom: 1px solid var(--rule); padding-bottom: .2rem; margin-top: 2rem; }
.caption, .muted { color: var(--muted); }
.badge { display: inline-block; padding: .15rem .6rem; border-radius: .4rem; color: white; font-weight: 600; }
.badge.pass, td.pass { background: var(--pass); } .badge.fail, td.fail { background: var(--fail); }
td.pass, td.fail { color: white; font-weight: 600; text-align: center; }
td.na { color: var(--muted); font-style: italic; text-align: center; }
table { border-collapse: collapse; margin: .6rem 0; font-size: .92rem; }
th, td { border: 1px solid var(--rule); padding: .3rem .55rem; vertical-align: top; text-align: left; }
th { background: #f6f8fa; }
td.num { text-align: right; font-variant-numeric: tabular-nums; font-family: ui-monospace, monospace; white-space: nowrap; }
.grid { display: grid; grid-template-columns: repeat(auto-fit, minmax(420px, 1fr)); gap: 1rem; }
figure { margin: 0; break-inside: avoid; page-break-inside: avoid; }
figure img, video { max-width: 100%; height: auto; border: 1px solid var(--rule); }
figcaption { color: var(--muted); font-size: .88rem; }
code, pre { font-family: ui-monospace, monospace; font-size: .88rem; }
pre { background: #f6f8fa; padding: .6rem; overflow-x: auto; white-space: pre-wrap; }
.print-only { display: none; }
@media print {
  body { margin: 0; max-width: none; font-size: 11pt; }
  video { display: none; } .print-only { display: block; }
  h2, h3 { break-after: avoid; page-break-after: avoid; }
  table, figure, .grid > div { break-inside: avoid; page-break-inside: avoid; }
  #scenario, #figures { break-before: page; page-break-before: always; }
  .grid { grid-template-columns: 1fr 1fr; }
  a { color: inherit; text-decoration: none; }
}
"""


def _e(value) -> str:
    return html.escape(str(value))


def _num(value, digits=4) -> str:
    if value is None:
        return "-"
    if isinstance(value, (list, tuple)):
        return ", ".join(_num(v, digits) for v in value)
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        if math.isinf(value):
            return "never" if value > 0 else "-"
        return f"{value:.{digits}g}"
    return _e(value)


def _measure(value, unit: str) -> str:
    """A figure with its unit; "never" (an error that never settled) and "-" (none) stand alone."""
    text = _num(value)
    return text if text in ("never", "-") or not unit else f"{text} {_e(unit)}"


def _data_uri(path: Path, mime: str) -> str:
    return f"data:{mime};base64,{base64.b64encode(Path(path).read_bytes()).decode('ascii')}"


def _table(rows, header=None, cls="") -> str:
    head = "" if header is None else "<tr>" + "".join(f"<th>{_e(h)}</th>" for h in header) + "</tr>"
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f'<table class="{cls}">{head}{body}</table>'


def _scenario_section(summary: dict, verdict) -> str:
    arm = summary["arm"]
    lumped = summary["arm_lumped"]
    arm_rows = [[_e(k), f'<span class="num">{_num(v)}</span>'] for k, v in arm.items()]
    arm_rows += [[_e(k), f'<span class="num">{_num(v)}</span>'] for k, v in lumped.items()]
    c = summary["controller"]
    gain_rows = [["type", _e(c["type"])], ["K_P diagonal", _num(c["kp"])], ["K_D diagonal", _num(c["kd"])]]
    if "natural_frequency_rad_s" in c:
        gain_rows += [
            ["natural frequency wn [rad/s]", _num(c["natural_frequency_rad_s"])],
            ["damping ratio zeta", _num(c["damping_ratio"])],
            ["predicted settling time to the tolerance [s]", _num(verdict.design.predicted_settling_time_s)],
        ]
    gain_rows += [
        ["controller's model is the plant", "yes" if c["model_is_plant"] else "no (model mismatch)"],
        ["rate [Hz]", "continuous" if c["rate_hz"] is None else _num(c["rate_hz"])],
        ["torque limit [N m]", "none" if c["torque_limit_n_m"] is None else _num(c["torque_limit_n_m"])],
        [
            "singularity policy",
            _e(c["singularity_policy"])
            + (f", lambda = {_num(c['damping_m'])} m" if c["damping_m"] is not None else "")
            + (f" below sigma_min = {_num(c['damping_band_m'])} m" if c["damping_band_m"] is not None else ""),
        ],
    ]
    ref_rows = [[_e(k), _num(v)] for k, v in summary["reference"].items()]
    init = summary["initial"]
    other_rows = [
        ["plane", _e(summary["plane"])],
        ["initial q [deg]", _num(init["q_deg"])],
        ["initial q' [rad/s]", _num(init["qd_rad_s"])],
        [
            "payload [kg]",
            _num(summary["payload"]["mass_kg"]) + (" (known)" if summary["payload"]["known_to_controller"] else ""),
        ],
        ["duration [s]", _num(summary["simulation"]["duration_s"])],
        ["integrator", _e(summary["simulation"]["method"]) + f", rtol {_num(summary['simulation']['rtol'])}"],
    ]
    return (
        '<h2 id="scenario">Scenario</h2><div class="grid">'
        f"<div><h3>Arm (SI units)</h3>{_table(arm_rows, ['parameter', 'value'])}</div>"
        f"<div><h3>Controller</h3>{_table(gain_rows)}</div>"
        f"<div><h3>Reference</h3>{_table(ref_rows, ['parameter', 'value'])}</div>"
        f"<div><h3>Run</h3>{_table(other_rows)}</div></div>"
    )


def _judged_by(run) -> str:
    """What the run is and what its kinds' rows say it is judged by, in a sentence."""
    controller = run.scenario.controller.kind
    reference = reference_kind(run.scenario.reference)
    theory = reference.theory.summary if not reference.theory.tracking else controller.theory.summary
    noun = reference.noun or reference.title
    return f"{controller.title[0].upper()}{controller.title[1:]} of a planar RR arm on {noun}, judged by {theory}."


def _verdict_section(verdict) -> str:
    rows = []
    for check in verdict.checks:
        cls = {True: "pass", False: "fail", None: "na"}[check.passed]
        why = f"<br><em>not evaluated: {_e(check.reason)}</em>" if check.passed is None else ""
        rows.append(
            f'<tr data-check="{_e(check.name)}"><td><code>{_e(check.name)}</code></td>'
            f'<td>{_e(check.description)}{why}</td><td class="num">{_measure(check.threshold, check.unit)}</td>'
            f'<td class="num">{_measure(check.measured, check.unit)}</td>'
            f'<td class="{cls} verdict-cell">{_e(check.status)}</td></tr>'
        )
    head = "<tr><th>check</th><th>passes when</th><th>threshold</th><th>measured</th><th>result</th></tr>"
    m = verdict.loop
    extra = [
        ["final |e| [m]", _num(m.final_error_m)],
        [f"steady-state RMS |e| over the last {m.steady_state_window_s:g} s [m]", _num(m.steady_state_rms_error_m)],
        ["measured settling time [s]", _num(m.settling_time_s)],
        ["peak |tau| per joint [N m]", _num(m.peak_torque_n_m)],
        ["smallest |det J| [m^2]", _num(m.min_abs_det_j_m2)],
    ]
    if m.saturation_fraction is not None:
        extra.append(["time saturated per joint [%]", _num([100 * v for v in m.saturation_fraction])])
    if m.damping_active_fraction is not None:
        extra.append(["damping active [% of the run]", _num(100 * m.damping_active_fraction)])
    return (
        '<h2 id="verdict">Verdict</h2>'
        f'<table id="verdict-table">{head}{"".join(rows)}</table>'
        f"{_table(extra, ['figure', 'value'])}"
    )


def _prediction_section(run, times=(0.0, 0.25, 0.5, 1.0, 2.0, 5.0)) -> str:
    result, verdict = run.result, run.verdict
    if verdict.design.space != "task":
        return (
            '<h2 id="prediction">Closed-form prediction</h2><p class="muted">This design has no task-space '
            "closed-form error to compare with; see the verdict.</p>"
        )
    rows = []
    for t in times:
        if t > result.t[-1]:
            continue
        k = int(np.argmin(np.abs(result.t - t)))
        e_sim, e_pred = result.e[k], verdict.e_pred[k]
        rows.append(
            [f'<span class="num">{result.t[k]:.2f}</span>']
            + [f'<span class="num">{v:.6e}</span>' for v in (*e_sim, *e_pred)]
            + [f'<span class="num">{np.linalg.norm(e_sim - e_pred):.2e}</span>']
        )
    header = [
        "t [s]",
        "e_x simulated [m]",
        "e_y simulated [m]",
        "e_x closed form [m]",
        "e_y closed form [m]",
        "|difference| [m]",
    ]
    return (
        '<h2 id="prediction">Closed-form prediction against the simulation</h2>'
        "<p>With a perfect model the task error obeys e'' + K_D e' + K_P e = 0; its closed-form solution from the "
        "run's own e(0) and e'(0) against the simulated error:</p>" + _table(rows, header)
    )


def render_report(run, folder, *, command: str = "", versions: dict | None = None, document: dict | None = None) -> str:
    """The run's report as one self-contained HTML page.

    Parameters
    ----------
    run : ScenarioRun
    folder : str or Path
        Where the run's figures (``<stem>.png``) and animation
        (``animation.mp4`` or ``animation.gif``) were written; they are
        embedded, so the page needs nothing else.
    command : str
        The command line that produced the run.
    versions : dict, optional
        Software versions to list.
    document : dict
        The run's metrics document (``metrics.json`` content).

    Returns
    -------
    str
    """
    folder = Path(folder)
    passed = document["verdict"] == "PASS"
    summary = document["scenario"]
    label = html.escape(run.scenario.description or run.scenario.name)
    figures = "".join(
        f'<figure><img src="{_data_uri(folder / f"{stem}.png", "image/png")}" alt="{_e(caption)}">'
        f"<figcaption>{_e(caption)}</figcaption></figure>"
        for stem, caption in FIGURE_CAPTIONS.items()
        if (folder / f"{stem}.png").exists()
    )
    if (folder / "animation.mp4").exists():
        media = (
            f'<video id="animation" controls muted loop playsinline preload="auto" '
            f'src="{_data_uri(folder / "animation.mp4", "video/mp4")}"></video>'
            '<p class="print-only muted">The animation plays in the HTML version of this report.</p>'
        )
    elif (folder / "animation.gif").exists():
        media = f'<img id="animation" src="{_data_uri(folder / "animation.gif", "image/gif")}" alt="animation">'
    else:
        media = '<p class="muted">No animation was rendered for this run (--no-animation).</p>'
    versions_rows = [[_e(k), _e(v)] for k, v in (versions or document.get("software", {})).items()]
    sim = document["simulation"]
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>rrarm report: {_e(run.scenario.name)}</title>
<style>{_STYLE}</style></head>
<body>
<header>
<h1>{_e(run.scenario.name)} <span id="overall-verdict" class="badge {"pass" if passed else "fail"}">{document["verdict"]}</span></h1>
<p class="caption">{label}</p>
<p class="muted">{_e(_judged_by(run))} Simulation: {_e(sim["message"])}.</p>
</header>
{_verdict_section(run.verdict)}
{_scenario_section(summary, run.verdict)}
<h2 id="figures">Figures</h2>
<div class="grid">{figures}</div>
<h2 id="animation-section">Animation</h2>
{media}
{_prediction_section(run)}
<h2 id="provenance">Software and command</h2>
{_table(versions_rows, ["package", "version"])}
<pre>{_e(command)}</pre>
{_provenance_table(folder)}
</body></html>
"""


def _provenance_table(folder: Path) -> str:
    """Where the run came from, as the folder's provenance.json records it ("" for a folder without one)."""
    import json

    path = folder / "provenance.json"
    if not path.is_file():
        return ""
    record = json.loads(path.read_text(encoding="utf-8"))
    source = record["software"].get("rrarm_source")
    machine = record["machine"]
    rows = [
        [
            "rrarm source",
            "an installed copy" if source is None else source["commit"] + (" (modified)" if source["modified"] else ""),
        ],
        ["machine", f"{machine['cpu']}, {machine['usable_cores']} of {machine['cores']} cores, {machine['platform']}"],
        ["ran", f"{record['started']} to {record['finished']}"],
        *(
            [f"input: {i['role']}", f"{i.get('path')} (SHA-256 {i.get('sha256', '?')[:16]}...)"]
            for i in record["inputs"]
        ),
        *([f"seed: {k}", str(v)] for k, v in record["seeds"].items()),
    ]
    return _table([[_e(a), _e(b)] for a, b in rows], ["provenance.json", ""])


def render_index(entries, *, title: str = "rrarm demo: the exercise, both cases") -> str:
    """An index page linking several reports side by side.

    Parameters
    ----------
    entries : sequence of dict
        Each with ``name``, ``href`` (relative link to its report.html),
        ``verdict`` ("PASS"/"FAIL"), ``description`` and ``thumbnail`` (path
        of a PNG to embed).

    Returns
    -------
    str
    """
    cards = []
    for entry in entries:
        cls = "pass" if entry["verdict"] == "PASS" else "fail"
        cards.append(
            f'<figure class="case" data-case="{_e(entry["name"])}"><h2><a href="{_e(entry["href"])}">{_e(entry["name"])}</a> '
            f'<span class="badge {cls}">{_e(entry["verdict"])}</span></h2><p class="caption">{_e(entry["description"])}</p>'
            f'<a href="{_e(entry["href"])}"><img src="{_data_uri(entry["thumbnail"], "image/png")}" '
            f'alt="tracking error of {_e(entry["name"])}"></a></figure>'
        )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{_e(title)}</title><style>{_STYLE}</style></head>
<body><h1>{_e(title)}</h1>
<p class="muted">Each case's full report (scenario, verdict, figures and, where rendered, the animation) opens from its title.</p>
<div class="grid">{"".join(cards)}</div></body></html>
"""
