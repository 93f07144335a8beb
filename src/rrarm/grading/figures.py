"""The class summary's figure: how the scores fall and what the class got wrong.

Takes the data of ``class_summary.json`` (:func:`rrarm.grading.class_grading.class_summary`) and
returns the Figure; saving is the caller's job.
"""

from __future__ import annotations

import textwrap

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_class_summary"]

#: Mistakes drawn at most (the most frequent); the JSON lists them all.
_MOST = 12


def plot_class_summary(summary: dict) -> Figure:
    """Left: the histogram of scores (points, with the maximum marked). Right: the mistakes by count.

    Parameters
    ----------
    summary : dict
        ``scores`` (name -> points), ``max_score``, ``mean``, ``median``, ``mistakes`` (most frequent first).
    """
    mistakes = summary["mistakes"][:_MOST]
    fig = Figure(figsize=(12.0, max(4.2, 1.2 + 0.42 * len(mistakes))), layout="constrained")
    left, right = fig.subplots(1, 2, width_ratios=(1.0, 1.35))
    scores = np.asarray(list(summary["scores"].values()), dtype=float)
    top = float(summary["max_score"]) or 1.0
    edges = np.linspace(0.0, top, min(20, max(5, int(top))) + 1)
    left.hist(np.clip(scores, 0.0, top), bins=edges, color="tab:blue", edgecolor="white")
    left.axvline(
        summary["mean"],
        color="black",
        linestyle=(0, (4, 2)),
        linewidth=1.0,
        label=f"mean {summary['mean']:.1f}, median {summary['median']:.1f}",
    )
    left.set_xlim(0.0, top * 1.02)
    left.set_xlabel(f"score [points of {top:g}]")
    left.set_ylabel("submissions")
    left.yaxis.get_major_locator().set_params(integer=True)
    left.set_title(f"Scores of {summary['submissions']} submissions ({summary['full_marks']} full marks)")
    left.legend(loc="upper left", fontsize=8)
    left.grid(True, axis="y", alpha=0.3)
    if mistakes:
        labels = [textwrap.shorten(f"{m['part']}: {m['name']}", 48) for m in mistakes]
        counts = [m["count"] for m in mistakes]
        y = np.arange(len(mistakes))[::-1]
        right.barh(y, counts, color="tab:red", alpha=0.8)
        right.set_yticks(y, labels, fontsize=9)
        for yi, c in zip(y, counts):
            right.text(c, yi, f" {c}", va="center", fontsize=8)
        right.set_xlim(0, max(counts) * 1.15 + 0.5)
        right.xaxis.get_major_locator().set_params(integer=True)
        right.set_xlabel("submissions making it")
        shown = (
            "" if len(summary["mistakes"]) <= _MOST else f" (the {_MOST} most frequent of {len(summary['mistakes'])})"
        )
        right.set_title("Mistakes the grader recognised" + shown)
        right.grid(True, axis="x", alpha=0.3)
    else:
        right.set_axis_off()
        right.text(0.5, 0.5, "no catalogued mistake in this class", ha="center", va="center", transform=right.transAxes)
    return fig
