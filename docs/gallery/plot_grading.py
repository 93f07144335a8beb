"""
Grading a submission with a classic mistake
===========================================

What ``rrarm grade submission.py`` does for a teacher, from the library. The submission below is a student's
solution of the exercise with one mistake the catalogue knows: B11 written without the factor 2 on beta cos q2.
The grader checks each function against rrarm's model at random states of random arms, names the mistake, and,
because credit does not cascade, grades the controller with rrarm's B in place of the student's wrong one. The
class summary's figure is drawn from the same reports; here it is drawn for this one submission beside a correct
one.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from rrarm.app.grading import grade_submission
from rrarm.app.grading_config import GradingConfig
from rrarm.io.grading_output import report_text

CORRECT = '''
import numpy as np

def _lumped(p):
    alpha = p["iz1"] + p["iz2"] + p["m1"] * p["r1"]**2 + p["m2"] * (p["l1"]**2 + p["r2"]**2)
    beta = p["m2"] * p["l1"] * p["r2"]
    delta = p["iz2"] + p["m2"] * p["r2"]**2
    return alpha, beta, delta

def mass_matrix(q, params):
    a, b, d = _lumped(params)
    c2 = np.cos(q[1])
    return np.array([[a + 2 * b * c2, d + b * c2], [d + b * c2, d]])

def coriolis_matrix(q, qd, params):
    _, b, _ = _lumped(params)
    h = -b * np.sin(q[1])
    return np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])

def gravity_torque(q, params):
    p = params
    n2 = p["m2"] * p["r2"] * p["g"] * np.cos(q[0] + q[1])
    return np.array([(p["m1"] * p["r1"] + p["m2"] * p["l1"]) * p["g"] * np.cos(q[0]) + n2, n2])

def tip_position(q, params):
    l1, l2 = params["l1"], params["l2"]
    return np.array([l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]), l1 * np.sin(q[0]) + l2 * np.sin(q[0] + q[1])])

def jacobian(q, params):
    l1, l2 = params["l1"], params["l2"]
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])

def jacobian_dot(q, qd, params):
    l1, l2 = params["l1"], params["l2"]
    w1, w12 = qd[0], qd[0] + qd[1]
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array([[-l1 * c1 * w1 - l2 * c12 * w12, -l2 * c12 * w12],
                     [-l1 * s1 * w1 - l2 * s12 * w12, -l2 * s12 * w12]])

def control_torque(t, q, qd, params, reference, kp, kd):
    p_d, pd_d, pdd_d = reference(t)
    J = jacobian(q, params)
    e = p_d - tip_position(q, params)
    ed = pd_d - J @ qd
    y = pdd_d + kd * ed + kp * e - jacobian_dot(q, qd, params) @ qd
    return mass_matrix(q, params) @ np.linalg.solve(J, y) + coriolis_matrix(q, qd, params) @ qd + gravity_torque(q, params)
'''
# The mistake: B11 = alpha + beta cos q2 instead of alpha + 2 beta cos q2.
MISTAKEN = CORRECT.replace("[[a + 2 * b * c2,", "[[a + b * c2,")

# %%
# Grade both with one seed (a class is graded with one), as ``rrarm grade FILE`` would with a ``grading.toml``
# that sets ``seed = 7``; the report is what the terminal shows.
config = GradingConfig(seed=7)
reports = {}
with tempfile.TemporaryDirectory() as folder:
    for name, source in (("correct.py", CORRECT), ("b11_without_2.py", MISTAKEN)):
        path = Path(folder) / name
        path.write_text(source)
        reports[name] = grade_submission(path, config)
print(report_text(reports["b11_without_2.py"]).replace(folder + "/", ""))

# %%
# Where the points went: the mistaken B costs its own values test; every other part, graded with rrarm's B in
# place of the student's, keeps its points.
fig, ax = plt.subplots(figsize=(8, 4.2), layout="constrained")
names = [t.name for t in reports["correct.py"].tests]
for offset, (label, report) in zip((-0.2, 0.2), reports.items()):
    ax.barh([i + offset for i in range(len(names))], [t.score for t in report.tests], height=0.4,
            label=f"{label}: {report.score:g} / {report.max_score:g}")
ax.set_yticks(range(len(names)), names, fontsize=7)
ax.invert_yaxis()
ax.set(xlabel="points", title="points per test, seed 7", xlim=(0, 9))
ax.legend(loc="center right")
plt.show()
