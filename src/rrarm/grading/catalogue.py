"""The grader's answers and the classic wrong ones: what each part should return, and what it returns when...

For every part of the submission (the functions of :data:`PARTS`) the correct value comes
from rrarm's model (:class:`rrarm.RRArm`, :class:`rrarm.OperationalSpaceController`), and
:data:`MISTAKES` lists the wrong answers students hand in, each written out as its own
function of the same inputs. A submission whose output matches a wrong variant at every
state the grader tried (and not the correct answer) is told which mistake it made, in words,
and where it would show in the closed loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import combinations
from typing import Callable

import numpy as np

from ..control.controllers import OperationalSpaceController
from ..model.arm import RRArm

__all__ = [
    "Part",
    "PART_ROWS",
    "PART",
    "PARTS",
    "PARAMETER_KEYS",
    "Mistake",
    "MISTAKES",
    "correct_value",
    "random_arm",
    "params_of",
    "combined_mistakes",
    "LAW_TERMS",
    "law_terms",
    "SYMBOLS",
]

#: The keys of the ``params`` mapping a submission receives (SI units).
PARAMETER_KEYS = ("l1", "l2", "r1", "r2", "m1", "m2", "iz1", "iz2", "g")


def params_of(arm: RRArm) -> dict:
    """The mapping a submission's functions receive."""
    return {k: getattr(arm, k) for k in PARAMETER_KEYS}


def random_arm(rng) -> RRArm:
    """A physical arm the student never saw: lengths 0.4-1.6 m, masses 0.5-4 kg, g 0-15 m/s^2 (l1 != l2)."""
    l1, l2 = rng.uniform(0.4, 1.6, 2)
    return RRArm(
        l1=l1,
        l2=l2,
        r1=rng.uniform(0.2, 0.8) * l1,
        r2=rng.uniform(0.2, 0.8) * l2,
        m1=rng.uniform(0.5, 4.0),
        m2=rng.uniform(0.5, 4.0),
        iz1=rng.uniform(0.05, 1.5),
        iz2=rng.uniform(0.05, 1.5),
        g=rng.uniform(0.0, 15.0),
    )


def _circle_reference(spec: dict):
    from ..control.references import Circle

    return Circle(center=tuple(spec["center"]), radius=spec["radius"], omega=spec["omega"], phase=spec["phase"])


def _control_torque(arm: RRArm, args: tuple) -> np.ndarray:
    t, q, qd, spec, kp, kd = args
    return OperationalSpaceController(arm, _circle_reference(spec), kp=tuple(kp), kd=tuple(kd))(t, q, qd)


@dataclass(frozen=True)
class Part:
    """One graded function of a submission: its name, its symbol, the shape of its answer and rrarm's answer.

    Attributes
    ----------
    name : str
        The function the submission defines, e.g. ``"mass_matrix"``.
    symbol : str
        What the student is told it is, e.g. ``"B(q)"``.
    shape : tuple of int
        The shape of its value (a 2-vector may come as any 2 numbers).
    value : callable
        ``value(arm, args) -> ndarray``: rrarm's answer at the submission's arguments (``params`` excluded).
    """

    name: str
    symbol: str
    shape: tuple
    value: object


#: The graded functions, in grading order, each one row; control_torque's arguments are (t, q, qd, spec, kp, kd).
PART_ROWS = (
    Part("mass_matrix", "B(q)", (2, 2), lambda arm, args: arm.mass_matrix(args[0])),
    Part("coriolis_matrix", "C(q, q')", (2, 2), lambda arm, args: arm.coriolis_matrix(*args)),
    Part("gravity_torque", "N(q)", (2,), lambda arm, args: arm.gravity_torque(args[0])),
    Part("tip_position", "p(q)", (2,), lambda arm, args: arm.tip_position(args[0])),
    Part("jacobian", "J(q)", (2, 2), lambda arm, args: arm.jacobian(args[0])),
    Part("jacobian_dot", "J'(q, q')", (2, 2), lambda arm, args: arm.jacobian_dot(*args)),
    Part("control_torque", "u", (2,), _control_torque),
)
#: The rows by name.
PART = {part.name: part for part in PART_ROWS}
#: The functions a submission defines, in grading order.
PARTS = tuple(PART)
#: Each part's symbol, as the student is told about it.
SYMBOLS = {part.name: part.symbol for part in PART_ROWS}


