"""Closed-loop simulation of the arm under a controller, and its result.

The plant is ``arm.forward_dynamics`` driven by ``controller(t, q, qd)``,
integrated by SciPy's ``solve_ivp`` (DOP853 by default) to tight tolerances so
that only the integrator separates the simulated task error from the
closed-form solution of the error equation. A terminal event stops the run
when |det J| falls below a threshold: beyond that point the
operational-space controller's J^-1 is meaningless.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from .arm import RRArm

__all__ = [
    "SimulationResult",
    "SimulationSettings",
    "MeasurementNoise",
    "ControlLog",
    "simulate",
    "CSV_COLUMNS",
    "DEFAULT_SINGULARITY_THRESHOLD",
]

#: |det J| [m^2] below which a run is stopped as singular. For l1 = l2 = 1 m
#: it is |sin q2| = 0.01, q2 within 0.57 deg of stretched or folded, where the
#: torques of the exercise's controller grow past 10^3 N m.
DEFAULT_SINGULARITY_THRESHOLD = 1e-2

#: Integrator defaults: they keep the exercise's task error within about
#: 2e-11 m of the closed-form solution (``benchmarks/bench_accuracy.py``),
#: three orders of magnitude inside the verdict's 1e-8 m.
DEFAULT_RTOL = 1e-11
DEFAULT_ATOL = 1e-12
DEFAULT_METHOD = "DOP853"
DEFAULT_OUTPUT_RATE = 100.0
#: Largest RK4 step between control ticks under sampled-data control [s].
DEFAULT_PLANT_STEP = 1e-3
INTEGRATION_METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA", "RK4")
#: Fixed step of method "RK4" when max_step is not given [s].
DEFAULT_RK4_STEP = 1e-3

#: Columns of the time-series CSV, in order (SI units, radians).
CSV_COLUMNS = (
    "t", "q1", "q2", "qd1", "qd2", "tau1", "tau2",
    "x", "y", "x_ref", "y_ref", "xd", "yd", "xd_ref", "yd_ref", "ex", "ey",
)  # fmt: skip


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Time-major record of one closed-loop run.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times [s]. A uniform grid at the output rate; a run stopped by
        the singularity event ends with one extra sample at the stop time.
    q, qd : ndarray, shape (N, 2)
        Joint angles [rad] and rates [rad/s].
    tau : ndarray, shape (N, 2)
        Joint torques applied at each sample, after any saturation [N m];
        under sampled control, the value held at that instant.
    p, pd : ndarray, shape (N, 2)
        Tip position [m] and velocity [m/s].
    p_ref, pd_ref, pdd_ref : ndarray, shape (N, 2)
        Reference position [m], velocity [m/s], acceleration [m/s^2].
    e, ed : ndarray, shape (N, 2)
        Task error ``p_ref - p`` [m] and its rate [m/s].
    det_j : ndarray, shape (N,)
        det J(q) [m^2].
    success : bool
        True if the run reached its duration.
    status : str
        "completed", "singularity" or "integrator failure".
    message : str
        Human-readable outcome; for a singular stop it says when and where.
    settings : dict
        The options that produced the run, and solver statistics.
    tau_demand : ndarray, shape (N, 2)
        What the controller asked for, before saturation [N m].
    control : ControlLog or None
        The controller's own grid under sampled-data control, else None.
    arm : RRArm or None
        The plant that was simulated.
    reference : callable or None
        The reference that was tracked.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    p: np.ndarray
    pd: np.ndarray
    p_ref: np.ndarray
    pd_ref: np.ndarray
    pdd_ref: np.ndarray
    det_j: np.ndarray
    success: bool
    status: str
    message: str
    settings: dict = field(default_factory=dict)
    tau_demand: np.ndarray | None = None
    control: ControlLog | None = None
    arm: RRArm | None = None
    reference: object = None

    # Display hooks for notebooks. They import the display layer lazily: the
    # numerics never load matplotlib unless a result is actually shown.
    def _repr_html_(self) -> str:
        from .notebook import result_html

        return result_html(self)

    def animate(self, **options):
        """An animation of the run that plays inline in a notebook.

        Parameters
        ----------
        **options
            ``fps``, ``speed``, ``width_px``, ``height_px``, ``trace``, ``title``
            as in :func:`rrarm.animation.render_animation`.

        Returns
        -------
        rrarm.notebook.InlineAnimation
            Displays as an HTML5 video; ``.save(path)`` writes the MP4.
        """
        from .notebook import InlineAnimation

        return InlineAnimation(self, **options)

    @property
    def e(self) -> np.ndarray:
        """Task error p_ref - p, shape (N, 2) [m]."""
        return self.p_ref - self.p

    @property
    def ed(self) -> np.ndarray:
        """Task error rate pd_ref - pd, shape (N, 2) [m/s]."""
        return self.pd_ref - self.pd

    @property
    def error_norm(self) -> np.ndarray:
        """|e|, shape (N,) [m]."""
        return np.linalg.norm(self.e, axis=-1)

    def table(self) -> np.ndarray:
        """The samples as one array whose columns are :data:`CSV_COLUMNS`.

        Returns
        -------
        ndarray, shape (N, 17)
        """
        return np.column_stack(
            [self.t, self.q, self.qd, self.tau, self.p, self.p_ref, self.pd, self.pd_ref, self.e]
        )

    def to_csv(self, path) -> None:
        """Write the samples to ``path`` as CSV with the header :data:`CSV_COLUMNS`.

        Values are written with 17 significant digits, so reading them back
        gives the same doubles.
        """
        with open(path, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(CSV_COLUMNS)
            writer.writerows([[repr(float(v)) for v in row] for row in self.table()])

    @staticmethod
    def read_csv(path) -> dict[str, np.ndarray]:
        """Read a CSV written by :meth:`to_csv` as a dict of column arrays, shape (N,)."""
        data = np.loadtxt(Path(path), delimiter=",", skiprows=1, ndmin=2)
        with open(path, newline="") as f:
            header = next(csv.reader(f))
        if tuple(header) != CSV_COLUMNS:
            raise ValueError(f"{path}: header {header} is not the rrarm time-series header {list(CSV_COLUMNS)}")
        return {name: data[:, i] for i, name in enumerate(CSV_COLUMNS)}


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
            raise ValueError(f"singularity_threshold must be a finite number >= 0 m^2, got {self.singularity_threshold!r}")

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


@dataclass(frozen=True)
class MeasurementNoise:
    """Gaussian noise on the measured q and q', drawn once per control tick.

    Parameters
    ----------
    q_std : tuple of float, shape (2,)
        Standard deviation per joint angle [rad], >= 0.
    qd_std : tuple of float, shape (2,)
        Standard deviation per joint rate [rad/s], >= 0.
    seed : int
        Seed of the run's own generator, so a run is reproducible.
    """

    q_std: tuple[float, float] = (0.0, 0.0)
    qd_std: tuple[float, float] = (0.0, 0.0)
    seed: int = 0

    def __post_init__(self):
        for name in ("q_std", "qd_std"):
            value = np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (2,))
            if not np.all(np.isfinite(value)) or np.any(value < 0.0):
                raise ValueError(f"{name} must be two finite numbers >= 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(v) for v in value))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed must be a whole number >= 0, got {self.seed!r}")


@dataclass(frozen=True, eq=False)
class ControlLog:
    """The sampled-data loop as the controller saw it, one row per control tick.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Tick times [s].
    q, qd : ndarray, shape (K, 2)
        True joint state at the tick [rad], [rad/s].
    q_measured, qd_measured : ndarray, shape (K, 2)
        What the controller was given (true state plus noise) [rad], [rad/s].
    tau_demand : ndarray, shape (K, 2)
        The controller's output [N m].
    tau : ndarray, shape (K, 2)
        The torque held until the next tick, after saturation [N m].
    p, p_ref : ndarray, shape (K, 2)
        True tip position and reference at the tick [m].
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_measured: np.ndarray
    qd_measured: np.ndarray
    tau_demand: np.ndarray
    tau: np.ndarray
    p: np.ndarray
    p_ref: np.ndarray

    @property
    def e(self) -> np.ndarray:
        """True task error at the ticks, shape (K, 2) [m]."""
        return self.p_ref - self.p

    #: Columns of :meth:`to_csv`, in order (SI units, radians).
    CSV_COLUMNS = ("t", "q1", "q2", "qd1", "qd2", "q1_measured", "q2_measured", "qd1_measured", "qd2_measured",
                   "tau1_demand", "tau2_demand", "tau1", "tau2", "x", "y", "x_ref", "y_ref", "ex", "ey")  # fmt: skip

    def to_csv(self, path) -> None:
        """Write the controller's grid to ``path`` as CSV with the header :attr:`CSV_COLUMNS`."""
        table = np.column_stack([self.t, self.q, self.qd, self.q_measured, self.qd_measured, self.tau_demand,
                                 self.tau, self.p, self.p_ref, self.e])  # fmt: skip
        with open(path, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(self.CSV_COLUMNS)
            writer.writerows([[repr(float(v)) for v in row] for row in table])


def _saturate(tau, limit):
    return tau if limit is None else np.clip(tau, -limit, limit)


def _rk4_steps(rhs, t, y, h, n):
    """n classical RK4 steps of size h of y' = rhs(t, y) from (t, y); y shape (4,)."""
    for j in range(n):
        s = t + j * h
        k1 = rhs(s, y)
        k2 = rhs(s + 0.5 * h, y + 0.5 * h * k1)
        k3 = rhs(s + 0.5 * h, y + 0.5 * h * k2)
        k4 = rhs(s + h, y + h * k3)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y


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
) -> SimulationResult:
    """Simulate the closed loop B(q) q'' + C(q, q') q' + N(q) = tau.

    Continuous control (the default): tau = sat(controller(t, q, q')) at every
    instant, integrated by ``solve_ivp``. Sampled-data control
    (``control_rate`` set): the controller runs at the ticks k / rate on the
    (optionally noisy) measured state, its saturated output is held
    constant (zero-order hold) until the next tick, and the plant is
    integrated between ticks by fixed-step RK4 with steps of at most
    ``plant_step``, restarted at every tick and every output sample, so no
    step ever straddles a torque jump.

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

    Returns
    -------
    SimulationResult
        ``success`` is False if the run stopped at a singularity or the
        integrator failed; the samples up to that point are kept.

    Raises
    ------
    ValueError
        For a non-positive duration or rate, a bad initial state, an initial
        configuration already within the singularity threshold, a bad torque
        limit, or noise without a control rate.
    """
    if not isinstance(arm, RRArm):
        raise TypeError(f"arm must be an RRArm, got {type(arm).__name__}")
    if not callable(controller):
        raise TypeError("controller must be callable as controller(t, q, qd) -> tau")
    if reference is None:
        reference = getattr(controller, "reference", None)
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

    forward_dynamics = arm.forward_dynamics if plant_dynamics is None else plant_dynamics
    n_samples = int(math.floor(duration * output_rate + 1e-9)) + 1
    t_eval = np.arange(n_samples) / output_rate
    y0 = np.concatenate([q0, qd0])
    settings = {
        "duration": float(duration),
        "output_rate": float(output_rate),
        "singularity_threshold": float(singularity_threshold),
        "plant_dynamics": "RRArm.forward_dynamics" if plant_dynamics is None else repr(plant_dynamics),
        "torque_limit": None if limit is None else limit.tolist(),
        "control_rate": None if control_rate is None else float(control_rate),
        "noise": None if noise is None else {"q_std": list(noise.q_std), "qd_std": list(noise.qd_std), "seed": int(noise.seed)},
        # The error dynamics the controller designs, if it declares them (see
        # OperationalSpaceController.design), so a result can verify itself.
        "design": getattr(controller, "design", None),
    }
    control = None
    if control_rate is None and method == "RK4":
        step = DEFAULT_RK4_STEP if not math.isfinite(max_step) else float(max_step)
        t, y, _, status, message, _ = _integrate_sampled(
            controller, forward_dynamics, arm, reference, y0, duration, t_eval, limit, singularity_threshold,
            control_rate=None, noise=None, plant_step=step,
        )  # fmt: skip
        settings.update(method="RK4", step=step)
    elif control_rate is None:
        t, y, status, message, nfev = _integrate_continuous(
            controller, forward_dynamics, arm, y0, duration, t_eval, limit, singularity_threshold,
            method=method, rtol=rtol, atol=atol, max_step=max_step,
        )  # fmt: skip
        settings.update(method=method, rtol=float(rtol), atol=float(atol), max_step=float(max_step), nfev=nfev)
    else:
        t, y, tau_demand, status, message, control = _integrate_sampled(
            controller, forward_dynamics, arm, reference, y0, duration, t_eval, limit, singularity_threshold,
            control_rate=control_rate, noise=noise, plant_step=plant_step,
        )  # fmt: skip
        settings.update(method="zero-order hold + RK4", plant_step=float(plant_step))
    q, qd = y[:, :2], y[:, 2:]
    if control_rate is None:
        # Continuous control: the integrators do not return the torque, so the
        # (stateless) controller gives it again at each sample.
        tau_demand = np.array([controller(ti, qi, qdi) for ti, qi, qdi in zip(t, q, qd)]).reshape(-1, 2)
    tau = _saturate(tau_demand, limit)
    p_ref, pd_ref, pdd_ref = (np.asarray(a, dtype=float).reshape(-1, 2) for a in reference(t))
    return SimulationResult(
        t=t,
        q=q,
        qd=qd,
        tau=tau,
        p=arm.tip_position(q),
        pd=arm.tip_velocity(q, qd),
        p_ref=p_ref,
        pd_ref=pd_ref,
        pdd_ref=pdd_ref,
        det_j=arm.jacobian_det(q),
        success=status == "completed",
        status=status,
        message=message,
        settings=settings,
        tau_demand=tau_demand,
        control=control,
        arm=arm,
        reference=reference,
    )


