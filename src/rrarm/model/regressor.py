"""The arm's dynamics as a linear function of its base parameters: tau = Y(q, q', q'') pi.

The columns of Y are derived in :func:`rrarm.model.symbolic.derive` (the
Euler-Lagrange model rewritten in pi) and written out here for speed; the
tests compare the two, and Y pi with :meth:`RRArm.inverse_dynamics`. With
c_2 = cos q2, s_2 = sin q2, c_1 = cos q1, c_12 = cos(q1 + q2) and
t_i = tanh(q_i'/v_c)::

    tau1 = alpha q1'' + beta (c_2 (2 q1'' + q2'') - s_2 (2 q1' q2' + q2'^2)) + delta q2''
           + gamma1 c_1 + gamma2 c_12 + fv1 q1' + fc1 t_1
    tau2 = beta (c_2 q1'' + s_2 q1'^2) + delta (q1'' + q2'') + gamma2 c_12 + fv2 q2' + fc2 t_2

pi = (alpha, beta, delta, gamma1, gamma2, fv1, fv2, fc1, fc2) is a minimal
set: every column of Y is independent of the others (over a trajectory that
excites them), so every entry of pi can be identified from torques and
motions alone. Of the nine physical rigid-body parameters only these five
combinations act on the motion (Siciliano et al., sec. 7.4); gamma2 = g beta / l1
for a real arm, a relation the identification does not impose and checks.

The Slotine-Li form (:func:`slotine_li_regressor`) evaluates
B(q) q_r'' + C(q, q') q_r' + F(q_r') + N(q) with a reference velocity q_r' in
place of q' where it multiplies C and enters friction, as the adaptive
controllers need.
"""

from __future__ import annotations

import numpy as np

from .arm import DEFAULT_COULOMB_VELOCITY, RRArm

__all__ = [
    "BASE_PARAMETERS",
    "BASE_UNITS",
    "base_parameters",
    "regressor",
    "slotine_li_regressor",
    "mass_matrix_margin",
    "arm_from_base_parameters",
    "N_BASE",
]

#: Names of the base parameters, in the column order of Y.
BASE_PARAMETERS = ("alpha", "beta", "delta", "gamma1", "gamma2", "fv1", "fv2", "fc1", "fc2")
#: Their units.
BASE_UNITS = ("kg m^2", "kg m^2", "kg m^2", "N m", "N m", "N m s/rad", "N m s/rad", "N m", "N m")
#: How many there are.
N_BASE = len(BASE_PARAMETERS)


def base_parameters(arm: RRArm) -> np.ndarray:
    """The base parameters pi of an arm.

    Parameters
    ----------
    arm : RRArm

    Returns
    -------
    ndarray, shape (9,)
        alpha, beta, delta [kg m^2]; gamma1 = (m1 r1 + m2 l1) g, gamma2 = m2 r2 g [N m];
        fv1, fv2 [N m s/rad]; fc1, fc2 [N m].
    """
    return np.array(
        [
            arm.alpha,
            arm.beta,
            arm.delta,
            (arm.m1 * arm.r1 + arm.m2 * arm.l1) * arm.g,
            arm.m2 * arm.r2 * arm.g,
            arm.fv1,
            arm.fv2,
            arm.fc1,
            arm.fc2,
        ]
    )


def slotine_li_regressor(q, qd, qrd, qrdd, *, coulomb_velocity: float = DEFAULT_COULOMB_VELOCITY):
    """Y(q, q', q_r', q_r'') with Y pi = B(q) q_r'' + C(q, q') q_r' + F(q_r') + N(q).

    Parameters
    ----------
    q, qd : array_like, shape (..., 2)
        Joint angles [rad] and rates [rad/s].
    qrd, qrdd : array_like, shape (..., 2)
        Reference joint velocity [rad/s] and acceleration [rad/s^2].
    coulomb_velocity : float
        v_c of the Coulomb columns [rad/s].

    Returns
    -------
    ndarray, shape (..., 2, 9)
    """
    q, qd, qrd, qrdd = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (q, qd, qrd, qrdd)))
    c1, c12 = np.cos(q[..., 0]), np.cos(q[..., 0] + q[..., 1])
    c2, s2 = np.cos(q[..., 1]), np.sin(q[..., 1])
    w1, w2 = qd[..., 0], qd[..., 1]
    r1, r2 = qrd[..., 0], qrd[..., 1]
    a1, a2 = qrdd[..., 0], qrdd[..., 1]
    y = np.zeros(q.shape[:-1] + (2, N_BASE))
    # C(q, q') = -beta s2 [[q2', q1' + q2'], [-q1', 0]]: C q_r' written out.
    y[..., 0, 0] = a1
    y[..., 0, 1] = c2 * (2.0 * a1 + a2) - s2 * (w2 * r1 + (w1 + w2) * r2)
    y[..., 0, 2] = a2
    y[..., 0, 3] = c1
    y[..., 0, 4] = c12
    y[..., 0, 5] = r1
    y[..., 0, 7] = np.tanh(r1 / coulomb_velocity)
    y[..., 1, 1] = c2 * a1 + s2 * w1 * r1
    y[..., 1, 2] = a1 + a2
    y[..., 1, 4] = c12
    y[..., 1, 6] = r2
    y[..., 1, 8] = np.tanh(r2 / coulomb_velocity)
    return y


