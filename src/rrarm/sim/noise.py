"""Measurement noise on the joint sensors: what the controller sees instead of the true state."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MeasurementNoise"]


@dataclass(frozen=True)
class MeasurementNoise:
    """Gaussian noise on the measured q and q', drawn once per control tick.

    Parameters
    ----------
    q_std : tuple of float, shape (2,)
        Standard deviation per joint angle [rad], >= 0.
    qd_std : tuple of float, shape (2,)
        Standard deviation per joint rate [rad/s], >= 0.
    seed : int
        Seed of the run's own generator, so a run is reproducible.
    """

    q_std: tuple[float, float] = (0.0, 0.0)
    qd_std: tuple[float, float] = (0.0, 0.0)
    seed: int = 0

    def __post_init__(self):
        for name in ("q_std", "qd_std"):
            value = np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (2,))
            if not np.all(np.isfinite(value)) or np.any(value < 0.0):
                raise ValueError(f"{name} must be two finite numbers >= 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(v) for v in value))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed must be a whole number >= 0, got {self.seed!r}")

