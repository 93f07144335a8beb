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
Admittance control (sec. 9.3) moves a compliant frame by the measured force and tracks it with an inner loop.

Direct force control is :mod:`rrarm.control.force_control`, hybrid force/motion control
:mod:`rrarm.control.hybrid`; their classes are named here too, as the interaction laws.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.arm import RRArm
from ..model.linalg2 import solve_2x2
from .controllers import (
    OperationalSpacePDController,
    _check_model_and_reference,
    gains_from_natural_frequency,
    positive_diagonal,
)
from .force_control import INNER_LOOPS, ForceController, force_loop_polynomial, force_loop_routh
from .force_sensing import ForceSensing
from .hybrid import HybridController

# The force and hybrid laws are named here too: every interaction law imports from one place.
__all__ = [
    "ComplianceController",
    "ImpedanceController",
    "AdmittanceController",
    "ForceController",
    "HybridController",
    "force_loop_routh",
    "force_loop_polynomial",
    "INNER_LOOPS",
    "ForceSensing",
]


@dataclass(frozen=True)
class ComplianceController(OperationalSpacePDController):
    """Compliance control (Siciliano et al., sec. 9.2.1): the Jacobian-transpose PD with gravity compensation,
    tau = N + J^T (K_P x~ - K_D x'), on a fixed x_d, against elastic walls.

    The same law as :class:`~rrarm.control.controllers.OperationalSpacePDController`; its own class says what
    its run claims: not tracking, but the rest x_inf = (K_P + K)^-1 (K_P x_d + K x_r) on the walls, where it
    exerts h_inf = K (K_P + K)^-1 K_P (x_d - x_r) (:func:`rrarm.analysis.interaction.compliance_checks`).

    Parameters
    ----------
    arm_hat : RRArm
        The controller's model (only N and J are used).
    reference : callable
        The target x_d (a fixed point).
    kp : float or tuple of float, shape (2,)
        Task stiffness K_P [N/m], > 0.
    kd : float or tuple of float, shape (2,)
        Task damping K_D [N s/m], > 0.
    """


