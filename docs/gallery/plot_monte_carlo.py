"""
Monte Carlo in the compiled batch: how much does a wrong mass cost?
===================================================================

``rrarm.simulate_batch`` runs N closed loops in one call, each with its own parameters, in a compiled RK4 kernel
(Numba, in the default install). Here 2,000 runs of the vertical exercise, each with the controller's link
masses drawn uniformly within +-20 % of the plant's, measured by the same metrics a single run's verdict uses.
The steady-state error grows with the mass error; the exact model's run (the first) tracks to rounding.
"""

import time

import matplotlib.pyplot as plt
import numpy as np

import rrarm

arm = rrarm.RRArm(g=9.81)
rng = np.random.default_rng(2026)
n = 2000
relative = rng.uniform(-0.2, 0.2, size=(n, 2))
relative[0] = 0.0  # run 0: the exact model
model = {"m1": arm.m1 * (1 + relative[:, 0]), "m2": arm.m2 * (1 + relative[:, 1])}

start = time.perf_counter()
batch = rrarm.simulate_batch(arm, np.radians([-60.0, 120.0]), [0.0, 0.0], 10.0, model=model, kp=25.0, kd=10.0)
elapsed = time.perf_counter() - start
rms = batch.steady_state_rms_error
print(f"{n} runs of 10 s (RK4 at 1 ms) in {elapsed:.2f} s, the kernel's load or first compile included")
print(f"all completed: {bool(batch.success.all())}; exact model's steady RMS error {rms[0]:.2g} m")
print(f"steady RMS error: median {np.median(rms) * 1e3:.1f} mm, 95th percentile {np.percentile(rms, 95) * 1e3:.1f} mm; "
      f"{int(np.sum(rms <= 1e-3))} of {n} within the 1 mm tolerance")

# %%
# The steady-state RMS error over the two mass errors: smallest near the exact model and along a valley where
# the two errors partly offset each other, largest where both masses are underestimated.
fig, ax = plt.subplots(figsize=(6.4, 4.6), layout="constrained")
dots = ax.scatter(100 * relative[:, 0], 100 * relative[:, 1], c=1e3 * rms, s=9, cmap="viridis")
fig.colorbar(dots, ax=ax, label="steady-state RMS |e| [mm]")
ax.set(xlabel="error of the model's m1 [%]", ylabel="error of the model's m2 [%]",
       title="2,000 runs, vertical plane, wn = 5 rad/s, zeta = 1")
plt.show()