def correct_value(part: str, arm: RRArm, args: tuple) -> np.ndarray:
    """rrarm's answer for ``part`` at ``args`` (the submission's arguments, without ``params``).

    Parameters
    ----------
    part : str
        A name of :data:`PARTS`.
    arm : RRArm
    args : tuple
        ``control_torque``'s are (t, q, qd, reference_spec, kp, kd).

    Returns
    -------
    ndarray
    """
    if part not in PART:
        raise ValueError(f"unknown part {part!r}")
    return PART[part].value(arm, args)


@dataclass(frozen=True)
class Mistake:
    """One classic wrong answer.

    Attributes
    ----------
    part : str
    name : str
        Short id, e.g. "C transposed".
    found : str
        What the student is told: "your C(q, q') is the transpose of the correct one".
    shows : str
        Where it would show in the closed loop.
    value : callable
        ``value(arm, *args) -> ndarray``: the wrong answer at the same inputs.
    variant : dict
        For a controller mistake, its keywords of the wrong law (``feedforward=False`` ...), so that two or
        three mistakes made together can be written as one law (:func:`combined_mistakes`); else empty.
    """

    part: str
    name: str
    found: str
    shows: str
    value: Callable
    variant: dict = field(default_factory=dict)


def _b(alpha, beta, delta, q, *, b11_factor=2.0, b12_factor=1.0):
    c2 = math.cos(q[1])
    return np.array(
        [[alpha + b11_factor * beta * c2, delta + b12_factor * beta * c2], [delta + b12_factor * beta * c2, delta]]
    )


def _c(beta, q, qd):
    h = -beta * math.sin(q[1])
    return np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])


def _n(arm, q, *, trig=math.cos, second_angle=None, sign=1.0, first_mass=None):
    angle2 = q[0] + q[1] if second_angle is None else second_angle
    n2 = arm.m2 * arm.r2 * arm.g * trig(angle2)
    first = (arm.m1 * arm.r1 + arm.m2 * arm.l1) if first_mass is None else first_mass
    return sign * np.array([first * arm.g * trig(q[0]) + n2, n2])


def _jacobian_swapped(arm, q) -> np.ndarray:
    """J(q) with every cos written as sin and every sin as cos (signs kept)."""
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    s1, s12 = math.sin(q[0]), math.sin(q[0] + q[1])
    return np.array([[-arm.l1 * c1 - arm.l2 * c12, -arm.l2 * c12], [arm.l1 * s1 + arm.l2 * s12, arm.l2 * s12]])


def _deg(q):
    return np.degrees(np.asarray(q, dtype=float))


def _controller_variant(
    arm,
    t,
    q,
    qd,
    spec,
    kp,
    kd,
    *,
    feedforward=True,
    jdot=True,
    transpose=False,
    swap_gains=False,
    error_sign=1.0,
    gravity=True,
    coriolis=True,
):
    reference = _circle_reference(spec)
    p_d, pd_d, pdd_d = reference(t)
    jac = arm.jacobian(q)
    e = error_sign * (p_d - arm.tip_position(q))
    ed = error_sign * (pd_d - jac @ qd)
    kp, kd = np.asarray(kp), np.asarray(kd)
    y = (pdd_d if feedforward else 0.0) + (kp * ed + kd * e if swap_gains else kd * ed + kp * e)
    if jdot:
        y = y - arm.jacobian_dot(q, qd) @ qd
    qdd = jac.T @ y if transpose else np.linalg.solve(jac, y)
    tau = arm.mass_matrix(q) @ qdd
    if coriolis:
        tau = tau + arm.coriolis_matrix(q, qd) @ qd
    if gravity:
        tau = tau + arm.gravity_torque(q)
    return tau


def _law_mistake(name, found, shows, **variant) -> Mistake:
    """A controller mistake: the law of :func:`_controller_variant` with ``variant``'s keywords."""
    return Mistake(
        "control_torque", name, found, shows, lambda arm, *a: _controller_variant(arm, *a, **variant), variant
    )


