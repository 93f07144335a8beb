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
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.arm import RRArm
from ..model.linalg2 import solve_2x2
from .controllers import (OperationalSpacePDController, _check_model_and_reference, gains_from_natural_frequency,
                          positive_diagonal)  # fmt: skip
from .law import Law

__all__ = ["ComplianceController", "ImpedanceController", "AdmittanceController", "ForceController", "HybridController", "force_loop_routh",
           "force_loop_polynomial", "INNER_LOOPS"]


class _ForceSensing(Law):
    """What a law that reads the tip's force sensor shares: binding the sensor, and reading it.

    The simulation binds ``sensor(q, qd) -> h_e`` [N] (the force the tip exerts on the walls) through
    :meth:`with_force_sensor`; a law not yet bound reads zero.
    """

    senses_force = True

    def with_force_sensor(self, sensor: Callable):
        """This law reading ``sensor``.

        Parameters
        ----------
        sensor : callable
            ``sensor(q, qd) -> h_e`` [N], shape (2,).

        Returns
        -------
        the same type as this law
        """
        return dataclasses.replace(self, sensor=sensor)

    def measured_force(self, q, qd) -> np.ndarray:
        """The sensor's h_e [N]; zeros without a sensor.

        Parameters
        ----------
        q, qd : array_like, shape (2,)
            Joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (2,)
        """
        return np.zeros(2) if self.sensor is None else np.asarray(self.sensor(q, qd), dtype=float)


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
class ImpedanceController(_ForceSensing):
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
class AdmittanceController(_ForceSensing):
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
                raise ValueError(f"{name} must be a finite number > 0{' ' + unit if unit else ''}, "
                                 f"got {getattr(self, name)!r}")  # fmt: skip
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


def force_loop_polynomial(md: float, kd: float, kp: float, kf: float, ki: float, stiffness: float, damping: float,
                          inner_loop: str = "position") -> np.ndarray:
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
class ForceController(_ForceSensing):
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
        roots = np.roots(force_loop_polynomial(self.md, self.kd, self.kp, self.kf, self.ki, wall.stiffness,
                                               wall.damping, self.inner_loop))  # fmt: skip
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


#: Points per second of the reference on which the switches between motion and force control are searched.
_SWITCH_SCAN_RATE = 1000.0


@dataclass(frozen=True)
class HybridController(_ForceSensing):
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
        for name, unit, strict in (("force", "N", False), ("wn", "rad/s", True), ("zeta", "", True),
                                   ("force_wn", "rad/s", True), ("force_zeta", "", True)):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and (value > 0.0 if strict else value >= 0.0)):
                raise ValueError(f"{name} must be a finite number {'>' if strict else '>='} 0"
                                 f"{' ' + unit if unit else ''}, got {getattr(self, name)!r}")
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
        times = [brentq(gap_at, grid[i], grid[i + 1], xtol=4 * eps, rtol=4 * eps) if gap[i] * gap[i + 1] < 0.0
                 else grid[i + 1] for i in changes]  # fmt: skip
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
