"""Notebook use: rich display of results and animations, and the example notebook runs end to end."""

from pathlib import Path

import nbformat
import pytest
import numpy as np
from helpers import EXERCISE_Q0
from nbclient import NotebookClient

import rrarm

REPO = Path(__file__).resolve().parents[1]


def test_result_displays_its_verdict_and_tracking_figure():
    arm = rrarm.RRArm(g=9.81)
    ctrl = rrarm.OperationalSpaceController(arm, rrarm.Circle())
    res = rrarm.simulate(arm, ctrl, EXERCISE_Q0, [0.0, 0.0], 4.0)
    page = res._repr_html_()
    assert "Verdict: PASS" in page and page.count("PASS") >= 6
    assert "matches_error_dynamics" in page and 'src="data:image/png;base64,' in page
    # A wrong model shows FAIL.
    wrong = rrarm.simulate(arm, rrarm.OperationalSpaceController(rrarm.RRArm(), rrarm.Circle()), EXERCISE_Q0, [0, 0], 4.0)
    assert "Verdict: FAIL" in wrong._repr_html_()


def test_animate_returns_an_inline_video():
    arm = rrarm.RRArm()
    res = rrarm.simulate(arm, rrarm.OperationalSpaceController(arm, rrarm.Circle()), EXERCISE_Q0, [0, 0], 1.0)
    anim = res.animate(fps=10, width_px=200, height_px=200)
    assert anim.frames == 10
    assert anim.data[4:8] == b"ftyp"  # an MP4 container
    assert anim._repr_html_().startswith("<video") and "data:video/mp4;base64," in anim._repr_html_()


def test_scenario_run_displays_itself():
    run = rrarm.run_scenario(rrarm.parse_scenario({"initial": {"q_deg": [-60, 120]}, "simulation": {"duration": 6.0}}))
    assert "ScenarioRun scenario" in run._repr_html_() and "Verdict: PASS" in run._repr_html_()


@pytest.mark.slow
def test_example_notebook_runs_without_error():
    notebook = nbformat.read(REPO / "examples" / "exercise.ipynb", as_version=4)
    NotebookClient(notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(REPO)}}).execute()
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    html_outputs = [o["data"]["text/html"] for o in outputs if "data" in o and "text/html" in o["data"]]
    assert any("Verdict: PASS" in h for h in html_outputs)
    assert any(h.startswith("<video") for h in html_outputs)
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "verdict: FAIL" in text and "same motion:" in text
    assert np.isfinite(float(text.split("largest |e_sim - e_closed form| = ")[1].split(" m")[0]))
