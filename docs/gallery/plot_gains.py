"""
Choosing the gains: settling time against natural frequency
===========================================================

With the exact model, the operational-space law makes each axis of the tip error a second-order system,
e'' + K_D e' + K_P e = 0, with K_P = wn^2 and K_D = 2 zeta wn. Its settling time to 1 mm is known in closed form
from e(0) and e'(0); here it is measured on simulated runs of the horizontal exercise for a range of natural
frequencies, critically damped, and set beside the prediction and the peak torque each design asks for (which
grows as wn^2).
"""

import matplotlib.pyplot as plt
import numpy as np

import rrarm

arm = rrarm.RRArm()
q0, qd0 = np.radians([-60.0, 120.0]), np.zeros(2)
frequencies = [2.0, 3.0, 5.0, 8.0, 12.0]
measured, predicted, peak = [], [], []
for wn in frequencies:
    kp, kd = rrarm.gains_from_natural_frequency(wn, 1.0)
    controller = rrarm.OperationalSpaceController(arm, rrarm.Circle(), kp=kp, kd=kd)
    result = rrarm.simulate(arm, controller, q0, qd0, duration=6.0)
    verdict = rrarm.verify(result, controller.kp, controller.kd)
    measured.append(verdict.loop.settling_time_s)
    predicted.append(verdict.design.predicted_settling_time_s)
    peak.append(max(verdict.loop.peak_torque_n_m))
    print(f"wn = {wn:4.1f} rad/s: settled at {measured[-1]:.3f} s (predicted {predicted[-1]:.3f} s), "
          f"peak torque {peak[-1]:6.1f} N m, {verdict.label}")

# %%
# The measured settling times lie on the prediction; the price of speed is torque.
fig, (ax_t, ax_tau) = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained")
ax_t.plot(frequencies, predicted, "-", color="0.6", label="closed form")
ax_t.plot(frequencies, measured, "o", color="C0", label="simulated")
ax_t.set(xlabel="natural frequency wn [rad/s]", ylabel="settling time to 1 mm [s]",
         title="critically damped (zeta = 1)")
ax_t.legend()
ax_tau.plot(frequencies, peak, "o-", color="C3")
ax_tau.set(xlabel="natural frequency wn [rad/s]", ylabel="peak |tau| [N m]", yscale="log",
           title="the torque it takes")
plt.show()
