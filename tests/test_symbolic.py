"""The SymPy derivation against the numeric model, the spec's closed forms and the passivity property."""

import numpy as np
import pytest
import sympy as sp
from helpers import random_arm

import rrarm
from rrarm.model.symbolic import PARAMETER_SYMBOLS, derive


@pytest.fixture(scope="module")
def model():
    return derive()


def relative_close(actual, expected, rtol=1e-12):
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    scale = max(np.max(np.abs(expected)), 1.0)
    assert np.max(np.abs(actual - expected)) <= rtol * scale, (actual, expected)


def test_symbolic_equals_numeric_at_random_states_for_random_arms(model, rng):
    functions = {name: model.lambdify(name) for name in ("B", "C", "N", "p", "J", "Jd")}
    for _ in range(5):
        arm = random_arm(rng, g=rng.uniform(1.0, 15.0))
        for q, qd in zip(rng.uniform(-np.pi, np.pi, (40, 2)), rng.uniform(-4, 4, (40, 2))):
            args = model.arguments(arm, q, qd)
            relative_close(functions["B"](*args), arm.mass_matrix(q))
            relative_close(functions["C"](*args), arm.coriolis_matrix(q, qd))
            relative_close(np.ravel(functions["N"](*args)), arm.gravity_torque(q))
            relative_close(np.ravel(functions["p"](*args)), arm.tip_position(q))
            relative_close(functions["J"](*args), arm.jacobian(q))
            relative_close(functions["Jd"](*args), arm.jacobian_dot(q, qd))
        for name in ("alpha", "beta", "delta"):
            value = float(model.matrices()[name].subs({model.params[k]: getattr(arm, k) for k in PARAMETER_SYMBOLS}))
            assert value == pytest.approx(getattr(arm, name), rel=1e-12)


def test_b_dot_minus_2c_simplifies_to_skew_symmetric(model):
    q1, q2 = model.q
    qd1, qd2 = model.qd
    b_dot = sum((model.B.diff(q) * qd for q, qd in ((q1, qd1), (q2, qd2))), sp.zeros(2, 2))
    n = sp.simplify(b_dot - 2 * model.C)
    assert sp.simplify(n + n.T) == sp.zeros(2, 2)
    assert n != sp.zeros(2, 2)  # skew, not zero: the check has teeth


def test_derivation_equals_the_spec_closed_forms(model):
    q1, q2 = model.q
    qd1, qd2 = model.qd
    l1, l2, r1, r2, m1, m2, iz1, iz2, g = (model.params[k] for k in PARAMETER_SYMBOLS)
    # Transcribed from docs/exercise.md.
    alpha = iz1 + iz2 + m1 * r1**2 + m2 * (l1**2 + r2**2)
    beta = m2 * l1 * r2
    delta = iz2 + m2 * r2**2
    spec = {
        "alpha": alpha,
        "beta": beta,
        "delta": delta,
        "B": sp.Matrix([[alpha + 2 * beta * sp.cos(q2), delta + beta * sp.cos(q2)], [delta + beta * sp.cos(q2), delta]]),
        "C": sp.Matrix([[-beta * sp.sin(q2) * qd2, -beta * sp.sin(q2) * (qd1 + qd2)], [beta * sp.sin(q2) * qd1, 0]]),
        "N": sp.Matrix([(m1 * r1 + m2 * l1) * g * sp.cos(q1) + m2 * r2 * g * sp.cos(q1 + q2), m2 * r2 * g * sp.cos(q1 + q2)]),
        "p": sp.Matrix([l1 * sp.cos(q1) + l2 * sp.cos(q1 + q2), l1 * sp.sin(q1) + l2 * sp.sin(q1 + q2)]),
        "J": sp.Matrix([[-l1 * sp.sin(q1) - l2 * sp.sin(q1 + q2), -l2 * sp.sin(q1 + q2)],
                        [l1 * sp.cos(q1) + l2 * sp.cos(q1 + q2), l2 * sp.cos(q1 + q2)]]),
        "Jd": sp.Matrix([
            [-l1 * sp.cos(q1) * qd1 - l2 * sp.cos(q1 + q2) * (qd1 + qd2), -l2 * sp.cos(q1 + q2) * (qd1 + qd2)],
            [-l1 * sp.sin(q1) * qd1 - l2 * sp.sin(q1 + q2) * (qd1 + qd2), -l2 * sp.sin(q1 + q2) * (qd1 + qd2)],
        ]),
    }  # fmt: skip
    for name, expected in spec.items():
        difference = sp.simplify(model.matrices()[name] - expected)
        zero = sp.zeros(*difference.shape) if isinstance(difference, sp.MatrixBase) else 0
        assert difference == zero, name
    assert sp.simplify(sp.det(model.J) - l1 * l2 * sp.sin(q2)) == 0


def test_substituting_the_exercise_gives_its_numbers(model):
    exercise = model.substitute(rrarm.RRArm(g=9.81))
    assert (exercise.alpha, exercise.beta, exercise.delta) == (sp.Rational(7, 2), sp.Rational(1, 2), sp.Rational(5, 4))
    q1, q2 = model.q
    assert sp.simplify(exercise.N[1] - sp.Rational(981, 200) * sp.cos(q1 + q2)) == 0


def test_numeric_package_does_not_import_sympy():
    import subprocess
    import sys

    code = "import sys, rrarm; rrarm.simulate; rrarm.RRArm().to_mjcf(); print('sympy' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout.strip() == "False"


def test_the_derivation_runs_once_and_cannot_be_changed_by_a_caller(model):
    assert derive() is model  # cached: the CLI, the docs and the tests share one derivation
    with pytest.raises(TypeError):
        model.B[0, 0] = 0
    with pytest.raises(TypeError):
        model.params["m1"] = sp.Symbol("x")
