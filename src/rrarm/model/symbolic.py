"""The arm's model derived from first principles with SymPy (optional extra ``rrarm[symbolic]``).

Euler-Lagrange on two homogeneous links (Siciliano et al., sec. 7.2-7.3):

* centres of mass  c1 = r1 (cos q1, sin q1),
  c2 = l1 (cos q1, sin q1) + r2 (cos(q1 + q2), sin(q1 + q2));
* kinetic energy   T = 1/2 sum_i (m_i |c_i'|^2 + Iz_i w_i^2), w1 = q1', w2 = q1' + q2';
* potential energy U = g (m1 c1_y + m2 c2_y), gravity along -y;
* B(q) = d^2 T / dq'^2 (T is quadratic in q'),
  C_ij = sum_k c_ijk q_k' with the Christoffel symbols
  c_ijk = 1/2 (dB_ij/dq_k + dB_ik/dq_j - dB_jk/dq_i),
  N(q) = dU/dq;
* joint friction F(q') = dD/dq' from the dissipation function
  D = sum_i (1/2 fv_i q_i'^2 + fc_i v_c ln cosh(q_i'/v_c)), so F_i = fv_i q_i' + fc_i tanh(q_i'/v_c);
* p(q) the tip, J = dp/dq, J' = sum_k dJ/dq_k q_k';
* alpha, beta, delta read off B: B22 = delta, B12 = delta + beta cos q2,
  B11 = alpha + 2 beta cos q2.
* the regressor: tau = B q'' + C q' + F + N is linear in the base parameters
  pi = (alpha, beta, delta, gamma1, gamma2, fv1, fv2, fc1, fc2), with
  gamma1 = (m1 r1 + m2 l1) g and gamma2 = m2 r2 g; tau is rewritten in pi (the
  inertias, then r2 and m1 eliminated) and Y = d tau / d pi, so tau = Y(q, q', q'') pi.

Nothing here is copied from :mod:`rrarm.model.arm`; the tests compare the two.
The numeric package never imports this module.
"""

from __future__ import annotations

import functools
import types
from dataclasses import dataclass

import sympy as sp

__all__ = ["SymbolicModel", "derive", "render", "PARAMETER_SYMBOLS", "FRICTION_SYMBOLS", "BASE_SYMBOLS"]

#: Names of the rigid-body parameters, in RRArm's keyword order.
PARAMETER_SYMBOLS = ("l1", "l2", "r1", "r2", "m1", "m2", "iz1", "iz2", "g")
#: Names of the friction parameters, in RRArm's keyword order.
FRICTION_SYMBOLS = ("fv1", "fv2", "fc1", "fc2", "coulomb_velocity")
#: Names of the base parameters pi of the regressor, in its column order.
BASE_SYMBOLS = ("alpha", "beta", "delta", "gamma1", "gamma2", "fv1", "fv2", "fc1", "fc2")


