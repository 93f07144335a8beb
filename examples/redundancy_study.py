"""The redundancy strategies compared on three tip tasks (rrarm.studies.redundancy): every run judged.

Run:  .venv/bin/python examples/redundancy_study.py [--out out/redundancy-study] [--duration S]

Writes into the folder: study.md (one table per task: each strategy's verdict and why, its closest approach to the
singularity, its joints' smallest limit margin, the self-motion's peak kinetic energy, the peak torque), one
comparison figure per task (TASK.png), and an animation of the seven-link arm (seven_links.gif). About 100 s here.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rrarm.studies.redundancy import run_redundancy_study
from rrarm.viz.planar_animation import render_planar_animation
from rrarm.viz.planar_figures import plot_redundancy_comparison


def _number(value, digits=3) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def _table(rows) -> list[str]:
    lines = [
        "| strategy | verdict | min sqrt(det J J^T) [m^2] | min limit margin [rad] | peak self-motion energy [J] "
        "| peak torque [N m] | max deviation from the closed form [m] | why it FAILed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for item in rows:
        s = item.summary()
        lines.append(
            f"| {s['strategy']} | {s['verdict']} | {_number(s['min_manipulability_m2'])} | "
            f"{_number(s['min_joint_limit_margin_rad'])} | {_number(s['peak_self_motion_energy_j'])} | "
            f"{_number(s['peak_torque_n_m'])} | {_number(s['max_deviation_from_closed_form_m'])} | "
            f"{s['reason'].split(' (')[0] or '-'} |"
        )
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/redundancy-study", help="folder to write into")
    parser.add_argument("--duration", type=float, default=None, help="every run's length [s] (default: each task's)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs = run_redundancy_study(
        duration=args.duration, progress=lambda case, strategy: print(f"{case.name}: {strategy.name}", file=sys.stderr)
    )
    document = ["# Redundancy strategies compared", ""]
    for name in dict.fromkeys(item.case.name for item in runs):
        rows = [item for item in runs if item.case.name == name]
        plot_redundancy_comparison(rows).savefig(out / f"{name}.png", dpi=90)
        document += [f"## {name}: {rows[0].case.description}", "", *_table(rows), "", f"![{name}]({name}.png)", ""]
    (out / "study.md").write_text("\n".join(document))
    seven = next(item for item in runs if item.case.name == "seven_links" and "manipulability" in item.strategy.name)
    render_planar_animation(seven.run, [("gif", out / "seven_links.gif")], speed=2.0, width_px=480, height_px=480,
                            title=f"7 links, {seven.strategy.name}: {seven.verdict.label}")  # fmt: skip
    print(f"wrote {out}/study.md, the figures and seven_links.gif")
    return 0


if __name__ == "__main__":
    sys.exit(main())
