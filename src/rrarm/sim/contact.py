"""The plant in contact: the arm's dynamics with the walls' force, and the contact phases the integrator tracks.

Each wall is either in contact or not, and that phase is part of the run's state: within a phase the
right-hand side is smooth (no max(0, .) inside the integrator's step), and the adaptive integrator stops at
each phase change, located on its dense output, and restarts from there
(:func:`rrarm.sim.continuous.integrate_continuous`). Contact starts where the penetration delta rises through
0 and ends where the wall's force law f_n falls to 0, never pulling the tip.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.arm import RRArm
from ..model.environment import Environment

__all__ = ["ContactPlant", "ContactEvent", "ContactLog"]


@dataclass(frozen=True)
class ContactEvent:
    """A contact onset or loss.

    Attributes
    ----------
    t : float
        When [s], located on the integrator's dense output.
    wall : int
        Which wall (its index in the environment).
    kind : str
        "onset" or "loss".
    """

    t: float
    wall: int
    kind: str

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {"t_s": self.t, "wall": self.wall, "kind": self.kind}


class ContactPlant:
    """``arm`` pressed on by ``environment``: forward dynamics and force sensing in the current contact phase.

    Parameters
    ----------
    arm : RRArm
        The plant.
    environment : Environment
    contact : tuple of bool
        The initial phase, one per wall.
    """

    def __init__(self, arm: RRArm, environment: Environment, contact: tuple):
        self.arm = arm
        self.environment = environment
        self.contact = tuple(bool(c) for c in contact)

    def exerted_force(self, q, qd) -> np.ndarray:
        """h_e [N], shape (2,): the force the tip exerts on the environment, in the current phase."""
        arm = self.arm
        return self.environment.exerted_force(arm.tip_position(q), arm.tip_velocity(q, qd), self.contact)

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """q'' [rad/s^2] of B q'' + C q' + N = tau - J^T h_e, shape (2,)."""
        h_e = self.exerted_force(q, qd)
        return self.arm.forward_dynamics(q, qd, np.asarray(tau, dtype=float) - self.arm.jacobian(q).T @ h_e)

    def event_values(self, y) -> np.ndarray:
        """Per wall, min(delta, f_n / k) at state ``y`` = (q, q', ...), shape (n_walls,).

        Positive exactly where the tip is inside the wall and the wall's law pushes it out: a wall's contact
        starts where this rises through 0 and ends where it falls through 0. It is continuous, so the crossing
        is located on the dense output, and it takes re-contact after a loss inside the wall (a Kelvin-Voigt
        wall whose damping let go of a fast-leaving tip) into account.
        """
        arm = self.arm
        q, qd = y[:2], y[2:4]
        p, pd = arm.tip_position(q), arm.tip_velocity(q, qd)
        return np.array(
            [
                min(float(w.penetration(p)), float(w.normal_force_law(p, pd)) / w.stiffness)
                for w in self.environment.walls
            ],
            dtype=float,
        )

    def crossed(self, before: np.ndarray, after: np.ndarray) -> list[int]:
        """Walls whose phase changes between two states: out of contact and rose through 0, or in and fell."""
        return [
            i
            for i, c in enumerate(self.contact)
            if (not c and before[i] <= 0.0 < after[i]) or (c and before[i] > 0.0 >= after[i])
        ]

    def switch(self, wall: int) -> str:
        """Toggle ``wall``'s phase; returns "onset" or "loss"."""
        contact = list(self.contact)
        contact[wall] = not contact[wall]
        self.contact = tuple(contact)
        return "onset" if contact[wall] else "loss"


@dataclass(frozen=True, eq=False)
class ContactLog:
    """What the walls did during a run, at the output samples.

    Attributes
    ----------
    environment : Environment
    events : tuple of ContactEvent
        Every onset and loss, in time order.
    contact : ndarray of bool, shape (N, n_walls)
        Each wall's phase at each sample (after an event falling exactly on a sample).
    penetration : ndarray, shape (N, n_walls)
        delta [m] (> 0 inside the wall).
    normal_force : ndarray, shape (N, n_walls)
        f_n [N] the wall pushes with (0 out of contact).
    exerted_force : ndarray, shape (N, 2)
        h_e [N], the total force the tip exerts on the environment.
    """

    environment: Environment
    events: tuple
    contact: np.ndarray
    penetration: np.ndarray
    normal_force: np.ndarray
    exerted_force: np.ndarray

    def friction_force(self, pd) -> np.ndarray:
        """Each wall's friction on the tip along its tangent, f_t = -mu f_n tanh(v_t / v_s) [N], shape (N, n_walls).

        Parameters
        ----------
        pd : array_like, shape (N, 2)
            The tip's velocity at the log's samples [m/s].
        """
        pd = np.asarray(pd, dtype=float)
        columns = []
        for w, wall in enumerate(self.environment.walls):
            tx, ty = wall.tangent
            v_t = pd[:, 0] * tx + pd[:, 1] * ty
            columns.append(-wall.friction * self.normal_force[:, w] * np.tanh(v_t / wall.friction_velocity))
        return np.column_stack(columns)

    @staticmethod
    def at_samples(environment: Environment, initial: tuple, events: tuple, t, p, pd) -> "ContactLog":
        """The log of a run's samples ``t`` (N,), tip ``p``, ``pd`` (N, 2), from its initial phase and events."""
        t = np.asarray(t, dtype=float)
        contact = np.tile(np.asarray(initial, dtype=bool), (t.size, 1))
        for event in events:  # each event flips its wall from its time on
            contact[t >= event.t, event.wall] = event.kind == "onset"
        walls = environment.walls
        penetration = np.column_stack([w.penetration(p) for w in walls])
        normal = np.column_stack([np.where(contact[:, i], w.normal_force_law(p, pd), 0.0) for i, w in enumerate(walls)])
        return ContactLog(
            environment, tuple(events), contact, penetration, normal, environment.exerted_force(p, pd, contact)
        )

    @property
    def column_names(self) -> tuple[str, ...]:
        """The CSV's contact columns: the exerted force, then per wall its penetration, force and phase."""
        per_wall = [
            f"{what}_{i + 1}"
            for i in range(len(self.environment.walls))
            for what in ("penetration", "force_n", "contact")
        ]
        return ("hx", "hy", *per_wall)

    def table(self) -> np.ndarray:
        """The columns of :attr:`column_names`, shape (N, 2 + 3 n_walls)."""
        parts = [self.exerted_force]
        for i in range(self.contact.shape[1]):
            parts += [self.penetration[:, i], self.normal_force[:, i], self.contact[:, i].astype(float)]
        return np.column_stack(parts)
