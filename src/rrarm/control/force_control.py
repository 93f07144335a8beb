"""Direct force control (Siciliano et al., sec. 9.4): a PI on the force moves an inner motion loop's target.

The inner loop is a position loop the force moves the target of (sec. 9.4.1), or a velocity loop with the
position feedback along the normal removed (sec. 9.4.2). On an elastic wall of stiffness k the force loop is
stable iff the Routh-Hurwitz condition of :func:`force_loop_routh` holds; at rest f = f_d with the integral.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.arm import RRArm
from ..model.linalg2 import solve_2x2
from .controllers import _check_model_and_reference
from .force_sensing import ForceSensing

__all__ = ["ForceController", "force_loop_routh", "force_loop_polynomial", "INNER_LOOPS"]


#: The inner loops of direct force control: a position loop the force moves the target of, or a velocity loop.
INNER_LOOPS = ("position", "velocity")


def force_loop_routh(md: float, kd: float, kf: float, ki: float, stiffness: float, inner_loop: str = "position"):
    """Both sides of the force loop's Routh-Hurwitz condition on an elastic wall: stable iff the first is larger.

    Along the normal the loop's characteristic polynomial is m_d s^3 + k_D s^2 + k_P (1 + k_F k) s + k_P k_I k with
    the inner position loop, m_d s^3 + k_D s^2 + k_P k_F k s + k_P k_I k with the inner velocity loop (its
    position feedback removed), so the conditions are k_D (1 + k_F k) > m_d k_I k and k_D k_F k > m_d k_I k.
    With k_I = 0 the first is always met; the second needs k_F > 0 (else nothing holds the force).

    Parameters
    ----------
    md, kd : float
        The inner loop's apparent mass [kg] and damping [N s/m].
    kf, ki : float
        The force loop's proportional [m/N] and integral [m/(N s)] gains.
    stiffness : float
        k [N/m].
    inner_loop : {"position", "velocity"}

    Returns
    -------
    (float, float)
        (stable side, unstable side) [N s/m].
    """
    if inner_loop == "velocity":
        return kd * kf * stiffness, md * ki * stiffness
    return kd * (1.0 + kf * stiffness), md * ki * stiffness


def force_loop_polynomial(
    md: float,
    kd: float,
    kp: float,
    kf: float,
    ki: float,
    stiffness: float,
    damping: float,
    inner_loop: str = "position",
) -> np.ndarray:
    """The force loop's characteristic polynomial along the normal on a Kelvin-Voigt wall, highest power first.

    With the penetration xi, the wall's force f = k xi + c xi' and e_f = f_d - f, the inner position loop gives
    m_d s^3 + (k_D + k_P k_F c) s^2 + k_P (1 + k_F k + k_I c) s + k_P k_I k, the velocity loop the same without
    the 1; with k_I = 0 the loop is second order (the integral's root at 0 removed). With c = 0 the Routh-Hurwitz
    condition is :func:`force_loop_routh`'s; the wall's damping only adds to the left side, so that condition is
    the conservative one.

    Parameters
    ----------
    md, kd, kp : float
        The inner loop's apparent mass [kg], damping [N s/m] and stiffness [N/m].
    kf, ki : float
        The force loop's gains [m/N], [m/(N s)].
    stiffness, damping : float
        The wall's k [N/m] and c [N s/m].
    inner_loop : {"position", "velocity"}

    Returns
    -------
    ndarray, shape (4,) or (3,)
        Coefficients for ``numpy.roots``.
    """
    position = 1.0 if inner_loop == "position" else 0.0
    if ki == 0.0:
        return np.array([md, kd + kp * kf * damping, kp * (position + kf * stiffness)])
    return np.array([md, kd + kp * kf * damping, kp * (position + kf * stiffness + ki * damping), kp * ki * stiffness])


@dataclass(frozen=True)
class ForceController(ForceSensing):
    """Direct force control with an inner position or velocity loop (Siciliano et al., sec. 9.4), along a wall's normal.

    An outer loop on the force error e_f = f_d - f, f = -n . h_e the force the tip presses along -n with, moves the
    inner loop's target into the wall: x_F = x_d - (k_F e_f + k_I integral of e_f) n. The inner loop,
    tau = B y + n + J^T h_e with y = J^-1 (x_d'' + M_d^-1 (K_D (x_d' - x') + K_P (x_F - x)) - J' q'), makes the
    tip a mass-spring-damper driven by x_F whatever the contact force (the sensor's reading is compensated). On an
    elastic wall of stiffness k the normal axis obeys m_d s^3 + k_D s^2 + k_P (1 + k_F k) s + k_P k_I k = 0,
    stable (Routh-Hurwitz) if and only if k_D (1 + k_F k) > m_d k_I k; at rest f = f_d (k_I > 0) and the tip sits
    f_d / k inside the wall, at x_d along it. The inner velocity loop (``inner_loop="velocity"``) is described with
    the parameter.

    Parameters
    ----------
    arm_hat : RRArm
        The controller's model.
    reference : callable
        ``reference(t) -> (x_d, x_d', x_d'')`` [m], [m/s], [m/s^2]: where the tip goes along the wall (its
        normal part is where the force loop starts from).
    normal : tuple of float, shape (2,)
        The wall's outward normal n (unit), along which the force is controlled.
    force : float
        f_d [N] >= 0, the normal force to press with.
    md, kd, kp : float
        The inner loop's apparent mass [kg], damping [N s/m] and stiffness [N/m], > 0.
    kf : float
        Proportional gain of the force loop [m/N], >= 0.
    ki : float
        Integral gain of the force loop [m/(N s)], >= 0 (0: P only, a steady force error in closed form with the
        position loop, none with the velocity loop).
    sensor : callable or None
        ``sensor(q, qd) -> h_e`` [N]; bound by the simulation (:meth:`with_force_sensor`), 0 without one.
    inner_loop : {"position", "velocity"}
        "velocity" (sec. 9.4.2): along the normal the position feedback is removed and the force loop's output
        drives the tip through the damping alone, m_d x_n'' = -k_D x_n' - k_P (k_F e_f + k_I integral e_f):
        at rest f = f_d even with P only; stable iff k_D k_F > m_d k_I. Along the wall the position loop stays.
    """

    arm_hat: RRArm
    reference: Callable
    normal: tuple[float, float]
    force: float
    md: float = 1.0
    kd: float = 60.0
    kp: float = 900.0
    kf: float = 0.0
    ki: float = 1e-3
    sensor: Callable | None = None
    inner_loop: str = "position"
    #: The integral of the force error [N s]: the law's state, integrated with the arm (a CSV column).
    has_state = True
    controls_force = True
    state_names = ("force_error_integral",)

    def __post_init__(self):
        _check_model_and_reference(self.arm_hat, self.reference)
        normal = np.asarray(self.normal, dtype=float).reshape(2)
        length = float(np.hypot(*normal))
        if not (np.all(np.isfinite(normal)) and length > 0.0):
            raise ValueError(f"normal must be a non-zero direction, got {self.normal!r}")
        object.__setattr__(self, "normal", tuple(float(v) for v in normal / length))
        for name, unit, strict in (
            ("md", "kg", True),
            ("kd", "N s/m", True),
            ("kp", "N/m", True),
            ("kf", "m/N", False),
            ("ki", "m/(N s)", False),
            ("force", "N", False),
        ):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and (value > 0.0 if strict else value >= 0.0)):
                raise ValueError(
                    f"{name} must be a finite number {'>' if strict else '>='} 0 {unit}, got {getattr(self, name)!r}"
                )
            object.__setattr__(self, name, value)
        if self.inner_loop not in INNER_LOOPS:
            raise ValueError(f"inner_loop must be one of {', '.join(INNER_LOOPS)}, got {self.inner_loop!r}")

    def initial_state(self) -> np.ndarray:
        """The force error's integral at t = 0: zero, shape (1,)."""
        return np.zeros(1)

    def pressing_force(self, h_e) -> float:
        """f = -n . h_e [N]: how hard the tip presses along -n (into the wall).

        Parameters
        ----------
        h_e : array_like, shape (2,)
            The force the tip exerts [N].

        Returns
        -------
        float
        """
        return -float(h_e[0] * self.normal[0] + h_e[1] * self.normal[1])

    def torque_and_rate(self, t, q, qd, state):
        """Joint torques and the rate of the force error's integral.

        Parameters
        ----------
        t : float
            Time [s].
        q, qd : array_like, shape (2,)
            Measured joint angles [rad] and rates [rad/s].
        state : array_like, shape (1,)
            The force error's integral [N s].

        Returns
        -------
        tau : ndarray, shape (2,)
            [N m].
        rate : ndarray, shape (1,)
            e_f [N].
        """
        arm = self.arm_hat
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        h_e = self.measured_force(q, qd)
        force_error = self.force - self.pressing_force(h_e)
        x_d, xd_d, xdd_d = (np.asarray(v, dtype=float) for v in self.reference(t))
        n = np.asarray(self.normal)
        push = self.kf * force_error + self.ki * float(state[0])  # [m]: how far into the wall the loop asks
        jac = arm.jacobian(q)
        xd = jac @ qd
        if self.inner_loop == "velocity":
            # Along the wall the position loop on x_d; along n only the damping, driven by the force loop.
            along = xdd_d + (self.kd * (xd_d - xd) + self.kp * (x_d - arm.tip_position(q))) / self.md
            normal = (-self.kd * float(n @ xd) - self.kp * push) / self.md
            acceleration = along - float(n @ along) * n + normal * n
        else:
            target = x_d - push * n
            acceleration = xdd_d + (self.kd * (xd_d - xd) + self.kp * (target - arm.tip_position(q))) / self.md
        y = solve_2x2(jac, acceleration - arm.jacobian_dot(q, qd) @ qd)
        return arm.inverse_dynamics(q, qd, y) + jac.T @ h_e, np.array([force_error])

    def __call__(self, t, q, qd):
        """Joint torques [N m] with the integral at 0 (the simulation integrates it: :meth:`torque_and_rate`)."""
        return self.torque_and_rate(t, q, qd, np.zeros(1))[0]

    def routh_margin(self, stiffness: float) -> float:
        """The Routh-Hurwitz margin on an elastic wall (:func:`rrarm.control.interaction.force_loop_routh`).

        Parameters
        ----------
        stiffness : float
            k [N/m].

        Returns
        -------
        float
            [N s/m], > 0 exactly where the loop is stable: k_D (1 + k_F k) - m_d k_I k with the position loop.
        """
        stable, unstable = force_loop_routh(self.md, self.kd, self.kf, self.ki, stiffness, self.inner_loop)
        return stable - unstable

    def dominant_rate(self, wall) -> float:
        """The largest real part of the force loop's roots on ``wall``, the wall's damping included
        (:func:`rrarm.control.interaction.force_loop_polynomial`).

        Parameters
        ----------
        wall : Wall

        Returns
        -------
        float
            [1/s], < 0 where the force error decays: its envelope's rate.
        """
        roots = np.roots(
            force_loop_polynomial(
                self.md, self.kd, self.kp, self.kf, self.ki, wall.stiffness, wall.damping, self.inner_loop
            )
        )
        return float(np.max(roots.real))

    def steady_state(self, wall) -> tuple[np.ndarray, float]:
        """The rest on ``wall`` (its normal the law's): tip position x_inf [m], shape (2,), and force f_inf [N].

        With k_I > 0 or the velocity loop, f_inf = f_d; with P only on the position loop,
        f_inf = k (n . (x_r - x_d) + k_F f_d) / (1 + k k_F). The tip rests f_inf / k inside the wall, at x_d's place
        along it.

        Parameters
        ----------
        wall : Wall
            The pressed wall (its normal the law's).

        Returns
        -------
        x_inf : ndarray, shape (2,)
            [m].
        f_inf : float
            [N].
        """
        n = np.asarray(self.normal)
        x_d = np.asarray(self.reference(0.0)[0], dtype=float)
        k = wall.stiffness
        gap = float(n @ (np.asarray(wall.point) - x_d))  # > 0: x_d lies outside the wall by this much
        integral = self.ki > 0.0 or self.inner_loop == "velocity"
        force = self.force if integral else k * (gap + self.kf * self.force) / (1.0 + k * self.kf)
        normal_coordinate = float(n @ np.asarray(wall.point)) - force / k
        return x_d + (normal_coordinate - float(n @ x_d)) * n, force
