"""The regressor tau = Y(q, q', q'') pi against the model, its own derivation and Pinocchio.

Y is derived in rrarm.model.symbolic (Euler-Lagrange rewritten in the base
parameters) and written out in rrarm.model.regressor; here the two agree,
Y pi equals RRArm.inverse_dynamics with friction, the Slotine-Li form equals
B q_r'' + C(q, q') q_r' + F(q_r') + N, and Pinocchio's joint torque regressor
(10 inertial parameters per link, about the joint frames) maps onto ours by
the change of parameters written out below.
"""

import dataclasses

import numpy as np
import pytest
import sympy as sp
from helpers import random_arm

from rrarm.model.regressor import (BASE_PARAMETERS, base_parameters, mass_matrix_margin, regressor,
                                   slotine_li_regressor)  # fmt: skip
from rrarm.model.symbolic import BASE_SYMBOLS, derive


def with_random_friction(arm, rng):
    return dataclasses.replace(arm, fv1=rng.uniform(0, 2), fv2=rng.uniform(0, 2), fc1=rng.uniform(0, 3),
                               fc2=rng.uniform(0, 3), coulomb_velocity=rng.uniform(0.005, 0.5))  # fmt: skip


def random_states(rng, n):
    return rng.uniform(-np.pi, np.pi, (n, 2)), rng.uniform(-4, 4, (n, 2)), rng.uniform(-20, 20, (n, 2))


def test_y_pi_is_the_inverse_dynamics_with_friction():
    rng = np.random.default_rng(5)
    for _ in range(10):
        arm = with_random_friction(random_arm(rng), rng)
        q, qd, qdd = random_states(rng, 500)
        y = regressor(q, qd, qdd, coulomb_velocity=arm.coulomb_velocity)
        assert y.shape == (500, 2, 9)
        np.testing.assert_allclose(y @ base_parameters(arm), arm.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-11)


@pytest.mark.slow  # SymPy's derivation, 5 s: a cross-check; the fast tier holds Y times the base parameters to
# the inverse dynamics above
def test_written_out_regressor_equals_the_derived_one():
    model = derive()
    assert model.base_symbols[5:] == tuple(model.params[k] for k in BASE_SYMBOLS[5:])
    assert BASE_SYMBOLS == BASE_PARAMETERS
    y_derived = model.lambdify("Y")
    rng = np.random.default_rng(6)
    arm = with_random_friction(random_arm(rng), rng)
    for q, qd, qdd in zip(*random_states(rng, 200)):
        ours = regressor(q, qd, qdd, coulomb_velocity=arm.coulomb_velocity)
        np.testing.assert_allclose(ours, np.asarray(y_derived(*model.arguments(arm, q, qd, qdd)), dtype=float),
                                   rtol=0, atol=1e-12)  # fmt: skip
    # pi as the derivation defines it, at this arm, equals base_parameters
    values = {model.params[k]: getattr(arm, k) for k in model.params}
    derived_pi = [float(model.base[name].subs(values)) for name in BASE_SYMBOLS]
    np.testing.assert_allclose(derived_pi, base_parameters(arm), rtol=1e-14)


def test_the_derived_regressor_holds_only_motion_and_v_c():
    model = derive()
    allowed = {*model.q, *model.qd, *model.qdd, model.params["coulomb_velocity"]}
    assert model.Y.free_symbols <= allowed
    tau = model.B * sp.Matrix(model.qdd) + model.C * sp.Matrix(model.qd) + model.F + model.N
    pi = sp.Matrix([model.base[name] for name in BASE_SYMBOLS])
    assert sp.simplify(model.Y * pi - tau) == sp.zeros(2, 1)


