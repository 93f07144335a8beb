"""
The exercise and its verdict
============================

The vertical case of the exercise, run from the shipped scenario file as ``rrarm run scenarios/vertical.toml``
runs it, then read the way its ``metrics.json`` is: the verdict, each check with its measurement and threshold,
and the tracking error against the closed-form solution of e'' + K_D e' + K_P e = 0.
"""

import matplotlib.pyplot as plt

import rrarm
from rrarm.config.shipped import exercise_scenario_path
from rrarm.viz.figures import plot_tracking_error

scenario = rrarm.load_scenario(exercise_scenario_path("vertical"))
run = rrarm.run_scenario(scenario)

print(run.verdict.label, "-", scenario.description)
for check in run.verdict.checks:
    print(f"  {check.name:24s} {check.status:5s} measured {check.measured:.3g} {check.unit}, "
          f"threshold {check.threshold:.3g} {check.unit}")

# %%
# Every figure is the library's own: ``rrarm.viz.figures`` takes a result and returns what it drew. The top panel
# is the error of the simulation (lines) over the closed form's prediction (dashes), on a log scale; the bottom
# panel is their difference against the verdict's accuracy threshold. Each function draws into axes it is given
# (here pyplot's), or into a figure of its own it returns (what ``rrarm run`` saves).
fig, axes = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True, height_ratios=(2.2, 1.0), layout="constrained")
plot_tracking_error(run.result, run.verdict, axes=axes)
plt.show()

# %%
# The design behind the prediction: K_P = wn^2, K_D = 2 zeta wn, and the settling time to 1 mm the closed form
# gives, against the one measured on the run.
design, loop = run.verdict.design, run.verdict.loop
print(f"largest deviation from the closed form: {design.max_deviation_from_closed_form_m:.2g} m")
print(f"settled below 1 mm at {loop.settling_time_s:.3f} s (predicted {design.predicted_settling_time_s:.3f} s)")
print(f"peak torque: {loop.peak_torque_n_m[0]:.1f}, {loop.peak_torque_n_m[1]:.1f} N m")