@dataclass(frozen=True)
class SymbolicModel:
    """Symbolic B, C, N, p, J, J' of the arm and their symbols.

    Attributes
    ----------
    q, qd, qdd : tuple of sympy.Symbol
        (q1, q2), (q1', q2') and (q1'', q2'').
    params : mapping of str to sympy.Symbol
        l1 l2 r1 r2 m1 m2 iz1 iz2 g fv1 fv2 fc1 fc2 coulomb_velocity (read-only).
    kinetic_energy, potential_energy : sympy.Expr
    B, C : sympy.ImmutableMatrix, 2 x 2
    N, F, p : sympy.ImmutableMatrix, 2 x 1
        F is the joint friction torque.
    J, Jd : sympy.ImmutableMatrix, 2 x 2
    alpha, beta, delta : sympy.Expr
    Y : sympy.ImmutableMatrix, 2 x 9
        The regressor in q, q', q'' and coulomb_velocity: tau = Y pi.
    base : mapping of str to sympy.Expr
        The base parameters pi (:data:`BASE_SYMBOLS`) as functions of the physical ones (read-only).
    base_symbols : tuple of sympy.Symbol
        pi's symbols, in Y's column order.

    Every field is immutable, so :func:`derive` can hand the same model to every caller.
    """

    q: tuple
    qd: tuple
    qdd: tuple
    params: types.MappingProxyType
    kinetic_energy: sp.Expr
    potential_energy: sp.Expr
    B: sp.Matrix
    C: sp.Matrix
    N: sp.Matrix
    F: sp.Matrix
    p: sp.Matrix
    J: sp.Matrix
    Jd: sp.Matrix
    alpha: sp.Expr
    beta: sp.Expr
    delta: sp.Expr
    Y: sp.Matrix
    base: types.MappingProxyType
    base_symbols: tuple

    def matrices(self) -> dict:
        """The derived quantities by name, in the spec's order."""
        return {
            "alpha": self.alpha,
            "beta": self.beta,
            "delta": self.delta,
            "B": self.B,
            "C": self.C,
            "N": self.N,
            "F": self.F,
            "p": self.p,
            "J": self.J,
            "Jd": self.Jd,
            "Y": self.Y,
        }

    def substitute(self, arm) -> "SymbolicModel":
        """The same model with an arm's numbers in place of the parameter symbols.

        Parameters
        ----------
        arm : RRArm

        Returns
        -------
        SymbolicModel
            Expressions in q and q' only; decimals become exact rationals
            (9.81 -> 981/100), so nothing is rounded.
        """
        values = {
            self.params[k]: sp.nsimplify(getattr(arm, k), rational=True) for k in PARAMETER_SYMBOLS + FRICTION_SYMBOLS
        }

        def sub(expr):
            return sp.simplify(expr.subs(values))

        return SymbolicModel(
            q=self.q,
            qd=self.qd,
            qdd=self.qdd,
            params=self.params,
            kinetic_energy=sub(self.kinetic_energy),
            potential_energy=sub(self.potential_energy),
            B=sub(self.B),
            C=sub(self.C),
            N=sub(self.N),
            F=sub(self.F),
            p=sub(self.p),
            J=sub(self.J),
            Jd=sub(self.Jd),
            alpha=sub(self.alpha),
            beta=sub(self.beta),
            delta=sub(self.delta),
            Y=sub(self.Y),
            base=types.MappingProxyType({k: sub(v) for k, v in self.base.items()}),
            base_symbols=self.base_symbols,
        )

    def arguments(self, arm, q, qd, qdd=(0.0, 0.0)) -> tuple:
        """The arguments of a :meth:`lambdify` function for one arm and state.

        Parameters
        ----------
        arm : RRArm
        q, qd, qdd : array_like, shape (2,)
            Joint angles [rad], rates [rad/s], accelerations [rad/s^2].

        Returns
        -------
        tuple of float
        """
        return (*q, *qd, *qdd, *(getattr(arm, k) for k in PARAMETER_SYMBOLS + FRICTION_SYMBOLS))

    def lambdify(self, name: str):
        """A NumPy function ``f(q1, q2, qd1, qd2, qdd1, qdd2, l1, ..., g, fv1, ..., coulomb_velocity)`` of one quantity.

        The arguments are the joint state, then :data:`PARAMETER_SYMBOLS` and
        :data:`FRICTION_SYMBOLS` (:meth:`arguments` makes them from an arm);
        a quantity ignores those it does not contain.

        Parameters
        ----------
        name : str
            A key of :meth:`matrices`.

        Returns
        -------
        callable
        """
        args = [*self.q, *self.qd, *self.qdd, *(self.params[k] for k in PARAMETER_SYMBOLS + FRICTION_SYMBOLS)]
        return sp.lambdify(args, self.matrices()[name], modules="numpy")