@dataclass(frozen=True)
class ImpedanceController(ForceSensing):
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
        return super().with_force_sensor(sensor) if self.force_measurement else self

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
        return super().measured_force(q, qd) if self.force_measurement else np.zeros(2)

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
class AdmittanceController(ForceSensing):
    """Admittance control: a compliant frame driven by the force, tracked by an inner motion loop (sec. 9.3).

    The compliant frame x_t is the law's state: it obeys the admittance M_t x~'' + K_Dt x~' + K_Pt x~ = h_e,
    x~ = x_d - x_t, driven by the sensor's h_e (the force the tip exerts). The inner loop is inverse dynamics in the
    task space with the force compensated, tau = B J^-1 (a - J' q') + C q' + N + J^T h_e,
    a = x_t'' + K_D (x_t' - x') + K_P (x_t - x), so the tip's error from the frame, e = x_t - x, obeys
    e'' + K_D e' + K_P e = 0 whatever the contact: a stiff inner loop gives position accuracy in free space, the
    admittance the compliance in contact. At rest on elastic walls x = x_t and
    x_inf = (K_Pt + K)^-1 (K_Pt x_d + K x_r), compliance control's rest with K_Pt as the stiffness.

    Parameters
    ----------
    arm_hat : RRArm
        The controller's model.
    reference : callable
        ``reference(t) -> (x_d, x_d', x_d'')`` [m], [m/s], [m/s^2].
    mt, kdt, kpt : tuple of float, shape (2,)
        Diagonals of the admittance's mass M_t [kg], damping K_Dt [N s/m] and stiffness K_Pt [N/m], > 0.
    wn, zeta : float
        The inner loop's natural frequency [rad/s] and damping ratio: K_P = wn^2, K_D = 2 zeta wn.
    sensor : callable or None
        ``sensor(q, qd) -> h_e`` [N]; bound by the simulation (:meth:`with_force_sensor`), 0 without one.
    """

    arm_hat: RRArm
    reference: Callable
    mt: tuple[float, float] = (1.0, 1.0)
    kdt: tuple[float, float] = (100.0, 100.0)
    kpt: tuple[float, float] = (500.0, 500.0)
    wn: float = 30.0
    zeta: float = 1.0
    sensor: Callable | None = None
    #: The compliant frame's position and velocity: the law's state, integrated with the arm (CSV columns).
    has_state = True
    state_names = ("xt", "yt", "xt_rate", "yt_rate")

    def __post_init__(self):
        _check_model_and_reference(self.arm_hat, self.reference)
        object.__setattr__(self, "mt", positive_diagonal(self.mt, "mt", "kg"))
        object.__setattr__(self, "kdt", positive_diagonal(self.kdt, "kdt", "N s/m"))
        object.__setattr__(self, "kpt", positive_diagonal(self.kpt, "kpt", "N/m"))
        for name, unit in (("wn", "rad/s"), ("zeta", "")):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(
                    f"{name} must be a finite number > 0{' ' + unit if unit else ''}, got {getattr(self, name)!r}"
                )
            object.__setattr__(self, name, value)

    @property
    def inner_gains(self) -> tuple[float, float]:
        """(K_P [1/s^2], K_D [1/s]) of the inner motion loop."""
        kp, kd = gains_from_natural_frequency(self.wn, self.zeta)
        return float(kp[0]), float(kd[0])

    @property
    def kp(self) -> tuple[float, float]:
        """K_Pt [N/m]: the stiffness the tip shows the walls at rest (the rest's closed form reads it)."""
        return self.kpt

    def initial_state(self) -> np.ndarray:
        """The compliant frame at t = 0 without the arm's state: on the reference, moving with it, shape (4,)."""
        x_d, xd_d, _ = (np.asarray(v, dtype=float) for v in self.reference(0.0))
        return np.concatenate([x_d, xd_d])

    def initial_state_at(self, q0, qd0) -> np.ndarray:
        """The compliant frame at t = 0: at the tip, moving with it (by the model's kinematics).

        The frame then moves to the reference by the admittance's own dynamics, and the inner loop starts at rest
        on it: no initial error for a stiff inner loop to close at once.

        Parameters
        ----------
        q0, qd0 : array_like, shape (2,)
            The arm's initial joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (4,)
            (x_t, x_t') [m], [m/s].
        """
        arm = self.arm_hat
        return np.concatenate([arm.tip_position(np.asarray(q0, dtype=float)), arm.tip_velocity(q0, qd0)])

    def frame_acceleration(self, t, frame, h_e) -> np.ndarray:
        """The compliant frame's acceleration x_t'' by the admittance.

        Parameters
        ----------
        t : float
            Time [s] (the reference's).
        frame : array_like, shape (4,)
            (x_t, x_t') [m], [m/s].
        h_e : array_like, shape (2,)
            The sensed force [N].

        Returns
        -------
        ndarray, shape (2,)
            x_t'' [m/s^2].
        """
        x_d, xd_d, xdd_d = (np.asarray(v, dtype=float) for v in self.reference(t))
        mt, kdt, kpt = (np.asarray(v) for v in (self.mt, self.kdt, self.kpt))
        return xdd_d - (h_e - kdt * (xd_d - frame[2:]) - kpt * (x_d - frame[:2])) / mt

    def torque_and_rate(self, t, q, qd, state):
        """Joint torques and the compliant frame's rate.

        Parameters
        ----------
        t : float
            Time [s].
        q, qd : array_like, shape (2,)
            Measured joint angles [rad] and rates [rad/s].
        state : array_like, shape (4,)
            The compliant frame (x_t, x_t') [m], [m/s].

        Returns
        -------
        tau : ndarray, shape (2,)
            [N m].
        rate : ndarray, shape (4,)
            (x_t', x_t'').
        """
        arm = self.arm_hat
        q, qd, state = np.asarray(q, dtype=float), np.asarray(qd, dtype=float), np.asarray(state, dtype=float)
        h_e = self.measured_force(q, qd)
        frame_acceleration = self.frame_acceleration(t, state, h_e)
        kp, kd = self.inner_gains
        jac = arm.jacobian(q)
        a = frame_acceleration + kd * (state[2:] - jac @ qd) + kp * (state[:2] - arm.tip_position(q))
        y = solve_2x2(jac, a - arm.jacobian_dot(q, qd) @ qd)
        return arm.inverse_dynamics(q, qd, y) + jac.T @ h_e, np.concatenate([state[2:], frame_acceleration])

    def __call__(self, t, q, qd):
        """Joint torques [N m] with the frame on the reference at ``t`` (the simulation integrates the frame:
        :meth:`torque_and_rate`)."""
        x_d, xd_d, _ = (np.asarray(v, dtype=float) for v in self.reference(t))
        return self.torque_and_rate(t, q, qd, np.concatenate([x_d, xd_d]))[0]
