"""Measurement noise on the joint sensors: what the controller sees instead of the true state.

The noise of a run is a function of its seed and the tick's number alone,
not of the order in which runs or ticks are computed: tick k's four
standard normals (two for q, two for q') are Box-Muller pairs made from
outputs 4k .. 4k + 3 of a SplitMix64 generator seeded with the run's seed
(Steele, Lea and Flood 2014, the generator of Java's SplittableRandom).
So a single run and the same run inside a batch, whichever block or thread
computes it, see the same noise: :func:`standard_normals` is compiled as it
is for the batch kernel (:mod:`rrarm.compiled.kernel`) and runs on NumPy arrays
here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MeasurementNoise", "standard_normals", "NORMALS_PER_TICK", "MAX_SEED", "FORCE_COUNTER_OFFSET"]

#: Normal deviates drawn per control tick: q1, q2, q1', q2'.
NORMALS_PER_TICK = 4
#: Seeds are 64-bit: at most 2^64 - 1.
MAX_SEED = 2**64 - 1
#: The force sensor's deviates come from counters 2^62 + 2k, 2^62 + 2k + 1 of the run's stream: past any joint
#: counter a run can reach (4 per tick), so adding a force sensor changes none of the joints' noise.
FORCE_COUNTER_OFFSET = 2**62

# SplitMix64's increment and output mix (Steele, Lea, Flood, OOPSLA 2014).
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_ONE = np.uint64(1)
_TWO_POW_MINUS_53 = 2.0**-53


def standard_normals(seed, counters):
    """Standard normal deviates number ``counters`` of the stream of ``seed``.

    Counter c's uniform is (x_c >> 11 + 1/2) 2^-53, x_c the c-th output of
    SplitMix64 seeded with ``seed``; counters 2i and 2i + 1 make one
    Box-Muller pair (cos, sin).

    Parameters
    ----------
    seed : numpy.uint64
    counters : ndarray of uint64, shape (M,)
        Even first counter and even length: whole pairs.

    Returns
    -------
    ndarray, shape (M,)

    Examples
    --------
    >>> z = standard_normals(np.uint64(7), np.arange(20000, dtype=np.uint64))
    >>> bool(abs(z.mean()) < 0.03 and abs(z.std() - 1.0) < 0.02)
    True
    """
    x = seed + (counters + _ONE) * _GOLDEN
    x = (x ^ (x >> _S30)) * _MIX1
    x = (x ^ (x >> _S27)) * _MIX2
    x = x ^ (x >> _S31)
    u = ((x >> _S11).astype(np.float64) + 0.5) * _TWO_POW_MINUS_53  # in (0, 1): log never sees 0
    u1, u2 = u[0::2], u[1::2]
    radius = np.sqrt(-2.0 * np.log(u1))
    angle = (2.0 * math.pi) * u2
    out = np.empty(u.shape[0])
    out[0::2] = radius * np.cos(angle)
    out[1::2] = radius * np.sin(angle)
    return out


@dataclass(frozen=True)
class MeasurementNoise:
    """Gaussian noise on the measured q and q', drawn once per control tick.

    Parameters
    ----------
    q_std : tuple of float, shape (2,)
        Standard deviation per joint angle [rad], >= 0.
    qd_std : tuple of float, shape (2,)
        Standard deviation per joint rate [rad/s], >= 0.
    force_std : tuple of float, shape (2,)
        Standard deviation of the tip's force sensor per axis [N], >= 0 (a run with walls; drawn from the same
        seed's stream at counters from :data:`rrarm.sim.noise.FORCE_COUNTER_OFFSET`, so the joints' noise is the same with or
        without it).
    seed : int
        Seed of the run's own stream (0 to 2^64 - 1), so a run is reproducible.

    Examples
    --------
    >>> MeasurementNoise(q_std=1e-3, seed=3).deviations(2).shape
    (2, 4)
    """

    q_std: tuple[float, float] = (0.0, 0.0)
    qd_std: tuple[float, float] = (0.0, 0.0)
    seed: int = 0
    force_std: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        for name in ("q_std", "qd_std", "force_std"):
            value = np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (2,))
            if not np.all(np.isfinite(value)) or np.any(value < 0.0):
                raise ValueError(f"{name} must be two finite numbers >= 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(v) for v in value))
        if (
            isinstance(self.seed, bool)
            or not isinstance(self.seed, (int, np.integer))
            or not 0 <= self.seed <= MAX_SEED
        ):
            raise ValueError(f"seed must be a whole number from 0 to 2^64 - 1, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))

    def deviations(self, n_ticks: int) -> np.ndarray:
        """The noise added at ticks 0 .. n_ticks - 1.

        Parameters
        ----------
        n_ticks : int

        Returns
        -------
        ndarray, shape (n_ticks, 4)
            Per tick: q1, q2 [rad], q1', q2' [rad/s].
        """
        counters = np.arange(NORMALS_PER_TICK * n_ticks, dtype=np.uint64)
        z = standard_normals(np.uint64(self.seed), counters).reshape(n_ticks, NORMALS_PER_TICK)
        return z * np.array([*self.q_std, *self.qd_std])

    def force_deviations(self, n_ticks: int) -> np.ndarray:
        """The force sensor's noise at ticks 0 .. n_ticks - 1, shape (n_ticks, 2) [N].

        Parameters
        ----------
        n_ticks : int

        Returns
        -------
        ndarray, shape (n_ticks, 2)
        """
        counters = np.uint64(FORCE_COUNTER_OFFSET) + np.arange(2 * n_ticks, dtype=np.uint64)
        z = standard_normals(np.uint64(self.seed), counters).reshape(n_ticks, 2)
        return z * np.array(self.force_std)
