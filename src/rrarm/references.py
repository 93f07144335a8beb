"""Task-space references: ``reference(t) -> (p_ref, pd_ref, pdd_ref)``.

A reference is any callable of that signature; each array has shape
``(..., 2)`` for ``t`` of shape ``(...)``, so a whole time grid is one call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .arm import RRArm
from .linalg2 import pack2

__all__ = ["Circle", "circle_workspace_problem"]


@dataclass(frozen=True)
class Circle:
    """A point moving on a circle at constant angular velocity.

    p_ref(t) = c + r (cos(s omega t + phi), sin(s omega t + phi)), with
    s = +1 counterclockwise and -1 clockwise.

    Parameters
    ----------
    center : tuple of float, shape (2,)
        Centre c [m].
    radius : float
        Radius r [m], > 0.
    omega : float
        Angular speed [rad/s], > 0.
    phase : float
        Angle phi of the point at t = 0 [rad], measured from the x axis.
    clockwise : bool
        Direction of travel; counterclockwise (the exercise) by default.

    Examples
    --------
    >>> ref = Circle(center=(1.0, 1.0), radius=0.5, omega=1.0)
    >>> p, pd, pdd = ref(0.0)
    >>> p.tolist(), (pd + 0.0).tolist(), (pdd + 0.0).tolist()  # + 0.0 turns -0.0 into 0.0
    ([1.5, 1.0], [0.0, 0.5], [-0.5, 0.0])
    """

    center: tuple[float, float] = (1.0, 1.0)
    radius: float = 0.5
    omega: float = 1.0
    phase: float = 0.0
    clockwise: bool = False

    def __post_init__(self):
        center = tuple(float(c) for c in np.asarray(self.center, dtype=float).reshape(-1))
        if len(center) != 2 or not all(math.isfinite(c) for c in center):
            raise ValueError(f"center must be two finite numbers (x, y) in m, got {self.center!r}")
        object.__setattr__(self, "center", center)
        for name, unit in (("radius", "m"), ("omega", "rad/s")):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be a finite number > 0 {unit}, got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        if not math.isfinite(float(self.phase)):
            raise ValueError(f"phase must be finite (rad), got {self.phase!r}")
        object.__setattr__(self, "phase", float(self.phase))

    @property
    def signed_omega(self) -> float:
        """Angular velocity with its sign: > 0 counterclockwise [rad/s]."""
        return -self.omega if self.clockwise else self.omega

    def distance_range(self) -> tuple[float, float]:
        """Smallest and largest distance from the origin met on the circle [m]."""
        d = math.hypot(*self.center)
        return abs(d - self.radius), d + self.radius

    def __call__(self, t):
        """Reference position, velocity and acceleration at time ``t``.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Time [s].

        Returns
        -------
        p_ref, pd_ref, pdd_ref : ndarray, shape (..., 2)
            Position [m], velocity [m/s] and acceleration [m/s^2].
        """
        w = self.signed_omega
        angle = w * np.asarray(t, dtype=float) + self.phase
        cos, sin = np.cos(angle), np.sin(angle)
        p_ref = pack2(self.center[0] + self.radius * cos, self.center[1] + self.radius * sin)
        pd_ref = pack2(-self.radius * w * sin, self.radius * w * cos)
        pdd_ref = pack2(-self.radius * w * w * cos, -self.radius * w * w * sin)
        return p_ref, pd_ref, pdd_ref


def _abs_det_at_distance(arm: RRArm, d: float) -> float:
    """|det J| = l1 l2 |sin q2| of any configuration whose tip is at distance d."""
    c2 = (d * d - arm.l1**2 - arm.l2**2) / (2.0 * arm.l1 * arm.l2)
    return arm.l1 * arm.l2 * math.sqrt(max(0.0, 1.0 - min(1.0, c2 * c2)))


def circle_workspace_problem(arm: RRArm, circle: Circle, singularity_threshold: float) -> str | None:
    """Say why a circle cannot be tracked by the arm, or return None if it can.

    The tip reaches the annulus |l1 - l2| <= |p| <= l1 + l2, singular on both
    boundary circles (the arm folded or stretched). |det J| depends on the
    distance |p| alone and is monotone in it on each side of its maximum, so
    its smallest value on the circle is met at the nearest or farthest point.

    Parameters
    ----------
    arm : RRArm
    circle : Circle
    singularity_threshold : float
        Smallest acceptable |det J| along the circle [m^2].

    Returns
    -------
    str or None
        A one-line reason naming the distances involved, or None.

    Examples
    --------
    >>> circle_workspace_problem(RRArm(), Circle(), 0.01) is None
    True
    >>> print(circle_workspace_problem(RRArm(), Circle(center=(1.5, 1.0)), 0.01))
    circle leaves the reachable workspace: its distance from the base spans [1.30, 2.30] m, the arm reaches [0.00, 2.00] m (|l1 - l2| to l1 + l2); move the center or shrink the radius
    """
    inner, outer = arm.reach
    d_min, d_max = circle.distance_range()
    if d_min < inner or d_max > outer:
        return (
            f"circle leaves the reachable workspace: its distance from the base spans [{d_min:.2f}, {d_max:.2f}] m, "
            f"the arm reaches [{inner:.2f}, {outer:.2f}] m (|l1 - l2| to l1 + l2); move the center or shrink the radius"
        )
    worst = min(_abs_det_at_distance(arm, d_min), _abs_det_at_distance(arm, d_max))
    if worst <= singularity_threshold:
        return (
            f"circle passes through or too near a singularity: |det J| falls to {worst:.3g} m^2 on it "
            f"(threshold {singularity_threshold:g} m^2) where its distance from the base nears "
            f"{inner:.2f} or {outer:.2f} m; keep it inside the annulus"
        )
    return None
