"""Interaction control: impedance control of the tip against the environment (Siciliano et al., sec. 9.3).

With x~ = x_d - x the tip's error from the reference, the law imposes a mass-spring-damper between the tip and
the reference, with an apparent mass M_d, damping K_D and stiffness K_P (diagonal):

- without force measurement, tau = B y + n, y = J^-1 M_d^-1 (M_d x_d'' + K_D x~' + K_P x~ - M_d J' q'):
  the closed loop is M_d x~'' + K_D x~' + K_P x~ = M_d B_A^-1(q) h_e, with B_A^-1 = J B^-1 J^T;
- with force measurement, y = J^-1 M_d^-1 (M_d x_d'' + K_D x~' + K_P x~ - M_d J' q' - h_e) and
  tau = B y + n + J^T h_e: the closed loop is M_d x~'' + K_D x~' + K_P x~ = h_e, the same in every configuration.

h_e is the force the tip exerts on the environment (the sensor's reading); the plant is
B q'' + n = tau - J^T h_e. Compliance control (sec. 9.2.1) is the Jacobian-transpose PD with gravity
compensation of :class:`rrarm.control.controllers.OperationalSpacePDController`, regulating to a fixed point.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.arm import RRArm
from ..model.linalg2 import solve_2x2
from .controllers import _check_model_and_reference, positive_diagonal

__all__ = ["ImpedanceController", "ForceController"]


@dataclass(frozen=True)
class ImpedanceController:
    """Impedance control in the operational space, with or without a force sensor at the tip.

    Parameters
    ----------
    arm_hat : RRArm
        The controller's model.
    reference : callable
        ``reference(t) -> (x_d, x_d', x_d'')``, each shape (2,) [m], [m/s], [m/s^2].
    md : tuple of float, shape (2,)
        Diagonal of the apparent mass M_d [kg], > 0.
    kd : tuple of float, shape (2,)
        Diagonal of the damping K_D [N s/m], > 0.
    kp : tuple of float, shape (2,)
        Diagonal of the stiffness K_P [N/m], > 0.
    force_measurement : bool
        Whether the law reads the tip's force (and so imposes M_d x~'' + K_D x~' + K_P x~ = h_e).
    sensor : callable or None
        ``sensor(q, qd) -> h_e`` [N], shape (2,): the force the tip exerts on the environment. The simulation
        binds its walls' sensor (:meth:`with_force_sensor`); without one the sensor reads 0 (free space).
    """

    arm_hat: RRArm
    reference: Callable
    md: tuple[float, float] = (1.0, 1.0)
    kd: tuple[float, float] = (40.0, 40.0)
    kp: tuple[float, float] = (400.0, 400.0)
    force_measurement: bool = False
    sensor: Callable | None = None

    def __post_init__(self):
        _check_model_and_reference(self.arm_hat, self.reference)
        object.__setattr__(self, "md", positive_diagonal(self.md, "md", "kg"))
        object.__setattr__(self, "kd", positive_diagonal(self.kd, "kd", "N s/m"))
        object.__setattr__(self, "kp", positive_diagonal(self.kp, "kp", "N/m"))

    def with_force_sensor(self, sensor: Callable) -> "ImpedanceController":
        """This law reading a force sensor (a law without force measurement is returned as it is).

        Parameters
        ----------
        sensor : callable
            ``sensor(q, qd) -> h_e`` [N], shape (2,).

        Returns
        -------
        ImpedanceController
        """
        return dataclasses.replace(self, sensor=sensor) if self.force_measurement else self

    def measured_force(self, q, qd) -> np.ndarray:
        """The sensor's h_e [N]; zeros without force measurement or without a sensor.

        Parameters
        ----------
        q, qd : array_like, shape (2,)
            Joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (2,)
        """
        if not self.force_measurement or self.sensor is None:
            return np.zeros(2)
        return np.asarray(self.sensor(q, qd), dtype=float)

    def __call__(self, t, q, qd):
        """Joint torques [N m], shape (2,), for measured q [rad], qd [rad/s]."""
        arm = self.arm_hat
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        x_d, xd_d, xdd_d = (np.asarray(v, dtype=float) for v in self.reference(t))
        jac = arm.jacobian(q)
        h_e = self.measured_force(q, qd)
        error, error_rate = x_d - arm.tip_position(q), xd_d - jac @ qd
        md, kd, kp = (np.asarray(v) for v in (self.md, self.kd, self.kp))
        task_acceleration = xdd_d + (kd * error_rate + kp * error - h_e) / md - arm.jacobian_dot(q, qd) @ qd
        y = solve_2x2(jac, task_acceleration)
        return arm.inverse_dynamics(q, qd, y) + jac.T @ h_e


@dataclass(frozen=True)
class ForceController:
    """Direct force control with an inner position loop (Siciliano et al., sec. 9.4.1), along a wall's normal.

    An outer loop on the force error e_f = f_d - f, f = -n . h_e the force the tip presses along -n with, moves the
    inner loop's target into the wall: x_F = x_d - (k_F e_f + k_I integral of e_f) n. The inner loop,
    tau = B y + n + J^T h_e with y = J^-1 (x_d'' + M_d^-1 (K_D (x_d' - x') + K_P (x_F - x)) - J' q'), makes the
    tip a mass-spring-damper driven by x_F whatever the contact force (the sensor's reading is compensated). On an
    elastic wall of stiffness k the normal axis obeys m_d s^3 + k_D s^2 + k_P (1 + k_F k) s + k_P k_I k = 0,
    stable (Routh-Hurwitz) if and only if k_D (1 + k_F k) > m_d k_I k; at rest f = f_d (k_I > 0) and the tip sits
    f_d / k inside the wall, at x_d along it.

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
        Integral gain of the force loop [m/(N s)], >= 0 (0: P only, a steady force error in closed form).
    sensor : callable or None
        ``sensor(q, qd) -> h_e`` [N]; bound by the simulation (:meth:`with_force_sensor`), 0 without one.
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
    #: The integral of the force error [N s]: the law's state, integrated with the arm (a CSV column).
    state_names = ("force_error_integral",)

    def __post_init__(self):
        _check_model_and_reference(self.arm_hat, self.reference)
        normal = np.asarray(self.normal, dtype=float).reshape(2)
        length = float(np.hypot(*normal))
        if not (np.all(np.isfinite(normal)) and length > 0.0):
            raise ValueError(f"normal must be a non-zero direction, got {self.normal!r}")
        object.__setattr__(self, "normal", tuple(float(v) for v in normal / length))
        for name, unit, strict in (("md", "kg", True), ("kd", "N s/m", True), ("kp", "N/m", True),
                                   ("kf", "m/N", False), ("ki", "m/(N s)", False), ("force", "N", False)):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and (value > 0.0 if strict else value >= 0.0)):
                raise ValueError(f"{name} must be a finite number {'>' if strict else '>='} 0 {unit}, "
                                 f"got {getattr(self, name)!r}")  # fmt: skip
            object.__setattr__(self, name, value)

    def with_force_sensor(self, sensor: Callable) -> "ForceController":
        """This law reading ``sensor``."""
        return dataclasses.replace(self, sensor=sensor)

    def initial_state(self) -> np.ndarray:
        """The force error's integral at t = 0: zero, shape (1,)."""
        return np.zeros(1)

    def pressing_force(self, h_e) -> float:
        """f = -n . h_e [N]: how hard the tip presses along -n (into the wall)."""
        return -float(h_e[0] * self.normal[0] + h_e[1] * self.normal[1])

    def torque_and_rate(self, t, q, qd, state):
        """Joint torques [N m], shape (2,), and the rate of the force error's integral (e_f [N]), shape (1,)."""
        arm = self.arm_hat
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        h_e = np.asarray(self.sensor(q, qd), dtype=float) if self.sensor is not None else np.zeros(2)
        force_error = self.force - self.pressing_force(h_e)
        x_d, xd_d, xdd_d = (np.asarray(v, dtype=float) for v in self.reference(t))
        target = x_d - (self.kf * force_error + self.ki * float(state[0])) * np.asarray(self.normal)
        jac = arm.jacobian(q)
        acceleration = xdd_d + (self.kd * (xd_d - jac @ qd) + self.kp * (target - arm.tip_position(q))) / self.md
        y = solve_2x2(jac, acceleration - arm.jacobian_dot(q, qd) @ qd)
        return arm.inverse_dynamics(q, qd, y) + jac.T @ h_e, np.array([force_error])

    def __call__(self, t, q, qd):
        """Joint torques [N m] with the integral at 0 (the simulation integrates it: :meth:`torque_and_rate`)."""
        return self.torque_and_rate(t, q, qd, np.zeros(1))[0]

    def routh_margin(self, stiffness: float) -> float:
        """k_D (1 + k_F k) - m_d k_I k [N s/m] on a wall of stiffness k [N/m]: > 0 exactly where the loop is stable."""
        return self.kd * (1.0 + self.kf * stiffness) - self.md * self.ki * stiffness

    def steady_state(self, wall) -> tuple[np.ndarray, float]:
        """The rest on ``wall`` (its normal the law's): tip position x_inf [m], shape (2,), and force f_inf [N].

        With k_I > 0, f_inf = f_d; with P only, f_inf = k (n . (x_r - x_d) + k_F f_d) / (1 + k k_F). The tip rests
        f_inf / k inside the wall, at x_d's place along it.
        """
        n = np.asarray(self.normal)
        x_d = np.asarray(self.reference(0.0)[0], dtype=float)
        k = wall.stiffness
        gap = float(n @ (np.asarray(wall.point) - x_d))  # > 0: x_d lies outside the wall by this much
        force = self.force if self.ki > 0.0 else k * (gap + self.kf * self.force) / (1.0 + k * self.kf)
        normal_coordinate = float(n @ np.asarray(wall.point)) - force / k
        return x_d + (normal_coordinate - float(n @ x_d)) * n, force
