"""``simulate``: one closed-loop run of the arm under a controller, along the path its options choose.

The plant is ``arm.forward_dynamics`` driven by ``controller(t, q, qd)``.
Continuous control is integrated by SciPy's ``solve_ivp`` (DOP853 by
default, :mod:`.continuous`) to tight tolerances, so that only the
integrator separates the simulated task error from the closed-form solution
of the error equation; method "RK4" and sampled-data control run the
fixed-step loop of :mod:`.fixed_step`. Every path stops a run when |det J|
falls below a threshold: beyond that point the operational-space
controller's J^-1 is meaningless.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..control.law import as_law
from ..model.arm import RRArm
from .assembly import assembled_result
from .contact import ContactEvent, ContactLog, ContactPlant
from .continuous import EVALUATIONS_PER_SECOND, integrate_continuous
from .fixed_step import integrate_fixed_step
from .limits import estimate_run, sample_count, run_size_problem
from .loop import (
    DEFAULT_FIXED_STEP,
    DEFAULT_OUTPUT_RATE,
    DEFAULT_SINGULARITY_THRESHOLD,
    demanded_torque,
    has_state,
    initial_controller_state,
    as_integrand,
    integrand_initial,
)
from .noise import MeasurementNoise
from .progress import SimulatedTime
from .result import RunSettings, SimulationResult
from .sampled_contact import SampledContactLoop

__all__ = ["SimulationSettings", "simulate", "DEFAULT_SINGULARITY_THRESHOLD", "INTEGRATION_METHODS", "PATHS", "Path"]


#: Integrator defaults: they keep the exercise's task error within about
#: 2e-11 m of the closed-form solution (``benchmarks/bench_accuracy.py``),
#: three orders of magnitude inside the verdict's 1e-8 m.
DEFAULT_RTOL = 1e-11
DEFAULT_ATOL = 1e-12
DEFAULT_METHOD = "DOP853"
#: Largest RK4 step between control ticks under sampled-data control [s].
DEFAULT_PLANT_STEP = 1e-3
INTEGRATION_METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA", "RK4")
#: Fixed step of method "RK4" when max_step is not given [s].
DEFAULT_RK4_STEP = DEFAULT_FIXED_STEP


@dataclass(frozen=True)
class SimulationSettings:
    """The run's length and the integrator's options, as a scenario gives them.

    Parameters
    ----------
    duration : float
        Length of the run [s], > 0.
    output_rate : float
        Samples per second of the result [Hz], > 0.
    rtol, atol : float
        ``solve_ivp`` tolerances, > 0.
    method : str
        ``solve_ivp`` method: one of "DOP853", "RK45", "Radau", "LSODA", "BDF", "RK23".
    singularity_threshold : float
        |det J| at which a run is stopped [m^2], >= 0.
    """

    duration: float = 10.0
    output_rate: float = DEFAULT_OUTPUT_RATE
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    method: str = DEFAULT_METHOD
    singularity_threshold: float = DEFAULT_SINGULARITY_THRESHOLD

    def __post_init__(self):
        for name, unit in (("duration", "s"), ("output_rate", "Hz"), ("rtol", ""), ("atol", "")):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be a finite number > 0{' ' + unit if unit else ''}, got {value!r}")
        if self.method not in INTEGRATION_METHODS:
            raise ValueError(f"method must be one of {', '.join(INTEGRATION_METHODS)}, got {self.method!r}")
        if not (math.isfinite(self.singularity_threshold) and self.singularity_threshold >= 0.0):
            raise ValueError(
                f"singularity_threshold must be a finite number >= 0 m^2, got {self.singularity_threshold!r}"
            )

    def options(self) -> dict:
        """Keyword options of :func:`simulate` (everything but ``duration``)."""
        return {
            "output_rate": self.output_rate,
            "rtol": self.rtol,
            "atol": self.atol,
            "method": self.method,
            "singularity_threshold": self.singularity_threshold,
        }


def _as_state(x, name):
    a = np.asarray(x, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be two finite numbers, got {x!r}")
    return a


def simulate(
    arm: RRArm,
    controller,
    q0,
    qd0,
    duration: float,
    *,
    reference=None,
    output_rate: float = DEFAULT_OUTPUT_RATE,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    method: str = DEFAULT_METHOD,
    max_step: float = math.inf,
    singularity_threshold: float = DEFAULT_SINGULARITY_THRESHOLD,
    plant_dynamics=None,
    torque_limit=None,
    control_rate: float | None = None,
    noise: MeasurementNoise | None = None,
    plant_step: float = DEFAULT_PLANT_STEP,
    integrand=None,
    environment=None,
    theory_integrand: bool = True,
    progress=None,
) -> SimulationResult:
    """Simulate the closed loop B(q) q'' + C(q, q') q' + N(q) = tau.

    Continuous control (the default): tau = sat(controller(t, q, q')) at every
    instant, integrated by one of ``solve_ivp``'s solvers. Sampled-data control
    (``control_rate`` set): the controller runs at the ticks k / rate on the
    (optionally noisy) measured state, its saturated output is held
    constant (zero-order hold) until the next tick, and the plant is
    integrated between ticks by fixed-step RK4 with steps of at most
    ``plant_step``, restarted at every tick and every output sample, so no
    step ever straddles a torque jump.

    Every path checks the state after each step: a run stops with status
    "singularity" where |det J| reaches ``singularity_threshold``,
    "diverged" where the state becomes non-finite or a joint passes 1e5 rad,
    and "integrator failure" where the adaptive integrator fails or needs
    more evaluations than its budget (:func:`rrarm.sim.continuous.evaluation_budget`).

    Parameters
    ----------
    arm : RRArm
        The plant.
    controller : callable
        ``controller(t, q, qd) -> tau``; ``q, qd`` shape (2,), tau shape (2,) [N m].
    q0, qd0 : array_like, shape (2,)
        Initial joint angles [rad] and rates [rad/s].
    duration : float
        Length of the run [s], > 0.
    reference : callable, optional
        ``reference(t) -> (p_ref, pd_ref, pdd_ref)`` recorded beside the
        motion; by default ``controller.reference``.
    output_rate : float
        Samples per second of the result [Hz]; the integrator's own steps are
        independent of it.
    rtol, atol : float
        Tolerances of ``solve_ivp`` (continuous control). The defaults keep the
        exercise's task error within about 2e-11 m of the closed-form solution.
    method : str
        A ``solve_ivp`` method name (continuous control), or "RK4": classical
        fixed-step RK4 with the controller at every stage, steps of at most
        ``max_step`` (1 ms if not given) restarted at every output sample;
        the single-run counterpart of :func:`rrarm.simulate_batch`.
    max_step : float
        Largest step [s] (continuous control).
    singularity_threshold : float
        The run stops when |det J(q)| falls to this value [m^2]; 0 never stops.
    plant_dynamics : callable, optional
        ``plant_dynamics(q, qd, tau) -> qdd`` to integrate instead of
        ``arm.forward_dynamics``, e.g. another engine's forward dynamics of
        the same arm; ``arm`` still gives the kinematics that are recorded.
    torque_limit : float or array_like, shape (2,), optional
        Saturation |tau_i| <= limit_i [N m], > 0, applied in the loop.
    control_rate : float, optional
        Controller rate [Hz] for sampled-data control with zero-order hold.
    noise : MeasurementNoise, optional
        Noise on the measured q, q'; needs ``control_rate`` (one draw per tick).
    plant_step : float
        Largest RK4 step between ticks [s] (sampled-data control).
    integrand : callable, optional
        ``integrand(t, y, tau, tau_demand) -> ndarray (m,)`` of the loop state y = (q, q', z)
        (z the controller's state, if it has one) and the applied and demanded torques:
        integrated from 0 with the loop, to the integrator's tolerance, into
        ``result.integrals`` (continuous control only). An energy balance's
        dissipation, say, without quadrature error. An integrand with an ``initial``
        state is a companion ODE, called with its own state as a fifth argument
        (the forced error equation, :mod:`rrarm.control.forced_error`). Without one,
        under continuous control, the law's own ``theory_integrand`` is integrated
        (:class:`rrarm.control.law.Law`: the forced error equation of a linearizing law
        on a mismatched model, the adaptive law's dissipation), so that
        :func:`rrarm.verify` judges the run from its record alone.
    theory_integrand : bool
        False skips the law's ``theory_integrand`` (a wrong model's forced equation costs about as much
        as the run again); :func:`rrarm.verify` then says its check was not evaluated, and why.
    environment : Environment, optional
        Walls the tip may touch (:mod:`rrarm.model.environment`): the plant becomes
        B q'' + C q' + N = tau - J^T h_e, h_e the force the tip exerts on them, and each contact onset and
        loss is located by the adaptive integrator and restarted from (an adaptive method; under sampled-data
        control the plant between the ticks too, :mod:`rrarm.sim.sampled_contact`). A controller with a
        ``with_environment(environment)`` method is given the walls (its model of them), one with a
        ``with_force_sensor(sensor)`` method the sensor ``sensor(q, qd) -> h_e`` [N] (at each tick, plus
        ``noise.force_std``, under sampled-data control), and one with ``segments(duration)`` is integrated
        segment by segment (a law switching at known instants). ``result.contact`` logs the events, forces and
        penetrations.
    progress : callable, optional
        ``progress(t, duration)`` as the run advances, ``t`` the simulated time reached [s], a few times a
        second of wall time (:mod:`rrarm.sim.progress`) and once at the end: for a progress bar.

    Returns
    -------
    SimulationResult
        ``success`` is False if the run stopped early; the samples up to that
        point are kept, with a last one at the stop for a singular stop.

    Raises
    ------
    ValueError
        For a non-positive duration or rate, a bad initial state, an initial
        configuration already within the singularity threshold, a bad torque
        limit, noise without a control rate, or a run too big to keep in
        memory or to finish in minutes (the message gives the estimate;
        :mod:`rrarm.sim.limits`).
    """
    run = _checked_request(
        arm,
        controller,
        q0,
        qd0,
        duration,
        reference=reference,
        output_rate=output_rate,
        rtol=rtol,
        atol=atol,
        method=method,
        max_step=max_step,
        singularity_threshold=singularity_threshold,
        plant_dynamics=plant_dynamics,
        torque_limit=torque_limit,
        control_rate=control_rate,
        noise=noise,
        plant_step=plant_step,
        integrand=integrand,
        environment=environment,
        theory_integrand=theory_integrand,
    )
    path = next(p for p in PATHS if p.applies(run))
    step = _fixed_step_size(run, path)
    # Refused before anything of the run's size is allocated (a year-long run, say), with the estimate.
    problem = run_size_problem(
        estimate_run(
            run.duration,
            run.output_rate,
            adaptive=not path.fixed_step,
            step=step or 1.0,
            evaluations_per_second=EVALUATIONS_PER_SECOND,
        )
    )
    if problem is not None:
        raise ValueError(problem[1])
    loop = _prepared_loop(run, step)
    if progress is not None:
        run = dataclasses.replace(run, progress=SimulatedTime(progress, run.duration))
    trajectory = path.integrate(run, loop)
    if run.progress is not None:
        run.progress.finish()
    return _assembled(run, path, loop, trajectory)


@dataclass(frozen=True, eq=False)
class _Request:
    """A run's inputs, checked: what every path reads (:func:`_checked_request`)."""

    arm: RRArm
    law: object  # the controller as a Law (rrarm.control.law.as_law)
    given: object  # the controller as the caller gave it, which the result records
    reference: object
    q0: np.ndarray
    qd0: np.ndarray
    duration: float
    output_rate: float
    rtol: float
    atol: float
    method: str
    max_step: float
    threshold: float
    plant_dynamics: object
    limit: np.ndarray | None
    control_rate: float | None
    noise: MeasurementNoise | None
    plant_step: float
    integrand: object
    environment: object
    theory_integrand: bool
    progress: object = None  # a SimulatedTime, or None


def _checked_request(
    arm,
    controller,
    q0,
    qd0,
    duration,
    *,
    reference,
    output_rate,
    rtol,
    atol,
    method,
    max_step,
    singularity_threshold,
    plant_dynamics,
    torque_limit,
    control_rate,
    noise,
    plant_step,
    integrand,
    environment,
    theory_integrand,
) -> _Request:
    """The inputs of :func:`simulate`, each checked, or the error naming the argument and how to fix it."""
    if not isinstance(arm, RRArm):
        raise TypeError(f"arm must be an RRArm, got {type(arm).__name__}")
    if not callable(controller):
        raise TypeError("controller must be callable as controller(t, q, qd) -> tau")
    law = as_law(controller)
    if law.has_state and control_rate is not None:
        raise ValueError(
            "a controller with state (an adaptive law's estimates) runs under continuous control "
            "only: drop control_rate"
        )
    if integrand is not None and control_rate is not None:
        raise ValueError("an integrand is integrated under continuous control only: drop control_rate")
    if reference is None:
        reference = getattr(law, "reference", None)
        if reference is None:
            raise ValueError("controller has no .reference; pass reference=callable(t) -> (p_ref, pd_ref, pdd_ref)")
    q0, qd0 = _as_state(q0, "q0"), _as_state(qd0, "qd0")
    if not (math.isfinite(duration) and duration > 0.0):
        raise ValueError(f"duration must be a finite number > 0 s, got {duration!r}")
    if not (math.isfinite(output_rate) and output_rate > 0.0):
        raise ValueError(f"output_rate must be a finite number > 0 Hz, got {output_rate!r}")
    if not singularity_threshold >= 0.0:
        raise ValueError(f"singularity_threshold must be >= 0 m^2, got {singularity_threshold!r}")
    limit = None
    if torque_limit is not None:
        limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (2,)).copy()
        if not np.all(limit > 0.0):
            raise ValueError(f"torque_limit must be > 0 N m per joint (inf for none), got {torque_limit!r}")
    if control_rate is not None and not (math.isfinite(control_rate) and control_rate > 0.0):
        raise ValueError(f"control_rate must be a finite number > 0 Hz, got {control_rate!r}")
    if noise is not None and control_rate is None:
        raise ValueError("measurement noise needs sampled-data control: set control_rate (one draw per tick)")
    if not (math.isfinite(plant_step) and plant_step > 0.0):
        raise ValueError(f"plant_step must be a finite number > 0 s, got {plant_step!r}")
    det0 = float(arm.jacobian_det(q0))
    if abs(det0) <= singularity_threshold:
        raise ValueError(
            f"initial configuration q0 = {q0.tolist()} rad is singular: |det J| = {abs(det0):.3g} m^2 "
            f"<= threshold {singularity_threshold:g}; move q2 away from 0 and pi"
        )
    if environment is not None:
        if method == "RK4" or plant_dynamics is not None:
            raise ValueError("walls run with an adaptive method and rrarm's plant: drop method='RK4' or plant_dynamics")
        if noise is not None and any(noise.force_std) and control_rate is None:
            raise ValueError("force-sensor noise needs sampled-data control: set control_rate")
    return _Request(
        arm=arm,
        law=law,
        given=controller,
        reference=reference,
        q0=q0,
        qd0=qd0,
        duration=float(duration),
        output_rate=float(output_rate),
        rtol=rtol,
        atol=atol,
        method=method,
        max_step=max_step,
        threshold=singularity_threshold,
        plant_dynamics=plant_dynamics,
        limit=limit,
        control_rate=control_rate,
        noise=noise,
        plant_step=plant_step,
        integrand=integrand,
        environment=environment,
        theory_integrand=theory_integrand,
    )


@dataclass(eq=False)
class _Loop:
    """What a path integrates: the law as bound to the walls, the plant's dynamics, the initial state."""

    law: object
    forward_dynamics: object
    y0: np.ndarray
    n_loop: int
    t_eval: np.ndarray
    step: float | None
    integrand: object = None
    theory_integrals: bool = False
    contact: ContactPlant | None = None
    initial_contact: tuple = ()
    sampled: SampledContactLoop | None = None


@dataclass(frozen=True)
class Path:
    """One way a run is integrated, one row of :data:`PATHS`.

    Attributes
    ----------
    name : str
    applies : callable
        ``applies(request) -> bool``: whether the run's options choose it (the first row that applies does).
    fixed_step : bool
        Whether it steps the plant by fixed-step RK4 (else an adaptive ``solve_ivp`` method).
    integrate : callable
        ``integrate(request, loop) -> Trajectory``.
    method : callable
        ``method(request) -> str``: what :attr:`rrarm.sim.result.RunSettings.method` records.
    """

    name: str
    applies: object
    fixed_step: bool
    integrate: object
    method: object


def _fixed_step(run: _Request, loop: _Loop):
    return integrate_fixed_step(
        loop.law,
        loop.forward_dynamics,
        run.arm,
        run.reference,
        loop.y0,
        run.duration,
        loop.t_eval,
        run.limit,
        run.threshold,
        control_rate=run.control_rate,
        noise=run.noise,
        step=loop.step,
        integrand=loop.integrand,
        on_time=run.progress,
    )


def _sampled_against_walls(run: _Request, loop: _Loop):
    trajectory = integrate_continuous(
        loop.law,
        loop.forward_dynamics,
        run.arm,
        loop.y0,
        run.duration,
        loop.t_eval,
        run.limit,
        run.threshold,
        method=run.method,
        rtol=run.rtol,
        atol=run.atol,
        max_step=run.max_step,
        contact=loop.contact,
        segments=loop.sampled.segments,
        on_segment=loop.sampled.law_at,
        on_time=run.progress,
    )
    return dataclasses.replace(
        trajectory,
        tau_demand=loop.sampled.demand_at_samples(trajectory.t),
        control=loop.sampled.control_log(run.arm, run.reference),
    )


def _adaptive(run: _Request, loop: _Loop):
    return integrate_continuous(
        loop.law,
        loop.forward_dynamics,
        run.arm,
        loop.y0,
        run.duration,
        loop.t_eval,
        run.limit,
        run.threshold,
        method=run.method,
        rtol=run.rtol,
        atol=run.atol,
        max_step=run.max_step,
        integrand=loop.integrand,
        contact=loop.contact,
        segments=loop.law.segments(run.duration),
        on_time=run.progress,
    )


#: The paths a run can take, in the order they are asked; the last applies to every run.
PATHS = (
    # Walls under sampled-data control: the torque held between ticks, the plant and its contacts integrated by
    # the adaptive solver restarted at each tick (rrarm.sim.sampled_contact).
    Path(
        "sampled against walls",
        lambda run: run.environment is not None and run.control_rate is not None,
        fixed_step=False,
        integrate=_sampled_against_walls,
        method=lambda run: f"zero-order hold + {run.method} between ticks",
    ),
    # Sampled-data control, or the controller at every stage of fixed-step RK4 (rrarm.sim.fixed_step).
    Path(
        "fixed step",
        lambda run: run.environment is None and (run.control_rate is not None or run.method == "RK4"),
        fixed_step=True,
        integrate=_fixed_step,
        method=lambda run: "zero-order hold + RK4" if run.control_rate is not None else "RK4",
    ),
    # Continuous control by one of solve_ivp's methods, stopping at each contact onset and loss
    # (rrarm.sim.continuous).
    Path("adaptive", lambda run: True, fixed_step=False, integrate=_adaptive, method=lambda run: run.method),
)


def _fixed_step_size(run: _Request, path: Path) -> float | None:
    """The fixed RK4 step [s] of a fixed-step path (the largest between ticks under sampled control); None else."""
    if not path.fixed_step:
        return None
    if run.control_rate is not None:
        return float(run.plant_step)
    return DEFAULT_RK4_STEP if not math.isfinite(run.max_step) else float(run.max_step)


def _prepared_loop(run: _Request, step: float | None) -> _Loop:
    """The law bound to the walls and the sensor, the plant's dynamics, the integrand and the initial state."""
    law, plant_dynamics = run.law, run.plant_dynamics
    contact = sampled = None
    initial_contact = ()
    if run.environment is not None:
        p0, pd0 = run.arm.tip_position(run.q0), run.arm.tip_velocity(run.q0, run.qd0)
        contact = ContactPlant(run.arm, run.environment, run.environment.initial_contact(p0, pd0))
        initial_contact = contact.contact
        plant_dynamics = contact.forward_dynamics
        law = law.with_environment(run.environment)  # a law's model of the walls (hybrid control)
        if run.control_rate is None:  # under sampled-data control the loop reads the sensor at each tick
            law = law.with_force_sensor(contact.exerted_force)
        else:
            sampled = SampledContactLoop(law, contact, run.duration, run.control_rate, run.limit, run.noise)
    integrand, theory_integrals = as_integrand(run.integrand), False
    if integrand is None and run.control_rate is None and run.theory_integrand:
        # What the law's theory integrates beside the motion (a mismatched model's forced error equation, the
        # adaptive law's dissipation), so that the run's own record is enough to judge it (rrarm.verify).
        integrand = as_integrand(law.theory_integrand(run.arm, run.q0, run.qd0, run.limit))
        theory_integrals = integrand is not None
    y0 = np.concatenate([run.q0, run.qd0, initial_controller_state(law, run.q0, run.qd0)])
    n_loop = y0.size
    if integrand is not None:
        y0 = np.concatenate([y0, integrand_initial(integrand, law, y0, run.limit)])
    return _Loop(
        law=law,
        forward_dynamics=run.arm.forward_dynamics if plant_dynamics is None else plant_dynamics,
        y0=y0,
        n_loop=n_loop,
        t_eval=np.arange(sample_count(run.duration, run.output_rate)) / run.output_rate,
        step=step,
        integrand=integrand,
        theory_integrals=theory_integrals,
        contact=contact,
        initial_contact=initial_contact,
        sampled=sampled,
    )


def _assembled(run: _Request, path: Path, loop: _Loop, trajectory) -> SimulationResult:
    """The result: the samples, the torques at them, the settings that made them, the contact log."""
    arm, law, n_loop = run.arm, loop.law, loop.n_loop
    t, y = trajectory.t, trajectory.y
    adaptive = not path.fixed_step
    settings = RunSettings(
        duration_s=run.duration,
        output_rate_hz=run.output_rate,
        singularity_threshold_m2=float(run.threshold),
        method=path.method(run),
        step_s=loop.step,
        rtol=float(run.rtol) if adaptive else None,
        atol=float(run.atol) if adaptive else None,
        max_step_s=float(run.max_step) if adaptive else None,
        function_evaluations=trajectory.evaluations,
        torque_limit_n_m=None if run.limit is None else tuple(float(v) for v in run.limit),
        control_rate_hz=None if run.control_rate is None else float(run.control_rate),
        noise=run.noise,
        # What the controller declares of itself (OperationalSpaceController.design, .policy, .arm_hat), so a
        # result can verify itself and its metrics know the singularity policy.
        design=getattr(law, "design", None),
        singularity_policy=getattr(law, "policy", None),
        model=getattr(law, "arm_hat", None),
        theory_integrals=loop.theory_integrals,
        plant_dynamics=(
            "RRArm.forward_dynamics"
            if run.plant_dynamics is None and loop.contact is None
            else "RRArm.forward_dynamics with the walls' force"
            if loop.contact is not None
            else repr(run.plant_dynamics)
        ),
    )
    q, qd = y[:, :2], y[:, 2:4]
    contact_log = None
    if loop.contact is not None:
        events = tuple(ContactEvent(t_e, wall, kind) for t_e, wall, kind in trajectory.events)
        contact_log = ContactLog.at_samples(
            run.environment, loop.initial_contact, events, t, arm.tip_position(q), arm.tip_velocity(q, qd)
        )
    tau_demand = trajectory.tau_demand
    if tau_demand is None and contact_log is not None:
        # A controller sensing the force reads it in the phase of each sample, as it did while integrating.
        tau_demand = np.empty((t.size, 2))
        for i in range(t.size):
            loop.contact.contact = tuple(contact_log.contact[i])
            tau_demand[i] = demanded_torque(law, t[i : i + 1], y[i : i + 1, :n_loop])[0]
    elif tau_demand is None:
        # Controller at every instant: the integrators do not return the torque, so the
        # controller gives it again at each sample (from its state there, if it has one).
        tau_demand = demanded_torque(law, t, y[:, :n_loop])
    return assembled_result(
        arm,
        trajectory,
        settings,
        given=run.given,
        reference=run.reference,
        tau_demand=tau_demand,
        limit=run.limit,
        state_names=tuple(law.state_names) if has_state(law) else (),
        n_loop=n_loop,
        integrals=y[:, n_loop:] if loop.integrand is not None else None,
        contact=contact_log,
    )
