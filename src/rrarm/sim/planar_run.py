"""One closed-loop run of a planar n-link arm (:class:`rrarm.PlanarArm`) under ``controller(t, q, qd) -> tau``.

The plant is ``arm.forward_dynamics``, integrated by classical RK4 at a fixed step with the controller evaluated at
every stage (continuous control), as the two-link arm's method "RK4". Beside q and q' the integrator carries the
work the torques do on the joints, W = int q'^T tau dt, what friction takes, int q'^T F(q') dt, and
int |q'^T tau| dt (the scale of the energy balance), so the plant's energy balance
T + U - (T + U)(0) = W - W_friction holds to the integrator's order, a check of the model's B, C and N together
(B' - 2C skew-symmetric, N = dU/dq), not of a quadrature.

A run stops early, as the two-link arm's do, where the tip Jacobian loses rank (Yoshikawa's manipulability
sqrt(det J J^T) below the singularity threshold: the task inertia (J B^-1 J^T)^-1 no longer exists) or where the
state stops being finite.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..model.planar import as_planar_arm
from .loop import ANGLE_LIMIT, DEFAULT_SINGULARITY_THRESHOLD
from .result import write_csv

__all__ = ["PlanarRun", "simulate_planar", "MAX_PLANAR_STEPS", "planar_run_seconds"]

#: The most RK4 steps one run takes; longer runs are refused up front with an estimate.
MAX_PLANAR_STEPS = 1_000_000
# Wall seconds per RK4 step here with the redundant task law at every stage and its verdict, a + b n for n links
# (`rrarm run` of scenarios/redundant/: 3 links 8,000 steps in 5.5 s, 7 links 10,000 in 12 s), for the estimates.
_SECONDS_PER_STEP, _SECONDS_PER_STEP_PER_LINK = 2.5e-4, 1.35e-4


def planar_run_seconds(duration: float, step: float, links: int = 3) -> float:
    """Roughly how long :func:`simulate_planar` and the verdict take here for ``duration`` at ``step`` [s].

    Parameters
    ----------
    duration, step : float
        The run's length and RK4 step [s].
    links : int
        The arm's links (the task law's cost grows with them).
    """
    return round(duration / step) * (_SECONDS_PER_STEP + _SECONDS_PER_STEP_PER_LINK * links)


@dataclass(frozen=True, eq=False)
class PlanarRun:
    """A run of a planar n-link arm, sampled at every step; failure as data.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Time [s].
    q, qd : ndarray, shape (K, n)
        Joint angles [rad] and rates [rad/s].
    tau : ndarray, shape (K, n)
        The controller's torque at each sample [N m].
    work, friction_work, absolute_work : ndarray, shape (K,)
        int q'^T tau dt, int q'^T F(q') dt and int |q'^T tau| dt from the start [J].
    arm : rrarm.PlanarArm
        The plant (an :class:`rrarm.RRArm` is taken as its two links).
    controller : callable
        The law that drove it.
    step : float
        The RK4 step [s].
    singularity_threshold : float
        sqrt(det J J^T) [m^2] below which the run was to stop.
    duration : float
        The run's intended length [s].
    status : {"completed", "singular", "diverged"}
    message : str
        How the run ended, in a line.
    controller_state : ndarray, shape (K, m), or None
        A law with state's state at each sample (an adaptive law's estimates); None for a law without.
    dissipated : ndarray, shape (K,), or None
        The integral of the law's ``theory_integrand`` from the start [J] (a law with state that has one).
    """

    t: np.ndarray = field(repr=False)
    q: np.ndarray = field(repr=False)
    qd: np.ndarray = field(repr=False)
    tau: np.ndarray = field(repr=False)
    work: np.ndarray = field(repr=False)
    friction_work: np.ndarray = field(repr=False)
    absolute_work: np.ndarray = field(repr=False)
    arm: object
    controller: object
    step: float
    singularity_threshold: float
    duration: float
    status: str
    message: str
    controller_state: np.ndarray | None = field(default=None, repr=False)
    dissipated: np.ndarray | None = field(default=None, repr=False)

    @property
    def completed(self) -> bool:
        """Whether the run reached its intended duration."""
        return self.status == "completed"

    @property
    def tip(self) -> np.ndarray:
        """p(q) [m], shape (K, 2)."""
        return self.arm.tip_position(self.q)

    @property
    def tip_velocity(self) -> np.ndarray:
        """J(q) q' [m/s], shape (K, 2)."""
        return self.arm.tip_velocity(self.q, self.qd)

    @property
    def energy(self) -> np.ndarray:
        """T + U of the plant [J], shape (K,)."""
        return self.arm.kinetic_energy(self.q, self.qd) + self.arm.potential_energy(self.q)

    @property
    def columns(self) -> tuple[str, ...]:
        """The CSV's columns: t, q1..qn, qd1..qdn, tau1..taun, the tip x, y, the three works (SI units), then a
        law with state's state (its ``state_names``) and ``dissipated``."""
        joints = range(1, self.arm.n + 1)
        state = () if self.controller_state is None else tuple(self.controller.state_names)
        return (
            "t",
            *(f"q{j}" for j in joints),
            *(f"qd{j}" for j in joints),
            *(f"tau{j}" for j in joints),
            "x",
            "y",
            "work",
            "friction_work",
            "absolute_work",
            *state,
            *(() if self.dissipated is None else ("dissipated",)),
        )

    def table(self) -> np.ndarray:
        """The samples as one array whose columns are :attr:`columns`, shape (K, 3n + 6 [+ m + 1])."""
        works = (self.work, self.friction_work, self.absolute_work)
        law = () if self.controller_state is None else (self.controller_state, self.dissipated)
        return np.column_stack([self.t, self.q, self.qd, self.tau, self.tip, *works, *law])

    def _repr_html_(self) -> str:
        # The verdict shown is rrarm.verify_planar's, the library's (a display hook may reach up lazily).
        from ..viz.notebook import planar_run_html

        return planar_run_html(self)

    def animate(self, **options):
        """An animation of the run, every link drawn, that plays inline in a notebook.

        Parameters
        ----------
        **options
            ``fps``, ``speed``, ``width_px``, ``height_px``, ``title`` as in
            :func:`rrarm.viz.planar_animation.render_planar_animation`.

        Returns
        -------
        rrarm.viz.notebook.InlineAnimation
            Displays as an HTML5 video; ``.save(path)`` writes the MP4.
        """
        from ..viz.notebook import InlineAnimation

        return InlineAnimation(self, **options)

    def to_csv(self, path) -> None:
        """Write the samples as CSV with the header :attr:`columns`, each value as its repr (reads back exactly).

        Parameters
        ----------
        path : str or path-like
            The file to write (replaced if it exists).
        """
        write_csv(path, self.columns, self.table())


