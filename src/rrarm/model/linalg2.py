"""Closed-form 2x2 linear algebra over leading dimensions.

np.linalg.solve on stacks of 2x2 systems costs far more than the few
multiplications Cramer's rule needs, and the arm's matrices are all 2x2.
"""

from __future__ import annotations

import numpy as np

__all__ = ["solve_2x2", "matvec_2x2", "pack2"]


def pack2(x, y):
    """Stack two same-shape arrays along a new last axis of length 2.

    The same as ``np.stack([x, y], axis=-1)`` for equal shapes, at a fraction of
    its overhead, which dominates when the arrays are scalars inside an
    integrator's right-hand side.

    Parameters
    ----------
    x, y : array_like, shape (...)

    Returns
    -------
    ndarray, shape (..., 2)

    Examples
    --------
    >>> pack2(np.array([1.0, 2.0]), np.array([3.0, 4.0])).tolist()
    [[1.0, 3.0], [2.0, 4.0]]
    """
    x = np.asarray(x, dtype=float)
    out = np.empty(x.shape + (2,))
    out[..., 0] = x
    out[..., 1] = y
    return out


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
    return pack2(x0, x1)


def matvec_2x2(a, x):
    """The product a x, written out.

    Parameters
    ----------
    a : ndarray, shape (..., 2, 2)
    x : ndarray, shape (..., 2)

    Returns
    -------
    ndarray, shape (..., 2)

    Examples
    --------
    >>> matvec_2x2(np.array([[2.0, 1.0], [1.0, 3.0]]), np.array([0.5, 1.5])).tolist()
    [2.5, 5.0]
    """
    x0, x1 = x[..., 0], x[..., 1]
    return pack2(a[..., 0, 0] * x0 + a[..., 0, 1] * x1, a[..., 1, 0] * x0 + a[..., 1, 1] * x1)