def regressor(q, qd, qdd, *, coulomb_velocity: float = DEFAULT_COULOMB_VELOCITY):
    """Y(q, q', q'') with Y pi = B(q) q'' + C(q, q') q' + F(q') + N(q), the inverse dynamics.

    Parameters
    ----------
    q, qd, qdd : array_like, shape (..., 2)
        Joint angles [rad], rates [rad/s], accelerations [rad/s^2].
    coulomb_velocity : float
        v_c of the Coulomb columns [rad/s].

    Returns
    -------
    ndarray, shape (..., 2, 9)
        Rows: the joints; columns: :data:`BASE_PARAMETERS`.

    Examples
    --------
    >>> arm = RRArm(g=9.81, fv1=0.5)
    >>> q, qd, qdd = np.array([0.3, 1.2]), np.array([0.5, -1.0]), np.array([2.0, 1.0])
    >>> bool(np.allclose(regressor(q, qd, qdd) @ base_parameters(arm), arm.inverse_dynamics(q, qd, qdd)))
    True
    """
    return slotine_li_regressor(q, qd, qd, qdd, coulomb_velocity=coulomb_velocity)


def mass_matrix_margin(pi) -> float:
    """The smallest eigenvalue of B(q) over every q, for base parameters pi [kg m^2].

    B(q) = [[alpha + 2 beta c, delta + beta c], [delta + beta c, delta]], c = cos q2 in [-1, 1].
    Its eigenvalues are continuous in c, and det B = alpha delta - delta^2 - beta^2 c^2 is smallest
    at c = +-1, so B is positive definite for every q exactly when delta > 0 and
    delta (alpha - delta) > beta^2; the margin is the least eigenvalue over a fine grid of c,
    with c = +-1 included.

    Parameters
    ----------
    pi : array_like, shape (>= 3,)
        alpha, beta, delta first.

    Returns
    -------
    float
        > 0 when the model is physically consistent.
    """
    alpha, beta, delta = (float(v) for v in np.asarray(pi, dtype=float)[:3])
    c = np.linspace(-1.0, 1.0, 2001)
    b11, b12 = alpha + 2.0 * beta * c, delta + beta * c
    mean, half_gap = 0.5 * (b11 + delta), np.hypot(0.5 * (b11 - delta), b12)
    return float(np.min(mean - half_gap))


def arm_from_base_parameters(pi, nominal: RRArm, *, beta_weight: float = 0.5) -> RRArm:
    """A physical arm whose base parameters are ``pi``, with the geometry and gravity of ``nominal``.

    Only five rigid-body combinations act on the motion, so many arms share them; this one keeps
    the link lengths, g and v_c of ``nominal`` and its masses where they fit, and sets the rest:
    m2 r2 from beta = m2 l1 r2 and gamma2 = m2 r2 g (weighted ``beta_weight`` : 1 - ``beta_weight``
    when g > 0; they agree for a real arm), m1 r1 = gamma1 / g - m2 l1 (the nominal's in the
    horizontal plane, where gravity does not act), then Iz2 = delta - m2 r2^2 and
    Iz1 = alpha - delta - m1 r1^2 - m2 l1^2. A mass grows above the nominal where a centre of mass
    would leave its link or an inertia would be negative.

    Parameters
    ----------
    pi : array_like, shape (9,)
        :data:`BASE_PARAMETERS`.
    nominal : RRArm
        Known geometry (l1, l2), gravity and v_c, and the masses to start from [kg].
    beta_weight : float
        Weight of beta's estimate of m2 r2 against gamma2's, in [0, 1] (vertical plane only).

    Returns
    -------
    RRArm
        base_parameters(arm) equals pi, but for beta and gamma2, which it reconciles.

    Raises
    ------
    ValueError
        If no physical arm has these parameters (a negative m2 r2, m1 r1, friction or inertia),
        naming the parameter.
    """
    alpha, beta, delta, gamma1, gamma2, fv1, fv2, fc1, fc2 = (float(v) for v in np.asarray(pi, dtype=float))
    l1, l2, g = nominal.l1, nominal.l2, nominal.g
    u = beta / l1 if g == 0.0 else beta_weight * beta / l1 + (1.0 - beta_weight) * gamma2 / g  # m2 r2 [kg m]
    if u <= 0.0:
        raise ValueError(f"m2 r2 = {u:.3g} kg m (from beta and gamma2) must be > 0: no physical arm has it")
    if delta <= 0.0:
        raise ValueError(f"delta = {delta:.3g} kg m^2 must be > 0: no physical arm has it")
    # r2 = u / m2 <= l2 and Iz2 = delta - u^2 / m2 >= 0 both hold once m2 is large enough.
    m2 = max(nominal.m2, u / l2, u * u / delta)
    w = (nominal.m1 * nominal.r1 + nominal.m2 * l1) if g == 0.0 else gamma1 / g  # m1 r1 + m2 l1 [kg m]
    m1r1 = w - m2 * l1
    if m1r1 < 0.0:
        raise ValueError(f"m1 r1 = gamma1 / g - m2 l1 = {m1r1:.3g} kg m must be >= 0: no physical arm has it")
    m1 = max(nominal.m1, m1r1 / l1)
    iz1 = alpha - delta - m1r1 * m1r1 / m1 - m2 * l1 * l1
    if iz1 < 0.0:
        raise ValueError(
            f"Iz1 = alpha - delta - m1 r1^2 - m2 l1^2 = {iz1:.3g} kg m^2 must be >= 0: no physical arm "
            "has these parameters"
        )
    for name, value in (("fv1", fv1), ("fv2", fv2), ("fc1", fc1), ("fc2", fc2)):
        if value < 0.0:
            raise ValueError(f"{name} = {value:.3g} must be >= 0: friction that feeds energy in is not physical")
    return RRArm(
        l1=l1,
        l2=l2,
        r1=m1r1 / m1,
        r2=u / m2,
        m1=m1,
        m2=m2,
        iz1=iz1,
        iz2=delta - u * u / m2,
        g=g,
        fv1=fv1,
        fv2=fv2,
        fc1=fc1,
        fc2=fc2,
        coulomb_velocity=nominal.coulomb_velocity,
    )
