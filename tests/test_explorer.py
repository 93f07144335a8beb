"""The explorer page in headless Chromium: sliders re-simulate, and the page agrees with the library."""

import subprocess
import sys

import numpy as np
import pytest

import rrarm
from rrarm.app.shipped import exercise_scenario_path


@pytest.fixture(scope="module")
def explorer_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("explore") / "explore.html"
    proc = subprocess.run([sys.executable, "-m", "rrarm", "explore", "--out", str(out), "--no-browser"],
                          capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return out


def set_slider(page, slider, value):
    page.evaluate(f"""() => {{ const el = document.getElementById('{slider}');
        el.value = {value}; el.dispatchEvent(new Event('input')); }}""")


def library_run(wn, zeta, mass_error, rate):
    s = rrarm.load_scenario(exercise_scenario_path("vertical"))
    arm_hat = rrarm.with_relative_errors(s.arm, {"m1": mass_error, "m2": mass_error})
    kp, kd = rrarm.gains_from_natural_frequency(wn, zeta)
    ctrl = rrarm.OperationalSpaceController(arm_hat, s.reference, kp=kp, kd=kd)
    return rrarm.simulate(s.arm, ctrl, s.q0, s.qd0, s.simulation.duration, control_rate=rate or None)


def page_result(page):
    return page.evaluate("() => { const r = window.rrarmExplorer.last; return {t: r.t, e: r.e_norm, "
                         "final: r.final_error, params: r.params, elapsed: r.elapsed_ms}; }")  # fmt: skip


def test_moving_sliders_changes_the_error_as_the_library_predicts(explorer_file, browser, tmp_path):
    page = browser.open(explorer_file.as_uri())
    page.wait_for_function("window.rrarmExplorer && window.rrarmExplorer.updates >= 1")
    assert page.console_errors == []
    first = page_result(page)
    assert first["params"] == {"wn": 5.0, "zeta": 1.0, "massError": 0.0, "rate": 0}
    # Continuous control: the page's RK4 against the library's DOP853.
    np.testing.assert_allclose(first["e"], library_run(5.0, 1.0, 0.0, None).error_norm, atol=1e-8)

    # Sampled control at 100 Hz with a 20 % mass error: the same algorithm on both sides.
    set_slider(page, "mass", 20)
    set_slider(page, "rate", 4)  # RATES[4] = 100 Hz
    page.wait_for_function("window.rrarmExplorer.updates >= 3")
    sampled = page_result(page)
    assert sampled["params"]["rate"] == 100 and sampled["params"]["massError"] == pytest.approx(0.2)
    expected = library_run(5.0, 1.0, 0.2, 100.0)
    np.testing.assert_allclose(sampled["t"], expected.t, atol=1e-12)
    np.testing.assert_allclose(sampled["e"], expected.error_norm, rtol=1e-9, atol=1e-12)
    assert sampled["final"] > 1e-3 > first["final"]  # the mismatch shows as a lasting error

    # A faster design settles faster: wn = 10 leaves less error at t = 1 s than wn = 5.
    set_slider(page, "mass", 0)
    set_slider(page, "rate", 0)
    set_slider(page, "wn", 10)
    page.wait_for_function("window.rrarmExplorer.updates >= 6")
    fast = page_result(page)
    k = fast["t"].index(1.0)
    assert fast["e"][k] < 0.05 * first["e"][k]
    np.testing.assert_allclose(fast["e"], library_run(10.0, 1.0, 0.0, None).error_norm, atol=1e-7)
    # Within a fraction of a second of each change.
    assert fast["elapsed"] < 500
    assert "converges" in page.inner_text("#summary")
    page.screenshot(path=str(tmp_path / "explorer.png"))
    assert page.console_errors == []
    page.close()


def test_explore_rejects_what_it_cannot_show(tmp_path):
    scenario = tmp_path / "pd.toml"
    scenario.write_text('[initial]\nq_deg = [-60, 120]\n[controller]\ntype = "joint_pd"\n')
    proc = subprocess.run([sys.executable, "-m", "rrarm", "explore", str(scenario), "--no-browser",
                           "--out", str(tmp_path / "x.html")], capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 2 and "operational_space" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.html").exists()
