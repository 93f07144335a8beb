"""Start-up: the wall time of `import rrarm` and of `rrarm --help` in fresh processes, and what they load.

Run:  .venv/bin/python benchmarks/bench_startup.py [--repeat 7]

Prints the median wall time of each (a new interpreter every time, as a user's shell starts one) and the
heavy packages each loads: `import rrarm` is meant to load none of scipy.optimize, matplotlib, numba or
sympy, which the commands import when they need them.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

HEAVY = ("scipy.optimize", "scipy.integrate", "matplotlib", "numba", "sympy")
PROBE = "import sys; {code}; print(','.join(m for m in {heavy!r} if m in sys.modules))"


def timed(args, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        out = subprocess.run(args, capture_output=True, text=True, check=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times), out.stdout


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args(argv)
    python = sys.executable
    bare, _ = timed([python, "-c", "pass"], args.repeat)
    imported, loaded = timed([python, "-c", PROBE.format(code="import rrarm", heavy=HEAVY)], args.repeat)
    helped, _ = timed([python, "-m", "rrarm", "--help"], args.repeat)
    print(f"python -c pass       {bare:6.3f} s (median of {args.repeat})")
    print(f"import rrarm         {imported:6.3f} s; heavy packages loaded: {loaded.strip() or 'none'}")
    print(f"rrarm --help         {helped:6.3f} s")


if __name__ == "__main__":
    main()
