"""Benchmark: how far each long command's quoted time is from what it then takes on this machine.

Run:  .venv/bin/python benchmarks/bench_estimates.py [--only NAME ...] [--no-warm-up]

Each command runs as a user types it, in a fresh process and into a fresh folder, after one warm-up run (the
compiled kernels are then on disk, as on any machine after its first use, and the machine has measured its own
rates; ``--no-warm-up`` measures a first use instead, whose quote is the project machine's and names the
compile). The quote is the figure after "about" on the first line that has one ("about 12 s", "about 2.5 min"),
taken at the figure its line calls the whole ("about X in all") where it names several. Printed per command: the
quote, the time from the quote's line to the command's end, and their ratio (taken / quoted: the target lies
between 1/1.5 and 1.5), and the command's whole wall time. A class of ten made as benchmarks/bench_grade_class.py
makes one is graded too.

``--rates`` instead runs every shipped scenario once in this process and prints each controller kind's wall
seconds per simulated second (``rrarm.run_scenario``: simulation and verdict), the figures its row's
``run_seconds_per_second`` holds. ``--references`` runs each reference kind's documented example under seven laws
(the vertical arm, 10 s each) and prints its cost against the circle's under the same law, the geometric mean over
the laws: the figure its row's ``run_cost_factor`` holds.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_commands import COMMANDS as TIMED_COMMANDS  # after the path: the commands the guides quote a time for
from bench_grade_class import make_class  # the benchmark's own class of students

#: name -> the command's arguments after ``rrarm``; "{out}" is a fresh output folder, "{class}" a made class:
#: bench_commands.py's, and the other long commands.
COMMANDS = {
    **TIMED_COMMANDS,
    "run vertical with its animation": ["run", "scenarios/vertical.toml", "--out", "{out}"],
    "run adaptive excitation": ["run", "scenarios/identification/adaptive_excitation.toml", "--no-animation", "--out", "{out}"],
    "demo": ["demo", "--no-animation", "--out", "{out}"],
    "compare robust control": ["compare", "scenarios/studies/robust_control.toml", "--out", "{out}"],
    "compare model learning": ["compare", "scenarios/studies/model_learning.toml", "--out", "{out}"],
    "compare soft and stiff": ["compare", "scenarios/interaction/soft_and_stiff.toml", "--out", "{out}"],
    "sweep adaptation gains": ["sweep", "scenarios/sweeps/adaptation_gains.toml", "--out", "{out}"],
    "sweep identification Monte Carlo": ["sweep", "scenarios/sweeps/identification_monte_carlo.toml", "--out", "{out}"],
    "grade a class of ten": ["grade", "{class}", "--out", "{out}", "--seed", "1"],
    "run seven links with its animation": ["run", "scenarios/redundant/seven_links_manipulability.toml", "--out", "{out}"],
    "sweep a redundant arm's grid": ["sweep", "scenarios/sweeps/redundancy_joint_range.toml", "--out", "{out}"],
    "run three links adaptive": ["run", "scenarios/redundant/three_links_adaptive.toml", "--out", "{out}"],
    "sweep a redundant arm's Monte Carlo": ["sweep", "scenarios/sweeps/redundancy_model_monte_carlo.toml", "--out", "{out}"],
}  # fmt: skip

_QUOTE = re.compile(r"about ([0-9.]+(?:e[+-]?[0-9]+)?) (s|min|h|days|years)\b")
_SCALE = {"s": 1.0, "min": 60.0, "h": 3600.0, "days": 86400.0, "years": 3.15e7}


def quoted_seconds(text: str) -> float | None:
    """The time a command's output quotes for the whole command [s], or None if it quotes none."""
    for line in text.splitlines():
        found = _QUOTE.findall(line)
        if not found:
            continue
        whole = re.search(r"about ([0-9.]+(?:e[+-]?[0-9]+)?) (s|min|h|days|years) in all", line)
        value, unit = whole.groups() if whole else found[0]
        return float(value) * _SCALE[unit]
    return None


