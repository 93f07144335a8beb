"""Benchmark: grading a class of 100 with ``rrarm grade DIR --workers 2`` (the issue's target: at most 5 min).

Run:  .venv/bin/python benchmarks/bench_grade_class.py [--students 100] [--workers 2]

The class is made from tests/grading/correct.py: two in five correct, the others each with one or two
catalogued mistakes (a model part, the controller, or both), one folder per student as GitHub Classroom
clones them, graded with the default grading (seven parts, three closed loops each). Printed: the wall
time of the whole command (finding, grading, writing the gradebook and the summary), the time per
submission, and the summary's mean score and mistake counts (a check that the class was really graded).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CORRECT = Path(__file__).resolve().parents[1] / "tests" / "grading" / "correct.py"
#: One textual change per catalogued mistake (as tests/test_grade.py makes them).
CHANGES = (
    ("[[a + 2 * b * c2,", "[[a + b * c2,"),
    ('n2 = p["m2"] * p["r2"] * p["g"] * np.cos(q[0] + q[1])', 'n2 = p["m2"] * p["r2"] * p["g"] * np.cos(q[1])'),
    ("[l1 * c1 + l2 * c12, l2 * c12]])", "[l1 * c1 + l2 * c12, l2 * c12]]).T"),
    ("w1, w12 = qd[0], qd[0] + qd[1]", "w1, w12 = qd[0], qd[0]"),
    ("y = pdd_d + kd", "y = kd"),
    (" - jacobian_dot(q, qd, params) @ qd", ""),
    ("np.linalg.solve(J, y)", "J.T @ y"),
)


def make_class(root: Path, students: int) -> None:
    source = CORRECT.read_text()
    for k in range(students):
        text = source
        if k % 5 >= 2:  # three in five make mistakes: one, or two in different places
            for old, new in {CHANGES[k % len(CHANGES)], CHANGES[(3 * k + 1) % len(CHANGES)]} if k % 2 else {CHANGES[k % len(CHANGES)]}:
                text = text.replace(old, new)
        folder = root / f"student-{k:03d}"
        folder.mkdir()
        (folder / "submission.py").write_text(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--students", type=int, default=100)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "class"
        root.mkdir()
        make_class(root, args.students)
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "rrarm", "grade", str(root), "--out", str(Path(tmp) / "out"),
                               "--workers", str(args.workers), "--seed", "1"], capture_output=True, text=True)  # fmt: skip
        wall = time.perf_counter() - start
        if done.returncode != 0:
            sys.exit(f"rrarm grade failed: {done.stderr}")
        summary = json.loads((Path(tmp) / "out" / "class_summary.json").read_text())
    print(f"rrarm grade of {args.students} submissions on {args.workers} workers: {wall:.1f} s "
          f"({wall / args.students:.2f} s per submission; target <= 300 s for 100)")  # fmt: skip
    print(f"  mean {summary['mean']:.1f} / {summary['max_score']:g}, full marks {summary['full_marks']}; mistakes: "
          + ", ".join(f"{m['name']} {m['count']}" for m in summary["mistakes"]))  # fmt: skip


if __name__ == "__main__":
    main()
