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
* p(q) the tip, J = dp/dq, J' = sum_k dJ/dq_k q_k';
* alpha, beta, delta read off B: B22 = delta, B12 = delta + beta cos q2,
  B11 = alpha + 2 beta cos q2.

Nothing here is copied from :mod:`rrarm.model.arm`; the tests compare the two.
The numeric package never imports this module.
"""

from __future__ import annotations

import functools
import types
from dataclasses import dataclass

import sympy as sp

__all__ = ["SymbolicModel", "derive", "render", "PARAMETER_SYMBOLS"]

#: Names of the physical parameters, in RRArm's keyword order.
PARAMETER_SYMBOLS = ("l1", "l2", "r1", "r2", "m1", "m2", "iz1", "iz2", "g")


@dataclass(frozen=True)
class SymbolicModel:
    """Symbolic B, C, N, p, J, J' of the arm and their symbols.

    Attributes
    ----------
    q, qd : tuple of sympy.Symbol
        (q1, q2) and (q1', q2').
    params : mapping of str to sympy.Symbol
        l1 l2 r1 r2 m1 m2 iz1 iz2 g (read-only).
    kinetic_energy, potential_energy : sympy.Expr
    B, C : sympy.ImmutableMatrix, 2 x 2
    N, p : sympy.ImmutableMatrix, 2 x 1
    J, Jd : sympy.ImmutableMatrix, 2 x 2
    alpha, beta, delta : sympy.Expr

    Every field is immutable, so :func:`derive` can hand the same model to every caller.
    """

    q: tuple
    qd: tuple
    params: types.MappingProxyType
    kinetic_energy: sp.Expr
    potential_energy: sp.Expr
    B: sp.Matrix
    C: sp.Matrix
    N: sp.Matrix
    p: sp.Matrix
    J: sp.Matrix
    Jd: sp.Matrix
    alpha: sp.Expr
    beta: sp.Expr
    delta: sp.Expr

    def matrices(self) -> dict:
        """The derived quantities by name, in the spec's order."""
        return {
            "alpha": self.alpha,
            "beta": self.beta,
            "delta": self.delta,
            "B": self.B,
            "C": self.C,
            "N": self.N,
            "p": self.p,
            "J": self.J,
            "Jd": self.Jd,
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
        values = {self.params[k]: sp.nsimplify(getattr(arm, k), rational=True) for k in PARAMETER_SYMBOLS}

        def sub(expr):
            return sp.simplify(expr.subs(values))

        return SymbolicModel(
            q=self.q,
            qd=self.qd,
            params=self.params,
            kinetic_energy=sub(self.kinetic_energy),
            potential_energy=sub(self.potential_energy),
            B=sub(self.B),
            C=sub(self.C),
            N=sub(self.N),
            p=sub(self.p),
            J=sub(self.J),
            Jd=sub(self.Jd),
            alpha=sub(self.alpha),
            beta=sub(self.beta),
            delta=sub(self.delta),
        )

    def lambdify(self, name: str):
        """A NumPy function ``f(q1, q2, qd1, qd2, l1, l2, r1, r2, m1, m2, iz1, iz2, g)`` of one quantity.

        Parameters
        ----------
        name : str
            A key of :meth:`matrices`.

        Returns
        -------
        callable
        """
        args = [*self.q, *self.qd, *(self.params[k] for k in PARAMETER_SYMBOLS)]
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
    # Displayed as the spec writes them (Iz1, not iz1); keyed by RRArm's keywords.
    params = {k: sp.Symbol(k.replace("iz", "Iz"), positive=True) for k in PARAMETER_SYMBOLS}
    l1, l2, r1, r2, m1, m2, iz1, iz2, g = (params[k] for k in PARAMETER_SYMBOLS)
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

    p = sp.Matrix([l1 * sp.cos(q1) + l2 * sp.cos(q1 + q2), l1 * sp.sin(q1) + l2 * sp.sin(q1 + q2)])
    J = p.jacobian(q)
    Jd = sp.simplify(sum((J.diff(q[k]) * qd[k] for k in range(2)), sp.zeros(2, 2)))

    delta = sp.simplify(B[1, 1])
    beta = sp.simplify(sp.expand(B[0, 1] - delta).coeff(sp.cos(q2)))
    alpha = sp.simplify(sp.expand(B[0, 0] - 2 * beta * sp.cos(q2)))
    return SymbolicModel(
        q=(q1, q2),
        qd=(qd1, qd2),
        params=types.MappingProxyType(params),
        kinetic_energy=sp.simplify(kinetic),
        potential_energy=sp.simplify(potential),
        B=sp.ImmutableMatrix(B),
        C=sp.ImmutableMatrix(C),
        N=sp.ImmutableMatrix(N),
        p=sp.ImmutableMatrix(p),
        J=sp.ImmutableMatrix(J),
        Jd=sp.ImmutableMatrix(Jd),
        alpha=alpha,
        beta=beta,
        delta=delta,
    )


_TITLES = {
    "alpha": "alpha",
    "beta": "beta",
    "delta": "delta",
    "B": "B(q), inertia matrix",
    "C": "C(q, q'), Coriolis and centrifugal matrix (Christoffel symbols)",
    "N": "N(q), gravity torque",
    "p": "p(q), tip position",
    "J": "J(q) = dp/dq",
    "Jd": "J'(q, q') = dJ/dt",
}

_LATEX_NAMES = {"alpha": r"\alpha", "beta": r"\beta", "delta": r"\delta", "B": "B(q)", "C": r"C(q, \dot q)",
                "N": "N(q)", "p": "p(q)", "J": "J(q)", "Jd": r"\dot J(q, \dot q)"}  # fmt: skip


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
                    entries = [f"  [{i + 1},{j + 1}] = {expr[i, j]}" for i in range(expr.rows) for j in range(expr.cols)]
                lines.append(f"{_TITLES[key]}:\n" + "\n".join(entries))
            else:
                lines.append(f"{_TITLES[key]} = {expr}")
    return "\n\n".join(lines) + "\n"
