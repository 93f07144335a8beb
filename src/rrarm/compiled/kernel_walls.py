"""The walls of :mod:`rrarm.model.environment` on scalars, for the compiled loop with walls (:mod:`.contact_loop`).

A run's walls are one row of :data:`WALL_WIDTH` numbers per wall, in the order of :data:`WALL_ROW`:
the surface point x_w [m], the outward unit normal n, the stiffness k [N/m], the damping c (N s/m for
Kelvin-Voigt, N s/m^2 for Hunt-Crossley), the friction coefficient mu, the friction's sliding speed v_s [m/s],
and 1 for a Hunt-Crossley wall (0: Kelvin-Voigt). Each function is the NumPy method of
:class:`rrarm.model.environment.Wall` or :class:`rrarm.sim.contact.ContactPlant` it names, formula for
formula, so the loop with walls is the single run's plant in contact. Not imported by ``import rrarm``.
"""

from __future__ import annotations

import numpy as np

from ..sim.branchless import tanh
from ..sim.jit import njit

__all__ = [
    "WALL_ROW",
    "WALL_WIDTH",
    "wall_rows",
    "wall_of",
    "normal_force",
    "penetration_rate",
    "event_value",
    "wall_force",
    "force_on_tip",
]

#: A wall's numbers in the loop, in order.
WALL_ROW = ("x", "y", "nx", "ny", "stiffness", "damping", "friction", "friction_velocity", "hunt_crossley")
#: Numbers per wall.
WALL_WIDTH = len(WALL_ROW)


def wall_rows(environment) -> np.ndarray:
    """An environment's walls as the loop reads them, shape (n_walls * WALL_WIDTH,).

    Parameters
    ----------
    environment : Environment

    Returns
    -------
    ndarray
    """
    return np.array(
        [
            value
            for w in environment.walls
            for value in (
                *w.point,
                *w.normal,
                w.stiffness,
                w.damping,
                w.friction,
                w.friction_velocity,
                1.0 if w.law == "hunt_crossley" else 0.0,
            )
        ],
        dtype=float,
    )


@njit(forceinline=True, error_model="numpy")
def wall_of(walls, i):
    """Wall ``i``'s row of :data:`WALL_ROW` from the walls' array, as a tuple."""
    b = i * WALL_WIDTH
    return (
        walls[b],
        walls[b + 1],
        walls[b + 2],
        walls[b + 3],
        walls[b + 4],
        walls[b + 5],
        walls[b + 6],
        walls[b + 7],
        walls[b + 8],
    )


@njit(forceinline=True, error_model="numpy")
def normal_force(wall, px, py, vx, vy):
    """A wall's penetration delta [m] and its law's normal force f_n [N], unclipped, at tip (px, py), (vx, vy).

    ``wall`` is its row of :data:`WALL_ROW` (a tuple): :meth:`rrarm.model.environment.Wall.penetration` and
    :meth:`~rrarm.model.environment.Wall.normal_force_law`, Hunt-Crossley's k delta + c delta delta' chosen by a
    select, not a branch (the loop over runs stays vectorized).
    """
    nx, ny = wall[2], wall[3]
    delta = (wall[0] - px) * nx + (wall[1] - py) * ny
    rate = -(vx * nx + vy * ny)
    damping = wall[5] * delta * rate if wall[8] > 0.5 else wall[5] * rate
    return delta, wall[4] * delta + damping


@njit(forceinline=True, error_model="numpy")
def penetration_rate(wall, vx, vy):
    """A wall's penetration rate delta' = -n . p' [m/s] at tip velocity (vx, vy)."""
    return -(vx * wall[2] + vy * wall[3])


@njit(forceinline=True, error_model="numpy")
def event_value(wall, px, py, vx, vy):
    """min(delta, f_n / k) of a wall: > 0 exactly where it holds the tip (:meth:`ContactPlant.event_values`)."""
    delta, f_n = normal_force(wall, px, py, vx, vy)
    scaled = f_n / wall[4]
    return scaled if scaled < delta else delta  # min(delta, scaled) as a select: Numba's min left the loop scalar


@njit(forceinline=True, error_model="numpy")
def wall_force(wall, px, py, vx, vy):
    """A wall's force on the tip in contact, f_n n + f_t t [N] (x, y), with f_t = -mu f_n tanh(v_t / v_s) along
    the tangent t = (-n_y, n_x) (:meth:`rrarm.model.environment.Wall.force_on_tip`)."""
    nx, ny = wall[2], wall[3]
    _, f_n = normal_force(wall, px, py, vx, vy)
    tx, ty = -ny, nx
    f_t = -wall[6] * f_n * tanh((vx * tx + vy * ty) / wall[7])
    return f_n * nx + f_t * tx, f_n * ny + f_t * ty


@njit(forceinline=True, error_model="numpy")
def force_on_tip(walls, n_walls, contact, px, py, vx, vy):
    """The walls' force on the tip, the sum of :func:`wall_force` over the walls in contact [N] (x, y).

    ``contact[i]`` > 0.5 where wall i is in contact (:meth:`rrarm.model.environment.Environment.force_on_tip`).
    """
    fx = 0.0
    fy = 0.0
    for i in range(n_walls):
        if contact[i] > 0.5:
            wx, wy = wall_force(wall_of(walls, i), px, py, vx, vy)
            fx += wx
            fy += wy
    return fx, fy
