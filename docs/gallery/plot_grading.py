"""
Grading a submission with a classic mistake
===========================================

What ``rrarm grade submission.py`` does for a teacher, from the library. The submission is a correct solution of
the exercise (``tests/grading/correct.py``) with one mistake the catalogue knows planted in it: B11 written
without the factor 2 on beta cos q2.
The grader checks each function against rrarm's model at random states of random arms, names the mistake, and,
because credit does not cascade, grades the controller with rrarm's B in place of the student's wrong one. The
class summary's figure is drawn from the same reports; here it is drawn for this one submission beside a correct
one.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from rrarm.grading.grade import grade_submission
from rrarm.grading.config import GradingConfig
from rrarm.grading.output import report_text

# A correct solution written from the exercise's equations: the test suite's, which scores full marks.
try:
    HERE = Path(__file__).resolve().parent
except NameError:  # the manual's build runs each example in its own folder, without __file__
    HERE = Path.cwd()
CORRECT = (HERE.parents[1] / "tests" / "grading" / "correct.py").read_text()
# The mistake: B11 = alpha + beta cos q2 instead of alpha + 2 beta cos q2.
MISTAKEN = CORRECT.replace("[[a + 2 * b * c2,", "[[a + b * c2,")
assert MISTAKEN != CORRECT
print(MISTAKEN[MISTAKEN.index("def mass_matrix"):MISTAKEN.index("def coriolis_matrix")])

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
