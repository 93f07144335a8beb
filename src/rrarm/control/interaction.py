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

__all__ = ["ImpedanceController"]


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
        """This law reading ``sensor`` (a law without force measurement ignores it and is returned as it is)."""
        return dataclasses.replace(self, sensor=sensor) if self.force_measurement else self

    def measured_force(self, q, qd) -> np.ndarray:
        """The sensor's h_e [N], shape (2,); zeros without force measurement or without a sensor."""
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
