"""Benchmark: the whole commands the guides quote a time for, each as a fresh process, as a user types it.

Run:  .venv/bin/python benchmarks/bench_commands.py [--repeat 3] [--only NAME ...]

Each command runs once to warm up (the compiled kernels are then on disk, as on any machine after its first
sweep), then ``--repeat`` times; prints the median wall time with the fastest and slowest run, and the machine's
cores. The guides' figures of a command's time are this benchmark's output (docs/guides/sweeps.md,
identification.md, interaction.md).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: name -> the command's arguments after ``rrarm``; "{out}" is a fresh output folder.
COMMANDS = {
    "run vertical": ["run", "scenarios/vertical.toml", "--no-animation", "--out", "{out}"],
    "sweep gains": ["sweep", "scenarios/sweeps/gains.toml", "--out", "{out}"],
    "sweep mass Monte Carlo": ["sweep", "scenarios/sweeps/mass_monte_carlo.toml", "--out", "{out}"],
    "sweep force loop stability": ["sweep", "scenarios/sweeps/force_loop_stability.toml", "--out", "{out}"],
    "sweep wall MC, force control": ["sweep", "scenarios/sweeps/wall_monte_carlo_force.toml", "--out", "{out}"],
    "sweep wall MC, impedance": ["sweep", "scenarios/sweeps/wall_monte_carlo_impedance.toml", "--out", "{out}"],
    "excitation of the lab plant": [
        "excitation",
        "scenarios/identification/plant.toml",
        "-o",
        "{out}/plant-excitation.toml",
    ],
}


def time_command(arguments: list[str]) -> float:
    """Wall seconds of ``rrarm ARGUMENTS`` in a fresh process, into a fresh folder."""
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "rrarm", *(a.replace("{out}", out) for a in arguments)]
        start = time.perf_counter()
        done = subprocess.run(command, cwd=REPO, capture_output=True, text=True)
        elapsed = time.perf_counter() - start
    if done.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(command)} exited {done.returncode}: {done.stderr.strip()}")
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--only", nargs="*", choices=list(COMMANDS), help="time only these")
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores; each command warmed up once, then the median of {args.repeat} runs")
    for name, arguments in COMMANDS.items():
        if args.only and name not in args.only:
            continue
        time_command(arguments)  # warm-up: compiles what a first use compiles
        times = sorted(time_command(arguments) for _ in range(args.repeat))
        shown = " ".join(a for a in arguments if "{out}" not in a and a not in ("--out", "-o"))
        print(
            f"  {name:<30} {statistics.median(times):7.1f} s  ({times[0]:.1f} to {times[-1]:.1f})   rrarm {shown}",
            flush=True,
        )


if __name__ == "__main__":
    main()
