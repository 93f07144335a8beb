"""What the laws that read the tip's force sensor share: binding the sensor to the law, and reading it."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from .law import Law

__all__ = ["ForceSensing"]


class ForceSensing(Law):
    """What a law that reads the tip's force sensor shares: binding the sensor, and reading it.

    The simulation binds ``sensor(q, qd) -> h_e`` [N] (the force the tip exerts on the walls) through
    :meth:`with_force_sensor`; a law not yet bound reads zero.
    """

    senses_force = True

    def with_force_sensor(self, sensor: Callable):
        """This law reading ``sensor``.

        Parameters
        ----------
        sensor : callable
            ``sensor(q, qd) -> h_e`` [N], shape (2,).

        Returns
        -------
        the same type as this law
        """
        return dataclasses.replace(self, sensor=sensor)

    def measured_force(self, q, qd) -> np.ndarray:
        """The sensor's h_e [N]; zeros without a sensor.

        Parameters
        ----------
        q, qd : array_like, shape (2,)
            Joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (2,)
        """
        return np.zeros(2) if self.sensor is None else np.asarray(self.sensor(q, qd), dtype=float)
