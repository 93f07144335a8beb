"""Benchmark: the compiled batch's loop for every kind (rrarm.compiled.row_kernel), kind by kind, and its compile cache.

Run:  .venv/bin/python benchmarks/bench_kinds.py [--runs 400] [--repeat 3]

Printed: for each controller kind, RK4 steps per second over all runs (N runs of the vertical exercise,
10 s at 1 ms, two cores), the median of --repeat calls after a warm-up, and "of the kernel": its rate over the
exercise's own law on the vectorized kernel, the median over --repeat pairs of calls timed back to back (a
shared host's load drifts over the minutes the whole benchmark takes, so a kernel timed once at the start
would skew every ratio); the exercise's law on every other reference kind; each interaction law on the loop with walls
(rrarm.compiled.contact_loop), N runs of its first shipped scenario in scenarios/interaction/ (10 s, its walls,
each contact onset and loss located inside its step), and impedance's sampled at 1 kHz (a tick at every step);
then, in fresh interpreters with the kernels' folder new and empty (RRARM_KERNEL_DIR, NUMBA_CACHE_DIR), the first
batch call (which compiles the loop) and the same call in the next process (which loads it from the cache), for
the loop and for the loop with walls.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rrarm
from rrarm.studies.batch_runs import batch_spec
from rrarm.kinds.controllers import CONTROLLERS
from rrarm.kinds.references import REFERENCES
from rrarm.studies.paths import BATCH

_FIRST_CALL = """
import sys, time
import rrarm
from rrarm.studies.batch_runs import batch_spec
if sys.argv[1] == "walls":
    scenario = rrarm.load_scenario("scenarios/interaction/press_force.toml")
else:
    scenario = rrarm.parse_scenario({"arm": {"plane": "vertical"}, "initial": {"q_deg": [-60.0, 120.0]},
                                     "controller": {"type": "joint_pd"}, "simulation": {"duration": 0.01}}, origin="x.toml")
t0 = time.perf_counter()
batch_spec(scenario, {}, 2).simulate()
print(time.perf_counter() - t0)
"""
REPO = Path(__file__).resolve().parents[1]
#: Where a reference kind's documented example leaves the default arm's workspace (2 m), a smaller one.
_INSIDE = {"ellipse": {"center": [1.0, 0.5], "semi_axes": [0.4, 0.2]}}


def _scenario(kind: str, *, friction: bool = True, reference: str = "circle"):
    """10 s of controller ``kind`` on reference kind ``reference`` (its documented example; the circle: the
    exercise's), the vertical arm with viscous friction unless ``friction`` is False."""
    arm = {"plane": "vertical", **({"fv1": 0.1} if friction else {})}
    document = {"arm": arm, "initial": {"q_deg": [-60.0, 120.0]}, "controller": {"type": kind},
                "simulation": {"duration": 10.0}}  # fmt: skip
    if reference != "circle":
        document["reference"] = {"type": reference, **REFERENCES[reference].file.example, **_INSIDE.get(reference, {})}
    return rrarm.parse_scenario(document, origin=f"{kind}.toml")


def _walls_scenario(kind: str):
    """Interaction law ``kind``'s first shipped scenario, 10 s, and its file's name; None where none uses it."""
    import tomllib

    for path in sorted((REPO / "scenarios" / "interaction").glob("*.toml")):
        document = tomllib.loads(path.read_text())
        if document.get("controller", {}).get("type") == kind and "variants" not in document:
            break
    else:
        return None
    scenario = rrarm.load_scenario(path)
    scenario = dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation, duration=10.0))
    return scenario, path.name


def _seconds(spec) -> float:
    t0 = time.perf_counter()
    spec.simulate()
    return time.perf_counter() - t0


def paired(scenario, kernel_spec, runs: int, repeat: int) -> tuple[float, float]:
    """Median RK4 steps per second of ``runs`` runs of ``scenario``, and the median over ``repeat`` pairs of
    its rate over the vectorized kernel's, each pair timed back to back (the host's load drifts between kinds)."""
    spec = batch_spec(scenario, {}, runs)
    spec.simulate()  # compile or load, and warm up
    rates, ratios = [], []
    for _ in range(repeat):
        kernel = _seconds(kernel_spec)
        this = _seconds(spec)
        rates.append(runs * 10_000 / this)
        ratios.append(kernel / this)
    return statistics.median(rates), statistics.median(ratios)


def first_and_cached_call(loop: str = "rows") -> tuple[float, float]:
    """Seconds of the first batch call in a new install, and of the same call in the next process."""
    with tempfile.TemporaryDirectory() as folder:
        env = {**os.environ, "RRARM_KERNEL_DIR": folder, "NUMBA_CACHE_DIR": folder}
        run = [subprocess.run([sys.executable, "-c", _FIRST_CALL, loop], env=env, capture_output=True, text=True,
                              check=True, cwd=REPO) for _ in range(2)]  # fmt: skip
        return float(run[0].stdout), float(run[1].stdout)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=400)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    kernel_spec = batch_spec(_scenario("operational_space", friction=False), {}, args.runs)
    kernel_spec.simulate()
    exercise = statistics.median(args.runs * 10_000 / _seconds(kernel_spec) for _ in range(args.repeat))
    print(f"{args.runs} runs x 10 s, RK4 at 1 ms, vertical plane (fv1 = 0.1 N m s/rad: the loop of every kind), "
          f"median of {args.repeat}; 'of the kernel': the median ratio of {args.repeat} pairs timed back to back")
    print(f"  {'exercise, vectorized kernel':<34}: {exercise:10.3g} steps/s")
    for kind in CONTROLLERS:
        if BATCH.command not in kind.backends.paths:
            print(f"  {kind.name:<34}: not run by the batch ({', '.join(sorted(kind.backends.paths))} only)")
            continue
        walls = _walls_scenario(kind.name)
        scenario = _scenario(kind.name) if walls is None else walls[0]
        rate, ratio = paired(scenario, kernel_spec, args.runs, args.repeat)
        where = "" if walls is None else f"   against walls ({walls[1]})"
        print(f"  {kind.name:<34}: {rate:10.3g} steps/s   of the kernel {ratio:5.2f}{where}")
    # Sampled-data control against walls: the controller ticks at every step, each run reading the force sensor.
    impedance, name = _walls_scenario("impedance")
    sampled = dataclasses.replace(impedance, controller=dataclasses.replace(impedance.controller, rate=1000.0))
    rate, ratio = paired(sampled, kernel_spec, args.runs, args.repeat)
    label = "impedance, sampled at 1 kHz"
    print(f"  {label:<34}: {rate:10.3g} steps/s   of the kernel {ratio:5.2f}   against walls ({name}, rate = 1000)")
    for reference in REFERENCES:
        if reference.name == "circle" or reference.backends.rows is None:
            continue
        scenario = _scenario("operational_space", reference=reference.name)
        rate, ratio = paired(scenario, kernel_spec, args.runs, args.repeat)
        print(f"  {'operational_space on ' + reference.name:<34}: {rate:10.3g} steps/s   of the kernel {ratio:5.2f}")
    for loop, what in (("rows", "the loop of every kind"), ("walls", "the loop with walls (force control)")):
        first, cached = first_and_cached_call(loop)
        print(f"{what}: first call in a new install {first:.1f} s, the next process {cached:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