def _derivative(arm, controller, dynamics, t: float, y: np.ndarray, n: int, theory=None):
    """y' of y = (q, q', W, W_friction, W_abs[, s, D]), and the torque at (t, y).

    ``theory`` is a law with state's ``theory_integrand(arm)``: y then carries the law's state s and the integral D
    of that integrand.
    """
    q, qd = y[:n], y[n : 2 * n]
    if theory is None:
        tau = np.asarray(controller(t, q, qd), dtype=float)
    else:
        state = y[2 * n + 3 : -1]
        tau, state_rate = controller.torque_and_rate(t, q, qd, state)
        tau = np.asarray(tau, dtype=float)
    power, friction_power = float(qd @ tau), float(qd @ arm.friction_torque(qd))
    rate = np.concatenate([qd, np.asarray(dynamics(q, qd, tau), dtype=float), [power, friction_power, abs(power)]])
    if theory is not None:
        rate = np.concatenate([rate, state_rate, [theory(t, q, qd, state)]])
    return rate, tau


#: Why a run stopped where its state stopped being finite.
DIVERGED_MESSAGE = "the state stopped being finite (the arm diverged)"


def singular_message(manipulability: float, threshold: float) -> str:
    """Why a run stopped where its tip Jacobian lost rank (sqrt(det J J^T) [m^2] below ``threshold``)."""
    return (
        f"the tip Jacobian lost rank: sqrt(det J J^T) = {manipulability:.3g} m^2 < {threshold:g} m^2 (the "
        "singularity threshold), where the task inertia no longer exists"
    )


