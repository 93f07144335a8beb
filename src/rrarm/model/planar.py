"""The planar n-link arm, n = 2 to 7: one formulation of its kinematics and dynamics, in closed-form sums.

Every joint turns about z; q_j is joint j's angle relative to link j - 1 (q_1 from the x axis), so link a points
along theta_a = q_1 + ... + q_a, u_a = (cos theta_a, sin theta_a), and joint j moves every link a >= j
(D[j, a] = 1 where j <= a). Link i's centre of mass lies r_i along it:

* c_i = sum_a L[i, a] u_a with L[i, a] = l_a for a < i, r_i for a = i, 0 beyond; the tip p = sum_a l_a u_a;
* J = dp/dq, J[:, j] = sum_a l_a D[j, a] u_a^perp (u^perp = (-sin, cos)); J' q' = -sum_a l_a theta_a'^2 u_a;
* B = sum_i m_i J_ci^T J_ci + Iz_i w_i w_i^T (w_i[j] = D[j, i]), written as
  B_jk = sum_{a, b} M[a, b, j, k] cos(theta_a - theta_b) + I_jk with constant M and I, so that
  dB_jk/dq_l = -sum_{a, b} M[a, b, j, k] sin(theta_a - theta_b) (D[l, a] - D[l, b]) in the same sums; evaluated
  as B = D B_theta D^T, B_theta = diag(J) + K cos(theta_a - theta_b) in the links' absolute angles (each link's
  inertia J_a about its joint and K_ab = l_min(a, b) h_max(a, b) from its first moment h_a, the links beyond it a
  point mass at its end: O(n^2) per state where M takes O(n^4));
* C_ij = sum_k c_ijk q_k' with the Christoffel symbols c_ijk = 1/2 (dB_ij/dq_k + dB_ik/dq_j - dB_jk/dq_i),
  so B' - 2C is skew-symmetric (Siciliano et al., sec. 7.2-7.3); in the absolute angles the symbols give
  C_theta[a, b] = K_ab sin(theta_a - theta_b) theta_b', and C = D C_theta D^T;
* N = dU/dq with U = g sum_i m_i (c_i)_y, gravity along -y: N_j = g sum_a G_a D[j, a] cos theta_a,
  G_a = sum_i m_i L[i, a];
* joint friction fv_j q_j' + fc_j tanh(q_j' / v_c), as the two-link arm's.

Every method broadcasts over leading axes as :class:`rrarm.RRArm`'s do: ``q`` of shape (..., n). Two links are
the same arm as :class:`rrarm.RRArm` (:meth:`PlanarArm.two_link`, :meth:`PlanarArm.from_two_link`), which keeps
its own closed forms and speed; the tests hold the two to 1e-12, and this one to MuJoCo, Pinocchio and a SymPy
Euler-Lagrange derivation for 3, 5 and 7 links.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .arm import DEFAULT_COULOMB_VELOCITY, RRArm, store_finite_floats

__all__ = ["Link", "PlanarArm", "MIN_LINKS", "MAX_LINKS", "PRESETS", "preset", "as_planar_arm"]

#: The planar arms rrarm models: 2 to 7 links.
MIN_LINKS, MAX_LINKS = 2, 7


@dataclass(frozen=True)
class Link:
    """One link of a planar arm and the joint that turns it.

    Parameters
    ----------
    length : float
        l [m], > 0.
    com : float
        r, the centre of mass's distance from the link's joint along it [m], in [0, l].
    mass : float
        m [kg], > 0.
    inertia : float
        Iz, the barycentric moment of inertia about z [kg m^2], >= 0.
    fv : float
        The joint's viscous friction [N m s/rad], >= 0.
    fc : float
        The joint's Coulomb friction level [N m], >= 0.
    """

    length: float
    com: float
    mass: float
    inertia: float
    fv: float = 0.0
    fc: float = 0.0

    def __post_init__(self):
        store_finite_floats(self, ("length", "com", "mass", "inertia", "fv", "fc"))
        for name, unit in (("length", "m"), ("mass", "kg")):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name} must be > 0 {unit}, got {getattr(self, name)!r}")
        if not 0.0 <= self.com <= self.length:
            raise ValueError(f"com must lie on the link, 0 <= com <= length = {self.length!r} m, got {self.com!r}")
        for name, unit in (("inertia", "kg m^2"), ("fv", "N m s/rad"), ("fc", "N m")):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name} must be >= 0 {unit}, got {getattr(self, name)!r}")


def _angles(x, n: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0 or a.shape[-1] != n:
        raise ValueError(f"{name} must have shape (..., {n}), got shape {a.shape}")
    return a


@dataclass(frozen=True)
class PlanarArm:
    """A planar arm of 2 to 7 revolute joints about z, gravity along -y.

    Parameters
    ----------
    links : tuple of Link
        From the base out.
    g : float
        Gravity along -y [m/s^2], >= 0; 0 for the horizontal plane.
    coulomb_velocity : float
        v_c of the smoothed Coulomb friction fc tanh(q'/v_c) [rad/s], > 0.
    joint_limits : tuple of (float, float) or None
        Each joint's range (low, high) [rad], low < high; None for none.

    Raises
    ------
    ValueError
        A link list of the wrong length, a value out of range; the message names ``links[i].<field>``.

    Examples
    --------
    >>> arm = preset("siciliano_3r")
    >>> arm.n, arm.reach
    (3, 1.5)
    >>> arm.tip_position([0.0, 0.0, 0.0]).tolist()
    [1.5, 0.0]
    """

    links: tuple
    g: float = 0.0
    coulomb_velocity: float = DEFAULT_COULOMB_VELOCITY
    joint_limits: tuple | None = None

    def __post_init__(self):
        links = tuple(self.links)
        if not MIN_LINKS <= len(links) <= MAX_LINKS:
            raise ValueError(f"links must be {MIN_LINKS} to {MAX_LINKS} links, got {len(links)}")
        checked = []
        for i, link in enumerate(links):
            try:
                checked.append(link if isinstance(link, Link) else Link(**link))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"links[{i}].{exc}") from None
        object.__setattr__(self, "links", tuple(checked))
        for name, unit, strict in (("g", "m/s^2", False), ("coulomb_velocity", "rad/s", True)):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and (value > 0.0 if strict else value >= 0.0)):
                raise ValueError(f"{name} must be a finite number {'>' if strict else '>='} 0 {unit}, got {value!r}")
            object.__setattr__(self, name, value)
        if self.joint_limits is not None:
            limits = tuple((float(low), float(high)) for low, high in self.joint_limits)
            if len(limits) != len(checked):
                raise ValueError(f"joint_limits must give one (low, high) per joint, {len(checked)}, got {len(limits)}")
            for j, (low, high) in enumerate(limits):
                if not (math.isfinite(low) and math.isfinite(high) and low < high):
                    raise ValueError(f"joint_limits[{j}] must be finite with low < high, got {(low, high)!r}")
            object.__setattr__(self, "joint_limits", limits)
        # The dynamics' sums are constant tensors of the parameters: overflowing ones are refused here.
        if not (np.all(np.isfinite(self._inertia_sums[0])) and np.all(np.isfinite(self._gravity_sums))):
            raise ValueError("the arm's dynamic parameters overflow; give physical values in SI units")

    # ------------------------------------------------------------------ parameters
    @property
    def n(self) -> int:
        """The number of links and joints."""
        return len(self.links)

    @property
    def reach(self) -> float:
        """The arm's reach, sum of the lengths [m]."""
        return float(sum(link.length for link in self.links))

    @functools.cached_property
    def has_friction(self) -> bool:
        """True when a joint has viscous or Coulomb friction."""
        return any(link.fv != 0.0 or link.fc != 0.0 for link in self.links)

    @functools.cached_property
    def _lengths(self) -> np.ndarray:
        return np.array([link.length for link in self.links])

    @functools.cached_property
    def _moves(self) -> np.ndarray:
        """D[j, a] = 1 where joint j moves link a (j <= a), shape (n, n)."""
        return np.triu(np.ones((self.n, self.n)))

    @functools.cached_property
    def _com_lever(self) -> np.ndarray:
        """L[i, a]: c_i = sum_a L[i, a] u_a, shape (n, n)."""
        n = self.n
        lever = np.tril(np.tile(self._lengths, (n, 1)), -1)
        lever[np.arange(n), np.arange(n)] = [link.com for link in self.links]
        return lever

    @functools.cached_property
    def _inertia_sums(self) -> tuple[np.ndarray, np.ndarray]:
        """(M, I): B_jk = sum_ab M[a, b, j, k] cos(theta_a - theta_b) + I_jk, shapes (n, n, n, n) and (n, n)."""
        mass = np.array([link.mass for link in self.links])
        inertia = np.array([link.inertia for link in self.links])
        # A[i, a, j] = L[i, a] D[j, a]: the lever of link a's direction in c_i's motion by joint j.
        lever = self._com_lever[:, :, None] * self._moves.T[None, :, :]
        with np.errstate(over="ignore", invalid="ignore"):
            m = np.einsum("i,iaj,ibk->abjk", mass, lever, lever)
            rotation = np.einsum("i,ji,ki->jk", inertia, self._moves, self._moves)
        return m, rotation

    @functools.cached_property
    def lumped_links(self) -> tuple[np.ndarray, np.ndarray]:
        """(J, h): each link's inertia about its joint [kg m^2] and first moment [kg m], shapes (n,), (n,), with the
        links beyond it lumped as a point mass at its end: J_a = Iz_a + m_a r_a^2 + l_a^2 M_a and
        h_a = m_a r_a + l_a M_a, M_a the mass beyond link a. The dynamics depend on the masses, centres and
        inertias only through these (the base parameters of :mod:`rrarm.model.planar_regressor`).
        """
        mass = np.array([link.mass for link in self.links])
        com = np.array([link.com for link in self.links])
        beyond = np.concatenate([np.cumsum(mass[::-1])[::-1][1:], [0.0]])
        with np.errstate(over="ignore", invalid="ignore"):
            inertia = np.array([link.inertia for link in self.links]) + mass * com**2 + self._lengths**2 * beyond
            moment = mass * com + self._lengths * beyond
        return inertia, moment

    @functools.cached_property
    def _absolute_form(self) -> tuple[np.ndarray, np.ndarray]:
        """(J, K): B_theta = diag(J) + K cos(theta_a - theta_b) in the links' absolute angles, shapes (n,), (n, n).

        J from :attr:`lumped_links`, K_ab = l_min(a, b) h_max(a, b) off the diagonal: B = D B_theta D^T in O(n^2)
        per state where the tensor M of :attr:`_inertia_sums` takes O(n^4).
        """
        inertia, moment = self.lumped_links
        index = np.arange(self.n)
        inner, outer = np.minimum.outer(index, index), np.maximum.outer(index, index)
        with np.errstate(over="ignore", invalid="ignore"):
            lever = np.where(inner == outer, 0.0, self._lengths[inner] * moment[outer])
        return inertia, lever

    @functools.cached_property
    def _gravity_sums(self) -> np.ndarray:
        """G_a = g sum_i m_i L[i, a] [N m]: N_j = sum_a G_a D[j, a] cos theta_a."""
        mass = np.array([link.mass for link in self.links])
        with np.errstate(over="ignore", invalid="ignore"):
            return self.g * (mass @ self._com_lever)

    @functools.cached_property
    def _friction(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([link.fv for link in self.links]), np.array([link.fc for link in self.links])

    # ------------------------------------------------------------------ kinematics
    def _theta(self, q) -> np.ndarray:
        return np.cumsum(_angles(q, self.n, "q"), axis=-1)

    def joint_positions(self, q):
        """Every joint's position, the base first, and the tip last.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (..., n + 1, 2)
            (x, y) [m]: row 0 the base (the origin), row a + 1 the end of link a, row n the tip.
        """
        theta = self._theta(q)
        points = np.cumsum(np.stack([np.cos(theta), np.sin(theta)], axis=-1) * self._lengths[:, None], axis=-2)
        return np.concatenate([np.zeros(points.shape[:-2] + (1, 2)), points], axis=-2)

    def tip_position(self, q):
        """The tip p(q) = sum_a l_a u_a.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (..., 2)
            [m].
        """
        theta = self._theta(q)
        return np.stack([np.cos(theta) @ self._lengths, np.sin(theta) @ self._lengths], axis=-1)

    def jacobian(self, q):
        """The tip's Jacobian J = dp/dq.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (..., 2, n)
            Rows (x, y), a column per joint [m/rad].
        """
        theta = self._theta(q)
        weighted = self._lengths * self._moves  # (j, a): l_a where joint j moves link a
        return np.stack([-np.sin(theta) @ weighted.T, np.cos(theta) @ weighted.T], axis=-2)

    def tip_velocity(self, q, qd):
        """p' = J(q) q' [m/s], shape (..., 2).

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Joint angles [rad] and rates [rad/s].
        """
        return np.einsum("...dj,...j->...d", self.jacobian(q), _angles(qd, self.n, "qd"))

    def jacobian_dot(self, q, qd):
        """J'(q, q') [m/(rad s)], shape (..., 2, n).

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Joint angles [rad] and rates [rad/s].
        """
        theta, rate = self._theta(q), np.cumsum(_angles(qd, self.n, "qd"), axis=-1)
        weighted = self._lengths * self._moves
        return np.stack(
            [
                np.einsum("...a,ja->...j", -np.cos(theta) * rate, weighted),
                np.einsum("...a,ja->...j", -np.sin(theta) * rate, weighted),
            ],
            axis=-2,
        )

    def jacobian_dot_times_qd(self, q, qd):
        """J'(q, q') q' = -sum_a l_a theta_a'^2 u_a [m/s^2], shape (..., 2).

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Joint angles [rad] and rates [rad/s].
        """
        theta, rate = self._theta(q), np.cumsum(_angles(qd, self.n, "qd"), axis=-1)
        square = self._lengths * rate * rate
        return -np.stack([np.sum(square * np.cos(theta), axis=-1), np.sum(square * np.sin(theta), axis=-1)], axis=-1)

    def manipulability(self, q):
        """Yoshikawa's index sqrt(det(J J^T)) [m^2], shape (...).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint angles [rad].
        """
        jac = self.jacobian(q)
        return np.sqrt(np.maximum(np.linalg.det(jac @ np.swapaxes(jac, -1, -2)), 0.0))

    def pseudo_inverse(self, q, damping: float = 0.0):
        """J^T (J J^T + lambda^2 I)^-1 [rad/m], shape (..., n, 2): the pseudo-inverse of J, damped by ``damping``.

        The least-norm joint velocity q' = J^+ p' for a tip velocity p' (Siciliano et al., sec. 3.5.1); with
        lambda > 0 the damped least-squares inverse (sec. 3.7.3), defined at singular configurations too.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint angles [rad].
        damping : float
            lambda [m], >= 0.

        Raises
        ------
        ValueError
            A negative or non-finite ``damping``.
        """
        damping = float(damping)
        if not (math.isfinite(damping) and damping >= 0.0):
            raise ValueError(f"damping must be a finite number >= 0 m, got {damping!r}")
        jac = self.jacobian(q)
        jac_t = np.swapaxes(jac, -1, -2)
        return jac_t @ np.linalg.inv(jac @ jac_t + damping * damping * np.eye(2))

    def task_inertia(self, q):
        """Lambda = (J B^-1 J^T)^-1 [kg], shape (..., 2, 2): the tip's inertia for a 2-D task (sec. 7.8).

        For a redundant arm (n > 2) this is the inertia the tip task feels with the spare joints free (the
        minimum-kinetic-energy motion), not the square arm's J^-T B J^-1, which needs n = 2.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint angles [rad].
        """
        return np.linalg.inv(self._task_mobility(q))

    def dynamically_consistent_inverse(self, q):
        """J_bar = B^-1 J^T Lambda [rad/m], shape (..., n, 2): the inverse of J weighted by B (Khatib 1987).

        J J_bar = I; q' = J_bar p' is the joint velocity of least kinetic energy for the tip velocity p', and a
        torque (I - J^T J_bar^T) tau_0 gives no tip acceleration (:meth:`null_space_projector`).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint angles [rad].
        """
        jac = self.jacobian(q)
        b_inv_jt = np.linalg.solve(self.mass_matrix(q), np.swapaxes(jac, -1, -2))
        return b_inv_jt @ np.linalg.inv(jac @ b_inv_jt)

    def null_space_projector(self, q):
        """I - J^T J_bar^T, shape (..., n, n): the torques that move the joints but not the tip.

        J B^-1 (I - J^T J_bar^T) = 0, so a secondary torque tau_0 added as (I - J^T J_bar^T) tau_0 leaves the tip's
        acceleration unchanged (dynamic consistency); for n = 2 (no redundancy) it is 0 away from singularities.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint angles [rad].
        """
        jac_bar = self.dynamically_consistent_inverse(q)
        return np.eye(self.n) - np.swapaxes(self.jacobian(q), -1, -2) @ np.swapaxes(jac_bar, -1, -2)

    def _task_mobility(self, q):
        """J B^-1 J^T [1/kg], shape (..., 2, 2)."""
        jac = self.jacobian(q)
        return jac @ np.linalg.solve(self.mass_matrix(q), np.swapaxes(jac, -1, -2))

    # ------------------------------------------------------------------ dynamics
    def _differences(self, q):
        theta = self._theta(q)
        gap = theta[..., :, None] - theta[..., None, :]
        return np.cos(gap), np.sin(gap)

    def mass_matrix(self, q):
        """B(q), symmetric positive definite [kg m^2], shape (..., n, n).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint angles [rad].
        """
        cos_gap, _ = self._differences(q)
        inertia, lever = self._absolute_form
        return _joint_sums(lever * cos_gap + np.diag(inertia))

    def mass_matrix_derivatives(self, q):
        """dB/dq: ``out[..., j, k, l]`` = dB_jk / dq_l [kg m^2/rad], shape (..., n, n, n).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint angles [rad].
        """
        _, sin_gap = self._differences(q)
        m, _ = self._inertia_sums
        moves = self._moves
        turn = moves[:, :, None] - moves[:, None, :]  # (l, a, b): d(theta_a - theta_b)/dq_l
        return -np.einsum("abjk,...ab,lab->...jkl", m, sin_gap, turn)

    def coriolis_matrix(self, q, qd):
        """C(q, q') from the Christoffel symbols, so that B' - 2C is skew-symmetric [kg m^2/s], shape (..., n, n).

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Joint angles [rad] and rates [rad/s].
        """
        # The Christoffel symbols of B_theta give C_theta[a, b] = K_ab sin(theta_a - theta_b) theta_b', and C = D C_theta
        # D^T (the symbols of a linear change of coordinates transform as a tensor); the tests hold it to the
        # symbols of dB/dq (mass_matrix_derivatives), B' - 2C skew-symmetric.
        _, sin_gap = self._differences(q)
        rate = np.cumsum(_angles(qd, self.n, "qd"), axis=-1)
        return _joint_sums(self._absolute_form[1] * sin_gap * rate[..., None, :])

    def gravity_torque(self, q):
        """N(q) = dU/dq [N m], shape (..., n); zero in the horizontal plane.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint angles [rad].
        """
        theta = self._theta(q)
        return (np.cos(theta) * self._gravity_sums) @ self._moves.T

    def friction_torque(self, qd):
        """fv q' + fc tanh(q' / v_c) [N m], shape (..., n).

        Parameters
        ----------
        qd : array_like, shape (..., n)
            Joint rates [rad/s].
        """
        qd = _angles(qd, self.n, "qd")
        fv, fc = self._friction
        return fv * qd + fc * np.tanh(qd / self.coulomb_velocity)

    def bias_torque(self, q, qd):
        """C(q, q') q' + N(q) [N m], shape (..., n) (friction apart, as :meth:`rrarm.RRArm.bias_torque`).

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Joint angles [rad] and rates [rad/s].
        """
        # C q' = D C_theta theta': row a of C_theta theta' is sum_b K_ab sin(theta_a - theta_b) theta_b'^2.
        _, sin_gap = self._differences(q)
        rate = np.cumsum(_angles(qd, self.n, "qd"), axis=-1)
        absolute = np.einsum("ab,...ab,...b->...a", self._absolute_form[1], sin_gap, rate * rate)
        return np.flip(np.cumsum(np.flip(absolute, -1), axis=-1), -1) + self.gravity_torque(q)

    def _passive(self, q, qd):
        """C q' + N + F(q'): what the torque works against."""
        passive = self.bias_torque(q, qd)
        return passive + self.friction_torque(qd) if self.has_friction else passive

    def inverse_dynamics(self, q, qd, qdd):
        """tau = B q'' + C q' + F(q') + N [N m], shape (..., n).

        Parameters
        ----------
        q, qd, qdd : array_like, shape (..., n)
            Joint angles [rad], rates [rad/s], accelerations [rad/s^2].
        """
        qdd = _angles(qdd, self.n, "qdd")
        return np.einsum("...ij,...j->...i", self.mass_matrix(q), qdd) + self._passive(q, qd)

    def forward_dynamics(self, q, qd, tau):
        """q'' = B^-1 (tau - C q' - F(q') - N) [rad/s^2], shape (..., n).

        Parameters
        ----------
        q, qd, tau : array_like, shape (..., n)
            Joint angles [rad], rates [rad/s], torques [N m].
        """
        rhs = _angles(tau, self.n, "tau") - self._passive(q, qd)
        return np.linalg.solve(self.mass_matrix(q), rhs[..., None])[..., 0]

    def kinetic_energy(self, q, qd):
        """T = 1/2 q'^T B q' [J], shape (...).

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Joint angles [rad] and rates [rad/s].
        """
        qd = _angles(qd, self.n, "qd")
        return 0.5 * np.einsum("...i,...ij,...j->...", qd, self.mass_matrix(q), qd)

    def potential_energy(self, q):
        """U = g sum_i m_i (c_i)_y [J], zero at y = 0, shape (...).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint angles [rad].
        """
        return np.sin(self._theta(q)) @ self._gravity_sums

    # ------------------------------------------------------------------ the two-link arm and export
    def two_link(self) -> RRArm:
        """The same arm as :class:`rrarm.RRArm`, for two links (its closed forms and the whole toolkit).

        Returns
        -------
        RRArm

        Raises
        ------
        ValueError
            With another number of links.
        """
        if self.n != 2:
            raise ValueError(f"an arm of {self.n} links is not a two-link RRArm")
        a, b = self.links
        return RRArm(
            l1=a.length,
            l2=b.length,
            r1=a.com,
            r2=b.com,
            m1=a.mass,
            m2=b.mass,
            iz1=a.inertia,
            iz2=b.inertia,
            g=self.g,
            fv1=a.fv,
            fv2=b.fv,
            fc1=a.fc,
            fc2=b.fc,
            coulomb_velocity=self.coulomb_velocity,
        )

    @classmethod
    def from_two_link(cls, arm: RRArm) -> "PlanarArm":
        """A two-link :class:`rrarm.RRArm` in this formulation.

        Parameters
        ----------
        arm : RRArm

        Returns
        -------
        PlanarArm
        """
        links = (
            Link(arm.l1, arm.r1, arm.m1, arm.iz1, arm.fv1, arm.fc1),
            Link(arm.l2, arm.r2, arm.m2, arm.iz2, arm.fv2, arm.fc2),
        )
        return cls(links, g=arm.g, coulomb_velocity=arm.coulomb_velocity)

    def to_mjcf(self, *, name: str = "rrarm", timestep: float = 1e-3) -> str:
        """This arm as a MuJoCo MJCF document (:func:`rrarm.model.export.planar_to_mjcf`).

        Parameters
        ----------
        name : str
        timestep : float
            [s].

        Returns
        -------
        str
        """
        from .export import planar_to_mjcf

        return planar_to_mjcf(self, name=name, timestep=timestep)

    def to_urdf(self, *, name: str = "rrarm") -> str:
        """This arm as a URDF document (:func:`rrarm.model.export.planar_to_urdf`).

        Parameters
        ----------
        name : str

        Returns
        -------
        str
        """
        from .export import planar_to_urdf

        return planar_to_urdf(self, name=name)


def _joint_sums(absolute):
    """D X D^T of a matrix X over the links' absolute angles, shape (..., n, n): entry (j, k) the sum of X[a, b]
    over a >= j and b >= k (joint j turns every link from j on)."""
    rows = np.flip(np.cumsum(np.flip(absolute, -2), axis=-2), -2)
    return np.flip(np.cumsum(np.flip(rows, -1), axis=-1), -1)


def as_planar_arm(arm, name: str = "arm") -> PlanarArm:
    """``arm`` as a :class:`PlanarArm`: itself, or an :class:`rrarm.RRArm` as the same two links.

    Parameters
    ----------
    arm : PlanarArm or RRArm
    name : str
        What to call it in the error.

    Raises
    ------
    TypeError
        Anything else.
    """
    if isinstance(arm, PlanarArm):
        return arm
    if isinstance(arm, RRArm):
        return PlanarArm.from_two_link(arm)
    raise TypeError(f"{name} must be an rrarm.PlanarArm (or an RRArm, its two links), got {type(arm).__name__}")


def _homogeneous_links(n: int, length: float, mass: float) -> tuple:
    """n uniform rods of ``length`` and ``mass``: the centre of mass halfway, Iz = m l^2 / 12."""
    return tuple(Link(length, length / 2.0, mass, mass * length * length / 12.0) for _ in range(n))


#: The shipped arms, by name: what ``[arm] preset`` names (the plane sets g).
PRESETS = {
    "exercise": lambda: PlanarArm.from_two_link(RRArm()),
    "siciliano_3r": lambda: PlanarArm(_homogeneous_links(3, 0.5, 1.0)),
}


def preset(name: str, *, g: float = 0.0) -> PlanarArm:
    """A shipped arm: "exercise" (the exercise's two links) or "siciliano_3r" (three links of 0.5 m, the planar
    3R arm of Siciliano et al., sec. 3.7.5; uniform rods of 1 kg).

    Parameters
    ----------
    name : str
        A key of :data:`PRESETS`.
    g : float
        Gravity along -y [m/s^2].

    Returns
    -------
    PlanarArm

    Raises
    ------
    ValueError
        An unknown name.
    """
    if name not in PRESETS:
        raise ValueError(f"preset must be one of {', '.join(PRESETS)}, got {name!r}")
    arm = PRESETS[name]()
    return PlanarArm(arm.links, g=g, coulomb_velocity=arm.coulomb_velocity)
