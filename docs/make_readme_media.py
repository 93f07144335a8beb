"""Regenerate the images the README and the manual show (kept small, committed).

Run:  .venv/bin/python docs/make_readme_media.py

Writes docs/tracking_error.png (the vertical case's error against the closed
form) and docs/animation.gif (the vertical case, 480 x 480 px, 10 fps, real
time), from scenarios/vertical.toml, docs/compare_mass_error.png (the
error norms of scenarios/studies/mass_error.toml) and docs/report.png (the
top of the vertical case's report in headless Chromium), docs/sweep_gains.png
(the settling-time heat map of scenarios/sweeps/gains.toml) and
docs/compare_model_learning.png (the error norms of
scenarios/studies/model_learning.toml: a minute of simulated time each) and
docs/sweep_force_loop_stability.png (scenarios/sweeps/force_loop_stability.toml's
map: 30 runs with a wall, about 45 s on two cores).
"""

from dataclasses import replace
from pathlib import Path

import rrarm
from rrarm.viz.animation import render_animation
from rrarm.io.documents import case_label
from rrarm.viz.figures import plot_tracking_error

HERE = Path(__file__).resolve().parent


def main():
    scenario = rrarm.load_scenario(HERE.parent / "scenarios" / "vertical.toml")
    run = rrarm.run_scenario(scenario)
    fig = plot_tracking_error(run.result, run.verdict)
    fig.suptitle(case_label(run).replace("; ", "\n"), fontsize=8.5, color="0.35", x=0.01, ha="left")
    fig.savefig(HERE / "tracking_error.png", dpi=90)
    small = replace(scenario.animation, fps=10, width_px=480, height_px=480)
    render_animation(run.result, scenario.arm, scenario.reference, [("gif", HERE / "animation.gif")],
                     fps=small.fps, speed=small.speed, width_px=small.width_px, height_px=small.height_px,
                     title=case_label(run))  # fmt: skip


def comparison_figure():
    """docs/compare_mass_error.png: the error norms of scenarios/studies/mass_error.toml."""
    from rrarm.viz.figures import plot_comparison_errors
    from rrarm.config.scenario import load_scenarios

    runs = [rrarm.run_scenario(s) for s in load_scenarios(HERE.parent / "scenarios" / "studies" / "mass_error.toml")]
    fig = plot_comparison_errors(runs)
    fig.axes[0].set_title("Vertical plane: the controller's model exact, or 20 % off in both masses")
    fig.savefig(HERE / "compare_mass_error.png", dpi=90)


def model_learning_figure():
    """docs/compare_model_learning.png: the error norms of scenarios/studies/model_learning.toml."""
    from concurrent.futures import ProcessPoolExecutor

    from rrarm.viz.figures import plot_comparison_errors
    from rrarm.config.scenario import load_scenarios

    with ProcessPoolExecutor(2) as pool:
        runs = list(pool.map(rrarm.run_scenario, load_scenarios(HERE.parent / "scenarios" / "studies" / "model_learning.toml")))
    fig = plot_comparison_errors(runs)
    fig.axes[0].set_title("Model 20 % heavier, friction unknown: plain, identified, adaptive")
    fig.axes[0].set_ylim(1e-7, 3.0)
    fig.savefig(HERE / "compare_model_learning.png", dpi=90)


def report_screenshot():
    """docs/report.png: the top of the vertical case's report.html in headless Chromium (needs the test extras)."""
    import shutil
    import tempfile

    from playwright.sync_api import sync_playwright

    from rrarm.io.folders import write_run

    run = rrarm.run_scenario(rrarm.load_scenario(HERE.parent / "scenarios" / "vertical.toml"))
    with tempfile.TemporaryDirectory() as tmp:
        write_run(run, Path(tmp) / "vertical", animation_formats=("mp4",), command="rrarm demo")
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=shutil.which("chromium"),
                                        args=["--no-sandbox", "--disable-gpu", "--disable-background-networking"])  # fmt: skip
            page = browser.new_page(viewport={"width": 1100, "height": 1000}, device_scale_factor=0.75)
            page.goto((Path(tmp) / "vertical" / "report.html").as_uri())
            page.screenshot(path=str(HERE / "report.png"))
            browser.close()


def sweep_figure():
    """docs/sweep_gains.png: the settling-time heat map of scenarios/sweeps/gains.toml."""
    from rrarm.viz.figures import plot_sweep_heatmap
    from rrarm.studies.sweep import load_sweep, run_sweep

    result = run_sweep(load_sweep(HERE.parent / "scenarios" / "sweeps" / "gains.toml"))
    plot_sweep_heatmap(result, "settling_time_s").savefig(HERE / "sweep_gains.png", dpi=80)


def force_sweep_figure():
    """docs/sweep_force_loop_stability.png: the force loop's runs over the Routh-Hurwitz boundary."""
    from rrarm.studies.sweep import load_sweep, run_sweep
    from rrarm.viz.force_sweep_figures import plot_force_stability_map

    result = run_sweep(load_sweep(HERE.parent / "scenarios" / "sweeps" / "force_loop_stability.toml"))
    plot_force_stability_map(result).savefig(HERE / "sweep_force_loop_stability.png", dpi=70)


if __name__ == "__main__":
    main()
    comparison_figure()
    report_screenshot()
    sweep_figure()
    model_learning_figure()
    force_sweep_figure()
