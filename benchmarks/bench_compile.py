"""Benchmark: what the compiled batch kernel costs a new machine once, and every process after.

Run:  .venv/bin/python benchmarks/bench_compile.py [--repeat 3]

Each measurement is a fresh interpreter that imports rrarm and calls
rrarm.simulate_batch once (two runs of 10 ms), then once with the damped
singularity policy (the kernel's second variant), with Numba's cache in a new
empty folder (NUMBA_CACHE_DIR): the first process compiles the kernel and
writes the cache, the next ones load it. Printed: medians over --repeat
fresh folders, and the time of ``import rrarm`` alone (which loads no Numba).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile

_CALL = """
import time
t0 = time.perf_counter()
import rrarm
t1 = time.perf_counter()
rrarm.simulate_batch(rrarm.RRArm(g=9.81), [-1.0, 2.0], [0.0, 0.0], 0.01, n_runs=2)
t2 = time.perf_counter()
rrarm.simulate_batch(rrarm.RRArm(g=9.81), [-1.0, 2.0], [0.0, 0.0], 0.01, n_runs=2, damping=0.05, damping_band=0.1)
t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2)
"""


def timed_call(cache_dir: str) -> tuple[float, float, float]:
    """(import, first simulate_batch, first damped simulate_batch) seconds in a fresh interpreter using ``cache_dir``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    out = subprocess.run([sys.executable, "-c", _CALL], env=env, capture_output=True, text=True, check=True)
    return tuple(float(v) for v in out.stdout.split())


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    imports, compiles, damped, loads = [], [], [], []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as cache:
            t_import, t_compile, t_damped = timed_call(cache)
            _, t_load, _ = timed_call(cache)
        imports.append(t_import)
        compiles.append(t_compile)
        damped.append(t_damped)
        loads.append(t_load)
    print(f"import rrarm                          : {statistics.median(imports):6.2f} s (median of {args.repeat})")
    print(f"first simulate_batch, empty cache     : {statistics.median(compiles):6.2f} s (compiles the kernel)")
    print(f"first damped simulate_batch           : {statistics.median(damped):6.2f} s (compiles its second variant)")
    print(f"first simulate_batch, cache written   : {statistics.median(loads):6.2f} s (every later process)")


if __name__ == "__main__":
    main()
