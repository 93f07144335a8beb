"""Hybrid force/motion control (Siciliano et al., sec. 9.7): force along the wiped wall's normal, motion along it.

Where the reference lies beyond the wall, the law tracks it along the wall and drives the elastic force to f_d
along the normal; elsewhere it is the exercise's motion law. It switches at known instants, so the simulation
integrates it segment by segment (:meth:`HybridController.segments`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.arm import RRArm
from ..model.linalg2 import solve_2x2
from .controllers import _check_model_and_reference, gains_from_natural_frequency
from .force_sensing import ForceSensing

__all__ = ["HybridController"]


#: Points per second of the reference on which the switches between motion and force control are searched.
_SWITCH_SCAN_RATE = 1000.0


@dataclass(frozen=True)
class HybridController(ForceSensing):
    """Hybrid force/motion control on a compliant wall (Siciliano et al., sec. 9.7), the selection along its normal.

    With n the wall's outward normal and t = (-n_y, n_x) its tangent, the law is inverse dynamics in the task
    space with the sensor's force compensated, tau = B J^-1 (a - J' q') + C q' + N + J^T h_e, so the tip's
    acceleration is a whatever the contact force. Where the reference lies beyond the wall's surface
    (n'(x_d - x_r) < 0: the circle crosses the wall) the selection splits a:

    - along t, motion control: t'a = t'(x_d'' + K_D (x_d' - x') + K_P (x_d - x)), so the tangential error
      e_t = t'(x_d - x) obeys e_t'' + K_D e_t' + K_P e_t = 0;
    - along n, force control of the wall's elastic force f = k n'(x_r - x) (k delta, delta the penetration):
      n'a = (k_Df f' - k_Pf (f_d - f)) / k with f' = -k n'x', so the force error e_f = f_d - f obeys
      e_f'' + k_Df e_f' + k_Pf e_f = 0, through the contact's onset as on the wall (x'' = a in both phases).

    Elsewhere the law is the exercise's motion control on both axes, e'' + K_D e' + K_P e = 0. The tip wipes along
    the wall at f_d (the measured force: k delta + c delta' = f_d once delta' = 0) tracking the reference's
    projection on it, and leaves the wall where the reference does. The law switches at the instants the
    reference crosses the surface, known before the run (:meth:`segments`): the integrator restarts there.

    Parameters
    ----------
    arm_hat : RRArm
        The controller's model of the arm.
    reference : callable
        ``reference(t) -> (x_d, x_d', x_d'')`` [m], [m/s], [m/s^2].
    normal : tuple of float, shape (2,)
        The controlled wall's outward normal n (normalized here).
    force : float
        f_d [N] >= 0, the normal force to wipe with.
    wn, zeta : float
        The motion loop's natural frequency [rad/s] and damping ratio: K_P = wn^2, K_D = 2 zeta wn.
    force_wn, force_zeta : float
        The force loop's: k_Pf = force_wn^2 [1/s^2], k_Df = 2 force_zeta force_wn [1/s].
    wall : Wall or None
        The controller's model of the wall (its surface point x_r and stiffness k); the simulation binds the
        environment's wall with the law's normal (:meth:`with_environment`).
    sensor : callable or None
        ``sensor(q, qd) -> h_e`` [N]; bound by the simulation (:meth:`with_force_sensor`), 0 without one.
    phase : {None, "motion", "force"}
        None: decided by the reference's place at each t. The integrator fixes it over each of
        :meth:`segments`, so the law at a switch instant is the segment's own on either side.
    """

    arm_hat: RRArm
    reference: Callable
    normal: tuple[float, float] = (-1.0, 0.0)
    force: float = 10.0
    wn: float = 5.0
    zeta: float = 1.0
    force_wn: float = 30.0
    force_zeta: float = 1.0
    wall: object = None
    sensor: Callable | None = None
    phase: str | None = None

    def __post_init__(self):
        _check_model_and_reference(self.arm_hat, self.reference)
        normal = np.asarray(self.normal, dtype=float).reshape(2)
        length = float(np.hypot(*normal))
        if not (np.all(np.isfinite(normal)) and length > 0.0):
            raise ValueError(f"normal must be a non-zero direction, got {self.normal!r}")
        object.__setattr__(self, "normal", tuple(float(v) for v in normal / length))
        for name, unit, strict in (
            ("force", "N", False),
            ("wn", "rad/s", True),
            ("zeta", "", True),
            ("force_wn", "rad/s", True),
            ("force_zeta", "", True),
        ):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and (value > 0.0 if strict else value >= 0.0)):
                raise ValueError(
                    f"{name} must be a finite number {'>' if strict else '>='} 0"
                    f"{' ' + unit if unit else ''}, got {getattr(self, name)!r}"
                )
            object.__setattr__(self, name, value)
        if self.phase not in (None, "motion", "force"):
            raise ValueError(f"phase must be None, 'motion' or 'force', got {self.phase!r}")

    @property
    def tangent(self) -> np.ndarray:
        """t = (-n_y, n_x), shape (2,): the direction of motion control on the wall."""
        return np.array([-self.normal[1], self.normal[0]])

    @property
    def motion_gains(self) -> tuple[float, float]:
        """(K_P [1/s^2], K_D [1/s]) of the motion loop."""
        kp, kd = gains_from_natural_frequency(self.wn, self.zeta)
        return float(kp[0]), float(kd[0])

    @property
    def force_gains(self) -> tuple[float, float]:
        """(k_Pf [1/s^2], k_Df [1/s]) of the force loop."""
        kp, kd = gains_from_natural_frequency(self.force_wn, self.force_zeta)
        return float(kp[0]), float(kd[0])

    def with_environment(self, environment) -> "HybridController":
        """This law with its model of the environment's wall whose normal is the law's (unchanged if none is).

        Parameters
        ----------
        environment : Environment

        Returns
        -------
        HybridController
        """
        wall = next((w for w in environment.walls if np.allclose(w.normal, self.normal, rtol=0.0, atol=1e-12)), None)
        return dataclasses.replace(self, wall=wall) if wall is not None else self

    def reference_gap(self, x_d) -> np.ndarray:
        """s = n'(x_d - x_r): how far the reference lies outside the wall (< 0: beyond it).

        Parameters
        ----------
        x_d : array_like, shape (..., 2)
            Reference positions [m].

        Returns
        -------
        ndarray, shape (...)
            [m]; +inf without a wall.
        """
        if self.wall is None:
            return np.full(np.shape(x_d)[:-1], np.inf)
        return (np.asarray(x_d, dtype=float) - np.asarray(self.wall.point)) @ np.asarray(self.normal)

    def on_wall(self, t) -> np.ndarray:
        """Whether force control runs along n (the reference beyond the surface, or the segment's fixed phase).

        Parameters
        ----------
        t : float or array_like
            Time(s) [s].

        Returns
        -------
        ndarray of bool, shape of ``t``
        """
        if self.phase is not None:
            return np.full(np.shape(t), self.phase == "force")
        return self.reference_gap(np.asarray(self.reference(t)[0], dtype=float).reshape(*np.shape(t), 2)) < 0.0

    def switch_times(self, duration: float) -> np.ndarray:
        """The instants in (0, duration) where the reference crosses the wall's surface.

        Searched on a 1 ms grid of the reference and refined by Brent's method to a few ulps: a crossing and
        its return within one millisecond are not seen (the law then stays in one phase across them).

        Parameters
        ----------
        duration : float
            [s].

        Returns
        -------
        ndarray, shape (m,)
            [s], increasing.
        """
        from scipy.optimize import brentq

        if self.wall is None:
            return np.empty(0)
        grid = np.linspace(0.0, duration, max(2, int(math.ceil(duration * _SWITCH_SCAN_RATE)) + 1))
        gap = self.reference_gap(np.asarray(self.reference(grid)[0], dtype=float).reshape(-1, 2))
        changes = np.flatnonzero((gap[:-1] < 0.0) != (gap[1:] < 0.0))

        def gap_at(s):
            return float(self.reference_gap(np.asarray(self.reference(s)[0], dtype=float)))

        eps = float(np.finfo(float).eps)
        times = [
            brentq(gap_at, grid[i], grid[i + 1], xtol=4 * eps, rtol=4 * eps)
            if gap[i] * gap[i + 1] < 0.0
            else grid[i + 1]
            for i in changes
        ]
        return np.array([t for t in times if 0.0 < t < duration])

    def segments(self, duration: float) -> list[tuple[float, float, "HybridController"]]:
        """The run cut where the law switches, the law's phase fixed over each piece.

        Parameters
        ----------
        duration : float
            [s].

        Returns
        -------
        list of (float, float, HybridController)
            ``(start, end, law)`` [s], covering [0, duration].
        """
        edges = [0.0, *self.switch_times(duration), float(duration)]
        out = []
        for start, end in zip(edges[:-1], edges[1:]):
            phase = "force" if bool(self.on_wall(0.5 * (start + end))) else "motion"
            out.append((start, end, dataclasses.replace(self, phase=phase)))
        return out

    def task_acceleration(self, t, q, qd) -> np.ndarray:
        """The acceleration a the law gives the tip.

        Parameters
        ----------
        t : float
            Time [s].
        q, qd : array_like, shape (2,)
            Measured joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (2,)
            a [m/s^2].
        """
        arm = self.arm_hat
        x_d, xd_d, xdd_d = (np.asarray(v, dtype=float) for v in self.reference(t))
        x, xd = arm.tip_position(q), arm.tip_velocity(q, qd)
        kp, kd = self.motion_gains
        motion = xdd_d + kd * (xd_d - xd) + kp * (x_d - x)
        if not bool(self.on_wall(t)) or self.wall is None:
            return motion
        n, tangent, k = np.asarray(self.normal), self.tangent, self.wall.stiffness
        kpf, kdf = self.force_gains
        force = k * float(n @ (np.asarray(self.wall.point) - x))  # the wall's elastic force k delta [N]
        force_rate = -k * float(n @ xd)
        normal_acceleration = (kdf * force_rate - kpf * (self.force - force)) / k
        return float(tangent @ motion) * tangent + normal_acceleration * n

    def __call__(self, t, q, qd):
        """Joint torques [N m], shape (2,), for measured q [rad], qd [rad/s]."""
        arm = self.arm_hat
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        h_e = self.measured_force(q, qd)
        jac = arm.jacobian(q)
        y = solve_2x2(jac, self.task_acceleration(t, q, qd) - arm.jacobian_dot(q, qd) @ qd)
        return arm.inverse_dynamics(q, qd, y) + jac.T @ h_e
