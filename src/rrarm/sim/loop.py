"""Rules every simulation path shares: saturation, when a run stops, and what it says then.

A run stops when, after a step, its state has diverged (a non-finite value,
or a joint angle past :data:`ANGLE_LIMIT`) or it has come within the
singularity threshold of det J = 0. The fixed-step paths (single runs and
the batch kernel) check this after every RK4 step; the adaptive path after
every accepted step, locating the singular crossing on its dense output.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import math

import numpy as np

__all__ = [
    "DEFAULT_SINGULARITY_THRESHOLD",
    "DEFAULT_OUTPUT_RATE",
    "DEFAULT_FIXED_STEP",
    "ANGLE_LIMIT",
    "STATUSES",
    "saturate",
    "stop_status",
    "stop_message",
    "has_state",
    "initial_controller_state",
    "closed_loop_rhs",
    "demanded_torque",
    "Integrand",
    "as_integrand",
    "integrand_initial",
]

#: |det J| [m^2] below which a run is stopped as singular. For l1 = l2 = 1 m
#: it is |sin q2| = 0.01, q2 within 0.57 deg of stretched or folded, where the
#: torques of the exercise's controller grow past 10^3 N m.
DEFAULT_SINGULARITY_THRESHOLD = 1e-2

#: A joint angle beyond this [rad] (16,000 turns) counts as diverged. It also
#: keeps every angle the batch kernel meets inside the range where its sine
#: and cosine are accurate (:data:`rrarm.sim.trig.SINCOS_MAX_ARGUMENT`).
ANGLE_LIMIT = 1e5

#: Samples per second of a run's output unless it says otherwise [Hz], on every path.
DEFAULT_OUTPUT_RATE = 100.0

#: The RK4 step of the fixed-step paths unless they say otherwise [s]: a single run's method "RK4" and the
#: batch, which the conformance matrix holds to each other.
DEFAULT_FIXED_STEP = 1e-3

#: Every way a run can end.
STATUSES = ("completed", "singularity", "diverged", "integrator failure")


def saturate(tau, limit):
    """``tau`` clipped to [-limit, limit] per joint; unchanged without a limit."""
    return tau if limit is None else np.clip(tau, -limit, limit)


# A controller is a rrarm.control.law.Law (simulate wraps a plain callable once, as_law): ``law(t, q, qd) -> tau``,
# or, when it has state (an adaptive law's estimates), ``torque_and_rate(t, q, qd, z) -> (tau, z')`` from
# ``initial_state()``: the loop's state is then y = (q, q', z), integrated together.
def has_state(controller) -> bool:
    """True for a law whose state the simulation integrates (:attr:`rrarm.control.law.Law.has_state`)."""
    return controller.has_state


def initial_controller_state(controller, q0=None, qd0=None) -> np.ndarray:
    """z(0), shape (nz,); empty for a stateless law.

    A law whose state starts from the arm's (an admittance's compliant frame at the tip) says so in
    ``initial_state_at(q0, qd0)``, called when the initial state is given.
    """
    if not controller.has_state:
        return np.empty(0)
    if q0 is not None:
        return np.asarray(controller.initial_state_at(q0, qd0), dtype=float).reshape(-1)
    return np.asarray(controller.initial_state(), dtype=float).reshape(-1)


def closed_loop_rhs(controller, forward_dynamics, limit, integrand=None):
    """rhs(t, y) of the loop with the controller at every instant.

    y = (q, q', z, I): the arm's state, the controller's (nz values, if it has state) and, with an
    ``integrand`` (an :class:`Integrand`, or what :func:`as_integrand` reads as one), the m integrals of it,
    which the integrator then computes to its own tolerance beside the motion: a quadrature of
    ``integrand(t, y_loop, tau, tau_demand) -> (m,)`` from zero, or a companion ODE (the forced error equation)
    from its ``initial`` state (:func:`integrand_initial`).
    """
    integrand = as_integrand(integrand)
    stateful = has_state(controller)
    if not stateful and integrand is None:  # the common loop, kept to the fewest array operations per call

        def rhs(t, y):
            q, qd = y[:2], y[2:4]
            return np.concatenate([qd, forward_dynamics(q, qd, saturate(controller(t, q, qd), limit))])

        return rhs
    n_loop = 4 + (initial_controller_state(controller).size if stateful else 0)

    def rhs(t, y):
        q, qd = y[:2], y[2:4]
        if stateful:
            demand, z_rate = controller.torque_and_rate(t, q, qd, y[4:n_loop])
        else:
            demand, z_rate = np.asarray(controller(t, q, qd), dtype=float), np.empty(0)
        tau = saturate(demand, limit)
        parts = [qd, forward_dynamics(q, qd, tau), z_rate]
        if integrand is not None:
            parts.append(integrand(t, y[:n_loop], tau, demand, y[n_loop:]))
        return np.concatenate(parts)

    return rhs


@dataclass(frozen=True, eq=False)
class Integrand:
    """What a run integrates beside the motion, in one form whatever the caller gave.

    Attributes
    ----------
    function : callable
        ``function(t, y, tau, tau_demand) -> ndarray (m,)`` of the loop state y = (q, q', z) [SI units], or, for a
        companion ODE, ``function(t, y, tau, tau_demand, I) -> I'`` of its own state I.
    initial : ndarray, shape (m,), or None
        I(0) of a companion ODE (the forced error equation starts from e(0), e'(0)); None for a plain quadrature,
        whose integrals start from zero.
    """

    function: Callable
    initial: np.ndarray | None = None

    @property
    def companion(self) -> bool:
        """True for a companion ODE, whose rate reads its own state."""
        return self.initial is not None

    def __call__(self, t, y, tau, tau_demand, integrals) -> np.ndarray:
        """The integrals' rate at one instant; ``integrals`` is the integrand's own part of the state."""
        if self.companion:
            return self.function(t, y, tau, tau_demand, integrals)
        return self.function(t, y, tau, tau_demand)


def as_integrand(integrand) -> Integrand | None:
    """An :class:`Integrand` from what :func:`rrarm.simulate` was given, read once at the boundary.

    A callable with an ``initial`` attribute is a companion ODE (the documented form of ``simulate``'s
    ``integrand``, which the laws' own ``theory_integrand`` also returns); any other callable a quadrature.
    """
    if integrand is None or isinstance(integrand, Integrand):
        return integrand
    initial = getattr(integrand, "initial", None)
    return Integrand(integrand, None if initial is None else np.asarray(initial, dtype=float).reshape(-1))


def integrand_initial(integrand: Integrand, controller, y0, limit) -> np.ndarray:
    """I(0) of an integrand: its ``initial`` state for a companion ODE, else zeros of its size."""
    if integrand.companion:
        return integrand.initial
    demand0 = demanded_torque(controller, [0.0], y0[None, :])[0]
    return np.zeros(np.asarray(integrand.function(0.0, y0, saturate(demand0, limit), demand0), dtype=float).size)


def demanded_torque(controller, t, y) -> np.ndarray:
    """What the controller asks for at samples ``t`` (N,) of the loop state ``y`` (N, 4 + nz); shape (N, 2)."""
    if has_state(controller):
        return np.array([controller.torque_and_rate(ti, yi[:2], yi[2:4], yi[4:])[0] for ti, yi in zip(t, y)]).reshape(
            -1, 2
        )
    return np.array([controller(ti, yi[:2], yi[2:4]) for ti, yi in zip(t, y)]).reshape(-1, 2)


def stop_status(y, l1: float, l2: float, threshold: float) -> str | None:
    """Why a run must stop at state ``y`` = (q1, q2, q1', q2'): "diverged", "singularity", or None to go on.

    Examples
    --------
    >>> stop_status([0.1, 1.0, 0.0, 0.0], 1.0, 1.0, 0.01) is None
    True
    >>> stop_status([0.1, 1e-3, 0.0, 0.0], 1.0, 1.0, 0.01), stop_status([0.1, 1.0, float("nan"), 0.0], 1.0, 1.0, 0.01)
    ('singularity', 'diverged')
    """
    q1, q2, w1, w2 = (float(v) for v in y[:4])
    if not (abs(q1) < ANGLE_LIMIT and abs(q2) < ANGLE_LIMIT and abs(w1) < math.inf and abs(w2) < math.inf):
        return "diverged"
    if abs(l1 * l2 * math.sin(q2)) <= threshold:
        return "singularity"
    return None


def stop_message(status: str, t_stop: float, y, threshold: float) -> str:
    """The one-line message of a run that stopped with ``status`` at ``t_stop`` [s] in state ``y``."""
    if status == "singularity":
        q_deg = np.degrees(np.asarray(y[:2], dtype=float))
        return (
            f"stopped at t = {t_stop:.4f} s: |det J| fell to {threshold:g} m^2 at "
            f"q = ({q_deg[0]:.2f}, {q_deg[1]:.2f}) deg, near a singular configuration (q2 = 0 or 180 deg)"
        )
    if status == "diverged":
        return (
            f"diverged at t = {t_stop:.4f} s: the state became non-finite or a joint passed {ANGLE_LIMIT:g} rad "
            "(unstable gains, or a step too long for them)"
        )
    raise ValueError(f"no stop message for status {status!r}")
