"""Closed-form 2x2 linear algebra over leading dimensions.

np.linalg.solve on stacks of 2x2 systems costs far more than the few
multiplications Cramer's rule needs, and the arm's matrices are all 2x2.
"""

from __future__ import annotations

import numpy as np

__all__ = ["solve_2x2"]


def solve_2x2(a, b):
    """Solve a x = b by Cramer's rule.

    Parameters
    ----------
    a : ndarray, shape (..., 2, 2)
    b : ndarray, shape (..., 2)

    Returns
    -------
    ndarray, shape (..., 2)
        x; inf or nan where det a = 0 (callers guard singular cases).

    Examples
    --------
    >>> solve_2x2(np.array([[2.0, 1.0], [1.0, 3.0]]), np.array([3.0, 5.0])).tolist()
    [0.8, 1.4]
    """
    det = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    x0 = (a[..., 1, 1] * b[..., 0] - a[..., 0, 1] * b[..., 1]) / det
    x1 = (a[..., 0, 0] * b[..., 1] - a[..., 1, 0] * b[..., 0]) / det
    return np.stack([x0, x1], axis=-1)
