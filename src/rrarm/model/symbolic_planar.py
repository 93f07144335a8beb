"""A planar arm of n links derived from first principles with SymPy (optional extra ``rrarm[symbolic]``).

Euler-Lagrange on n links turning about z (Siciliano et al., sec. 7.2), from the centres of mass alone:

* link a points along theta_a = q_1 + ... + q_a; its centre of mass
  c_i = sum_{a < i} l_a (cos theta_a, sin theta_a) + r_i (cos theta_i, sin theta_i);
* T = 1/2 sum_i (m_i |c_i'|^2 + Iz_i theta_i'^2), U = g sum_i m_i (c_i)_y, gravity along -y;
* B = d^2 T / dq'^2, C_ij = sum_k c_ijk q_k' with c_ijk = 1/2 (dB_ij/dq_k + dB_ik/dq_j - dB_jk/dq_i),
  N = dU/dq; the tip p, J = dp/dq, J' = sum_k dJ/dq_k q_k'.

Nothing here is taken from :mod:`rrarm.model.planar`'s sums; the tests compare the two (three links), and
``rrarm derive --links N`` prints it. The numeric package never imports this module.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = ["PlanarSymbolicModel", "derive_planar", "render_planar"]


@dataclass(frozen=True)
class PlanarSymbolicModel:
    """Symbolic B, C, N, p, J, J' of a planar arm of n links.

    Attributes
    ----------
    n : int
    q, qd : tuple of sympy.Symbol
        (q1 .. qn), (q1' .. qn').
    lengths, coms, masses, inertias : tuple of sympy.Symbol
        l_i, r_i, m_i, Iz_i.
    g : sympy.Symbol
    B, C : sympy.ImmutableMatrix, n x n
    N, p : sympy.ImmutableMatrix, n x 1 and 2 x 1
    J, Jd : sympy.ImmutableMatrix, 2 x n
    """

    n: int
    q: tuple
    qd: tuple
    lengths: tuple
    coms: tuple
    masses: tuple
    inertias: tuple
    g: sp.Symbol
    B: sp.Matrix
    C: sp.Matrix
    N: sp.Matrix
    p: sp.Matrix
    J: sp.Matrix
    Jd: sp.Matrix

    def matrices(self) -> dict:
        """The derived quantities by name."""
        return {"B": self.B, "C": self.C, "N": self.N, "p": self.p, "J": self.J, "Jd": self.Jd}

    def lambdify(self, name: str):
        """``f(q, qd, lengths, coms, masses, inertias, g)`` evaluating quantity ``name`` with NumPy."""
        args = (self.q, self.qd, self.lengths, self.coms, self.masses, self.inertias, self.g)
        return sp.lambdify(args, self.matrices()[name], modules="numpy")


def derive_planar(n: int) -> PlanarSymbolicModel:
    """Euler-Lagrange on a planar arm of ``n`` links (a few seconds for three, about a minute for five).

    Parameters
    ----------
    n : int
        2 to 7.

    Returns
    -------
    PlanarSymbolicModel
    """
    if not 2 <= n <= 7:
        raise ValueError(f"n must be 2 to 7 links, got {n!r}")
    index = range(1, n + 1)
    q = sp.symbols(f"q1:{n + 1}", real=True)
    qd = sp.symbols(" ".join(f"qd{i}" for i in index), real=True)
    lengths = sp.symbols(f"l1:{n + 1}", positive=True)
    coms = sp.symbols(f"r1:{n + 1}", nonnegative=True)
    masses = sp.symbols(f"m1:{n + 1}", positive=True)
    inertias = sp.symbols(f"iz1:{n + 1}", nonnegative=True)
    g = sp.Symbol("g", nonnegative=True)
    theta = [sum(q[: a + 1]) for a in range(n)]
    theta_rate = [sum(qd[: a + 1]) for a in range(n)]

    def along(a, lever):
        return sp.Matrix([lever * sp.cos(theta[a]), lever * sp.sin(theta[a])])

    def rate_of(expr):
        return sum(sp.diff(expr, q[k]) * qd[k] for k in range(n))

    kinetic, potential = sp.Integer(0), sp.Integer(0)
    for i in range(n):
        centre = sum((along(a, lengths[a]) for a in range(i)), sp.zeros(2, 1)) + along(i, coms[i])
        velocity = centre.applyfunc(rate_of)
        kinetic += (masses[i] * (velocity.T * velocity)[0, 0] + inertias[i] * theta_rate[i] ** 2) / 2
        potential += masses[i] * g * centre[1]
    B = sp.Matrix(n, n, lambda j, k: sp.trigsimp(sp.expand(sp.diff(kinetic, qd[j], qd[k]))))
    C = sp.Matrix(
        n,
        n,
        lambda i, j: sp.simplify(
            sum(
                (sp.diff(B[i, j], q[k]) + sp.diff(B[i, k], q[j]) - sp.diff(B[j, k], q[i])) / 2 * qd[k] for k in range(n)
            )
        ),
    )
    N = sp.Matrix([sp.simplify(sp.diff(potential, q[j])) for j in range(n)])
    p = sum((along(a, lengths[a]) for a in range(n)), sp.zeros(2, 1))
    J = p.jacobian(q)
    Jd = J.applyfunc(rate_of)
    return PlanarSymbolicModel(
        n=n,
        q=q,
        qd=qd,
        lengths=lengths,
        coms=coms,
        masses=masses,
        inertias=inertias,
        g=g,
        B=sp.ImmutableMatrix(B),
        C=sp.ImmutableMatrix(C),
        N=sp.ImmutableMatrix(N),
        p=sp.ImmutableMatrix(p),
        J=sp.ImmutableMatrix(J),
        Jd=sp.ImmutableMatrix(Jd.applyfunc(sp.simplify)),
    )


_TITLES = {
    "B": "B(q), the inertia matrix",
    "C": "C(q, q'), Coriolis and centrifugal terms from the Christoffel symbols",
    "N": "N(q), the gravity torque",
    "p": "p(q), the tip",
    "J": "J(q), the tip's Jacobian",
    "Jd": "J'(q, q')",
}


def render_planar(model: PlanarSymbolicModel) -> str:
    """The derived quantities as plain text, one block each, an entry per line.

    Parameters
    ----------
    model : PlanarSymbolicModel

    Returns
    -------
    str
    """
    blocks = []
    for key, matrix in model.matrices().items():
        entries = [
            f"  [{i + 1}]" + (f"[{j + 1}]" if matrix.cols > 1 else "") + f" = {matrix[i, j]}"
            for i in range(matrix.rows)
            for j in range(matrix.cols)
        ]
        blocks.append(f"{_TITLES[key]}:\n" + "\n".join(entries))
    return "\n\n".join(blocks) + "\n"