def _singular_stop_message(t_stop, q_stop, threshold):
    q_deg = np.degrees(q_stop)
    return (
        f"stopped at t = {t_stop:.4f} s: |det J| fell to {threshold:g} m^2 at "
        f"q = ({q_deg[0]:.2f}, {q_deg[1]:.2f}) deg, near a singular configuration (q2 = 0 or 180 deg)"
    )


def _integrate_continuous(controller, forward_dynamics, arm, y0, duration, t_eval, limit, threshold, **options):
    def rhs(t, y):
        q, qd = y[:2], y[2:]
        return np.concatenate([qd, forward_dynamics(q, qd, _saturate(controller(t, q, qd), limit))])

    def near_singularity(t, y):
        return abs(arm.l1 * arm.l2 * math.sin(y[1])) - threshold

    near_singularity.terminal = True
    near_singularity.direction = -1
    sol = solve_ivp(rhs, (0.0, float(duration)), y0, t_eval=t_eval, events=near_singularity, **options)
    t, y = sol.t, sol.y.T
    if sol.status == 1:
        t_stop, y_stop = sol.t_events[0][0], sol.y_events[0][0]
        if t.size == 0 or t_stop > t[-1]:
            t, y = np.append(t, t_stop), np.vstack([y, y_stop])
        return t, y, "singularity", _singular_stop_message(t_stop, y_stop[:2], threshold), int(sol.nfev)
    if sol.status == 0:
        return t, y, "completed", f"reached t = {duration:g} s", int(sol.nfev)
    failed_at = sol.t[-1] if sol.t.size else 0.0
    return t, y, "integrator failure", f"integrator failed at t = {failed_at:g} s: {sol.message}", int(sol.nfev)