_SETTLES = "the tip still converges to the circle"
MISTAKES = (
    # B(q)
    Mistake(
        "mass_matrix",
        "B11 without the factor 2",
        "your B11 is alpha + beta cos q2: the correct one has 2 beta cos q2",
        "the controller mis-scales the first joint's acceleration: a steady error wherever q2 changes the inertia",
        lambda arm, q: _b(arm.alpha, arm.beta, arm.delta, q, b11_factor=1.0),
    ),
    Mistake(
        "mass_matrix",
        "B12 doubled",
        "your B12 (and B21) has 2 beta cos q2: the correct one has beta cos q2",
        "the coupling between the joints is overcompensated: a steady error along the circle",
        lambda arm, q: _b(arm.alpha, arm.beta, arm.delta, q, b12_factor=2.0),
    ),
    Mistake(
        "mass_matrix",
        "beta with l2",
        "your beta is m2 l2 r2: it is m2 l1 r2 (link 1's length, to link 2's centre of mass)",
        "a wrong beta is a wrong model: the error no longer vanishes",
        lambda arm, q: _b(arm.alpha, arm.m2 * arm.l2 * arm.r2, arm.delta, q),
    ),
    Mistake(
        "mass_matrix",
        "delta without Iz2",
        "your delta is m2 r2^2: it is Iz2 + m2 r2^2 (link 2's own inertia is missing)",
        "the second joint is driven as if lighter than it is: a steady error",
        lambda arm, q: _b(arm.alpha, arm.beta, arm.m2 * arm.r2**2, q),
    ),
    Mistake(
        "mass_matrix",
        "alpha without m2 l1^2",
        "your alpha misses m2 l1^2 (link 2's mass carried at the end of link 1)",
        "the first joint is driven as if lighter than it is: a steady error",
        lambda arm, q: _b(arm.alpha - arm.m2 * arm.l1**2, arm.beta, arm.delta, q),
    ),
    Mistake(
        "mass_matrix",
        "degrees",
        "your B(q) takes cos of q2 in degrees: the angles arrive in radians",
        "every term with an angle is wrong: the loop does not track",
        lambda arm, q: _b(arm.alpha, arm.beta, arm.delta, _deg(q)),
    ),
    # C(q, q')
    Mistake(
        "coriolis_matrix",
        "C transposed",
        "your C(q, q') is the transpose of the correct one",
        "C q' is wrong though B' - 2C may still look fine entry by entry: a steady error that grows with speed",
        lambda arm, q, qd: _c(arm.beta, q, qd).T,
    ),
    Mistake(
        "coriolis_matrix",
        "C = B'/2",
        "your C(q, q') is B'/2 (only the first Christoffel term): C_ij = sum_k c_ijk q_k' "
        "with c_ijk = 1/2 (dB_ij/dq_k + dB_ik/dq_j - dB_jk/dq_i)",
        "the centrifugal terms are missing: a steady error that grows with speed",
        lambda arm, q, qd: (
            0.5
            * np.array(
                [
                    [-2 * arm.beta * math.sin(q[1]) * qd[1], -arm.beta * math.sin(q[1]) * qd[1]],
                    [-arm.beta * math.sin(q[1]) * qd[1], 0.0],
                ]
            )
        ),
    ),
    Mistake(
        "coriolis_matrix",
        "C sign",
        "your C(q, q') has the wrong sign",
        "the velocity terms are added instead of cancelled: a steady error that grows with speed",
        lambda arm, q, qd: -_c(arm.beta, q, qd),
    ),
    Mistake(
        "coriolis_matrix",
        "C12 without q1'",
        "your C12 is -beta sin q2 q2': it is -beta sin q2 (q1' + q2')",
        "part of the Coriolis torque is missing: a steady error",
        lambda arm, q, qd: _c(arm.beta, q, qd) + np.array([[0.0, arm.beta * math.sin(q[1]) * qd[0]], [0.0, 0.0]]),
    ),
    Mistake(
        "coriolis_matrix",
        "degrees",
        "your C(q, q') takes sin of q2 in degrees: the angles arrive in radians",
        "every term with an angle is wrong",
        lambda arm, q, qd: _c(arm.beta, _deg(q), qd),
    ),
    # N(q)
    Mistake(
        "gravity_torque",
        "N sign",
        "your N(q) has the wrong sign: gravity acts along -y, N = dU/dq",
        "in the vertical plane the controller adds gravity instead of cancelling it: the arm sags, a large error",
        lambda arm, q: _n(arm, q, sign=-1.0),
    ),
    Mistake(
        "gravity_torque",
        "N with sin",
        "your N(q) uses sin where cos belongs (angles from the vertical?): q1 is measured from the x axis",
        "gravity is cancelled at the wrong angle: a large steady error in the vertical plane",
        lambda arm, q: _n(arm, q, trig=math.sin),
    ),
    Mistake(
        "gravity_torque",
        "N2 with q2 alone",
        "your N(q) uses cos q2 for link 2: its angle from the x axis is q1 + q2",
        "gravity on link 2 is cancelled at the wrong angle: a steady error in the vertical plane",
        lambda arm, q: _n(arm, q, second_angle=q[1]),
    ),
    Mistake(
        "gravity_torque",
        "N1 without m2 l1",
        "your N1 misses m2 l1 g cos q1: link 2's weight also acts on joint 1",
        "the first joint sags under link 2: a steady error in the vertical plane",
        lambda arm, q: _n(arm, q, first_mass=arm.m1 * arm.r1),
    ),
    Mistake(
        "gravity_torque",
        "degrees",
        "your N(q) takes cos of the angles in degrees: they arrive in radians",
        "every term with an angle is wrong",
        lambda arm, q: _n(arm, _deg(q)),
    ),
    # p(q)
    Mistake(
        "tip_position",
        "q2 absolute",
        "your p(q) uses q2 as link 2's angle from the x axis: it is relative to link 1 (use q1 + q2)",
        "the controller steers a tip that is not there",
        lambda arm, q: np.array(
            [arm.l1 * math.cos(q[0]) + arm.l2 * math.cos(q[1]), arm.l1 * math.sin(q[0]) + arm.l2 * math.sin(q[1])]
        ),
    ),
    Mistake(
        "tip_position",
        "x and y swapped",
        "your p(q) has x and y swapped (sin for x, cos for y)",
        "the controller steers a mirrored tip",
        lambda arm, q: arm.tip_position(q)[::-1],
    ),
    Mistake(
        "tip_position",
        "degrees",
        "your p(q) takes cos and sin of the angles in degrees: they arrive in radians",
        "the controller steers a tip that is not there",
        lambda arm, q: arm.tip_position(_deg(q)),
    ),
    # J(q)
    Mistake(
        "jacobian",
        "J transposed",
        "your J(q) is the transpose of dp/dq (rows are x, y; columns q1, q2)",
        "the task-space law inverts the wrong matrix: the loop does not track",
        lambda arm, q: arm.jacobian(q).T,
    ),
    Mistake(
        "jacobian",
        "J without link 2 in column 1",
        "your J's first column misses link 2's terms: moving q1 moves the whole arm",
        "the loop does not track",
        lambda arm, q: (
            arm.jacobian(q) - np.array([[-arm.l2 * math.sin(q[0] + q[1]), 0.0], [arm.l2 * math.cos(q[0] + q[1]), 0.0]])
        ),
    ),
    Mistake(
        "jacobian",
        "J cos and sin swapped",
        "your J(q) has cos and sin swapped: x = l1 cos q1 + l2 cos(q1 + q2) differentiates to sines, y to cosines",
        "the task-space law inverts the wrong matrix: the loop does not track",
        lambda arm, q: _jacobian_swapped(arm, q),
    ),
    Mistake(
        "jacobian",
        "J sign",
        "your J(q) has the wrong sign",
        "the loop pushes the tip away: it diverges",
        lambda arm, q: -arm.jacobian(q),
    ),
    # J'(q, q')
    Mistake(
        "jacobian_dot",
        "J' without q2'",
        "your J'(q, q') uses q1' where q1' + q2' belongs (link 2's angular rate)",
        "J' q' is wrong: a steady error that grows with speed",
        lambda arm, q, qd: arm.jacobian_dot(q, np.array([qd[0], 0.0])),
    ),
    Mistake(
        "jacobian_dot",
        "J' sign",
        "your J'(q, q') has the wrong sign",
        "J' q' is added instead of subtracted: a steady error that grows with speed",
        lambda arm, q, qd: -arm.jacobian_dot(q, qd),
    ),
    Mistake(
        "jacobian_dot",
        "J' zero",
        "your J'(q, q') is zero: J changes as the arm moves",
        "the term J' q' is missing: a steady error that grows with speed",
        lambda arm, q, qd: np.zeros((2, 2)),
    ),
    # the controller
    _law_mistake(
        "no p_d'' feed-forward",
        "your controller leaves out the feed-forward p_d''",
        "the tip lags the moving circle: a steady error of about |p_d''| / K_P",
        feedforward=False,
    ),
    _law_mistake(
        "no J' q'",
        "your controller leaves out - J'(q, q') q' in the commanded acceleration",
        "the error dynamics are not linear: a steady error that grows with speed",
        jdot=False,
    ),
    _law_mistake(
        "J^T for J^-1",
        "your controller uses J^T where J^-1 belongs",
        "the error dynamics are not e'' + K_D e' + K_P e = 0: the transient is wrong and an error remains",
        transpose=True,
    ),
    _law_mistake(
        "gains on the wrong error",
        "your controller multiplies K_P with e' and K_D with e",
        "the error dynamics have the wrong poles: the transient is wrong, or the loop diverges",
        swap_gains=True,
    ),
    _law_mistake(
        "error sign",
        "your controller uses e = p - p_d: the error is p_d - p",
        "the feedback pushes the tip away: the loop diverges",
        error_sign=-1.0,
    ),
    _law_mistake(
        "no gravity compensation",
        "your controller leaves out N(q)",
        "in the vertical plane the arm sags: a steady error (in the horizontal plane " + _SETTLES + ")",
        gravity=False,
    ),
    _law_mistake(
        "no C q'",
        "your controller leaves out C(q, q') q'",
        "the velocity terms are not cancelled: a steady error that grows with speed",
        coriolis=False,
    ),
)


