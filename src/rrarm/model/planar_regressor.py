"""A planar n-link arm's dynamics as a linear function of its base parameters: tau = Y(q, q', q_r', q_r'') pi.

With link a pointing along theta_a = q_1 + ... + q_a (:mod:`rrarm.model.planar`), the arm's kinetic and potential
energy depend on each link's mass m_a, centre of mass r_a and inertia I_a only through two sums per link
(Siciliano et al., sec. 7.4; Khalil and Dombre, sec. 12.5, for the planar chain's grouping)::

    J_a = I_a + m_a r_a^2 + l_a^2 M_a     [kg m^2], the link's inertia about its joint with the links beyond
                                          it as a point mass M_a = m_(a+1) + ... + m_n at its end,
    h_a = m_a r_a + l_a M_a               [kg m], the first moment of the same,

so that in the absolute angles theta the mass matrix is B_theta[a, a] = J_a and
B_theta[a, b] = l_min(a, b) h_max(a, b) cos(theta_a - theta_b), and U = g sum_a h_a sin theta_a. With
K_ab = l_min(a, b) h_max(a, b) (0 on the diagonal) the Christoffel symbols of B_theta give
C_theta[a, b] = K_ab sin(theta_a - theta_b) theta_b', so B' - 2C is skew-symmetric; since theta = D^T q with
the constant D of :mod:`rrarm.model.planar`, B = D B_theta D^T and C = D C_theta D^T are the joint-space
matrices the arm's own Christoffel symbols give (:meth:`rrarm.PlanarArm.coriolis_matrix`). The Slotine-Li form
is then, with A = D^T q_r'', V = D^T q_r', W = D^T q' (the links' absolute accelerations and rates)::

    tau = D [J_a A_a + sum_(b != a) K_ab (cos(theta_a - theta_b) A_b + sin(theta_a - theta_b) W_b V_b)
             + g h_a cos theta_a]_a + fv q_r' + fc tanh(q_r' / v_c),

linear in pi = (J_1..J_n, h_1..h_n, fv_1..fv_n, fc_1..fc_n): 4n parameters. They are a minimal set in the
vertical plane (every column is excited by some motion); in the horizontal plane h_1's column is zero (link 1's
first moment acts through gravity only), so there 4n - 1 are identifiable. For two links they are the two-link
arm's base parameters regrouped: alpha = J_1 + J_2, beta = l_1 h_2, delta = J_2, gamma_1 = g h_1,
gamma_2 = g h_2 (:mod:`rrarm.model.regressor`, which keeps beta and gamma_2 apart).
"""

from __future__ import annotations

import numpy as np

from .planar import PlanarArm, as_planar_arm

__all__ = [
    "planar_base_parameter_names",
    "planar_base_parameter_units",
    "planar_base_parameters",
    "planar_slotine_li_regressor",
]

#: The groups of the base parameters, in the column order of Y, and their units.
_GROUPS = (("J", "kg m^2"), ("h", "kg m"), ("fv", "N m s/rad"), ("fc", "N m"))


def planar_base_parameter_names(n: int) -> tuple[str, ...]:
    """The names of an n-link arm's 4n base parameters, in the column order of Y: J1..Jn, h1..hn, fv1.., fc1..

    Parameters
    ----------
    n : int
        The arm's links.
    """
    return tuple(f"{group}{a}" for group, _ in _GROUPS for a in range(1, n + 1))


def planar_base_parameter_units(n: int) -> tuple[str, ...]:
    """Their units, as :func:`planar_base_parameter_names` orders them.

    Parameters
    ----------
    n : int
        The arm's links.
    """
    return tuple(unit for _, unit in _GROUPS for _ in range(n))


def planar_base_parameters(arm) -> np.ndarray:
    """The base parameters pi of a planar arm (see the module docstring).

    Parameters
    ----------
    arm : rrarm.PlanarArm or rrarm.RRArm
        (an :class:`rrarm.RRArm` is taken as its two links).

    Returns
    -------
    ndarray, shape (4n,)
        J_1..J_n [kg m^2], h_1..h_n [kg m], fv_1..fv_n [N m s/rad], fc_1..fc_n [N m].
    """
    arm = as_planar_arm(arm)
    inertia, first_moment = arm.lumped_links
    fv, fc = (np.array([getattr(link, name) for link in arm.links]) for name in ("fv", "fc"))
    return np.concatenate([inertia, first_moment, fv, fc])


def planar_slotine_li_regressor(arm: PlanarArm, q, qd, qrd, qrdd) -> np.ndarray:
    """Y(q, q', q_r', q_r'') with Y pi = B(q) q_r'' + C(q, q') q_r' + N(q) + F(q_r').

    Only the arm's kinematics (lengths), g and v_c enter Y; its masses and inertias are pi
    (:func:`planar_base_parameters`). With q_r' = q' and q_r'' = q'' it is the inverse dynamics' regressor.

    Parameters
    ----------
    arm : rrarm.PlanarArm
        The arm whose lengths, g and Coulomb smoothing v_c the regressor uses.
    q, qd : array_like, shape (..., n)
        Joint angles [rad] and rates [rad/s].
    qrd, qrdd : array_like, shape (..., n)
        Reference joint velocity [rad/s] and acceleration [rad/s^2].

    Returns
    -------
    ndarray, shape (..., n, 4n)
        Rows: the joints [N m per unit of each parameter]; columns: :func:`planar_base_parameter_names`.
    """
    arm = as_planar_arm(arm)
    n = arm.n
    q, qd, qrd, qrdd = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (q, qd, qrd, qrdd)))
    if q.shape[-1:] != (n,):
        raise ValueError(f"q, qd, qrd and qrdd must have {n} joint values in their last axis, got shape {q.shape}")
    theta = np.cumsum(q, axis=-1)
    rate, velocity, acceleration = (np.cumsum(v, axis=-1) for v in (qd, qrd, qrdd))  # W, V, A: D^T times each
    gap = theta[..., :, None] - theta[..., None, :]  # [a, b] = theta_a - theta_b
    cos_gap, sin_gap = np.cos(gap), np.sin(gap)
    # [a, b] = cos(theta_a - theta_b) A_b + sin(theta_a - theta_b) W_b V_b: what K_ab multiplies in row a.
    coupling = cos_gap * acceleration[..., None, :] + sin_gap * (rate * velocity)[..., None, :]
    lengths = np.array([link.length for link in arm.links])
    absolute = np.zeros(q.shape[:-1] + (n, 2 * n))  # rows: the links' absolute equations; columns: J, h
    links = np.arange(n)
    absolute[..., links, links] = acceleration
    absolute[..., links, n + links] = arm.g * np.cos(theta)
    for b in range(1, n):  # h_b's K_ab = l_a for every a < b, in row a and in row b
        absolute[..., :b, n + b] += lengths[:b] * coupling[..., :b, b]
        absolute[..., b, n + b] += coupling[..., b, :b] @ lengths[:b]
    # tau_j = sum_(a >= j) (row a): joint j turns every link beyond it.
    joint_rows = np.flip(np.cumsum(np.flip(absolute, axis=-2), axis=-2), axis=-2)
    friction = np.zeros(q.shape[:-1] + (n, 2 * n))
    friction[..., links, links] = qrd
    friction[..., links, n + links] = np.tanh(qrd / arm.coulomb_velocity)
    return np.concatenate([joint_rows, friction], axis=-1)