def time_command(arguments: list[str], class_root: Path) -> tuple[float, float, float | None, str]:
    """(wall seconds, seconds after the quote, quoted seconds or None, the quote's line) of ``rrarm ARGUMENTS``."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}  # each line as it is printed, to time the quote's
    with tempfile.TemporaryDirectory() as out:
        filled = [a.replace("{out}", out).replace("{class}", str(class_root)) for a in arguments]
        command = [sys.executable, "-m", "rrarm", *filled]
        start = time.perf_counter()
        quoted_at, lines = None, []
        with subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              env=env) as process:  # fmt: skip
            for line in process.stdout:
                lines.append(line)
                if quoted_at is None and _QUOTE.search(line):
                    quoted_at = time.perf_counter()
        elapsed = time.perf_counter() - start
    if process.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(command)} exited {process.returncode}: {''.join(lines)[-500:]}")
    text = "".join(lines)
    line = next((ln.strip() for ln in text.splitlines() if _QUOTE.search(ln)), "")
    after = elapsed - (quoted_at - start) if quoted_at is not None else elapsed
    return elapsed, after, quoted_seconds(text), line


def kind_rates() -> None:
    """Each controller kind's wall seconds per simulated second over its shipped scenarios (geometric mean), a law
    of chapter 8's as on the circle (divided by its reference's ``run_cost_factor``)."""
    import glob
    import math

    from rrarm import run_scenario
    from rrarm.config.scenario import load_scenarios
    from rrarm.kinds.references import reference_kind

    rates: dict = {}
    paths = sorted(glob.glob(str(REPO / "scenarios" / "**" / "*.toml"), recursive=True))
    for path in (p for p in paths if "/sweeps/" not in p):
        for scenario in load_scenarios(path):
            if scenario.controller.rate is not None or scenario.simulation.method == "RK4":
                continue  # the rows hold continuous control in the adaptive integrator
            start = time.perf_counter()
            run = run_scenario(scenario)
            per_second = (time.perf_counter() - start) / float(run.result.t[-1])
            if scenario.controller.kind.theory.contact_force is None:  # a law of chapter 8: as on the circle
                per_second /= reference_kind(scenario.reference).backends.run_cost_factor
            rates.setdefault(scenario.controller.kind.name, []).append(per_second)
            print(f"  {Path(path).relative_to(REPO)} {scenario.name}: {per_second:.3f} s/s", flush=True)
    print("each kind (geometric mean, range):")
    for kind, values in sorted(rates.items()):
        mean = math.exp(sum(map(math.log, values)) / len(values))
        print(f"  {kind:<24} {mean:.3f} s/s  ({min(values):.3f} to {max(values):.3f}, {len(values)} runs)")


#: The laws --references times each reference under: every kind of chapter 8 the batch runs, stateless and adaptive.
_LAWS = ("operational_space", "operational_pd", "joint_pd", "joint_computed_torque", "adaptive_operational",
         "adaptive_joint", "sliding_mode")  # fmt: skip
#: Where a reference kind's documented example leaves the default arm's workspace (2 m), a smaller one.
_INSIDE = {"ellipse": {"center": [1.0, 0.5], "semi_axes": [0.4, 0.2]}}


def reference_costs() -> None:
    """Each reference kind's cost in ``rrarm.run_scenario`` against the circle's, law by law, and their geometric
    mean."""
    import math

    import rrarm
    from rrarm.kinds.references import REFERENCES

    def scenario(law, reference, duration=10.0):
        document = {"arm": {"plane": "vertical"}, "initial": {"q_deg": [-60.0, 120.0]}, "controller": {"type": law},
                    "simulation": {"duration": duration}}  # fmt: skip
        if reference != "circle":
            example = {**REFERENCES[reference].file.example, **_INSIDE.get(reference, {})}
            document["reference"] = {"type": reference, **example}
        return rrarm.parse_scenario(document, origin=f"{law}-{reference}.toml")

    names = [kind.name for kind in REFERENCES]
    ratios: dict = {name: [] for name in names}
    for law in _LAWS:
        rrarm.run_scenario(scenario(law, "circle", 0.5))  # the law's first calls, untimed
        cost = {}
        for name in names:
            run = scenario(law, name)
            start = time.perf_counter()
            rrarm.run_scenario(run)
            cost[name] = (time.perf_counter() - start) / run.simulation.duration
        print(f"  {law:<24} " + " ".join(f"{n} {cost[n] / cost['circle']:.2f}" for n in names), flush=True)
        for name in names:
            ratios[name].append(cost[name] / cost["circle"])
    print("each reference against the circle (geometric mean over the laws, range):")
    for name, values in ratios.items():
        mean = math.exp(sum(map(math.log, values)) / len(values))
        print(f"  {name:<12} {mean:.2f}  ({min(values):.2f} to {max(values):.2f})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", choices=list(COMMANDS), help="time only these")
    parser.add_argument("--no-warm-up", action="store_true", help="time each command's first run")
    parser.add_argument("--quotes", action="store_true", help="print each command's quote line too")
    parser.add_argument("--rates", action="store_true", help="measure each controller kind's run rate instead")
    parser.add_argument(
        "--references", action="store_true", help="measure each reference kind's cost against the circle's instead"
    )
    args = parser.parse_args()
    if args.rates:
        kind_rates()
        return
    if args.references:
        reference_costs()
        return
    print(f"{os.cpu_count()} cores; taken (from the quote to the end) / quoted should lie in [0.67, 1.5]")
    print(f"  {'command':<34} {'quoted':>8} {'taken':>8} {'ratio':>6} {'whole':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        class_root = Path(tmp) / "class"
        class_root.mkdir()
        make_class(class_root, 10)
        for name, arguments in COMMANDS.items():
            if args.only and name not in args.only:
                continue
            if not args.no_warm_up:
                time_command(arguments, class_root)
            whole, taken, quoted, line = time_command(arguments, class_root)
            ratio = f"{taken / quoted:6.2f}" if quoted else "  none"
            shown = f"{quoted:7.1f}s" if quoted else "    none"
            print(f"  {name:<34} {shown} {taken:7.1f}s {ratio} {whole:7.1f}s", flush=True)
            if args.quotes:
                print(f"      {line}")


if __name__ == "__main__":
    main()
