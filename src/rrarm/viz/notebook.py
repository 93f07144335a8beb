"""Rich display in Jupyter: results as a verdict table with the tracking figure, animations as video.

``SimulationResult._repr_html_`` and ``SimulationResult.animate`` delegate
here; so do ``ScenarioRun._repr_html_`` and an n-link run's (``PlanarRun``).
"""

from __future__ import annotations

import base64
import html
import io
import tempfile
from pathlib import Path

__all__ = ["result_html", "run_html", "planar_run_html", "InlineAnimation"]


def _figure_png(fig) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=80)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _verdict_table(verdict) -> str:
    rows = []
    for c in verdict.checks:
        colour = {True: "#1a7f37", False: "#c62828", None: "#57606a"}[c.passed]
        if c.measured is None:
            measured = "-"
        elif c.measured == float("inf"):
            measured = "never"
        else:
            measured = f"{c.measured:.4g} {html.escape(c.unit)}"
        threshold = "-" if c.threshold is None else f"{c.threshold:.4g} {html.escape(c.unit)}"
        status = c.status if c.passed is not None else f"not evaluated: {html.escape(c.reason)}"
        rows.append(
            f"<tr><td><code>{html.escape(c.name)}</code></td><td>{threshold}</td><td>{measured}</td>"
            f'<td style="color:white;background:{colour};font-weight:600">{status}</td></tr>'
        )
    badge = "PASS" if verdict.passed else "FAIL"
    return (
        f"<p><b>Verdict: {badge}</b></p><table><tr><th>check</th><th>threshold</th><th>measured</th>"
        f"<th>result</th></tr>{''.join(rows)}</table>"
    )


def _html(result, verdict, title) -> str:
    from .figures import plot_tracking_error

    figure = _figure_png(plot_tracking_error(result, verdict))
    return (
        f"<div><p>{html.escape(title)}: {html.escape(result.message)}, {result.t.size} samples</p>"
        f'<div style="display:flex;gap:1em;flex-wrap:wrap;align-items:flex-start">{_verdict_table(verdict)}'
        f'<img style="max-width:560px" src="data:image/png;base64,{figure}"></div></div>'
    )


def result_html(result, verdict) -> str:
    """HTML of a SimulationResult: its verdict (:func:`rrarm.verify`'s) and tracking figure.

    Parameters
    ----------
    result : SimulationResult
    verdict : Verdict

    Returns
    -------
    str
    """
    return _html(result, verdict, "SimulationResult")


def run_html(run) -> str:
    """HTML of a ScenarioRun: its verdict and tracking figure."""
    return _html(run.result, run.verdict, f"ScenarioRun {run.scenario.name}")


def planar_run_html(run) -> str:
    """HTML of an n-link run (:class:`rrarm.PlanarRun`): its verdict (:func:`rrarm.verify_planar`'s) and, for the
    redundant task law, its figure; a law of one's own has no verdict, and the HTML says so."""
    from ..analysis.planar_verdicts import verify_planar
    from ..control.redundant import RedundantTaskController
    from .planar_figures import plot_redundant_run

    title = f"PlanarRun, {run.arm.n} links, {type(run.controller).__name__}: {html.escape(run.message)}"
    try:
        verdict = verify_planar(run)
    except TypeError as exc:
        return f"<div><p>{title}, {run.t.size} samples</p><p>{html.escape(str(exc))}</p></div>"
    figure = ""
    if isinstance(run.controller, RedundantTaskController):
        figure = (
            f'<img style="max-width:760px" src="data:image/png;base64,{_figure_png(plot_redundant_run(run, verdict))}">'
        )
    return (
        f"<div><p>{title}, {run.t.size} samples</p>"
        f'<div style="display:flex;gap:1em;flex-wrap:wrap;align-items:flex-start">{_verdict_table(verdict)}'
        f"{figure}</div></div>"
    )


class InlineAnimation:
    """An animation rendered to MP4 in memory, shown in a notebook as an HTML5 video.

    Parameters
    ----------
    result : SimulationResult or PlanarRun
        A two-link result must carry its ``arm`` and ``reference`` (as :func:`rrarm.simulate` records them).
    **options
        Passed to :func:`rrarm.viz.animation.render_animation` (an n-link run's to
        :func:`rrarm.viz.planar_animation.render_planar_animation`); defaults to 480 x 480 px at 25 fps.
    """

    def __init__(self, result, **options):
        from ..sim.planar_run import PlanarRun
        from .animation import render_animation
        from .planar_animation import render_planar_animation

        options = {"fps": 25, "width_px": 480, "height_px": 480, **options}
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "animation.mp4"
            if isinstance(result, PlanarRun):  # the n-link run draws every link
                self.frames = render_planar_animation(result, [("mp4", path)], **options)
            elif result.arm is None or result.reference is None:
                raise ValueError("this result does not record its arm and reference; simulate it with rrarm.simulate")
            else:
                self.frames = render_animation(result, result.arm, result.reference, [("mp4", path)], **options)
            self.data = path.read_bytes()
        self.fps = options["fps"]

    def save(self, path) -> None:
        """Write the MP4 to ``path``."""
        Path(path).write_bytes(self.data)

    def _repr_html_(self) -> str:
        encoded = base64.b64encode(self.data).decode("ascii")
        return (
            f'<video controls loop muted playsinline style="max-width:100%" '
            f'src="data:video/mp4;base64,{encoded}"></video>'
        )
