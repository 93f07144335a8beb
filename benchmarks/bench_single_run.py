"""The single-run simulation loop: one 10 s vertical exercise along each of its three schemes.

Run:  .venv/bin/python benchmarks/bench_single_run.py [--repeat 7]

Prints the median wall time of ``rrarm.simulate`` for the vertical exercise's 10 s run under
continuous control by DOP853 (the reference path), by fixed-step RK4 at 1 ms (``method="RK4"``),
and under sampled-data control at 1 kHz (zero-order hold, RK4 between ticks), and the
right-hand-side evaluations of the first. Only the public API is used, so the same script
times an older checkout (``PYTHONPATH=OLD/src``) for an A/B comparison.
"""

from __future__ import annotations

import argparse
import statistics
import time

import rrarm


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args(argv)
    arm = rrarm.RRArm(g=9.81)
    controller = rrarm.OperationalSpaceController(arm, rrarm.Circle())
    q0 = (-1.0471975511965976, 2.0943951023931953)
    cases = {"DOP853 (continuous)": {}, "RK4 at 1 ms (continuous)": {"method": "RK4"},
             "zero-order hold at 1 kHz": {"control_rate": 1000.0}}  # fmt: skip
    for name, options in cases.items():
        times = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            result = rrarm.simulate(arm, controller, q0, (0.0, 0.0), 10.0, **options)
            times.append(time.perf_counter() - start)
        evaluations = result.settings.function_evaluations
        extra = f", {evaluations} evaluations" if evaluations else ""
        print(f"{name:<26} {statistics.median(times):7.3f} s (median of {args.repeat}{extra})")


if __name__ == "__main__":
    main()
