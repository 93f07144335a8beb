"""Benchmark: many closed-loop runs, rrarm.simulate_batch against NumPy and MuJoCo, in one run.

Run:  .venv/bin/python benchmarks/bench_sim.py [--runs 10000] [--repeat 3]

The job: N independent runs of 1 s of the exercise in the vertical plane,
classical RK4 at 1 ms, the operational-space controller at every RK4 stage,
initial angles perturbed uniformly by up to 0.1 rad. Printed (medians):

* rrarm.simulate_batch (Numba: SIMD across blocks of 4 runs, blocks in
  parallel on every core), and the same on one thread;
* the job as a plain single-threaded C loop (benchmarks/c_loop.c, built here
  with ``cc -O2``; skipped if there is no C compiler);
* a straightforward NumPy implementation vectorised over the batch (RK4 over
  arrays of shape (N, 2), rrarm's broadcasting model and controller);
* MuJoCo stepping the exported arm with its RK4 integrator, the controller
  computed once per step (so compared with simulate_batch holding the torque
  for one step), on a subset of the runs;
* one 10 s run with the same fixed step, after warm-up, against the C loop's
  time per run scaled to 10 s;
* the processor, and the doubles one core multiplies per second in scalar,
  128-bit and 256-bit instructions (benchmarks/simd_throughput.c): their
  ratio times the cores bounds what any SIMD loop gains over a scalar loop
  of the same arithmetic on this machine;

and the largest difference of the final states between the implementations.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import rrarm
from rrarm.model.engines import MujocoArm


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


def c_loop_runs(arm, q0, duration, h, repeat):
    """(median seconds in the loop, final states) of benchmarks/c_loop.c, or None without a C compiler."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "c_loop"
        subprocess.run([compiler, "-O2", "-o", str(exe), str(Path(__file__).with_name("c_loop.c")), "-lm"], check=True)
        params = " ".join(repr(float(getattr(arm, f))) for f in ("l1", "l2", "r1", "r2", "m1", "m2", "iz1", "iz2", "g"))
        stdin = f"{params}\n{len(q0)} {int(round(duration / h))} {h!r}\n" + "\n".join(f"{float(a)!r} {float(b)!r}" for a, b in q0)
        times, finals = [], None
        for _ in range(repeat):
            done = subprocess.run([str(exe)], input=stdin, capture_output=True, text=True, check=True)
            times.append(float(done.stderr))
            finals = np.loadtxt(done.stdout.splitlines())
    return statistics.median(times), finals


