"""The n-link arm's single-run loop (rrarm.simulate_planar) against the two-link one, in the same process.

Run:  .venv/bin/python benchmarks/bench_planar.py [--repeat 5] [--duration 2]

Prints the median wall time and RK4 steps per second of ``rrarm.simulate_planar`` at 1 ms under the redundant
task law (joint-space compensation, the manipulability in the null space) on 2, 3, 5 and 7 links in the vertical
plane, and of ``rrarm.simulate(..., method="RK4")`` for the exercise's vertical case (its two-link closed forms),
the yardstick measured alongside: both are NumPy loops with the controller at every RK4 stage. A last row: the
n-link Slotine-Li law (``rrarm.PlanarAdaptiveController``) on 3 links, tracking a joint path, its 12 estimates
and the energy balance's dissipation integrated with the arm.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import rrarm


def _median_seconds(run, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--duration", type=float, default=2.0, help="simulated seconds per run")
    args = parser.parse_args(argv)
    steps = int(round(args.duration / 1e-3))
    two = rrarm.RRArm(g=9.81)
    exercise = rrarm.OperationalSpaceController(two, rrarm.Circle())
    q_exercise = (-1.0471975511965976, 2.0943951023931953)
    yardstick = _median_seconds(
        lambda: rrarm.simulate(two, exercise, q_exercise, (0.0, 0.0), args.duration, method="RK4"), args.repeat
    )
    print(f"rrarm.simulate, 2 links, RK4 at 1 ms   {yardstick:7.3f} s  {steps / yardstick:9.0f} steps/s (yardstick)")
    for n in (2, 3, 5, 7):
        length = 2.0 / n  # the exercise's reach, 2 m
        arm = rrarm.PlanarArm([rrarm.Link(length, length / 2, 1.0, length**2 / 12)] * n, g=9.81)
        q0 = np.full(n, 1.5 / n)
        secondary = {} if n == 2 else {"secondary": "manipulability", "k0": 2.0, "null_damping": 1.0}
        law = rrarm.RedundantTaskController(arm, rrarm.Circle(), **secondary)
        seconds = _median_seconds(
            lambda: rrarm.simulate_planar(arm, law, q0, np.zeros(n), args.duration), args.repeat
        )
        print(
            f"rrarm.simulate_planar, {n} links          {seconds:7.3f} s  {steps / seconds:9.0f} steps/s "
            f"({seconds / yardstick:.2f} x the yardstick's time)"
        )
    arm = rrarm.PlanarArm([rrarm.Link(0.7, 0.35, 1.0, 0.7**2 / 12)] * 3, g=9.81)
    q0 = np.radians([-5.889, 42.274, 33.529])  # on the exercise's circle
    clik = rrarm.closed_loop_inverse_kinematics(arm, rrarm.Circle(), q0, args.duration)
    law = rrarm.PlanarAdaptiveController(arm, rrarm.JointPath.from_clik(clik, rrarm.Circle()))
    seconds = _median_seconds(lambda: rrarm.simulate_planar(arm, law, q0, np.zeros(3), args.duration), args.repeat)
    print(
        f"simulate_planar, adaptive, 3 links      {seconds:7.3f} s  {steps / seconds:9.0f} steps/s "
        f"({seconds / yardstick:.2f} x the yardstick's time)"
    )


if __name__ == "__main__":
    main()