@functools.cache
def derive() -> SymbolicModel:
    """Derive the arm's model by Euler-Lagrange; see the module docstring.

    The derivation (about 2 s of simplification) runs once per process; later
    calls return the same immutable model.

    Returns
    -------
    SymbolicModel

    Examples
    --------
    >>> model = derive()
    >>> model.B[1, 1]
    Iz2 + m2*r2**2
    >>> model.beta
    l1*m2*r2
    """
    q1, q2 = sp.symbols("q1 q2", real=True)
    qd1, qd2 = sp.symbols("qd1 qd2", real=True)
    qdd1, qdd2 = sp.symbols("qdd1 qdd2", real=True)
    # Displayed as the spec writes them (Iz1, not iz1); keyed by RRArm's keywords.
    params = {k: sp.Symbol(k.replace("iz", "Iz"), positive=True) for k in PARAMETER_SYMBOLS}
    params |= {k: sp.Symbol("v_c" if k == "coulomb_velocity" else k, positive=True) for k in FRICTION_SYMBOLS}
    l1, l2, r1, r2, m1, m2, iz1, iz2, g = (params[k] for k in PARAMETER_SYMBOLS)
    fv1, fv2, fc1, fc2, vc = (params[k] for k in FRICTION_SYMBOLS)
    q = sp.Matrix([q1, q2])
    qd = sp.Matrix([qd1, qd2])

    c1 = sp.Matrix([r1 * sp.cos(q1), r1 * sp.sin(q1)])
    c2 = sp.Matrix([l1 * sp.cos(q1) + r2 * sp.cos(q1 + q2), l1 * sp.sin(q1) + r2 * sp.sin(q1 + q2)])
    v1 = c1.jacobian(q) * qd
    v2 = c2.jacobian(q) * qd
    w1, w2 = qd1, qd1 + qd2
    kinetic = sp.Rational(1, 2) * (m1 * v1.dot(v1) + m2 * v2.dot(v2) + iz1 * w1**2 + iz2 * w2**2)
    potential = g * (m1 * c1[1] + m2 * c2[1])

    B = sp.simplify(sp.hessian(kinetic, qd))
    C = sp.zeros(2, 2)
    for i in range(2):
        for j in range(2):
            C[i, j] = sum(
                sp.Rational(1, 2) * (B[i, j].diff(q[k]) + B[i, k].diff(q[j]) - B[j, k].diff(q[i])) * qd[k]
                for k in range(2)
            )
    C = sp.simplify(C)
    N = sp.simplify(sp.Matrix([potential]).jacobian(q).T)
    dissipation = sum(f / 2 * w**2 + c * vc * sp.log(sp.cosh(w / vc)) for f, c, w in ((fv1, fc1, qd1), (fv2, fc2, qd2)))
    # d/dw of v_c ln cosh(w / v_c) comes out as sinh/cosh; written as the tanh it is (simplify would take seconds).
    as_tanh = {sp.sinh(w / vc): sp.tanh(w / vc) * sp.cosh(w / vc) for w in (qd1, qd2)}
    F = sp.Matrix([dissipation]).jacobian(qd).T.subs(as_tanh)

    p = sp.Matrix([l1 * sp.cos(q1) + l2 * sp.cos(q1 + q2), l1 * sp.sin(q1) + l2 * sp.sin(q1 + q2)])
    J = p.jacobian(q)
    Jd = sp.simplify(sum((J.diff(q[k]) * qd[k] for k in range(2)), sp.zeros(2, 2)))

    delta = sp.simplify(B[1, 1])
    beta = sp.simplify(sp.expand(B[0, 1] - delta).coeff(sp.cos(q2)))
    alpha = sp.simplify(sp.expand(B[0, 0] - 2 * beta * sp.cos(q2)))
    Y, base, base_symbols = _regressor(B, C, N, F, q, qd, sp.Matrix([qdd1, qdd2]), params, alpha, beta, delta)
    return SymbolicModel(
        q=(q1, q2),
        qd=(qd1, qd2),
        qdd=(qdd1, qdd2),
        params=types.MappingProxyType(params),
        kinetic_energy=sp.simplify(kinetic),
        potential_energy=sp.simplify(potential),
        B=sp.ImmutableMatrix(B),
        C=sp.ImmutableMatrix(C),
        N=sp.ImmutableMatrix(N),
        F=sp.ImmutableMatrix(F),
        p=sp.ImmutableMatrix(p),
        J=sp.ImmutableMatrix(J),
        Jd=sp.ImmutableMatrix(Jd),
        alpha=alpha,
        beta=beta,
        delta=delta,
        Y=sp.ImmutableMatrix(Y),
        base=types.MappingProxyType(base),
        base_symbols=base_symbols,
    )


