"""The record of one closed-loop run: :class:`SimulationResult`, and the controller's grid, :class:`ControlLog`.

Both are time-major (shape ``(N, 2)`` per quantity) and hold their data
only; saving to CSV belongs to them, plotting does not (the display hooks
import the display layer lazily, so the numerics never load matplotlib).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..control.error_dynamics import ErrorDesign
from ..control.singularity import SingularityPolicy
from ..model.arm import RRArm
from .noise import MeasurementNoise

__all__ = [
    "SimulationResult",
    "RunSettings",
    "ControlLog",
    "CSV_COLUMNS",
    "RESULT_ARCHIVE_SCHEMA",
    "BATCH_SIMULATOR",
    "write_csv",
]

#: :attr:`RunSettings.simulated_by` of a run read out of a compiled batch (:func:`rrarm.simulate_batch`).
BATCH_SIMULATOR = "rrarm.simulate_batch"

#: The schema of :meth:`SimulationResult.to_npz`'s archive.
RESULT_ARCHIVE_SCHEMA = "rrarm.result/1"
#: The result's arrays an archive holds (each may be absent where the result has None).
_ARRAYS = (
    "t",
    "q",
    "qd",
    "tau",
    "p",
    "pd",
    "p_ref",
    "pd_ref",
    "pdd_ref",
    "det_j",
    "tau_demand",
    "controller_state",
    "integrals",
)
#: RunSettings' fields that are plain numbers or strings (the others are objects the loader rebuilds).
_PLAIN_SETTINGS = (
    "duration_s",
    "output_rate_hz",
    "singularity_threshold_m2",
    "method",
    "step_s",
    "rtol",
    "atol",
    "max_step_s",
    "function_evaluations",
    "torque_limit_n_m",
    "control_rate_hz",
    "theory_integrals",
    "plant_dynamics",
    "simulated_by",
)

#: Columns of the time-series CSV, in order (SI units, radians).
CSV_COLUMNS = (
    "t",
    "q1",
    "q2",
    "qd1",
    "qd2",
    "tau1",
    "tau2",
    "x",
    "y",
    "x_ref",
    "y_ref",
    "xd",
    "yd",
    "xd_ref",
    "yd_ref",
    "ex",
    "ey",
)


#: What may follow :data:`CSV_COLUMNS`: a controller's state (``alpha_hat``, the admittance's ``xt``) and a
#: run's contact columns
#: (:attr:`rrarm.sim.contact.ContactLog.column_names`).
_EXTRA_COLUMN = re.compile(r"\w+_hat|force_error_integral|[xy]t|[xy]t_rate|hx|hy|(penetration|force_n|contact)_\d+")


@dataclass(frozen=True)
class RunSettings:
    """How a run was made: its length, the loop's conditions, the integrator, and what the controller designs.

    Attributes
    ----------
    duration_s : float
        The run's length [s] (it may have stopped earlier).
    output_rate_hz : float
        Rate of the output samples [Hz].
    singularity_threshold_m2 : float
        |det J| at which the run stops [m^2]; 0 never stops.
    method : str
        A ``solve_ivp`` method, "RK4" (controller at every stage) or
        "zero-order hold + RK4" (sampled-data control).
    step_s : float or None
        The fixed RK4 step (its largest value between ticks under sampled control) [s].
    rtol, atol, max_step_s : float or None
        The adaptive integrator's options.
    function_evaluations : int or None
        Right-hand side evaluations of the adaptive integrator.
    torque_limit_n_m : tuple of float, shape (2,), or None
    control_rate_hz : float or None
    noise : MeasurementNoise or None
    design : ErrorDesign or None
        The error dynamics the controller imposes, if it declares them.
    singularity_policy : SingularityPolicy or None
        The controller's policy, if it declares one.
    model : RRArm or None
        The controller's model of the arm, if it declares one.
    theory_integrals : bool
        Whether ``integrals`` are what the controller's theory integrates (its ``theory_integrand``), not an
        integrand the caller passed.
    plant_dynamics : str
        What gave q'': ``RRArm.forward_dynamics`` or another engine's.
    simulated_by : str
        What made the run: ``rrarm.simulate``, or :data:`BATCH_SIMULATOR` for a run read out of a compiled batch
        (which integrates the loop only, nothing a law's theory integrates beside it).
    """

    duration_s: float
    output_rate_hz: float
    singularity_threshold_m2: float
    method: str
    step_s: float | None = None
    rtol: float | None = None
    atol: float | None = None
    max_step_s: float | None = None
    function_evaluations: int | None = None
    torque_limit_n_m: tuple[float, float] | None = None
    control_rate_hz: float | None = None
    noise: MeasurementNoise | None = None
    design: ErrorDesign | None = None
    singularity_policy: SingularityPolicy | None = None
    model: RRArm | None = None
    theory_integrals: bool = False
    plant_dynamics: str = "RRArm.forward_dynamics"
    simulated_by: str = "rrarm.simulate"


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
    settings : RunSettings
        The options that produced the run, and solver statistics.
    tau_demand : ndarray, shape (N, 2)
        What the controller asked for, before saturation [N m].
    control : ControlLog or None
        The controller's own grid under sampled-data control, else None.
    arm : RRArm or None
        The plant that was simulated.
    reference : callable or None
        The reference that was tracked.
    controller_state : ndarray, shape (N, nz), or None
        The controller's own state at the samples (an adaptive law's estimates), if it has one.
    controller_state_names : tuple of str
        A name per column of ``controller_state`` (``alpha_hat``, ...); also the CSV's extra columns.
    integrals : ndarray, shape (N, m), or None
        The integrals of :func:`rrarm.simulate`'s ``integrand`` from 0 to each sample.
    contact : ContactLog or None
        What the walls did (a run with an environment): the contact events, and at each sample the force the tip
        exerts, each wall's penetration, force and phase; also the CSV's last columns.
    controller : callable or None
        The control law as it was given to :func:`rrarm.simulate` (before binding it to walls or a sensor):
        with ``arm``, ``reference`` and ``settings``, what :func:`rrarm.verify` judges the run by.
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
    settings: RunSettings
    tau_demand: np.ndarray | None = None
    control: ControlLog | None = None
    arm: RRArm | None = None
    reference: object = None
    controller_state: np.ndarray | None = None
    controller_state_names: tuple = ()
    integrals: np.ndarray | None = None
    contact: object = None
    controller: object = None

    # Display hooks for notebooks. They import the display layer lazily: the
    # numerics never load matplotlib unless a result is actually shown.
    def _repr_html_(self) -> str:
        # The verdict shown is rrarm.verify's, the one `rrarm run` writes (a display hook may reach up lazily).
        from ..kinds.verdicts import verify
        from ..viz.notebook import result_html

        return result_html(self, verify(self))

    def animate(self, **options):
        """An animation of the run that plays inline in a notebook.

        Parameters
        ----------
        **options
            ``fps``, ``speed``, ``width_px``, ``height_px``, ``trace``, ``title``
            as in :func:`rrarm.viz.animation.render_animation`.

        Returns
        -------
        rrarm.viz.notebook.InlineAnimation
            Displays as an HTML5 video; ``.save(path)`` writes the MP4.
        """
        from ..viz.notebook import InlineAnimation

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

    @property
    def columns(self) -> tuple[str, ...]:
        """The CSV's columns: :data:`rrarm.sim.result.CSV_COLUMNS`, then the controller's state (``alpha_hat``, ...) if any."""
        contact = self.contact.column_names if self.contact is not None else ()
        return CSV_COLUMNS + tuple(self.controller_state_names) + contact

    def table(self) -> np.ndarray:
        """The samples as one array whose columns are :attr:`columns`.

        Returns
        -------
        ndarray, shape (N, 17 + nz + nc)
            nz the controller's state, nc the contact columns (2 + 3 per wall).
        """
        parts = [self.t, self.q, self.qd, self.tau, self.p, self.p_ref, self.pd, self.pd_ref, self.e]
        if self.controller_state is not None:
            parts.append(self.controller_state)
        if self.contact is not None:
            parts.append(self.contact.table())
        return np.column_stack(parts)

    def to_csv(self, path) -> None:
        """Write the samples as CSV with the header :attr:`columns`.

        Values are written with 17 significant digits, so reading them back
        gives the same doubles.

        Parameters
        ----------
        path : str or path-like
            The file to write (replaced if it exists).
        """
        write_csv(path, self.columns, self.table())

    @staticmethod
    def read_csv(path) -> dict[str, np.ndarray]:
        """Read a CSV written by :meth:`to_csv`.

        Parameters
        ----------
        path : str or path-like
            A ``timeseries.csv``.

        Returns
        -------
        dict of str to ndarray
            Each column by its header name, shape (N,), SI units.

        Raises
        ------
        ValueError
            The header is not rrarm's time-series header.
        """
        data = np.loadtxt(Path(path), delimiter=",", skiprows=1, ndmin=2)
        with open(path, newline="") as f:
            header = next(csv.reader(f))
        extra = header[len(CSV_COLUMNS) :]
        if tuple(header[: len(CSV_COLUMNS)]) != CSV_COLUMNS or not all(_EXTRA_COLUMN.fullmatch(name) for name in extra):
            raise ValueError(
                f"{path}: header {header} is not the rrarm time-series header {list(CSV_COLUMNS)} "
                "(then any controller state, *_hat, and contact columns)"
            )
        return {name: data[:, i] for i, name in enumerate(header)}

    def to_npz(self, path) -> None:
        """Write every array of the run, bit for bit, with its outcome and plain settings, as a NumPy archive.

        What the CSV rounds or leaves out (the reference's acceleration, det J, the torque demanded before
        saturation, the theory's integrals, the controller's grid, the contact events) is kept, so
        :meth:`from_npz` gives back a run that verifies as this one did. The objects a run refers to (arm,
        reference, controller, walls, noise) are not stored: the loader rebuilds them from the scenario.

        Parameters
        ----------
        path : str or path-like
            The file to write, conventionally ``result.npz``.
        """
        arrays = {name: getattr(self, name) for name in _ARRAYS if getattr(self, name) is not None}
        if self.control is not None:
            for f in dataclasses.fields(self.control):
                value = getattr(self.control, f.name)
                if value is not None:
                    arrays[f"control_{f.name}"] = value
        if self.contact is not None:
            log = self.contact
            for name in ("contact", "penetration", "normal_force", "exerted_force"):
                arrays[f"contact_{name}"] = getattr(log, name)
            arrays["contact_event_t"] = np.array([e.t for e in log.events], dtype=float)
            arrays["contact_event_wall"] = np.array([e.wall for e in log.events], dtype=np.int64)
            arrays["contact_event_onset"] = np.array([e.kind == "onset" for e in log.events], dtype=bool)
        record = {
            "schema": RESULT_ARCHIVE_SCHEMA,
            "success": bool(self.success),
            "status": self.status,
            "message": self.message,
            "controller_state_names": list(self.controller_state_names),
            "settings": {name: getattr(self.settings, name) for name in _PLAIN_SETTINGS},
        }
        np.savez_compressed(path, record=np.array(json.dumps(record)), **arrays)

    @staticmethod
    def from_npz(path, *, arm, reference, controller, environment=None, noise=None) -> "SimulationResult":
        """Read a run written by :meth:`to_npz`, joined again to the objects it refers to.

        Parameters
        ----------
        path : str or path-like
            A ``result.npz``.
        arm : RRArm
            The plant that was simulated (a scenario's ``plant``).
        reference : callable
            The reference that was tracked.
        controller : callable
            The control law as :func:`rrarm.simulate` was given it, rebuilt from the scenario; its declared
            ``design``, ``policy`` and ``arm_hat`` complete the settings, as :func:`rrarm.simulate` records them.
        environment : Environment, optional
            The walls (a run with contact).
        noise : MeasurementNoise, optional
            The sensors' noise.

        Returns
        -------
        SimulationResult

        Raises
        ------
        ValueError
            Not an archive of this schema, or one of a run with walls read without them.
        """
        from .contact import ContactEvent, ContactLog

        with np.load(Path(path), allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
        record = json.loads(str(arrays.pop("record")))
        if record.get("schema") != RESULT_ARCHIVE_SCHEMA:
            raise ValueError(
                f"{path}: not a run archive of schema {RESULT_ARCHIVE_SCHEMA} (got {record.get('schema')!r})"
            )
        plain = dict(record["settings"])
        if plain["torque_limit_n_m"] is not None:
            plain["torque_limit_n_m"] = tuple(plain["torque_limit_n_m"])
        settings = RunSettings(
            **plain,
            noise=noise,
            design=getattr(controller, "design", None),
            singularity_policy=getattr(controller, "policy", None),
            model=getattr(controller, "arm_hat", None),
        )
        control = None
        if "control_t" in arrays:
            names = [f.name for f in dataclasses.fields(ControlLog)]
            control = ControlLog(**{n: arrays.pop(f"control_{n}") for n in names if f"control_{n}" in arrays})
        contact = None
        if "contact_contact" in arrays:
            if environment is None:
                raise ValueError(f"{path}: the run had walls; give its environment to read it")
            kinds = np.where(arrays.pop("contact_event_onset"), "onset", "loss")
            events = tuple(
                ContactEvent(float(t), int(w), str(k))
                for t, w, k in zip(arrays.pop("contact_event_t"), arrays.pop("contact_event_wall"), kinds)
            )
            contact = ContactLog(
                environment,
                events,
                *(arrays.pop(f"contact_{n}") for n in ("contact", "penetration", "normal_force", "exerted_force")),
            )
        return SimulationResult(
            **{name: arrays.get(name) for name in _ARRAYS},
            success=record["success"],
            status=record["status"],
            message=record["message"],
            settings=settings,
            control=control,
            arm=arm,
            reference=reference,
            controller_state_names=tuple(record["controller_state_names"]),
            contact=contact,
            controller=controller,
        )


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
    h_measured : ndarray, shape (K, 2), or None
        What the force sensor read at the tick (the walls' force plus its noise) [N]; None without walls.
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
    h_measured: np.ndarray | None = None

    @property
    def e(self) -> np.ndarray:
        """True task error at the ticks, shape (K, 2) [m]."""
        return self.p_ref - self.p

    #: Columns of :meth:`to_csv`, in order (SI units, radians).
    CSV_COLUMNS = (
        "t",
        "q1",
        "q2",
        "qd1",
        "qd2",
        "q1_measured",
        "q2_measured",
        "qd1_measured",
        "qd2_measured",
        "tau1_demand",
        "tau2_demand",
        "tau1",
        "tau2",
        "x",
        "y",
        "x_ref",
        "y_ref",
        "ex",
        "ey",
    )

    @property
    def columns(self) -> tuple[str, ...]:
        """The CSV's columns: :attr:`CSV_COLUMNS`, then ``hx_measured``, ``hy_measured`` with walls."""
        return self.CSV_COLUMNS + (() if self.h_measured is None else ("hx_measured", "hy_measured"))

    def to_csv(self, path) -> None:
        """Write the controller's grid as CSV with the header :attr:`CSV_COLUMNS` (then ``hx_measured``,
        ``hy_measured`` with walls).

        Parameters
        ----------
        path : str or path-like
            The file to write (replaced if it exists).
        """
        parts = [
            self.t,
            self.q,
            self.qd,
            self.q_measured,
            self.qd_measured,
            self.tau_demand,
            self.tau,
            self.p,
            self.p_ref,
            self.e,
        ]
        if self.h_measured is not None:  # a run with walls: the force sensor's reading too
            parts = [*parts, self.h_measured]
        write_csv(path, self.columns, np.column_stack(parts))


def write_csv(path, header, table: np.ndarray, *, rows_per_write: int = 4096) -> None:
    """Write ``table`` under ``header``, each value as its repr (reads back as the same double), a block at a time."""
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        for start in range(0, table.shape[0], rows_per_write):
            writer.writerows([[repr(v) for v in row] for row in table[start : start + rows_per_write].tolist()])
