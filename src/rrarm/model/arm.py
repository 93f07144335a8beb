"""The planar two-link (RR) arm: physical parameters, kinematics and dynamics.

Every formula here is the closed form of ``docs/exercise.md`` (after
Siciliano et al., *Robotics: Modelling, Planning and Control*, sec. 7.3.2 and
8.6). Symbols follow that file: ``B``, ``C``, ``N``, ``J``, ``J'``.

All methods broadcast over leading dimensions: ``q`` of shape ``(..., 2)``
gives ``mass_matrix(q)`` of shape ``(..., 2, 2)``, so one call evaluates a
whole trajectory or a batch of configurations. The arm holds no state; the
configuration always travels explicitly.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields

import numpy as np

from .linalg2 import matvec_2x2, pack2, solve_2x2

__all__ = [
    "RRArm",
    "STANDARD_GRAVITY",
    "ARM_PARAMETERS",
    "RIGID_BODY_PARAMETERS",
    "FRICTION_PARAMETERS",
    "DEFAULT_COULOMB_VELOCITY",
]

#: Joint speed [rad/s] over which the smooth Coulomb friction fc tanh(q'/v) reaches 76 % of fc.
DEFAULT_COULOMB_VELOCITY = 0.01

#: Standard gravity [m/s^2], the exercise's value for the vertical plane.
STANDARD_GRAVITY = 9.81


def _pair(x, name):
    """Return ``x`` as a float array whose last axis has length 2."""
    a = np.asarray(x, dtype=float)
    if a.ndim == 0 or a.shape[-1] != 2:
        raise ValueError(f"{name} must have shape (..., 2), got shape {a.shape}")
    return a


def _pairs(x, y, names):
    """``x`` and ``y`` as float arrays of shape (..., 2), broadcast against each other.

    Arrays of one shape (one state in an integrator's right-hand side) skip
    ``np.broadcast_arrays``, which costs more than the dynamics of one state.
    """
    a, b = _pair(x, names[0]), _pair(y, names[1])
    return (a, b) if a.shape == b.shape else np.broadcast_arrays(a, b)


def store_finite_floats(instance, names) -> None:
    """Check that each field of the frozen dataclass ``instance`` in ``names`` is a finite real number, and store it
    as a plain float, so that equality, hashing and repr are predictable.

    Parameters
    ----------
    instance : dataclass instance (frozen)
    names : iterable of str
        Its fields to check.

    Raises
    ------
    ValueError
        Naming the field first ("m1 must be finite, ..."), as the scenario reader expects.
    """
    for name in names:
        value = getattr(instance, name)
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
            raise ValueError(f"{name} must be a real number, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")
        object.__setattr__(instance, name, float(value))


@dataclass(frozen=True)
class RRArm:
    """Physical parameters of a planar RR arm with two homogeneous links.

    The defaults are the exercise's arm in the horizontal plane (``g = 0``);
    ``RRArm(g=9.81)`` is the same arm in the vertical plane, gravity along -y.

    Parameters
    ----------
    l1, l2 : float
        Link lengths [m], > 0.
    r1, r2 : float
        Distance from joint i to the centre of mass of link i [m], in [0, l_i].
    m1, m2 : float
        Link masses [kg], > 0.
    iz1, iz2 : float
        Barycentric moments of inertia about z [kg m^2], >= 0.
    g : float
        Gravity along -y [m/s^2], >= 0; 0 for the horizontal plane.
    fv1, fv2 : float
        Viscous friction coefficient of joint i [N m s/rad], >= 0; default 0.
    fc1, fc2 : float
        Coulomb friction level of joint i [N m], >= 0; default 0.
    coulomb_velocity : float
        Smoothing speed v_c of the Coulomb term [rad/s], > 0: joint i's
        friction torque is fv_i q_i' + fc_i tanh(q_i' / v_c) (Siciliano et al.,
        eq. 7.109, with sgn smoothed so that the equations of motion stay
        differentiable and adaptive solvers step through velocity reversals).
        Where |q_i'| > 20 v_c the tanh equals sgn to machine precision.

    Raises
    ------
    ValueError
        If a parameter is not a finite number or is non-physical; the message
        names the parameter.

    Examples
    --------
    >>> arm = RRArm()
    >>> arm.alpha, arm.beta, arm.delta
    (3.5, 0.5, 1.25)
    >>> arm.tip_position([0.0, 0.0]).tolist()
    [2.0, 0.0]
    """

    l1: float = 1.0
    l2: float = 1.0
    r1: float = 0.5
    r2: float = 0.5
    m1: float = 1.0
    m2: float = 1.0
    iz1: float = 1.0
    iz2: float = 1.0
    g: float = 0.0
    fv1: float = 0.0
    fv2: float = 0.0
    fc1: float = 0.0
    fc2: float = 0.0
    coulomb_velocity: float = DEFAULT_COULOMB_VELOCITY

    def __post_init__(self):
        store_finite_floats(self, ARM_PARAMETERS)
        for name, unit in (("l1", "m"), ("l2", "m"), ("m1", "kg"), ("m2", "kg")):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name} must be > 0 {unit}, got {getattr(self, name)!r}")
        for name in ("iz1", "iz2"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name} must be >= 0 kg m^2, got {getattr(self, name)!r}")
        for r_name, l_name in (("r1", "l1"), ("r2", "l2")):
            r, length = getattr(self, r_name), getattr(self, l_name)
            if not 0.0 <= r <= length:
                raise ValueError(f"{r_name} must lie on the link, 0 <= {r_name} <= {l_name} = {length!r} m, got {r!r}")
        if self.g < 0.0:
            raise ValueError(f"g must be >= 0 m/s^2 (it acts along -y), got {self.g!r}")
        for name, unit in (("fv1", "N m s/rad"), ("fv2", "N m s/rad"), ("fc1", "N m"), ("fc2", "N m")):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name} must be >= 0 {unit} (friction dissipates), got {getattr(self, name)!r}")
        if self.coulomb_velocity <= 0.0:
            raise ValueError(f"coulomb_velocity must be > 0 rad/s, got {self.coulomb_velocity!r}")
        # Each value may be finite while the dynamics they make are not (m1 = 1e308 kg: (m1 r1 + m2 l1) g = inf).
        with np.errstate(over="ignore"):
            lumped = {
                "alpha": self.alpha,
                "beta": self.beta,
                "delta": self.delta,
                "(m1 r1 + m2 l1) g": (self.m1 * self.r1 + self.m2 * self.l1) * self.g,
                "alpha + 2 beta": self.alpha + 2.0 * self.beta,
            }
        for name, value in lumped.items():
            if not math.isfinite(value):
                raise ValueError(
                    f"the arm's dynamic parameters overflow ({name} = {value}); give physical values in SI units"
                )

    # ------------------------------------------------------------------
    # Lumped dynamic parameters (cached: the dynamics of one state in an integrator's right-hand side ask for
    # them several times per call, and their formulas cost more than the arithmetic that uses them)
    # ------------------------------------------------------------------
    @functools.cached_property
    def alpha(self) -> float:
        """alpha = Iz1 + Iz2 + m1 r1^2 + m2 (l1^2 + r2^2) [kg m^2]."""
        return self.iz1 + self.iz2 + self.m1 * self.r1**2 + self.m2 * (self.l1**2 + self.r2**2)

    @functools.cached_property
    def beta(self) -> float:
        """beta = m2 l1 r2 [kg m^2]."""
        return self.m2 * self.l1 * self.r2

    @functools.cached_property
    def delta(self) -> float:
        """delta = Iz2 + m2 r2^2 [kg m^2]."""
        return self.iz2 + self.m2 * self.r2**2

    @functools.cached_property
    def has_friction(self) -> bool:
        """True when a joint has viscous or Coulomb friction (cached: the dynamics ask at every call)."""
        return self.fv1 != 0.0 or self.fv2 != 0.0 or self.fc1 != 0.0 or self.fc2 != 0.0

    @property
    def reach(self) -> tuple[float, float]:
        """Inner and outer radius of the reachable annulus, (|l1 - l2|, l1 + l2) [m]."""
        return abs(self.l1 - self.l2), self.l1 + self.l2

    # ------------------------------------------------------------------
    # Kinematics
    # ------------------------------------------------------------------
    def elbow_position(self, q):
        """Position of joint 2 (the elbow).

        Parameters
        ----------
        q : array_like, shape (..., 2)
            Joint angles (q1, q2) [rad].

        Returns
        -------
        ndarray, shape (..., 2)
            (x, y) of the elbow [m].
        """
        q = _pair(q, "q")
        q1 = q[..., 0]
        return pack2(self.l1 * np.cos(q1), self.l1 * np.sin(q1))

    def tip_position(self, q):
        """Direct kinematics p(q) of the tip.

        p = (l1 cos q1 + l2 cos(q1 + q2), l1 sin q1 + l2 sin(q1 + q2)).

        Parameters
        ----------
        q : array_like, shape (..., 2)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (..., 2)
            Tip position p [m].
        """
        q = _pair(q, "q")
        q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
        return pack2(self.l1 * np.cos(q1) + self.l2 * np.cos(q12), self.l1 * np.sin(q1) + self.l2 * np.sin(q12))

    def tip_velocity(self, q, qd):
        """Tip velocity p' = J(q) q'.

        Parameters
        ----------
        q, qd : array_like, shape (..., 2)
            Joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (..., 2)
            Tip velocity [m/s].
        """
        return matvec_2x2(self.jacobian(q), _pair(qd, "qd"))

    def jacobian(self, q):
        """Analytical Jacobian J(q) of the tip position.

        Parameters
        ----------
        q : array_like, shape (..., 2)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (..., 2, 2)
            J with rows (x, y) and columns (q1, q2) [m/rad].
        """
        q = _pair(q, "q")
        q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
        s1, c1 = np.sin(q1), np.cos(q1)
        s12, c12 = np.sin(q12), np.cos(q12)
        jac = np.empty(q.shape[:-1] + (2, 2))
        jac[..., 0, 0] = -self.l1 * s1 - self.l2 * s12
        jac[..., 0, 1] = -self.l2 * s12
        jac[..., 1, 0] = self.l1 * c1 + self.l2 * c12
        jac[..., 1, 1] = self.l2 * c12
        return jac

    def jacobian_dot(self, q, qd):
        """Time derivative J'(q, q') of the Jacobian.

        Parameters
        ----------
        q, qd : array_like, shape (..., 2)
            Joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (..., 2, 2)
            J' [m/(rad s)].
        """
        q, qd = _pairs(q, qd, ("q", "qd"))
        q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
        w1, w12 = qd[..., 0], qd[..., 0] + qd[..., 1]
        s1, c1 = np.sin(q1), np.cos(q1)
        s12, c12 = np.sin(q12), np.cos(q12)
        jd = np.empty(q.shape[:-1] + (2, 2))
        jd[..., 0, 0] = -self.l1 * c1 * w1 - self.l2 * c12 * w12
        jd[..., 0, 1] = -self.l2 * c12 * w12
        jd[..., 1, 0] = -self.l1 * s1 * w1 - self.l2 * s12 * w12
        jd[..., 1, 1] = -self.l2 * s12 * w12
        return jd

    def jacobian_det(self, q):
        """det J(q) = l1 l2 sin q2 [m^2]; zero when stretched or folded.

        Parameters
        ----------
        q : array_like, shape (..., 2)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (...)
            The determinant (signed; positive on the elbow-up branch q2 in (0, pi)).
        """
        q = _pair(q, "q")
        return self.l1 * self.l2 * np.sin(q[..., 1])

    def manipulability(self, q):
        """Yoshikawa's index w = sqrt(det(J J^T)) = l1 l2 |sin q2| [m^2]: the velocity ellipse's area over pi.

        Parameters
        ----------
        q : array_like, shape (..., 2)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (...)
        """
        return np.abs(self.jacobian_det(q))

    def velocity_ellipse(self, q):
        """The manipulability ellipse {J q' : |q'| = 1}: its semi-axes and the direction of the major one.

        In closed form: sigma_1,2^2 = (T +- sqrt(T^2 - 4 w^2)) / 2, T = trace(J J^T) = l1^2 + 2 l2^2 +
        2 l1 l2 cos q2 and w = l1 l2 |sin q2|, so sigma_1 sigma_2 = w; the major axis is the eigenvector of
        J J^T for sigma_1^2. The dual force ellipse {f : |J^T f| = 1} has the same axes with semi-axes
        1 / sigma_i (:meth:`force_ellipse`): the tip moves fastest where it pushes weakest.

        Parameters
        ----------
        q : array_like, shape (..., 2)
            Joint angles [rad].

        Returns
        -------
        semi_axes : ndarray, shape (..., 2)
            sigma_1 >= sigma_2 >= 0 [m/rad]: tip speed per unit joint speed along each axis.
        angle : ndarray, shape (...)
            Direction of the major axis from x [rad], in (-pi/2, pi/2].
        """
        q = _pair(q, "q")
        l1, l2 = self.l1, self.l2
        trace = l1 * l1 + 2.0 * l2 * l2 + 2.0 * l1 * l2 * np.cos(q[..., 1])
        w = self.manipulability(q)
        major = np.sqrt((trace + np.sqrt(np.maximum(trace * trace - 4.0 * w * w, 0.0))) / 2.0)
        # sigma_2 = w / sigma_1: the difference (T - root) / 2 would cancel to noise near a singularity.
        semi_axes = np.stack([major, w / major], axis=-1)
        jac = self.jacobian(q)
        jjt = jac @ np.swapaxes(jac, -1, -2)
        # The major axis of the symmetric 2 x 2 J J^T: angle = atan2(2 b, a - c) / 2 for [[a, b], [b, c]].
        angle = 0.5 * np.arctan2(2.0 * jjt[..., 0, 1], jjt[..., 0, 0] - jjt[..., 1, 1])
        return semi_axes, angle

    def force_ellipse(self, q):
        """The force manipulability ellipse {f : |J^T f| = 1}, dual of :meth:`velocity_ellipse`.

        Parameters
        ----------
        q : array_like, shape (..., 2)
            Joint angles [rad], away from a singularity (a semi-axis 1 / sigma_2 is infinite there).

        Returns
        -------
        semi_axes : ndarray, shape (..., 2)
            1 / sigma_1 <= 1 / sigma_2 [N per N m]: tip force per unit joint torque, along the velocity
            ellipse's major and minor axes.
        angle : ndarray, shape (...)
            Direction of the first semi-axis (the velocity ellipse's major axis) from x [rad].
        """
        semi_axes, angle = self.velocity_ellipse(q)
        with np.errstate(divide="ignore"):
            return 1.0 / semi_axes, angle

    def inverse_kinematics(self, p, *, elbow="up"):
        """Joint angles that place the tip at ``p`` (closed form).

        Parameters
        ----------
        p : array_like, shape (..., 2)
            Tip position [m], inside the reachable annulus.
        elbow : {"up", "down"}
            Branch: "up" gives q2 in [0, pi] (det J >= 0), "down" q2 in [-pi, 0].

        Returns
        -------
        ndarray, shape (..., 2)
            Joint angles [rad].

        Raises
        ------
        ValueError
            If a point lies outside the reachable annulus or ``elbow`` is unknown.
        """
        if elbow not in ("up", "down"):
            raise ValueError(f"elbow must be 'up' or 'down', got {elbow!r}")
        p = _pair(p, "p")
        x, y = p[..., 0], p[..., 1]
        c2 = (x**2 + y**2 - self.l1**2 - self.l2**2) / (2.0 * self.l1 * self.l2)
        if np.any(np.abs(c2) > 1.0 + 1e-12):
            raise ValueError("p lies outside the reachable annulus |l1 - l2| <= |p| <= l1 + l2")
        c2 = np.clip(c2, -1.0, 1.0)
        s2 = np.sqrt(1.0 - c2**2) * (1.0 if elbow == "up" else -1.0)
        q2 = np.arctan2(s2, c2)
        q1 = np.arctan2(y, x) - np.arctan2(self.l2 * s2, self.l1 + self.l2 * c2)
        return pack2(q1, q2)

    # ------------------------------------------------------------------
    # Dynamics: B(q) q'' + C(q, q') q' + F(q') + N(q) = tau
    # ------------------------------------------------------------------
    def mass_matrix(self, q):
        """Inertia matrix B(q), symmetric positive definite.

        B = [[alpha + 2 beta cos q2, delta + beta cos q2], [delta + beta cos q2, delta]].

        Parameters
        ----------
        q : array_like, shape (..., 2)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (..., 2, 2)
            B [kg m^2].
        """
        q = _pair(q, "q")
        c2 = np.cos(q[..., 1])
        b = np.empty(q.shape[:-1] + (2, 2))
        b[..., 0, 0] = self.alpha + 2.0 * self.beta * c2
        b[..., 0, 1] = b[..., 1, 0] = self.delta + self.beta * c2
        b[..., 1, 1] = self.delta
        return b

    def coriolis_matrix(self, q, qd):
        """Coriolis and centrifugal matrix C(q, q') from the Christoffel symbols.

        With this choice B' - 2C is skew-symmetric.

        Parameters
        ----------
        q, qd : array_like, shape (..., 2)
            Joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (..., 2, 2)
            C [kg m^2/s].
        """
        q, qd = _pairs(q, qd, ("q", "qd"))
        h = -self.beta * np.sin(q[..., 1])
        c = np.empty(q.shape[:-1] + (2, 2))
        c[..., 0, 0] = h * qd[..., 1]
        c[..., 0, 1] = h * (qd[..., 0] + qd[..., 1])
        c[..., 1, 0] = -h * qd[..., 0]
        c[..., 1, 1] = 0.0
        return c

    def gravity_torque(self, q):
        """Gravity torque N(q) = dU/dq, zero in the horizontal plane.

        Parameters
        ----------
        q : array_like, shape (..., 2)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (..., 2)
            N [N m].
        """
        q = _pair(q, "q")
        c1, c12 = np.cos(q[..., 0]), np.cos(q[..., 0] + q[..., 1])
        n2 = self.m2 * self.r2 * self.g * c12
        n1 = (self.m1 * self.r1 + self.m2 * self.l1) * self.g * c1 + n2
        return pack2(n1, n2)

    def bias_torque(self, q, qd):
        """Velocity and gravity terms C(q, q') q' + N(q).

        Parameters
        ----------
        q, qd : array_like, shape (..., 2)
            Joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (..., 2)
            [N m].
        """
        q, qd = _pairs(q, qd, ("q", "qd"))
        # C q' written out: with h = -beta sin q2,
        # (C q')_1 = h (2 q1' q2' + q2'^2), (C q')_2 = -h q1'^2.
        h = -self.beta * np.sin(q[..., 1])
        w1, w2 = qd[..., 0], qd[..., 1]
        return pack2(h * (2.0 * w1 * w2 + w2 * w2), -h * w1 * w1) + self.gravity_torque(q)

    def friction_torque(self, qd):
        """Joint friction F_v q' + F_c tanh(q' / v_c), opposing the motion.

        Parameters
        ----------
        qd : array_like, shape (..., 2)
            Joint rates [rad/s].

        Returns
        -------
        ndarray, shape (..., 2)
            The torque friction takes from each joint [N m]; zero for the exercise's arm.
        """
        qd = _pair(qd, "qd")
        w1, w2 = qd[..., 0], qd[..., 1]
        vc = self.coulomb_velocity
        return pack2(self.fv1 * w1 + self.fc1 * np.tanh(w1 / vc), self.fv2 * w2 + self.fc2 * np.tanh(w2 / vc))

    def inverse_dynamics(self, q, qd, qdd):
        """Torque tau = B(q) q'' + C(q, q') q' + F(q') + N(q) that produces ``qdd``.

        Parameters
        ----------
        q, qd, qdd : array_like, shape (..., 2)
            Joint angles [rad], rates [rad/s], accelerations [rad/s^2].

        Returns
        -------
        ndarray, shape (..., 2)
            Joint torques [N m].
        """
        q, qdd = _pairs(q, qdd, ("q", "qdd"))
        c2 = np.cos(q[..., 1])
        b11, b12 = self.alpha + 2.0 * self.beta * c2, self.delta + self.beta * c2
        b_qdd = pack2(b11 * qdd[..., 0] + b12 * qdd[..., 1], b12 * qdd[..., 0] + self.delta * qdd[..., 1])
        passive = self.bias_torque(q, qd)
        return b_qdd + (passive + self.friction_torque(qd) if self.has_friction else passive)

    def forward_dynamics(self, q, qd, tau):
        """Joint accelerations q'' = B(q)^-1 (tau - C(q, q') q' - F(q') - N(q)).

        Parameters
        ----------
        q, qd, tau : array_like, shape (..., 2)
            Joint angles [rad], rates [rad/s], torques [N m].

        Returns
        -------
        ndarray, shape (..., 2)
            Joint accelerations [rad/s^2].
        """
        # B is positive definite for every q, so the 2x2 solve never divides by zero.
        passive = self.bias_torque(q, qd)
        if self.has_friction:  # the exercise's arm skips the tanh
            passive = passive + self.friction_torque(qd)
        return solve_2x2(self.mass_matrix(q), _pair(tau, "tau") - passive)

    # ------------------------------------------------------------------
    # Export
    # ------------------------------------------------------------------
    def to_mjcf(self, *, name: str = "rrarm", timestep: float = 1e-3, environment=None) -> str:
        """This arm as a MuJoCo MJCF document (gravity along -y in the vertical plane).

        Parameters
        ----------
        name : str
            The model's name in the document.
        timestep : float
            MuJoCo's integration step [s].
        environment : Environment, optional
            Kelvin-Voigt walls, each a plate on a slide joint in contact with a sphere at the tip
            (:func:`rrarm.model.export.to_mjcf`).

        Returns
        -------
        str
            The MJCF XML, with a ``tip`` site at the end of link 2.
        """
        from .export import to_mjcf

        return to_mjcf(self, name=name, timestep=timestep, environment=environment)

    def to_urdf(self, *, name: str = "rrarm") -> str:
        """This arm as a URDF document.

        URDF has no gravity element: set (0, -g, 0) in the loading engine for the vertical plane (Pinocchio:
        ``model.gravity.linear = [0, -g, 0]``).

        Parameters
        ----------
        name : str
            The robot's name in the document.

        Returns
        -------
        str
            The URDF XML, with a ``tip`` frame at the end of link 2.
        """
        from .export import to_urdf

        return to_urdf(self, name=name)

    # ------------------------------------------------------------------
    # Energy
    # ------------------------------------------------------------------
    def kinetic_energy(self, q, qd):
        """Kinetic energy T = 1/2 q'^T B(q) q' [J].

        Parameters
        ----------
        q, qd : array_like, shape (..., 2)
            Joint angles [rad] and rates [rad/s].

        Returns
        -------
        ndarray, shape (...)
        """
        qd = _pair(qd, "qd")
        return 0.5 * np.einsum("...i,...ij,...j->...", qd, self.mass_matrix(q), qd)

    def potential_energy(self, q):
        """Gravitational potential energy U(q), zero at y = 0 [J].

        Parameters
        ----------
        q : array_like, shape (..., 2)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (...)
        """
        q = _pair(q, "q")
        s1, s12 = np.sin(q[..., 0]), np.sin(q[..., 0] + q[..., 1])
        return self.g * (self.m1 * self.r1 * s1 + self.m2 * (self.l1 * s1 + self.r2 * s12))


#: Every physical parameter of :class:`RRArm`, in field order.
ARM_PARAMETERS = tuple(f.name for f in fields(RRArm))
#: The joint-friction parameters, zero (and coulomb_velocity its default) for a frictionless arm.
FRICTION_PARAMETERS = ("fv1", "fv2", "fc1", "fc2", "coulomb_velocity")
#: The rigid-body parameters: geometry, masses, inertias and gravity (the order of batch parameter rows).
RIGID_BODY_PARAMETERS = tuple(name for name in ARM_PARAMETERS if name not in FRICTION_PARAMETERS)
