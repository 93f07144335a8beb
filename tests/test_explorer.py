"""The explorer page in headless Chromium: sliders re-simulate, the page agrees with the library, its metrics mirror Python's."""

import json
import math

import numpy as np
import pytest
from helpers import rrarm_cli

import rrarm
from rrarm.analysis.metrics import sample_metrics
from rrarm.config.shipped import exercise_scenario_path
from rrarm.io.explorer import explorer_html


@pytest.fixture(scope="module")
def explorer_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("explore") / "explore.html"
    proc = rrarm_cli("explore", "--out", out, "--no-browser")
    assert proc.returncode == 0, proc.stderr
    return out


def set_slider(page, slider, value):
    page.evaluate(f"""() => {{ const el = document.getElementById('{slider}');
        el.value = {value}; el.dispatchEvent(new Event('input')); }}""")


def library_run(wn, zeta, mass_error, rate, **options):
    s = rrarm.load_scenario(exercise_scenario_path("vertical"))
    arm_hat = rrarm.with_relative_errors(s.arm, {"m1": mass_error, "m2": mass_error})
    kp, kd = rrarm.gains_from_natural_frequency(wn, zeta)
    ctrl = rrarm.OperationalSpaceController(arm_hat, s.reference, kp=kp, kd=kd)
    return rrarm.simulate(s.arm, ctrl, s.q0, s.qd0, s.simulation.duration, control_rate=rate or None, **options)


def page_result(page):
    return page.evaluate("() => { const r = window.rrarmExplorer.last; return {t: r.t, e: r.e_norm, "
                         "final: r.final_error_m, params: r.params, elapsed: r.elapsed_ms}; }")  # fmt: skip


@pytest.mark.slow  # 7 s; the page still runs in Chromium in the fast tier (its metrics against Python, a torque limit)
def test_moving_sliders_changes_the_error_as_the_library_predicts(explorer_file, browser, tmp_path):
    page = browser.open(explorer_file.as_uri())
    page.wait_for_function("window.rrarmExplorer && window.rrarmExplorer.updates >= 1")
    assert page.console_errors == []
    first = page_result(page)
    assert first["params"] == {"wn": 5.0, "zeta": 1.0, "massError": 0.0, "rate": 0}
    # Continuous control: the page's RK4 against the library's DOP853 (tests/test_conformance.py: against its RK4).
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


def _python_metrics(samples, settings):
    """sample_metrics on the page's own samples, as a dict of plain numbers."""
    n = len(samples["t"])
    demand = np.array(samples["demand"], dtype=float).T[:, None, :]
    limit = None if settings["torque_limit"] is None else np.array([settings["torque_limit"]], dtype=float)
    damped = settings["damping"] > 0
    m = sample_metrics(np.array([samples["t"]]), np.array([samples["e_norm"]]), demand, np.array([samples["sin_q2"]]),
                       np.array([samples["cos_q2"]]), plant_lengths=np.array([settings["plant"]]),
                       duration=settings["duration"], torque_limit=limit, model_lengths=np.array([settings["model"]]),
                       damping=np.array([settings["damping"]]) if damped else None,
                       damping_band=np.array([settings["damping_band"] or np.inf]) if damped else None,
                       tolerance=settings["tolerance"], window=settings["window"]).run(0)  # fmt: skip
    assert n == len(samples["e_norm"])
    return m


@pytest.mark.parametrize("limit, damping, band", [(None, 0.0, None), ((30.0, 8.0), 0.0, None), (None, 0.2, 0.3),
                                                  ((60.0, 20.0), 0.1, None)],
                         ids=["plain", "saturating", "damped-band", "damped-constant-saturating"])  # fmt: skip
