"""What the arm's tip can touch: planar compliant walls (Siciliano et al., ch. 9).

A wall is the half-plane behind a line through ``point`` with unit ``normal`` pointing out of it, into free
space. The tip penetrates it by delta = n . (x_w - p) > 0; the wall pushes back along n with

- Kelvin-Voigt: f_n = k delta + c delta',
- Hunt-Crossley (exponent 1): f_n = k delta + c delta delta',

and never pulls: contact ends where f_n reaches 0 (or delta does). Along the wall's tangent t (n turned by +90
deg) it resists sliding with f_t = -mu f_n tanh(v_t / v_s), v_t = t . p', smoothed Coulomb friction.

The force the tip exerts *on* the environment is h_e = -(f_n n + f_t t) (the textbook's h_e); the plant is
B(q) q'' + C(q, q') q' + N(q) = tau - J(q)^T h_e. For a Kelvin-Voigt wall in steady contact h_e = K (p - x_w)
with K = k n n^T, the textbook's elastic environment with rest position x_r = x_w.

Whether a wall is in contact is part of the simulation's state (:mod:`rrarm.sim.contact`): the force laws here
take it as an argument, so that within a phase the right-hand side is smooth and the adaptive integrator can
stop exactly at the onset and the loss of contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Wall", "Environment", "WallLaw", "WALL_LAW_ROWS", "WALL_LAWS", "DEFAULT_FRICTION_VELOCITY"]


@dataclass(frozen=True)
class WallLaw:
    """A wall's normal force law, one row: its force in the penetration and its rate, and what it supports.

    Attributes
    ----------
    name : str
        As ``[[environment.walls]] type`` and :attr:`Wall.law` name it.
    normal_force : callable
        ``normal_force(k, c, delta, delta_rate) -> f_n`` [N], unclipped (arrays broadcast).
    damping_unit : str
        The unit of c in this law ("N s/m" for Kelvin-Voigt).
    mjcf : bool
        Whether the MJCF export reproduces it (a plate on a slide joint: a spring and a damper in parallel).
    """

    name: str
    normal_force: object
    damping_unit: str
    mjcf: bool


#: The wall's normal force laws, by name; the scenario's wall kinds (:mod:`rrarm.kinds.walls`) take their units.
WALL_LAW_ROWS = {
    law.name: law
    for law in (
        WallLaw("kelvin_voigt", lambda k, c, delta, rate: k * delta + c * rate, "N s/m", mjcf=True),
        WallLaw("hunt_crossley", lambda k, c, delta, rate: k * delta + c * delta * rate, "N s/m^2", mjcf=False),
    )
}
#: Their names, as ``[[environment.walls]] type`` gives them.
WALL_LAWS = tuple(WALL_LAW_ROWS)
#: Sliding speed v_s [m/s] at which the smoothed Coulomb friction reaches tanh(1) = 76 % of mu f_n.
DEFAULT_FRICTION_VELOCITY = 1e-3


def _finite_pair(value, name: str) -> tuple[float, float]:
    pair = tuple(float(v) for v in np.broadcast_to(np.asarray(value, dtype=float), (2,)))
    if not all(math.isfinite(v) for v in pair):
        raise ValueError(f"{name} must be two finite numbers, got {value!r}")
    return pair


@dataclass(frozen=True)
class Wall:
    """One elastic planar wall.

    Parameters
    ----------
    point : tuple of float, shape (2,)
        A point x_w on the wall's surface [m].
    normal : tuple of float, shape (2,)
        The direction out of the wall into free space (normalized here; any length > 0).
    stiffness : float
        k [N/m], > 0.
    damping : float
        c [N s/m] (Kelvin-Voigt) or [N s/m^2] (Hunt-Crossley), >= 0.
    friction : float
        Coulomb coefficient mu along the wall, >= 0.
    friction_velocity : float
        v_s [m/s] of the smoothed friction mu f_n tanh(v_t / v_s), > 0.
    law : {"kelvin_voigt", "hunt_crossley"}
        The normal force law.

    Raises
    ------
    ValueError
        A value out of range; the message names the parameter.
    """

    point: tuple[float, float]
    normal: tuple[float, float]
    stiffness: float
    damping: float = 0.0
    friction: float = 0.0
    friction_velocity: float = DEFAULT_FRICTION_VELOCITY
    law: str = "kelvin_voigt"

    def __post_init__(self):
        point = _finite_pair(self.point, "point")
        normal = np.asarray(_finite_pair(self.normal, "normal"))
        length = float(np.hypot(*normal))
        if not length > 0.0:
            raise ValueError(f"normal must be a non-zero direction, got {self.normal!r}")
        object.__setattr__(self, "point", point)
        object.__setattr__(self, "normal", tuple(float(v) for v in normal / length))
        for name, low, strict, unit in (
            ("stiffness", 0.0, True, "N/m"),
            ("damping", 0.0, False, "N s/m"),
            ("friction", 0.0, False, ""),
            ("friction_velocity", 0.0, True, "m/s"),
        ):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and (value > low if strict else value >= low)):
                raise ValueError(
                    f"{name} must be a finite number {'>' if strict else '>='} {low:g}"
                    f"{' ' + unit if unit else ''}, got {getattr(self, name)!r}"
                )
            object.__setattr__(self, name, value)
        if self.law not in WALL_LAWS:
            raise ValueError(f"law must be one of {', '.join(WALL_LAWS)}, got {self.law!r}")

    @property
    def tangent(self) -> tuple[float, float]:
        """t, the normal turned by +90 deg: the direction of sliding the friction opposes."""
        return (-self.normal[1], self.normal[0])

    def penetration(self, p) -> np.ndarray:
        """The penetration delta = n . (x_w - p) [m]: > 0 inside the wall.

        Parameters
        ----------
        p : array_like, shape (..., 2)
            Tip positions [m].

        Returns
        -------
        ndarray, shape (...)
        """
        p = np.asarray(p, dtype=float)
        return (self.point[0] - p[..., 0]) * self.normal[0] + (self.point[1] - p[..., 1]) * self.normal[1]

    def penetration_rate(self, pd) -> np.ndarray:
        """The penetration's rate delta' = -n . p' [m/s].

        Parameters
        ----------
        pd : array_like, shape (..., 2)
            Tip velocities [m/s].

        Returns
        -------
        ndarray, shape (...)
        """
        pd = np.asarray(pd, dtype=float)
        return -(pd[..., 0] * self.normal[0] + pd[..., 1] * self.normal[1])

    def normal_force_law(self, p, pd) -> np.ndarray:
        """The law's normal force f_n [N], unclipped: where it reaches 0 in contact, contact ends.

        Parameters
        ----------
        p, pd : array_like, shape (..., 2)
            Tip position [m] and velocity [m/s].

        Returns
        -------
        ndarray, shape (...)
        """
        return WALL_LAW_ROWS[self.law].normal_force(
            self.stiffness, self.damping, self.penetration(p), self.penetration_rate(pd)
        )

    def force_on_tip(self, p, pd, in_contact) -> np.ndarray:
        """The wall's force on the tip, f_n n + f_t t [N], shape (..., 2); zero where ``in_contact`` is False.

        Parameters
        ----------
        p, pd : array_like, shape (..., 2)
            Tip position [m] and velocity [m/s].
        in_contact : bool or array_like of bool, shape (...)
            The contact phase (from the simulation's state, not recomputed here).
        """
        pd = np.asarray(pd, dtype=float)
        f_n = np.where(in_contact, self.normal_force_law(p, pd), 0.0)
        t = self.tangent
        v_t = pd[..., 0] * t[0] + pd[..., 1] * t[1]
        f_t = -self.friction * f_n * np.tanh(v_t / self.friction_velocity)
        return np.stack([f_n * self.normal[0] + f_t * t[0], f_n * self.normal[1] + f_t * t[1]], axis=-1)

    def starts_in_contact(self, p, pd) -> bool:
        """Whether a tip is in contact: inside the wall and pushed back by its law.

        Parameters
        ----------
        p, pd : array_like, shape (2,)
            Tip position [m] and velocity [m/s].

        Returns
        -------
        bool
        """
        return bool(self.penetration(p) > 0.0 and self.normal_force_law(p, pd) > 0.0)

    def stiffness_matrix(self) -> np.ndarray:
        """K = k n n^T [N/m], shape (2, 2): the elastic environment's stiffness, h_e = K (p - x_w) in contact."""
        n = np.asarray(self.normal)
        return self.stiffness * np.outer(n, n)


@dataclass(frozen=True)
class Environment:
    """The walls the tip may touch.

    Parameters
    ----------
    walls : tuple of Wall
        One or more.
    """

    walls: tuple

    def __post_init__(self):
        walls = tuple(self.walls)
        if not walls or not all(isinstance(w, Wall) for w in walls):
            raise ValueError("walls must be one or more Wall")
        object.__setattr__(self, "walls", walls)

    def force_on_tip(self, p, pd, contact) -> np.ndarray:
        """The walls' total force on the tip [N], shape (..., 2).

        Parameters
        ----------
        p, pd : array_like, shape (..., 2)
            Tip position [m] and velocity [m/s].
        contact : array_like of bool, shape (..., n_walls)
            Each wall's contact phase.

        Returns
        -------
        ndarray, shape (..., 2)
        """
        contact = np.asarray(contact, dtype=bool)
        return sum(w.force_on_tip(p, pd, contact[..., i]) for i, w in enumerate(self.walls))

    def exerted_force(self, p, pd, contact) -> np.ndarray:
        """h_e, the force the tip exerts on the environment [N]: minus :meth:`force_on_tip`.

        Parameters
        ----------
        p, pd : array_like, shape (..., 2)
            Tip position [m] and velocity [m/s].
        contact : array_like of bool, shape (..., n_walls)
            Each wall's contact phase.

        Returns
        -------
        ndarray, shape (..., 2)
        """
        return -self.force_on_tip(p, pd, contact)

    def initial_contact(self, p, pd) -> tuple[bool, ...]:
        """Each wall's contact phase at the start.

        Parameters
        ----------
        p, pd : array_like, shape (2,)
            Tip position [m] and velocity [m/s] at t = 0.

        Returns
        -------
        tuple of bool
            One per wall.
        """
        return tuple(w.starts_in_contact(p, pd) for w in self.walls)

    def problem(self, reach: float) -> str | None:
        """Why a wall cannot be simulated with this arm, as "walls[i]: ...", or None.

        A wall whose half-plane holds the base (the arm would start inside it) or that lies beyond the arm's
        reach (the tip could never touch it) is refused.

        Parameters
        ----------
        reach : float
            The arm's reach l1 + l2 [m].

        Returns
        -------
        str or None
        """
        for i, wall in enumerate(self.walls):
            base_depth = float(wall.penetration(np.zeros(2)))
            if base_depth >= 0.0:
                return (
                    f"walls[{i}]: the wall's half-plane holds the arm's base (the base is {base_depth:.3g} m "
                    "inside it): move point or turn normal so that the base is on the free side"
                )
            if -base_depth >= reach:
                return (
                    f"walls[{i}]: the wall is {-base_depth:.3g} m from the base, beyond the arm's reach of "
                    f"{reach:g} m: the tip could never touch it"
                )
        return None