def _integrate_sampled(controller, forward_dynamics, arm, reference, y0, duration, t_eval, limit, threshold, *,
                       control_rate, noise, plant_step):  # fmt: skip
    # control_rate None: no ticks, the controller runs at every RK4 stage (method "RK4").
    n_ticks = 0 if control_rate is None else int(math.floor(duration * control_rate + 1e-9)) + 1
    ticks = np.arange(n_ticks) / control_rate if n_ticks else np.empty(0)
    # Every tick and every output sample starts a new stretch of RK4 steps.
    grid = np.union1d(ticks, t_eval)
    grid = grid[grid <= duration + 1e-12]
    tick_index = np.searchsorted(grid, ticks)
    is_output = np.isin(grid, t_eval)
    rng = np.random.default_rng(noise.seed) if noise is not None else None
    q_std = np.asarray(noise.q_std) if noise is not None else None
    qd_std = np.asarray(noise.qd_std) if noise is not None else None

    def continuous_rhs(s, state):
        u = _saturate(np.asarray(controller(s, state[:2], state[2:]), dtype=float), limit)
        return np.concatenate([state[2:], forward_dynamics(state[:2], state[2:], u)])

    def held_rhs(s, state):
        # `tau` is the torque held since the last tick (read when called).
        return np.concatenate([state[2:], forward_dynamics(state[:2], state[2:], tau)])

    rhs = continuous_rhs if control_rate is None else held_rhs
    log = {k: [] for k in ("t", "q_measured", "qd_measured", "tau_demand", "tau", "y")}
    t_out, y_out, demand_out = [], [], []
    y = y0.copy()
    tau_demand = tau = None
    next_tick = 0
    status, message = "completed", f"reached t = {duration:g} s"
    for i, t in enumerate(grid):
        if next_tick < n_ticks and tick_index[next_tick] == i:
            q_meas, qd_meas = y[:2].copy(), y[2:].copy()
            if rng is not None:
                q_meas += rng.normal(0.0, 1.0, 2) * q_std
                qd_meas += rng.normal(0.0, 1.0, 2) * qd_std
            tau_demand = np.asarray(controller(t, q_meas, qd_meas), dtype=float).reshape(2)
            tau = _saturate(tau_demand, limit)
            for key, value in (("t", t), ("q_measured", q_meas), ("qd_measured", qd_meas),
                               ("tau_demand", tau_demand), ("tau", tau), ("y", y.copy())):  # fmt: skip
                log[key].append(value)
            next_tick += 1
        if is_output[i]:
            t_out.append(t)
            y_out.append(y.copy())
            demand_out.append(tau_demand)
        if i + 1 == grid.size:
            break
        h_total = grid[i + 1] - t
        n = max(1, int(math.ceil(h_total / plant_step - 1e-9)))
        y_next = _rk4_steps(rhs, t, y, h_total / n, n)
        if not np.all(np.isfinite(y_next)):
            status, message = "integrator failure", f"the state became non-finite after t = {t:g} s"
            break
        if abs(arm.l1 * arm.l2 * math.sin(y_next[1])) <= threshold:
            t_stop = float(grid[i + 1])
            t_out.append(t_stop)
            y_out.append(y_next)
            demand_out.append(tau_demand)
            status, message = "singularity", _singular_stop_message(t_stop, y_next[:2], threshold)
            break
        y = y_next
    if control_rate is None:
        return np.array(t_out), np.array(y_out).reshape(-1, 4), None, status, message, None
    y_ticks = np.array(log["y"]).reshape(-1, 4)
    t_ticks = np.array(log["t"])
    control = ControlLog(
        t=t_ticks,
        q=y_ticks[:, :2],
        qd=y_ticks[:, 2:],
        q_measured=np.array(log["q_measured"]).reshape(-1, 2),
        qd_measured=np.array(log["qd_measured"]).reshape(-1, 2),
        tau_demand=np.array(log["tau_demand"]).reshape(-1, 2),
        tau=np.array(log["tau"]).reshape(-1, 2),
        p=arm.tip_position(y_ticks[:, :2]),
        p_ref=np.asarray(reference(t_ticks)[0], dtype=float).reshape(-1, 2),
    )
    return np.array(t_out), np.array(y_out).reshape(-1, 4), np.array(demand_out).reshape(-1, 2), status, message, control