def test_the_pages_metrics_are_pythons_on_the_same_samples(explorer_file, browser, limit, damping, band):
    # Samples with everything the metrics look at: settling, a stop-free run near the boundary, saturation.
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 6.0, 601)
    e = np.exp(-t) * (1.0 + 0.3 * np.sin(7 * t)) + 1e-6 * rng.random(601)
    q2 = 0.05 + 2.9 * (0.5 + 0.5 * np.sin(0.8 * t))  # from near stretched to near folded
    demand = np.column_stack([80 * np.exp(-t) * np.cos(3 * t), 25 * np.sin(2 * t)])
    samples = {"t": t.tolist(), "e_norm": e.tolist(), "demand": demand.tolist(), "sin_q2": np.sin(q2).tolist(),
               "cos_q2": np.cos(q2).tolist()}  # fmt: skip
    settings = {"duration": 6.0, "tolerance": 0.01, "window": 2.0, "torque_limit": None if limit is None else list(limit),
                "plant": [1.0, 0.8], "model": [1.05, 0.8], "damping": damping, "damping_band": band}  # fmt: skip
    page = browser.open(explorer_file.as_uri())
    page.wait_for_function("window.rrarmExplorer && window.rrarmExplorer.updates >= 1")
    js = page.evaluate(f"""() => window.rrarmExplorer.metrics({json.dumps(samples)},
        Object.assign({json.dumps(settings)}, {{plant: {{l1: 1.0, l2: 0.8}}, model: {{l1: 1.05, l2: 0.8}}}}))""")
    py = _python_metrics(samples, {**settings, "plant": [1.0, 0.8], "model": [1.05, 0.8]})
    for name, value in js.items():
        expected = getattr(py, name)
        if expected is None or value is None:
            assert value is None and expected is None, name
        elif isinstance(expected, tuple):
            np.testing.assert_allclose(value, expected, rtol=1e-14, atol=1e-15, err_msg=name)
        elif math.isinf(expected):
            assert value is None or value == float("inf"), name  # JSON has no infinity
        else:
            assert value == pytest.approx(expected, rel=1e-14, abs=1e-15), name
    assert page.console_errors == []
    page.close()


@pytest.mark.slow
def test_the_page_honours_a_torque_limit_and_a_model_mismatch(tmp_path, browser):
    # The issue this page had: a scenario's torque limit and model were silently dropped.
    scenario = rrarm.parse_scenario({
        "arm": {"plane": "vertical"}, "initial": {"q_deg": [-60, 120]}, "simulation": {"duration": 3.0, "method": "RK4"},
        "controller": {"torque_limit": 30.0, "model": {"relative_error": {"m2": 0.2}}},
    }, origin="limited.toml")  # fmt: skip
    path = tmp_path / "limited.html"
    path.write_text(explorer_html(scenario))
    page = browser.open(path.as_uri())
    page.wait_for_function("window.rrarmExplorer && window.rrarmExplorer.updates >= 1")
    res = page.evaluate("() => { const r = window.rrarmExplorer.last; return {e: r.e_norm, sat: r.saturation_fraction, "
                        "peak: r.peak_torque_n_m}; }")  # fmt: skip
    run = rrarm.run_scenario(scenario)  # RK4 at 1 ms, the page's scheme
    assert max(res["peak"]) <= 30.0 and res["sat"][0] > 0.0
    assert res["sat"] == pytest.approx(list(run.verdict.loop.saturation_fraction), abs=1.5 / 301)
    np.testing.assert_allclose(res["e"], run.result.error_norm, atol=1e-11)
    assert "torque limits 30, 30 N m" in page.inner_text("#conditions")
    page.close()


@pytest.mark.parametrize("sections, message", [
    ({"controller": {"type": "joint_pd"}}, r"\[controller\]\.type: the joint PD controller is not run by `rrarm explore`"),
    ({"controller": {"rate": 200.0}, "noise": {"q_std_deg": 0.1}}, r"\[noise\]: measurement noise is not run by"),
    ({"controller": {"kp": [16.0, 36.0], "kd": [8.0, 12.0]}}, r"different gains per axis is not run by `rrarm explore`"),
    ({"simulation": {"duration": 600.0}}, r"\[simulation\]\.duration: 600 s is 600,000 RK4 steps"),
])  # fmt: skip
def test_explore_refuses_what_it_cannot_run_naming_the_key(tmp_path, sections, message):
    lines = ['[initial]', 'q_deg = [-60, 120]']
    for section, table in sections.items():
        lines.append(f"[{section}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in table.items()]
    scenario = tmp_path / "s.toml"
    scenario.write_text("\n".join(lines) + "\n")
    proc = rrarm_cli("explore", scenario, "--no-browser", "--out", tmp_path / "x.html")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.count("\n") == 1 and __import__("re").search(message, proc.stderr), proc.stderr
    assert "run this scenario with `rrarm run" in proc.stderr or "shorten the run" in proc.stderr
    assert not (tmp_path / "x.html").exists()
