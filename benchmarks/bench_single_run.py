"""The single-run simulation loop: one 10 s vertical exercise along each of its three schemes.

Run:  .venv/bin/python benchmarks/bench_single_run.py [--repeat 7]

Prints the median wall time of ``rrarm.simulate`` for the vertical exercise's 10 s run under
continuous control by DOP853 (the reference path), by fixed-step RK4 at 1 ms (``method="RK4"``),
and under sampled-data control at 1 kHz (zero-order hold, RK4 between ticks), and compliance
control pressing a wall for 6 s (press_compliance.toml: DOP853 with the contact's events), with
the right-hand-side evaluations of the adaptive ones. Only the public API is used, so the same script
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
    circle = rrarm.OperationalSpaceController(arm, rrarm.Circle())
    q0 = (-1.0471975511965976, 2.0943951023931953)
    # Compliance control pressing a wall (press_compliance.toml's law, wall and start): the contact's events.
    press = rrarm.OperationalSpacePDController(arm, rrarm.FixedPoint((1.321, 0.8)), kp=500.0, kd=100.0)
    wall = rrarm.Environment((rrarm.Wall(point=(1.3, 0.0), normal=(-1.0, 0.0), stiffness=1e4, damping=50.0),))
    q_press = (-0.3490658503988659, 1.9198621771937625)  # (-20, 110) deg
    cases = {  # name: (law, q0, duration [s], options)
        "DOP853 (continuous)": (circle, q0, 10.0, {}),
        "RK4 at 1 ms (continuous)": (circle, q0, 10.0, {"method": "RK4"}),
        "zero-order hold at 1 kHz": (circle, q0, 10.0, {"control_rate": 1000.0}),
        "DOP853 against a wall": (press, q_press, 6.0, {"environment": wall}),
    }
    for name, (law, start_q, duration, options) in cases.items():
        times = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            result = rrarm.simulate(arm, law, start_q, (0.0, 0.0), duration, **options)
            times.append(time.perf_counter() - start)
        evaluations = result.settings.function_evaluations
        extra = f", {evaluations} evaluations" if evaluations else ""
        print(f"{name:<26} {statistics.median(times):7.3f} s (median of {args.repeat}{extra})")


if __name__ == "__main__":
    main()
