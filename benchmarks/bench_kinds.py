"""Benchmark: the compiled batch's loop for every kind (rrarm.compiled.row_kernel), kind by kind, and its compile cache.

Run:  .venv/bin/python benchmarks/bench_kinds.py [--runs 400] [--repeat 3]

Printed: for each controller kind, RK4 steps per second over all runs (N runs of the vertical exercise,
10 s at 1 ms, two cores), the median of --repeat calls after a warm-up, beside the exercise's own law on the
vectorized kernel measured in the same process; the exercise's law on every other reference kind; each interaction law on the loop with walls
(rrarm.compiled.contact_loop), N runs of its first shipped scenario in scenarios/interaction/ (10 s, its walls,
each contact onset and loss located inside its step); then, in fresh interpreters with the kernels' folder new
and empty (RRARM_KERNEL_DIR, NUMBA_CACHE_DIR), the first batch call (which compiles the loop) and the same
call in the next process (which loads it from the cache), for the loop and for the loop with walls.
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


def steps_per_second(kind: str, runs: int, repeat: int, *, friction: bool = True, reference: str = "circle") -> float:
    """Median RK4 steps per second over ``runs`` runs of 10 s of controller ``kind`` on reference kind
    ``reference`` (its documented example; the circle: the exercise's)."""
    arm = {"plane": "vertical", **({"fv1": 0.1} if friction else {})}
    document = {"arm": arm, "initial": {"q_deg": [-60.0, 120.0]}, "controller": {"type": kind},
                "simulation": {"duration": 10.0}}  # fmt: skip
    if reference != "circle":
        document["reference"] = {"type": reference, **REFERENCES[reference].file.example, **_INSIDE.get(reference, {})}
    scenario = rrarm.parse_scenario(document, origin=f"{kind}.toml")
    spec = batch_spec(scenario, {}, runs)
    spec.simulate()  # compile or load, and warm up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        spec.simulate()
        times.append(time.perf_counter() - t0)
    return runs * 10_000 / statistics.median(times)


def against_walls(kind: str, runs: int, repeat: int) -> tuple[float, str] | None:
    """Median RK4 steps per second over ``runs`` runs of 10 s of interaction law ``kind`` on its first shipped
    scenario, and that scenario's name; None for a kind no shipped interaction scenario uses."""
    import dataclasses
    import tomllib

    for path in sorted((REPO / "scenarios" / "interaction").glob("*.toml")):
        document = tomllib.loads(path.read_text())
        if document.get("controller", {}).get("type") == kind and "variants" not in document:
            break
    else:
        return None
    scenario = rrarm.load_scenario(path)
    scenario = dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation, duration=10.0))
    spec = batch_spec(scenario, {}, runs)
    spec.simulate()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        spec.simulate()
        times.append(time.perf_counter() - t0)
    return runs * 10_000 / statistics.median(times), path.name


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
    exercise = steps_per_second("operational_space", args.runs, args.repeat, friction=False)
    print(f"{args.runs} runs x 10 s, RK4 at 1 ms, vertical plane (fv1 = 0.1 N m s/rad: the loop of every kind), "
          f"median of {args.repeat}")
    print(f"  {'exercise, vectorized kernel':<34}: {exercise:10.3g} steps/s")
    for kind in CONTROLLERS:
        if BATCH.command not in kind.backends.paths:
            print(f"  {kind.name:<34}: not run by the batch ({', '.join(sorted(kind.backends.paths))} only)")
            continue
        walls = against_walls(kind.name, args.runs, args.repeat)
        if walls is not None:
            rate, where = walls
            print(f"  {kind.name:<34}: {rate:10.3g} steps/s   vectorized / this = {exercise / rate:5.1f} x"
                  f"   against walls ({where})")  # fmt: skip
            continue
        rate = steps_per_second(kind.name, args.runs, args.repeat)
        print(f"  {kind.name:<34}: {rate:10.3g} steps/s   vectorized / this = {exercise / rate:5.1f} x")
    for reference in REFERENCES:
        if reference.name == "circle" or reference.backends.rows is None:
            continue
        rate = steps_per_second("operational_space", args.runs, args.repeat, reference=reference.name)
        print(f"  {'operational_space on ' + reference.name:<34}: {rate:10.3g} steps/s   "
              f"vectorized / this = {exercise / rate:5.1f} x")  # fmt: skip
    for loop, what in (("rows", "the loop of every kind"), ("walls", "the loop with walls (force control)")):
        first, cached = first_and_cached_call(loop)
        print(f"{what}: first call in a new install {first:.1f} s, the next process {cached:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