def stopped_message(t: float, reason: str, *, at_stage: bool) -> str:
    """How a run that stopped early ended: at the sample after the step from ``t`` [s], or at one of its stages."""
    if at_stage:
        return f"stopped at t = {t:.3f} s (the next step's RK4 stages reach it): {reason}"
    return f"stopped at t = {t:.3f} s: {reason}"


def completed_message(duration: float, n_steps: int, step: float) -> str:
    """How a run that reached its duration ended."""
    return f"completed {duration:g} s in {n_steps:,} RK4 steps of {step:g} s"


def _stop_reason(arm, y: np.ndarray, n: int, threshold: float) -> tuple[str, str]:
    """("singular" or "diverged", why) where the run must stop at state y, else ("", "")."""
    if not (np.all(np.isfinite(y)) and np.all(np.abs(y[:n]) < ANGLE_LIMIT)):
        return "diverged", DIVERGED_MESSAGE
    manipulability = float(arm.manipulability(y[:n]))
    if manipulability < threshold:
        return "singular", singular_message(manipulability, threshold)
    return "", ""


def simulate_planar(
    arm,
    controller,
    q0,
    qd0,
    duration: float,
    *,
    step: float = 1e-3,
    singularity_threshold=None,
    plant_dynamics=None,
    progress=None,
) -> PlanarRun:
    """Run ``arm`` under ``controller`` for ``duration`` seconds from (q0, qd0).

    Parameters
    ----------
    arm : rrarm.PlanarArm
        The plant (an :class:`rrarm.RRArm` is taken as its two links).
    controller : callable
        ``controller(t, q, qd) -> tau`` on n joints [N m] (a :class:`rrarm.RedundantTaskController` or one's own),
        or a law with state (``has_state`` true, as :class:`rrarm.PlanarAdaptiveController`): its
        ``initial_state()``, ``torque_and_rate(t, q, qd, s) -> (tau, s')`` and ``theory_integrand(arm)`` are then
        integrated with the arm (the run's ``controller_state`` and ``dissipated``).
    q0, qd0 : array_like, shape (n,)
        The start [rad], [rad/s].
    duration, step : float
        [s], 0 < step <= duration; the run is sampled at every step.
    singularity_threshold : float, optional
        sqrt(det J J^T) [m^2] below which the run stops; default the two-link arm's |det J| threshold, 1e-2.
    plant_dynamics : callable, optional
        ``plant_dynamics(q, qd, tau) -> qdd`` [rad/s^2] to integrate instead of ``arm.forward_dynamics``: another
        engine's for the same arm (``rrarm.model.engines.MujocoArm(arm).forward_dynamics``), to cross-check a
        closed loop; ``arm`` still gives the kinematics, the energies and the friction's work.
    progress : callable, optional
        ``progress(t, duration)`` [s], about a hundred times along the run and once at its end: for a progress bar.

    Returns
    -------
    PlanarRun
        Also when the run stopped early (``status`` and ``message`` say why).

    Raises
    ------
    TypeError
        An arm that is neither.
    ValueError
        A start of the wrong shape, not finite or singular (sqrt(det J J^T) below the threshold), a bad duration
        or step, more than
        ``rrarm.sim.planar_run.MAX_PLANAR_STEPS`` steps (with the time it would take).
    """
    arm = as_planar_arm(arm)
    dynamics = arm.forward_dynamics if plant_dynamics is None else plant_dynamics
    if not callable(dynamics):
        raise TypeError("plant_dynamics must be callable as plant_dynamics(q, qd, tau) -> qdd")
    n = arm.n
    start = []
    for name, value in (("q0", q0), ("qd0", qd0)):
        value = np.asarray(value, dtype=float)
        if value.shape != (n,) or not np.all(np.isfinite(value)):
            raise ValueError(f"{name} must be {n} finite numbers, one per joint, got shape {value.shape}")
        start.append(value)
    duration, step = float(duration), float(step)
    if not (math.isfinite(duration) and duration > 0.0 and math.isfinite(step) and 0.0 < step <= duration):
        raise ValueError(f"duration and step must be finite, 0 < step <= duration [s], got {duration!r}, {step!r}")
    threshold = DEFAULT_SINGULARITY_THRESHOLD if singularity_threshold is None else float(singularity_threshold)
    if not (math.isfinite(threshold) and threshold >= 0.0):
        raise ValueError(f"singularity_threshold must be a finite number >= 0 m^2, got {singularity_threshold!r}")
    n_steps = int(round(duration / step))
    if n_steps > MAX_PLANAR_STEPS:
        raise ValueError(
            f"duration / step = {n_steps:,} RK4 steps, more than {MAX_PLANAR_STEPS:,} (about "
            f"{planar_run_seconds(duration, step, n):,.0f} s here): lengthen step or shorten duration"
        )
    y = np.concatenate([start[0], start[1], np.zeros(3)])
    theory = None
    if getattr(controller, "has_state", False):  # the law's state and its theory's integral ride along
        theory = controller.theory_integrand(arm)
        y = np.concatenate([y, np.asarray(controller.initial_state(), dtype=float), [0.0]])
    states, torques = np.empty((n_steps + 1, y.size)), np.empty((n_steps + 1, n))
    status, message = _stop_reason(arm, y, n, threshold)
    if status:  # a run must start where it can go on: a singular start is bad input, not a run
        raise ValueError(f"q0 = {np.round(start[0], 6).tolist()} rad is where {message}; start away from it")
    kept = 0
    report_every = max(1, n_steps // 100)
    for k in range(n_steps + 1):
        if status:
            break
        t = k * step
        if progress is not None and k % report_every == 0:
            progress(t, duration)
        rate, torques[k] = _derivative(arm, controller, dynamics, t, y, n, theory)
        states[k] = y
        kept = k + 1
        if k == n_steps:
            break
        # Classical RK4; each stage's state is checked too, since near a singularity the arm can cross the
        # threshold between two samples (the task inertia's torques grow without bound there).
        stages = [rate]
        for fraction in (0.5, 0.5, 1.0):
            stage = y + fraction * step * stages[-1]
            status, message = _stop_reason(arm, stage, n, threshold)
            if status:
                message = stopped_message(t, message, at_stage=True)
                break
            stages.append(_derivative(arm, controller, dynamics, t + fraction * step, stage, n, theory)[0])
        if status:
            break
        y = y + (step / 6.0) * (stages[0] + 2.0 * stages[1] + 2.0 * stages[2] + stages[3])
        status, message = _stop_reason(arm, y, n, threshold)
        if status:
            message = stopped_message((k + 1) * step, message, at_stage=False)
    if not status:
        status, message = "completed", completed_message(duration, n_steps, step)
    if progress is not None:
        progress((kept - 1) * step, duration)
    states, torques = states[:kept], torques[:kept]
    return PlanarRun(
        t=np.arange(kept) * step,
        q=states[:, :n],
        qd=states[:, n : 2 * n],
        tau=torques,
        work=states[:, 2 * n],
        friction_work=states[:, 2 * n + 1],
        absolute_work=states[:, 2 * n + 2],
        arm=arm,
        controller=controller,
        step=step,
        singularity_threshold=threshold,
        duration=duration,
        status=status,
        message=message,
        controller_state=None if theory is None else states[:, 2 * n + 3 : -1],
        dissipated=None if theory is None else states[:, -1],
    )