def multiply_throughput():
    """Gflop/s of scalar, 128-bit and 256-bit multiplies on one core (benchmarks/simd_throughput.c), or None."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "simd_throughput"
        source = Path(__file__).with_name("simd_throughput.c")
        if subprocess.run([compiler, "-O2", "-mavx", "-o", str(exe), str(source)], capture_output=True).returncode:
            return None  # not an x86 machine with AVX
        return [float(x) for x in subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()]


def cpu_description() -> str:
    """The processor's name, family and model, and its widest vector extension (what bounds the SIMD gain)."""
    try:
        info = Path("/proc/cpuinfo").read_text()
    except OSError:
        return "unknown (no /proc/cpuinfo)"
    fields = dict(line.split(":", 1) for line in info.splitlines()[:30] if ":" in line)
    fields = {k.strip(): v.strip() for k, v in fields.items()}
    flags = set(fields.get("flags", "").split())
    widest = "AVX-512" if "avx512f" in flags else "AVX2" if "avx2" in flags else "AVX" if "avx" in flags else "SSE"
    # AMD family 23 models below 0x30 (Zen 1, Zen+) execute each 256-bit AVX instruction as two 128-bit halves.
    halves = fields.get("vendor_id") == "AuthenticAMD" and fields.get("cpu family") == "23" and int(fields.get("model", "0")) < 0x30
    return (f"{fields.get('model name', '?')}, family {fields.get('cpu family', '?')} model {fields.get('model', '?')}, "
            f"{widest}{' (256-bit instructions as two 128-bit halves)' if halves else ''}")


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
    import numba

    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    t_one, one = median_time(lambda: rrarm.simulate_batch(arm, q0, [0, 0], duration, step=h), args.repeat)
    numba.set_num_threads(threads)
    t_numpy, (q_np, qd_np) = median_time(lambda: numpy_batch(arm, ctrl, q0, duration, h), 1)
    c_loop = c_loop_runs(arm, q0, duration, h, args.repeat)
    m = min(args.mujoco_runs, args.runs)
    t_mj, mj_final = median_time(lambda: mujoco_runs(arm, ctrl, q0[:m], duration, h), 1)
    held = rrarm.simulate_batch(arm, q0[:m], [0, 0], duration, step=h, control_rate=1 / h)
    rrarm.simulate_batch(arm, q0[0], [0, 0], 10.0, step=h)
    t_single, _ = median_time(lambda: rrarm.simulate_batch(arm, q0[0], [0, 0], 10.0, step=h), 21)
    flops = multiply_throughput()

    ours, numpy_rate, mj_rate = args.runs / t_batch, args.runs / t_numpy, m / t_mj
    print(f"job: {args.runs} runs x {duration:g} s, RK4 at {h * 1e3:g} ms, controller every stage, vertical plane; "
          f"{threads} Numba threads")  # fmt: skip
    print(f"machine: {cpu_description()}")
    if flops is not None:
        # The batch's ceiling over a scalar loop doing the same arithmetic: the doubles a core multiplies per
        # second in vectors over those in scalars, times the cores.
        gain = max(flops[1:]) / flops[0]
        print(f"  multiplies, one core: scalar {flops[0]:.2f}, 128-bit {flops[1]:.2f}, 256-bit {flops[2]:.2f} Gflop/s: "
              f"vectors {gain:.2f} x scalar, so at most {gain:.2f} x {threads} cores = {gain * threads:.1f} x a scalar "
              "loop of the same arithmetic")  # fmt: skip
    print(f"  rrarm.simulate_batch      : {ours:10.0f} runs/s  ({t_batch:.3f} s, median of {args.repeat})")
    print(f"  the same on 1 thread      : {args.runs / t_one:10.0f} runs/s  ({t_one:.3f} s)    "
          f"{threads} threads / 1 = {t_one / t_batch:6.2f} x")  # fmt: skip
    if c_loop is not None:
        print(f"  plain C loop, 1 thread    : {args.runs / c_loop[0]:10.0f} runs/s  ({c_loop[0]:.3f} s)    "
              f"rrarm / C      = {c_loop[0] / t_batch:6.2f} x (1 thread: {c_loop[0] / t_one:.2f} x)")  # fmt: skip
    else:
        print("  plain C loop              : skipped (no C compiler)")
    print(f"  NumPy over the batch      : {numpy_rate:10.0f} runs/s  ({t_numpy:.3f} s)   rrarm / NumPy  = {ours / numpy_rate:6.1f} x")
    print(f"  MuJoCo mj_step RK4 loop   : {mj_rate:10.0f} runs/s  ({m} runs)      rrarm / MuJoCo = {ours / mj_rate:6.1f} x")
    if c_loop is not None:
        c_single = c_loop[0] / args.runs * (10.0 / duration)  # the C loop's time per run, scaled to 10 s
        print(f"  one 10 s run (10,000 steps): {t_single * 1e3:.2f} ms after warm-up (median of 21); the C loop's "
              f"{c_single * 1e3:.2f} ms per 10 s run: rrarm / C = {t_single / c_single:.2f} x (target <= 1.2)")  # fmt: skip
    else:
        print(f"  one 10 s run (10,000 steps): {t_single * 1e3:.2f} ms after warm-up (median of 21)")
    assert np.array_equal(one.q_final, batch.q_final), "results depend on the number of threads"
    dev_np = max(np.max(np.abs(batch.q_final - q_np)), np.max(np.abs(batch.qd_final - qd_np)))
    dev_mj = np.max(np.abs(np.column_stack([held.q_final, held.qd_final]) - mj_final))
    dev_c = np.max(np.abs(np.column_stack([batch.q_final, batch.qd_final]) - c_loop[1])) if c_loop else float("nan")
    print(f"  final states: |batch - NumPy| <= {dev_np:.1e}; |batch - C| <= {dev_c:.1e}; "
          f"|batch (torque held per step) - MuJoCo| <= {dev_mj:.1e}")  # fmt: skip


if __name__ == "__main__":
    main()
