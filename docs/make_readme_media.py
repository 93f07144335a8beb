"""Regenerate the two images the README shows (kept small, committed).

Run:  .venv/bin/python docs/make_readme_media.py

Writes docs/tracking_error.png (the vertical case's error against the closed
form) and docs/animation.gif (the vertical case, 480 x 480 px, 10 fps, real
time), from scenarios/vertical.toml, and docs/compare_mass_error.png (the
error norms of scenarios/studies/mass_error.toml).
"""

from dataclasses import replace
from pathlib import Path

import rrarm
from rrarm.animation import render_animation
from rrarm.output import case_label
from rrarm.plotting import plot_tracking_error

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
    from rrarm.plotting import plot_comparison_errors
    from rrarm.scenario import load_scenarios

    runs = [rrarm.run_scenario(s) for s in load_scenarios(HERE.parent / "scenarios" / "studies" / "mass_error.toml")]
    fig = plot_comparison_errors(runs)
    fig.axes[0].set_title("Vertical plane: the controller's model exact, or 20 % off in both masses")
    fig.savefig(HERE / "compare_mass_error.png", dpi=90)


if __name__ == "__main__":
    main()
    comparison_figure()
