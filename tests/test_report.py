"""The HTML report and the demo's index, opened in a real (headless) browser."""

import json
from pathlib import Path

import pytest
from helpers import SHORT_SCENARIO
from helpers import rrarm_cli as run_cli

REPO = Path(__file__).resolve().parents[1]

SHORT = SHORT_SCENARIO


def check_page_resources(page, *, video_duration=None):
    assert page.console_errors == []
    page.wait_for_load_state("load")
    sizes = page.evaluate("[...document.images].map(i => [i.complete, i.naturalWidth, i.naturalHeight])")
    assert sizes and all(complete and w > 0 and h > 0 for complete, w, h in sizes), sizes
    if video_duration is not None:
        page.wait_for_function("document.getElementById('animation').readyState >= 1", timeout=20000)
        duration = page.evaluate("document.getElementById('animation').duration")
        assert duration == pytest.approx(video_duration, abs=1e-3)
        assert page.evaluate("document.getElementById('animation').videoWidth") == 320


def verdict_cells(page):
    return page.evaluate(
        "[...document.querySelectorAll('#verdict-table tr[data-check]')]"
        ".map(r => [r.dataset.check, r.querySelector('.verdict-cell').textContent.trim()])"
    )


@pytest.mark.slow
def test_report_is_self_contained_and_loads_everything(tmp_path, browser):
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT)
    out = tmp_path / "out"
    assert run_cli("run", scenario, "--out", out).returncode == 0
    text = (out / "report.html").read_text()
    # No network and no external files: every src is inline data.
    assert "http://" not in text and "https://" not in text
    assert 'src="data:' in text and text.count('src="') == text.count('src="data:')
    page = browser.open((out / "report.html").as_uri())
    check_page_resources(page, video_duration=2.5)
    metrics = json.loads((out / "metrics.json").read_text())
    expected = [[c["name"], "PASS" if c["passed"] else "FAIL"] for c in metrics["checks"]]
    assert verdict_cells(page) == expected
    assert page.inner_text("#overall-verdict") == "PASS"
    # The command that made the report, as given (here to rrarm.cli.main, not pytest's own argv).
    assert f"rrarm run {scenario} --out {out}" in page.inner_text("#provenance ~ pre")
    page.screenshot(path=str(tmp_path / "report.png"), full_page=True)
    assert (tmp_path / "report.png").stat().st_size > 50_000
    pdf = page.pdf()  # prints: Chromium renders it to PDF without error
    assert pdf[:4] == b"%PDF" and len(pdf) > 50_000
    page.close()


def test_a_failing_run_shows_its_failed_checks(tmp_path, browser):
    scenario = tmp_path / "wrong.toml"
    scenario.write_text(SHORT.replace("[simulation]", "[controller.model.relative_error]\nm2 = 0.3\n[simulation]"))
    out = tmp_path / "out"
    assert run_cli("run", scenario, "--out", out, "--format", "gif").returncode == 1
    page = browser.open((out / "report.html").as_uri())
    check_page_resources(page)
    cells = dict(verdict_cells(page))
    # A wrong model: the exact-model check does not apply, the forced equation holds, tracking fails.
    assert cells["matches_error_dynamics"] == "not evaluated" and cells["completed"] == "PASS"
    assert cells["matches_forced_error_dynamics"] == "PASS" and "FAIL" in (cells["final_error"], cells["settles"])
    assert page.inner_text("#overall-verdict") == "FAIL"
    page.close()


@pytest.mark.slow
def test_demo_index_links_both_reports(demo_run, browser):
    proc, out = demo_run
    assert proc.returncode == 0, proc.stderr
    page = browser.open((out / "index.html").as_uri())
    check_page_resources(page)
    cases = page.evaluate("[...document.querySelectorAll('figure.case')].map(f => [f.dataset.case, f.querySelector('.badge').textContent])")
    assert cases == [["horizontal", "PASS"], ["vertical", "PASS"]]
    page.click("text=vertical")
    page.wait_for_load_state("load")
    assert page.url.endswith("vertical/report.html")
    assert page.inner_text("#overall-verdict") == "PASS"
    page.close()


def test_a_theory_checks_figure_prints_with_its_meaning():
    from rrarm.analysis.verdict import Check
    from rrarm.io.summaries import _with_margin

    held = Check("reaching_condition", "margin", -2.27, 0.0, "m/s^2", True)
    broken = Check("reaching_condition", "margin", 1.2, 0.0, "m/s^2", False)
    assert _with_margin(held) == "reaching_condition -2.27 against 0 m/s^2 (PASS, 2.27 to spare)"
    assert _with_margin(broken) == "reaching_condition 1.2 against 0 m/s^2 (FAIL, 1.2 over)"
    # A figure that is a lower bound's says only its status, never a spare or an excess read the wrong way.
    clear = Check("clear_of_singularity", "det", 0.5, 0.01, "m^2", True)
    near = Check("clear_of_singularity", "det", 0.005, 0.01, "m^2", False)
    assert _with_margin(clear) == "clear_of_singularity 0.5 against 0.01 m^2 (PASS)"
    assert _with_margin(near) == "clear_of_singularity 0.005 against 0.01 m^2 (FAIL)"
