"""The walls of :mod:`rrarm.model.environment` on scalars, for the compiled loop with walls (:mod:`.contact_loop`).

A run's walls are one row of :data:`WALL_WIDTH` numbers per wall, in the order of :data:`WALL_ROW`:
the surface point x_w [m], the outward unit normal n, the stiffness k [N/m], the damping c (N s/m for
Kelvin-Voigt, N s/m^2 for Hunt-Crossley), the friction coefficient mu, the friction's sliding speed v_s [m/s],
and 1 for a Hunt-Crossley wall (0: Kelvin-Voigt). Each function is the NumPy method of
:class:`rrarm.model.environment.Wall` or :class:`rrarm.sim.contact.ContactPlant` it names, formula for
formula, so the loop with walls is the single run's plant in contact. Not imported by ``import rrarm``.
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.jit import njit

__all__ = ["WALL_ROW", "WALL_WIDTH", "wall_rows", "normal_force", "event_value", "force_on_tip"]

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


@njit(inline="always", error_model="numpy")
def normal_force(walls, i, px, py, vx, vy):
    """Wall ``i``'s penetration delta [m] and its law's normal force f_n [N], unclipped, at tip (px, py), (vx, vy).

    :meth:`rrarm.model.environment.Wall.penetration` and :meth:`~rrarm.model.environment.Wall.normal_force_law`.
    """
    b = i * WALL_WIDTH
    nx, ny = walls[b + 2], walls[b + 3]
    delta = (walls[b] - px) * nx + (walls[b + 1] - py) * ny
    rate = -(vx * nx + vy * ny)
    if walls[b + 8] > 0.5:
        return delta, walls[b + 4] * delta + walls[b + 5] * delta * rate
    return delta, walls[b + 4] * delta + walls[b + 5] * rate


@njit(inline="always", error_model="numpy")
def event_value(walls, i, px, py, vx, vy):
    """min(delta, f_n / k) of wall ``i``: > 0 exactly where it holds the tip (:meth:`ContactPlant.event_values`)."""
    delta, f_n = normal_force(walls, i, px, py, vx, vy)
    return min(delta, f_n / walls[i * WALL_WIDTH + 4])


@njit(inline="always", error_model="numpy")
def force_on_tip(walls, n_walls, contact, px, py, vx, vy):
    """The walls' force on the tip, sum of f_n n + f_t t over the walls in contact [N] (x, y).

    ``contact[i]`` > 0.5 where wall i is in contact; f_t = -mu f_n tanh(v_t / v_s) along the tangent
    t = (-n_y, n_x) (:meth:`rrarm.model.environment.Environment.force_on_tip`).
    """
    fx = 0.0
    fy = 0.0
    for i in range(n_walls):
        if contact[i] > 0.5:
            b = i * WALL_WIDTH
            nx, ny = walls[b + 2], walls[b + 3]
            _, f_n = normal_force(walls, i, px, py, vx, vy)
            tx, ty = -ny, nx
            f_t = -walls[b + 6] * f_n * math.tanh((vx * tx + vy * ty) / walls[b + 7])
            fx += f_n * nx + f_t * tx
            fy += f_n * ny + f_t * ty
    return fx, fy