def _regressor(B, C, N, F, q, qd, qdd, params, alpha, beta, delta):
    """Y, pi(physical) and pi's symbols: tau = B q'' + C q' + F + N rewritten in the base parameters.

    The inertial part B q'' + C q' (free of g) is rewritten in alpha, beta, delta by eliminating
    Iz1, Iz2 and r2; the gravity part N in gamma1, gamma2 by eliminating m1 and r2; friction is
    already linear in fv_i, fc_i. Y is the Jacobian of the rewritten tau with respect to pi.
    """
    l1, r1, r2, m1, m2, iz1, iz2, g = (params[k] for k in ("l1", "r1", "r2", "m1", "m2", "iz1", "iz2", "g"))
    base = {
        "alpha": alpha,
        "beta": beta,
        "delta": delta,
        "gamma1": (m1 * r1 + m2 * l1) * g,
        "gamma2": m2 * r2 * g,
        **{k: params[k] for k in ("fv1", "fv2", "fc1", "fc2")},
    }
    a, b, d, g1, g2 = sp.symbols("alpha beta delta gamma1 gamma2", real=True)
    symbols = (a, b, d, g1, g2, *(params[k] for k in ("fv1", "fv2", "fc1", "fc2")))
    iz1_of_pi = sp.solve(sp.Eq(alpha, a), iz1)[0]
    iz2_of_pi = sp.solve(sp.Eq(delta, d), iz2)[0]
    inertial = (B * qdd + C * qd).subs(iz1, iz1_of_pi).subs(iz2, iz2_of_pi).subs(r2, b / (m2 * l1))
    gravity = N.subs(m1, sp.solve(sp.Eq(base["gamma1"], g1), m1)[0]).subs(r2, g2 / (m2 * g))
    tau = sp.expand(inertial + gravity + F)
    # tau is expanded, so each entry of Y is a sum of its terms in that symbol: no simplification needed.
    Y = tau.jacobian(sp.Matrix(symbols)).applyfunc(lambda e: sp.collect(sp.expand(e), [qdd[0], qdd[1]]))
    leftover = Y.free_symbols - {*q, *qd, *qdd, params["coulomb_velocity"]}
    if leftover or sp.expand(tau - Y * sp.Matrix(symbols)) != sp.zeros(2, 1):
        raise AssertionError(f"tau is not linear in the base parameters alone (left: {leftover})")
    return Y, base, symbols


_TITLES = {
    "alpha": "alpha",
    "beta": "beta",
    "delta": "delta",
    "B": "B(q), inertia matrix",
    "C": "C(q, q'), Coriolis and centrifugal matrix (Christoffel symbols)",
    "N": "N(q), gravity torque",
    "F": "F(q'), joint friction torque (viscous and smooth Coulomb)",
    "p": "p(q), tip position",
    "J": "J(q) = dp/dq",
    "Jd": "J'(q, q') = dJ/dt",
    "Y": "Y(q, q', q''), regressor: tau = Y pi, pi = (alpha, beta, delta, gamma1, gamma2, fv1, fv2, fc1, fc2)",
}

_LATEX_NAMES = {
    "alpha": r"\alpha",
    "beta": r"\beta",
    "delta": r"\delta",
    "B": "B(q)",
    "C": r"C(q, \dot q)",
    "N": "N(q)",
    "F": r"F(\dot q)",
    "Y": r"Y(q, \dot q, \ddot q)",
    "p": "p(q)",
    "J": "J(q)",
    "Jd": r"\dot J(q, \dot q)",
}


def render(model: SymbolicModel, *, latex: bool = False) -> str:
    """The derived quantities as text, one block each, in plain text or LaTeX.

    Parameters
    ----------
    model : SymbolicModel
    latex : bool
        LaTeX display equations (``\\begin{bmatrix}``) instead of plain text.

    Returns
    -------
    str
    """
    q1, q2 = model.q
    qd1, qd2 = model.qd
    lines = []
    if latex:
        names = {qd1: r"\dot{q}_1", qd2: r"\dot{q}_2", q1: "q_1", q2: "q_2"}
        for key, expr in model.matrices().items():
            body = sp.latex(expr, symbol_names=names, mat_delim="[", mat_str="bmatrix")
            lines.append(f"% {_TITLES[key]}\n\\[ {_LATEX_NAMES[key]} = {body} \\]")
    else:
        for key, expr in model.matrices().items():
            if isinstance(expr, sp.MatrixBase):
                if expr.cols == 1:
                    entries = [f"  [{i + 1}] = {expr[i, 0]}" for i in range(expr.rows)]
                else:
                    entries = [
                        f"  [{i + 1},{j + 1}] = {expr[i, j]}" for i in range(expr.rows) for j in range(expr.cols)
                    ]
                lines.append(f"{_TITLES[key]}:\n" + "\n".join(entries))
            else:
                lines.append(f"{_TITLES[key]} = {expr}")
    return "\n\n".join(lines) + "\n"
