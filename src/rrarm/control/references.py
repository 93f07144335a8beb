"""Task-space references: ``reference(t) -> (p_ref, pd_ref, pdd_ref)``.

A reference is any callable of that signature; each array has shape
``(..., 2)`` for ``t`` of shape ``(...)``, so a whole time grid is one call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.arm import RRArm
from ..model.linalg2 import pack2

__all__ = [
    "Circle",
    "FixedPoint",
    "Segment",
    "Ellipse",
    "Lemniscate",
    "circle_workspace_problem",
    "reference_workspace_problem",
]


def _finite_pair(value, name):
    pair = tuple(float(c) for c in np.asarray(value, dtype=float).reshape(-1))
    if len(pair) != 2 or not all(math.isfinite(c) for c in pair):
        raise ValueError(f"{name} must be two finite numbers (x, y) in m, got {value!r}")
    return pair


def _positive(value, name, unit):
    number = float(value)
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError(f"{name} must be a finite number > 0 {unit}, got {value!r}")
    return number


def _finite(value, name, unit):
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite ({unit}), got {value!r}")
    return number


def _constant_like(t, value):
    """``value`` (shape (2,)) broadcast to shape t.shape + (2,)."""
    t = np.asarray(t, dtype=float)
    return np.broadcast_to(np.asarray(value, dtype=float), t.shape + (2,)).copy()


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
        object.__setattr__(self, "center", _finite_pair(self.center, "center"))
        object.__setattr__(self, "radius", _positive(self.radius, "radius", "m"))
        object.__setattr__(self, "omega", _positive(self.omega, "omega", "rad/s"))
        object.__setattr__(self, "phase", _finite(self.phase, "phase", "rad"))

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


@dataclass(frozen=True)
class FixedPoint:
    """A fixed target: regulation to ``point``, zero velocity and acceleration.

    Parameters
    ----------
    point : tuple of float, shape (2,)
        Target position [m].

    Examples
    --------
    >>> p, pd, pdd = FixedPoint((1.0, 0.5))([0.0, 1.0])
    >>> p.tolist(), pd.tolist()
    ([[1.0, 0.5], [1.0, 0.5]], [[0.0, 0.0], [0.0, 0.0]])
    """

    point: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "point", _finite_pair(self.point, "point"))

    def __call__(self, t):
        """Reference at ``t`` (shape (...)): ``(p_ref, pd_ref, pdd_ref)``, each shape (..., 2)."""
        zero = _constant_like(t, (0.0, 0.0))
        return _constant_like(t, self.point), zero, zero.copy()


@dataclass(frozen=True)
class Segment:
    """A straight segment from ``start`` to ``end`` with a quintic time law.

    p_ref(t) = start + s(tau) (end - start), tau = (t - t0) / T clipped to [0, 1],
    s = 10 tau^3 - 15 tau^4 + 6 tau^5: rest to rest with zero velocity and
    acceleration at both ends (Siciliano et al., sec. 4.2.1).

    Parameters
    ----------
    start, end : tuple of float, shape (2,)
        End points [m].
    duration : float
        Travel time T [s], > 0.
    t0 : float
        Start time [s]; the target waits at ``start`` before and at ``end`` after.

    Examples
    --------
    >>> p, pd, pdd = Segment((1.0, 0.0), (1.0, 1.0), duration=2.0)(1.0)
    >>> p.tolist(), pd.tolist()
    ([1.0, 0.5], [0.0, 0.9375])
    """

    start: tuple[float, float] = (1.0, 0.0)
    end: tuple[float, float] = (1.0, 1.0)
    duration: float = 2.0
    t0: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "start", _finite_pair(self.start, "start"))
        object.__setattr__(self, "end", _finite_pair(self.end, "end"))
        object.__setattr__(self, "duration", _positive(self.duration, "duration", "s"))
        object.__setattr__(self, "t0", _finite(self.t0, "t0", "s"))

    def __call__(self, t):
        """Reference at ``t`` (shape (...)): ``(p_ref, pd_ref, pdd_ref)``, each shape (..., 2)."""
        t = np.asarray(t, dtype=float)
        T = self.duration
        tau = np.clip((t - self.t0) / T, 0.0, 1.0)
        moving = (t > self.t0) & (t < self.t0 + T)
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        sd = np.where(moving, 30.0 * tau**2 * (1.0 - tau) ** 2 / T, 0.0)
        sdd = np.where(moving, 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / T**2, 0.0)
        start, delta = np.asarray(self.start), np.subtract(self.end, self.start)
        return start + s[..., None] * delta, sd[..., None] * delta, sdd[..., None] * delta


@dataclass(frozen=True)
class Ellipse:
    """A point moving on an ellipse, its parameter angle at constant rate.

    p_ref(t) = c + R(rotation) (a cos th, b sin th), th = s omega t + phase,
    s = +1 counterclockwise, -1 clockwise.

    Parameters
    ----------
    center : tuple of float, shape (2,)
        Centre [m].
    semi_axes : tuple of float, shape (2,)
        Semi-axes (a, b) along the ellipse's own x and y [m], > 0.
    omega : float
        Rate of the parameter angle [rad/s], > 0.
    phase : float
        Parameter angle at t = 0 [rad].
    rotation : float
        Angle of the ellipse's x axis from the world x axis [rad].
    clockwise : bool
    """

    center: tuple[float, float] = (1.0, 1.0)
    semi_axes: tuple[float, float] = (0.6, 0.3)
    omega: float = 1.0
    phase: float = 0.0
    rotation: float = 0.0
    clockwise: bool = False

    def __post_init__(self):
        object.__setattr__(self, "center", _finite_pair(self.center, "center"))
        a, b = _finite_pair(self.semi_axes, "semi_axes")
        if min(a, b) <= 0.0:
            raise ValueError(f"semi_axes must both be > 0 m, got {self.semi_axes!r}")
        object.__setattr__(self, "semi_axes", (a, b))
        object.__setattr__(self, "omega", _positive(self.omega, "omega", "rad/s"))
        object.__setattr__(self, "phase", _finite(self.phase, "phase", "rad"))
        object.__setattr__(self, "rotation", _finite(self.rotation, "rotation", "rad"))

    def __call__(self, t):
        """Reference at ``t`` (shape (...)): ``(p_ref, pd_ref, pdd_ref)``, each shape (..., 2)."""
        w = -self.omega if self.clockwise else self.omega
        th = w * np.asarray(t, dtype=float) + self.phase
        a, b = self.semi_axes
        cr, sr = math.cos(self.rotation), math.sin(self.rotation)
        local = [
            (a * np.cos(th), b * np.sin(th)),
            (-a * w * np.sin(th), b * w * np.cos(th)),
            (-a * w * w * np.cos(th), -b * w * w * np.sin(th)),
        ]
        out = [pack2(cr * u - sr * v, sr * u + cr * v) for u, v in local]
        out[0] = out[0] + np.asarray(self.center)
        return tuple(out)


@dataclass(frozen=True)
class Lemniscate:
    """A figure eight (lemniscate of Gerono) traced at a constant parameter rate.

    p_ref(t) = c + (a sin th, b sin th cos th), th = omega t + phase: the
    crossing point is the centre, passed at th = 0 and pi.

    Parameters
    ----------
    center : tuple of float, shape (2,)
        Crossing point [m].
    half_width : float
        a, half the extent along x [m], > 0.
    half_height : float
        b, the lobes reach +-b/2 along y [m], > 0.
    omega : float
        Parameter rate [rad/s], > 0; one figure eight takes 2 pi / omega.
    phase : float
        Parameter at t = 0 [rad].
    """

    center: tuple[float, float] = (1.2, 0.6)
    half_width: float = 0.5
    half_height: float = 0.6
    omega: float = 0.8
    phase: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "center", _finite_pair(self.center, "center"))
        object.__setattr__(self, "half_width", _positive(self.half_width, "half_width", "m"))
        object.__setattr__(self, "half_height", _positive(self.half_height, "half_height", "m"))
        object.__setattr__(self, "omega", _positive(self.omega, "omega", "rad/s"))
        object.__setattr__(self, "phase", _finite(self.phase, "phase", "rad"))

    def __call__(self, t):
        """Reference at ``t`` (shape (...)): ``(p_ref, pd_ref, pdd_ref)``, each shape (..., 2)."""
        w = self.omega
        th = w * np.asarray(t, dtype=float) + self.phase
        a, b = self.half_width, self.half_height
        s, c = np.sin(th), np.cos(th)
        s2, c2 = np.sin(2.0 * th), np.cos(2.0 * th)
        # y = (b / 2) sin 2th.
        p = pack2(self.center[0] + a * s, self.center[1] + 0.5 * b * s2)
        pd = pack2(a * w * c, b * w * c2)
        pdd = pack2(-a * w * w * s, -2.0 * b * w * w * s2)
        return p, pd, pdd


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


def reference_workspace_problem(
    arm: RRArm, reference, duration: float, singularity_threshold: float, *, samples: int = 4001
) -> str | None:
    """Say why any reference cannot be tracked over ``[0, duration]``, or return None.

    The reference is sampled at ``samples`` evenly spaced times; a circle is
    checked exactly by :func:`circle_workspace_problem` instead.

    Parameters
    ----------
    arm : RRArm
    reference : callable
        ``reference(t) -> (p_ref, pd_ref, pdd_ref)``.
    duration : float
        Length of the run [s].
    singularity_threshold : float
        Smallest acceptable |det J| along the reference [m^2].
    samples : int

    Returns
    -------
    str or None
        A one-line reason with the time and place of the worst point, or None.
    """
    if isinstance(reference, Circle):
        return circle_workspace_problem(arm, reference, singularity_threshold)
    t = np.linspace(0.0, duration, samples)
    p = np.asarray(reference(t)[0], dtype=float).reshape(-1, 2)
    if not np.all(np.isfinite(p)):
        return "reference gives a non-finite position"
    d = np.hypot(p[:, 0], p[:, 1])
    inner, outer = arm.reach
    outside = (d < inner) | (d > outer)
    if np.any(outside):
        k = int(np.flatnonzero(outside)[0])
        return (
            f"reference leaves the reachable workspace at t = {t[k]:.2f} s, p = ({p[k, 0]:.2f}, {p[k, 1]:.2f}) m, "
            f"{d[k]:.2f} m from the base; the arm reaches [{inner:.2f}, {outer:.2f}] m"
        )
    dets = np.array([_abs_det_at_distance(arm, float(di)) for di in d])
    k = int(np.argmin(dets))
    if dets[k] <= singularity_threshold:
        return (
            f"reference passes through or too near a singularity at t = {t[k]:.2f} s, p = ({p[k, 0]:.2f}, "
            f"{p[k, 1]:.2f}) m: |det J| = {dets[k]:.3g} m^2 <= threshold {singularity_threshold:g} m^2"
        )
    return None
