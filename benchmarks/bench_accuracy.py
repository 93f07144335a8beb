"""Accuracy against theory: the simulated task error against the closed form, per tolerance.

Run:  .venv/bin/python benchmarks/bench_accuracy.py

For both exercise cases and a ladder of solve_ivp tolerances, prints the
largest |e_sim(t) - e_pred(t)| over the 10 s run (e_pred the closed-form
solution of e'' + K_D e' + K_P e = 0), the right-hand-side evaluations and the
median wall time of the simulation. The model is exact, so only the
integrator separates the two; the deviation shrinks with the tolerance.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

import rrarm
from rrarm.config.shipped import exercise_scenario_path

LADDER = [(1e-6, 1e-8), (1e-8, 1e-10), (1e-10, 1e-12), (1e-11, 1e-12), (1e-12, 1e-14)]


def main(repeat: int = 3):
    print(f"{'case':<11} {'rtol':>7} {'atol':>7} {'max |e_sim - e_pred| [m]':>25} {'nfev':>6} {'time [s]':>9}")
    for case in ("horizontal", "vertical"):
        s = rrarm.load_scenario(exercise_scenario_path(case))
        ctrl = rrarm.OperationalSpaceController(s.arm, s.reference, kp=s.kp, kd=s.kd)
        for rtol, atol in LADDER:
            elapsed = []
            for _ in range(repeat):
                start = time.perf_counter()
                res = rrarm.simulate(s.arm, ctrl, s.q0, s.qd0, s.simulation.duration, rtol=rtol, atol=atol)
                elapsed.append(time.perf_counter() - start)
            e_pred, _ = rrarm.predicted_error(res.t, res.e[0], res.ed[0], ctrl.kp, ctrl.kd)
            deviation = np.max(np.linalg.norm(res.e - e_pred, axis=-1))
            default = "  (default)" if (rtol, atol) == (rrarm.SimulationSettings().rtol, rrarm.SimulationSettings().atol) else ""
            print(f"{case:<11} {rtol:>7.0e} {atol:>7.0e} {deviation:>25.2e} {res.settings.function_evaluations:>6} "
                  f"{statistics.median(elapsed):>9.3f}{default}")  # fmt: skip


if __name__ == "__main__":
    main()
