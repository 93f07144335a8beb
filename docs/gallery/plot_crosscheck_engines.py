"""
How we know the model is right: rrarm against MuJoCo and Pinocchio
==================================================================

rrarm's dynamics are written out in closed form (the spec's B, C, N, p, J, J'). Two engines that share none of
that code compute the same quantities from the arm rrarm exports: MuJoCo from the MJCF (``mj_forward``,
``mj_fullM``, ``mj_jacSite``, ``mj_jacDot``), Pinocchio from the URDF (ABA, CRBA, RNEA, frame kinematics). Here
both are asked at 500 random states and torques of the vertical exercise's arm and of a random arm, and the
largest difference per quantity is set against the bound the test suite enforces, 1e-10.
(``validation/crosscheck_engines.py`` runs the full matrix: 8 arms x 1000 states.)
"""

import matplotlib.pyplot as plt
import numpy as np

import rrarm
from rrarm.model.engines import QUANTITIES, MujocoArm, PinocchioArm, worst_differences

rng = np.random.default_rng(1)
arms = {"the exercise's arm, vertical": rrarm.RRArm(g=9.81),
        "a random arm, vertical": rrarm.RRArm(l1=0.7, l2=1.3, r1=0.3, r2=0.8, m1=2.5, m2=0.6, iz1=0.2, iz2=0.05,
                                              g=9.81)}  # fmt: skip
worst = {}
for label, arm in arms.items():
    for engine_name, engine in (("MuJoCo", MujocoArm(arm)), ("Pinocchio", PinocchioArm(arm))):
        worst[f"{engine_name}, {label}"] = worst_differences(engine, arm, rng, n_states=500)
for name, differences in worst.items():
    print(f"{name}: " + ", ".join(f"{q} {d:.1e}" for q, d in differences.items()))

# %%
# Every quantity agrees to 1e-12 or better, a hundred times inside the 1e-10 the tests enforce.
fig, ax = plt.subplots(figsize=(8, 3.8), layout="constrained")
x = np.arange(len(QUANTITIES))
for k, (name, differences) in enumerate(worst.items()):
    ax.bar(x + (k - 1.5) * 0.2, [max(differences[q], 1e-17) for q in QUANTITIES], width=0.2, label=name)
ax.axhline(1e-10, color="tab:red", ls=":", label="bound the tests enforce")
ax.set_xticks(x, ["q''", "B", "C q' + N", "p", "J", "J' q'"])
ax.set(yscale="log", ylim=(1e-17, 1e-8), ylabel="largest |rrarm - engine|", title="500 random states per arm")
ax.legend(fontsize=7, ncols=2, loc="upper left")
plt.show()
