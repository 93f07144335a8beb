"""Joint angles across the +-pi seam."""

from __future__ import annotations

import numpy as np

__all__ = ["wrap_angle"]


def wrap_angle(angle):
    """Angles wrapped to [-pi, pi) [rad], for joint errors across the +-pi seam.

    Parameters
    ----------
    angle : array_like
        [rad].

    Returns
    -------
    ndarray, the shape of ``angle``

    Examples
    --------
    >>> float(wrap_angle(3.5 * 3.141592653589793) / 3.141592653589793)
    -0.5
    """
    return (np.asarray(angle, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi
