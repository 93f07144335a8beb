"""
A wrong model: the verdict judges what the run claims
=====================================================

Feedback linearization cancels the dynamics only as well as the controller knows them. Here the controller's
model of the vertical arm has link 2 20 % heavier than the plant's. The closed form of e'' + K_D e' + K_P e = 0 no
longer holds, so the verdict does not hold the run to it ("not evaluated", with the reason); it holds it instead to
the *forced* error equation e'' + K_D e' + K_P e = J B^-1 [(B - B_hat) y + (n - n_hat)], integrated beside the
run, and the tracking specification decides PASS or FAIL.
"""

import matplotlib.pyplot as plt
import rrarm

base = {"arm": {"plane": "vertical"}, "initial": {"q_deg": [-60.0, 120.0]}}
studies = {
    "exact model": {"name": "exact", **base},
    "m2 20 % heavier in the model": {"name": "heavier", **base,
                                     "controller": {"model": {"relative_error": {"m2": 0.2}}}},
}
runs = {}
for label, table in studies.items():
    run = rrarm.run_scenario(rrarm.parse_scenario(table))  # as a scenario file with these tables runs
    runs[label] = run.result
    print(f"{label}: {run.verdict.label}" + (f" ({run.verdict.reason})" if run.verdict.reason else ""))
    for check in run.verdict.checks:
        print(f"  {check.summary}")

# %%
# The error norms: the exact model's falls to rounding; the wrong model's settles into a steady error that the
# forced equation predicts to the integrator's tolerance.
fig, ax = plt.subplots(figsize=(7, 3.6), layout="constrained")
for label, result in runs.items():
    ax.semilogy(result.t, result.error_norm, label=label)
ax.axhline(1e-3, color="0.5", ls=":", label="tolerance 1 mm")
ax.set(xlabel="t [s]", ylabel="|e| [m]", title="vertical plane, the exercise's circle", ylim=(1e-16, 3))
ax.legend()
plt.show()
