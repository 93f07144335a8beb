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
INTEGRATION_METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")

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
        Joint torques commanded at each sample [N m].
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
) -> SimulationResult:
    """Simulate the closed loop B(q) q'' + C(q, q') q' + N(q) = controller(t, q, q').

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
        Tolerances of ``solve_ivp``. The defaults keep the exercise's task
        error within about 1e-10 m of the closed-form solution.
    method : str
        A ``solve_ivp`` method name.
    max_step : float
        Largest integrator step [s].
    singularity_threshold : float
        The run stops when |det J(q)| falls to this value [m^2].
    plant_dynamics : callable, optional
        ``plant_dynamics(q, qd, tau) -> qdd`` to integrate instead of
        ``arm.forward_dynamics``, e.g. another engine's forward dynamics of
        the same arm; ``arm`` still gives the kinematics that are recorded.

    Returns
    -------
    SimulationResult
        ``success`` is False if the run stopped at a singularity or the
        integrator failed; the samples up to that point are kept.

    Raises
    ------
    ValueError
        For a non-positive duration or rate, a bad initial state, or an
        initial configuration already within the singularity threshold.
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
    det0 = float(arm.jacobian_det(q0))
    if abs(det0) <= singularity_threshold:
        raise ValueError(
            f"initial configuration q0 = {q0.tolist()} rad is singular: |det J| = {abs(det0):.3g} m^2 "
            f"<= threshold {singularity_threshold:g}; move q2 away from 0 and pi"
        )

    forward_dynamics = arm.forward_dynamics if plant_dynamics is None else plant_dynamics

    def rhs(t, y):
        q, qd = y[:2], y[2:]
        tau = controller(t, q, qd)
        return np.concatenate([qd, forward_dynamics(q, qd, tau)])

    def near_singularity(t, y):
        return abs(arm.l1 * arm.l2 * math.sin(y[1])) - singularity_threshold

    near_singularity.terminal = True
    near_singularity.direction = -1

    n_samples = int(math.floor(duration * output_rate + 1e-9)) + 1
    t_eval = np.arange(n_samples) / output_rate
    sol = solve_ivp(
        rhs,
        (0.0, float(duration)),
        np.concatenate([q0, qd0]),
        method=method,
        t_eval=t_eval,
        events=near_singularity,
        rtol=rtol,
        atol=atol,
        max_step=max_step,
    )
    t, y = sol.t, sol.y.T
    if sol.status == 1:
        t_stop, y_stop = sol.t_events[0][0], sol.y_events[0][0]
        if t.size == 0 or t_stop > t[-1]:
            t, y = np.append(t, t_stop), np.vstack([y, y_stop])
        q_stop = np.degrees(y_stop[:2])
        status = "singularity"
        message = (
            f"stopped at t = {t_stop:.4f} s: |det J| fell to {singularity_threshold:g} m^2 at "
            f"q = ({q_stop[0]:.2f}, {q_stop[1]:.2f}) deg, near a singular configuration (q2 = 0 or 180 deg)"
        )
    elif sol.status == 0:
        status, message = "completed", f"reached t = {duration:g} s"
    else:
        status, message = "integrator failure", f"integrator failed at t = {sol.t[-1] if sol.t.size else 0.0:g} s: {sol.message}"

    q, qd = y[:, :2], y[:, 2:]
    tau = np.array([controller(ti, qi, qdi) for ti, qi, qdi in zip(t, q, qd)]).reshape(-1, 2)
    p_ref, pd_ref, pdd_ref = (np.asarray(a, dtype=float).reshape(-1, 2) for a in reference(t))
    settings = {
        "duration": float(duration),
        "output_rate": float(output_rate),
        "rtol": float(rtol),
        "atol": float(atol),
        "method": method,
        "max_step": float(max_step),
        "singularity_threshold": float(singularity_threshold),
        "plant_dynamics": "RRArm.forward_dynamics" if plant_dynamics is None else repr(plant_dynamics),
        "nfev": int(sol.nfev),
    }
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
    )
