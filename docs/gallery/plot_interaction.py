"""
Pressing on a wall: compliance control against its closed form
===============================================================

The textbook's next chapter in the library: a Kelvin-Voigt wall at x = 1.3 m, and compliance control (the
Jacobian-transpose PD with gravity compensation) pulling the tip towards a point 21 mm inside it. The tip comes to
rest where the PD's pull balances the wall's push, x_inf = (K_P + K)^-1 (K_P x_d + K x_r), and exerts
h_inf = K (K_P + K)^-1 K_P (x_d - x_r) on the wall: 10 N for these gains. The adaptive integrator stops exactly
at the contact's onset and restarts there, so the run reaches the closed form to rounding.
"""

import matplotlib.pyplot as plt
import numpy as np

import rrarm
from rrarm.analysis.interaction import compliance_steady_state
from rrarm.viz.contact_figures import plot_contact

arm = rrarm.RRArm(g=9.81)
wall = rrarm.Wall(point=(1.3, 0.0), normal=(-1.0, 0.0), stiffness=1e4, damping=50.0)
x_d = np.array([1.321, 0.8])
controller = rrarm.OperationalSpacePDController(arm, rrarm.FixedPoint(tuple(x_d)), kp=500.0, kd=100.0)
result = rrarm.simulate(arm, controller, np.radians([-20.0, 110.0]), [0.0, 0.0], 6.0,
                        environment=rrarm.Environment((wall,)))
x_inf, h_inf = compliance_steady_state(controller.kp, x_d, [wall])
(onset,) = result.contact.events
print(f"contact onset at t = {onset.t:.6f} s")
print(f"closed form: x_inf = ({x_inf[0]:.6f}, {x_inf[1]:.6f}) m, h_inf = {h_inf[0]:.6f} N")
print(f"the run at {result.t[-1]:g} s: |x - x_inf| = {np.hypot(*(result.p[-1] - x_inf)):.2g} m, "
      f"|h - h_inf| = {np.hypot(*(result.contact.exerted_force[-1] - h_inf)):.2g} N")

# %%
# The force on the wall against its closed form, and the penetration: the impact overshoots, the wall's damper
# and the PD's damping settle it onto h_inf.
fig, axes = plt.subplots(2, 1, figsize=(7.0, 5.6), sharex=True, height_ratios=(1.6, 1.0), layout="constrained")
plot_contact(result, ("h_inf in closed form", np.tile(h_inf, (result.t.size, 1))), axes=axes)
plt.show()