def test_slotine_li_form_uses_the_reference_velocity_where_the_proof_needs_it():
    rng = np.random.default_rng(8)
    arm = with_random_friction(random_arm(rng, g=9.81), rng)
    q, qd, qrdd = random_states(rng, 300)
    qrd = rng.uniform(-4, 4, (300, 2))
    y = slotine_li_regressor(q, qd, qrd, qrdd, coulomb_velocity=arm.coulomb_velocity)
    b, c = arm.mass_matrix(q), arm.coriolis_matrix(q, qd)
    expected = (np.einsum("nij,nj->ni", b, qrdd) + np.einsum("nij,nj->ni", c, qrd) + arm.friction_torque(qrd)
                + arm.gravity_torque(q))  # fmt: skip
    np.testing.assert_allclose(y @ base_parameters(arm), expected, rtol=0, atol=1e-11)
    np.testing.assert_array_equal(slotine_li_regressor(q, qd, qd, qrdd), regressor(q, qd, qrdd))


def pinocchio_to_base(l1: float, g: float) -> np.ndarray:
    """T, shape (5, 20): rigid-body base parameters = T @ Pinocchio's (m, m c, I at the joint frame) of both links.

    Per link Pinocchio orders (m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz), Izz about the joint axis:
    alpha = Izz1 + Izz2 + m2 l1^2, beta = l1 mc_x2, delta = Izz2, gamma1 = g (mc_x1 + l1 m2), gamma2 = g mc_x2.
    """
    t = np.zeros((5, 20))
    m2, mcx1, mcx2, izz1, izz2 = 10, 1, 11, 9, 19
    t[0, [izz1, izz2, m2]] = 1.0, 1.0, l1**2
    t[1, mcx2] = l1
    t[2, izz2] = 1.0
    t[3, [mcx1, m2]] = g, g * l1
    t[4, mcx2] = g
    return t


@pytest.mark.parametrize("seed", range(4))
def test_pinocchio_joint_torque_regressor_maps_onto_ours(seed):
    import pinocchio as pin

    rng = np.random.default_rng(40 + seed)
    arm = random_arm(rng, g=rng.uniform(0.0, 15.0))
    model = pin.buildModelFromXML(arm.to_urdf())
    model.gravity.linear = np.array([0.0, -arm.g, 0.0])
    data = model.createData()
    pi_pin = np.concatenate([model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)])
    t = pinocchio_to_base(arm.l1, arm.g)
    np.testing.assert_allclose(t @ pi_pin, base_parameters(arm)[:5], rtol=1e-13)
    # Every direction the planar model can express (each link's m, mc_x, Izz): Y_pin E = Y_5 T E column by column.
    expressible = [0, 1, 9, 10, 11, 19]
    for q, qd, qdd in zip(*random_states(rng, 100)):
        qp = np.array([np.cos(q[0]), np.sin(q[0]), np.cos(q[1]), np.sin(q[1])])
        y_pin = pin.computeJointTorqueRegressor(model, data, qp, qd, qdd)
        ours = regressor(q, qd, qdd)[:, :5]
        np.testing.assert_allclose(y_pin[:, expressible], ours @ t[:, expressible], rtol=0, atol=1e-10)
        np.testing.assert_allclose(y_pin @ pi_pin, ours @ base_parameters(arm)[:5], rtol=0, atol=1e-10)


def test_mass_matrix_margin_is_the_least_eigenvalue_over_q():
    rng = np.random.default_rng(9)
    for _ in range(5):
        arm = random_arm(rng)
        q = np.column_stack([np.zeros(721), np.linspace(-np.pi, np.pi, 721)])
        least = np.linalg.eigvalsh(arm.mass_matrix(q))[:, 0].min()
        assert mass_matrix_margin(base_parameters(arm)) == pytest.approx(least, rel=1e-6)
        assert least > 0
    # delta (alpha - delta) < beta^2: B is indefinite at the stretched arm, and the margin says so.
    assert mass_matrix_margin([1.0, 0.9, 0.5]) < 0
    assert mass_matrix_margin([3.5, 0.5, -0.1]) < 0
