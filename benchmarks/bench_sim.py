"""Benchmark: many closed-loop runs, rrarm.simulate_batch against NumPy and MuJoCo, in one run.

Run:  .venv/bin/python benchmarks/bench_sim.py [--runs 10000] [--repeat 3]

The job: N independent runs of 1 s of the exercise in the vertical plane,
classical RK4 at 1 ms, the operational-space controller at every RK4 stage,
initial angles perturbed uniformly by up to 0.1 rad. Printed (medians):

* rrarm.simulate_batch (Numba, parallel over runs on every core);
* a straightforward NumPy implementation vectorised over the batch (RK4 over
  arrays of shape (N, 2), rrarm's broadcasting model and controller);
* MuJoCo stepping the exported arm with its RK4 integrator, the controller
  computed once per step (so compared with simulate_batch holding the torque
  for one step), on a subset of the runs;
* one 10 s run with the same fixed step, after warm-up;

and the largest difference of the final states between the implementations.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import rrarm
from rrarm.engines import MujocoArm


def numpy_batch(arm, controller, q0, duration, h):
    q, qd = q0.copy(), np.zeros_like(q0)

    def f(t, q, qd):
        return qd, arm.forward_dynamics(q, qd, controller(t, q, qd))

    for k in range(int(round(duration / h))):
        t = k * h
        k1q, k1w = f(t, q, qd)
        k2q, k2w = f(t + h / 2, q + h / 2 * k1q, qd + h / 2 * k1w)
        k3q, k3w = f(t + h / 2, q + h / 2 * k2q, qd + h / 2 * k2w)
        k4q, k4w = f(t + h, q + h * k3q, qd + h * k3w)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd = qd + h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)
    return q, qd


def mujoco_runs(arm, controller, q0, duration, h):
    import mujoco

    engine = MujocoArm(arm)
    model, data = engine.model, engine.data
    model.opt.timestep = h
    finals = []
    for q_init in q0:
        mujoco.mj_resetData(model, data)
        data.qpos[:] = q_init
        for k in range(int(round(duration / h))):
            data.ctrl[:] = controller(k * h, data.qpos, data.qvel)
            mujoco.mj_step(model, data)
        finals.append(np.concatenate([data.qpos, data.qvel]))
    return np.array(finals)


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), out


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=10_000)
    parser.add_argument("--mujoco-runs", type=int, default=100, help="runs for the (slow) MuJoCo loop")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    arm = rrarm.RRArm(g=9.81)
    ctrl = rrarm.OperationalSpaceController(arm, rrarm.Circle())
    rng = np.random.default_rng(0)
    q0 = np.array([-np.pi / 3, 2 * np.pi / 3]) + rng.uniform(-0.1, 0.1, (args.runs, 2))
    h, duration = 1e-3, 1.0

    rrarm.simulate_batch(arm, q0[:2], [0, 0], 0.01)  # compile (or load the cache) outside the timing
    t_batch, batch = median_time(lambda: rrarm.simulate_batch(arm, q0, [0, 0], duration, step=h), args.repeat)
    t_numpy, (q_np, qd_np) = median_time(lambda: numpy_batch(arm, ctrl, q0, duration, h), 1)
    m = min(args.mujoco_runs, args.runs)
    t_mj, mj_final = median_time(lambda: mujoco_runs(arm, ctrl, q0[:m], duration, h), 1)
    held = rrarm.simulate_batch(arm, q0[:m], [0, 0], duration, step=h, control_rate=1 / h)
    rrarm.simulate_batch(arm, q0[0], [0, 0], 10.0, step=h)
    t_single, _ = median_time(lambda: rrarm.simulate_batch(arm, q0[0], [0, 0], 10.0, step=h), max(args.repeat, 5))

    ours, numpy_rate, mj_rate = args.runs / t_batch, args.runs / t_numpy, m / t_mj
    import numba

    print(f"job: {args.runs} runs x {duration:g} s, RK4 at {h * 1e3:g} ms, controller every stage, vertical plane; "
          f"{numba.get_num_threads()} Numba threads")  # fmt: skip
    print(f"  rrarm.simulate_batch      : {ours:10.0f} runs/s  ({t_batch:.3f} s, median of {args.repeat})")
    print(f"  NumPy over the batch      : {numpy_rate:10.0f} runs/s  ({t_numpy:.3f} s)   rrarm / NumPy  = {ours / numpy_rate:6.1f} x")
    print(f"  MuJoCo mj_step RK4 loop   : {mj_rate:10.0f} runs/s  ({m} runs)      rrarm / MuJoCo = {ours / mj_rate:6.1f} x")
    print(f"  one 10 s run (10,000 steps): {t_single * 1e3:.2f} ms after warm-up")
    dev_np = max(np.max(np.abs(batch.q_final - q_np)), np.max(np.abs(batch.qd_final - qd_np)))
    dev_mj = np.max(np.abs(np.column_stack([held.q_final, held.qd_final]) - mj_final))
    print(f"  final states: |batch - NumPy| <= {dev_np:.1e}; |batch (torque held per step) - MuJoCo| <= {dev_mj:.1e}")


if __name__ == "__main__":
    main()