def combined_mistakes(part: str, most: int = 3):
    """Every combination of two to ``most`` of ``part``'s mistakes that compose into one wrong answer.

    Only the controller's mistakes compose (each is one keyword of the same law); a model part's are
    alternatives of the same formula, so for those the result is empty.

    Yields
    ------
    tuple of Mistake, callable
        The mistakes and ``value(arm, *args)`` of the answer with all of them.
    """
    composable = [m for m in MISTAKES if m.part == part and m.variant]
    for size in range(2, most + 1):
        for group in combinations(composable, size):
            variant = {k: v for m in group for k, v in m.variant.items()}
            yield group, (lambda arm, *a, variant=variant: _controller_variant(arm, *a, **variant))


#: The terms of the law u = B J^-1 (p_d'' + K_D e' + K_P e - J' q') + C q' + N, as :func:`law_terms` orders them.
LAW_TERMS = ("the feed-forward B J^-1 p_d''", "B J^-1 K_D e'", "B J^-1 K_P e", "B J^-1 J' q'", "C(q, q') q'", "N(q)")


def law_terms(arm: RRArm, t, q, qd, spec, kp, kd) -> np.ndarray:
    """The law's terms at one state, shape (2, 6) [N m]: their sum is the correct torque.

    An unrecognised controller's deviation fitted on these columns says which term it scales wrongly.
    """
    p_d, pd_d, pdd_d = _circle_reference(spec)(t)
    jac = arm.jacobian(q)
    b_j_inv = arm.mass_matrix(q) @ np.linalg.inv(jac)
    e, ed = p_d - arm.tip_position(q), pd_d - jac @ qd
    return np.column_stack(
        [
            b_j_inv @ pdd_d,
            b_j_inv @ (np.asarray(kd) * ed),
            b_j_inv @ (np.asarray(kp) * e),
            -b_j_inv @ (arm.jacobian_dot(q, qd) @ qd),
            arm.coriolis_matrix(q, qd) @ qd,
            arm.gravity_torque(q),
        ]
    )
