"""Many closed-loop runs in one call: fixed-step RK4 over a batch, compiled with Numba when present.

Each run is the exercise's loop, the plant ``B q'' + C q' + N = tau`` under
the operational-space feedback-linearizing controller with its own model of
the arm, tracking a circle or a fixed point, from its own initial state,
with optional torque limits, an optional zero-order hold with measurement
noise, and any singularity policy. Every parameter may differ per run:
pass arrays of length N, or scalars that apply to all. With ``kinds``
(:class:`KernelKinds`) the runs are any registered controller and reference
kind instead, joint friction included, on the loop assembled from the kinds'
rows (:mod:`rrarm.compiled.row_kernel`).

The integration is classical RK4 with a fixed step ``step``; the controller
is evaluated at every RK4 stage (continuous control) or, with
``control_rate``, at the ticks only, its output held between them (the ticks
must fall on steps). The same scheme runs one run as
``rrarm.simulate(..., method="RK4", max_step=step)`` or with
``control_rate=...``, which the conformance tests compare with the batch
run by run.

This module checks the arguments, packs them into the kernel's parameter
matrix and returns the runs' samples (:class:`BatchSamples`); the loop
itself is :mod:`rrarm.compiled.kernel`, compiled by Numba (SIMD across runs,
parallel over blocks of runs, cached on disk so later processes do not
recompile). Without Numba the same code runs in plain Python: correct, and
much slower. :func:`rrarm.simulate_batch` measures the samples with the
one metrics module (:mod:`rrarm.analysis.batch`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..control.controllers import DEFAULT_KD, DEFAULT_KP
from ..control.references import Circle
from ..model.arm import ARM_PARAMETERS, FRICTION_PARAMETERS, RIGID_BODY_PARAMETERS, RRArm
from ..sim.jit import NUMBA_AVAILABLE
from .kernel import KERNEL_ROWS, run_kernel
from ..sim.limits import batch_size_problem
from ..sim.loop import DEFAULT_FIXED_STEP, DEFAULT_OUTPUT_RATE, DEFAULT_SINGULARITY_THRESHOLD, STATUSES
from ..sim.noise import FORCE_COUNTER_OFFSET, MAX_SEED, NORMALS_PER_TICK, standard_normals
from ..sim.trig import SINCOS_MAX_ARGUMENT

__all__ = [
    "run_batch",
    "BatchSamples",
    "KernelKinds",
    "NUMBA_AVAILABLE",
    "ARM_FIELDS",
    "KINDS_ARM_FIELDS",
    "DEFAULT_BATCH_STEP",
    "BatchWalls",
    "BatchContact",
    "initial_contact",
]

#: The batch's RK4 step unless a sweep says otherwise [s].
DEFAULT_BATCH_STEP = DEFAULT_FIXED_STEP
#: The exercise's circle, whose parameters are the batch's defaults.
_CIRCLE = Circle()

#: The arm's parameters that ``plant`` and ``model`` may override per run on the vectorized kernel. It has no
#: joint friction (its tanh would be a libm call in the vectorized loop): friction runs with ``kinds``.
ARM_FIELDS = RIGID_BODY_PARAMETERS
#: The same on the loop of every kind (``kinds``): every parameter of the arm, friction included.
KINDS_ARM_FIELDS = ARM_PARAMETERS


@dataclass(frozen=True, eq=False)
class KernelKinds:
    """A batch's controller and reference kinds on the loop assembled from the kinds' rows (:mod:`.row_kernel`).

    Attributes
    ----------
    law, reference : str
        ``"module:function"`` of this batch's law and reference (:attr:`rrarm.kinds.registry.KernelForm.function`).
    law_parameters, reference_parameters : ndarray, shape (N, wc), (N, wr)
        Each run's rows of the two functions.
    states : int
        The law's state size (0: stateless).
    elbow : int or None
        The law's row entry holding its elbow, for a law on the joint reference
        (:attr:`rrarm.kinds.registry.KernelForm.elbow`).
    reads_coulomb_velocity : bool
        :attr:`rrarm.kinds.registry.KernelForm.reads_coulomb_velocity`.
    initial_state : callable or None
        ``initial_state(model_rows (N, 12), y0 (N, 4)) -> (N, states)`` (:class:`rrarm.kinds.registry.KernelForm`).
    damping, damping_band : ndarray, shape (N,)
        Each run's singularity policy (lambda_max 0: none), for the metrics.
    """

    law: str
    reference: str
    law_parameters: np.ndarray
    reference_parameters: np.ndarray
    states: int = 0
    elbow: int | None = None
    reads_coulomb_velocity: bool = False
    initial_state: Callable | None = None
    damping: np.ndarray | None = None
    damping_band: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class BatchWalls:
    """A batch's walls, for the loop with walls (:mod:`rrarm.compiled.contact_loop`).

    Attributes
    ----------
    rows : ndarray, shape (N, n_walls * WALL_WIDTH)
        Each run's walls (:func:`rrarm.compiled.kernel_walls.wall_rows`).
    switches : ndarray, shape (N, m), or None
        The instants each run's law switches at [s] (hybrid control's segments), +inf past a run's last.
    phases : ndarray, shape (N, m + 1), or None
        The law's phase before the first switch and after each (1: force control along the wall's normal).
    force_std : ndarray, shape (2,) or (N, 2)
        The force sensor's noise deviations [N] (x, y), under sampled-data control.
    capacity : int
        Contact events recorded per run; a run with more stops as an integrator failure, saying so.
    """

    rows: np.ndarray
    switches: np.ndarray | None = None
    phases: np.ndarray | None = None
    force_std: object = 0.0
    capacity: int = 256


# Which of run_contact_rows's outputs hold the runs on their second axis (the demands, sin and cos q2: (2, N, K)),
# and which are the states at the samples, (1, 1, .) unless kept; the others hold them on their first.
_RUNS_SECOND, _SAMPLE_STATES = (3, 4), (5, 6, 7)
#: Contact events a run's record may grow to (a run with more is run again with a longer record, up to this).
MAX_EVENT_CAPACITY = 2**20
#: Events the records of the runs taken again hold together (16 bytes each): the chunk they are run in.
MAX_EVENT_ENTRIES = 2**22
#: Contact events a batch records per run unless told otherwise.
DEFAULT_EVENT_CAPACITY = BatchWalls.__dataclass_fields__["capacity"].default


def initial_contact(walls: np.ndarray, P: np.ndarray, Y0: np.ndarray) -> np.ndarray:
    """Each run's walls holding the tip at t = 0, 1 or 0, shape (N, n_walls)
    (:meth:`rrarm.model.environment.Environment.initial_contact`, on each run's plant).

    Parameters
    ----------
    walls : ndarray, shape (N, n_walls * WALL_WIDTH)
    P : ndarray, shape (N, >= 2)
        The plants' rows (l1, l2 first) [m].
    Y0 : ndarray, shape (N, >= 4)
        The initial states (q, q') [rad], [rad/s].
    """
    from ..model.environment import WALL_LAW_ROWS
    from .kernel_walls import WALL_WIDTH

    l1, l2 = P[:, 0], P[:, 1]
    q1, q2, w1, w2 = Y0[:, 0], Y0[:, 1], Y0[:, 2], Y0[:, 3]
    px = l1 * np.cos(q1) + l2 * np.cos(q1 + q2)
    py = l1 * np.sin(q1) + l2 * np.sin(q1 + q2)
    vx = (-l1 * np.sin(q1) - l2 * np.sin(q1 + q2)) * w1 - l2 * np.sin(q1 + q2) * w2
    vy = (l1 * np.cos(q1) + l2 * np.cos(q1 + q2)) * w1 + l2 * np.cos(q1 + q2) * w2
    n_walls = walls.shape[1] // WALL_WIDTH
    out = np.zeros((walls.shape[0], n_walls))
    for i in range(n_walls):
        x, y, nx, ny, k, c, _, _, hunt = walls[:, i * WALL_WIDTH : (i + 1) * WALL_WIDTH].T
        delta = (x - px) * nx + (y - py) * ny
        rate = -(vx * nx + vy * ny)
        # Each wall's own force law (rrarm.model.environment.WALL_LAW_ROWS), as Wall.starts_in_contact reads it.
        force = np.where(
            hunt > 0.5,
            WALL_LAW_ROWS["hunt_crossley"].normal_force(k, c, delta, rate),
            WALL_LAW_ROWS["kelvin_voigt"].normal_force(k, c, delta, rate),
        )
        out[:, i] = (delta > 0.0) & (force > 0.0)
    return out


@dataclass(frozen=True, eq=False)
class BatchSamples:
    """N runs' output samples and outcomes, and the per-run parameters the metrics need.

    Attributes
    ----------
    grid : ndarray, shape (K_out,)
        The output grid [s]: 0, 1 / output_rate, ..., duration.
    t : ndarray, shape (N, K_out + 1)
        Each run's sample times [s]: the output grid, then one sample at the
        stop time of a run that stopped at a singularity; NaN after a run's last.
    error_norm : ndarray, shape (N, K)
        |e| [m].
    tau_demand : ndarray, shape (2, N, K)
        The controller's demand in force per joint [N m].
    trig_q2 : ndarray, shape (2, N, K)
        sin q2 and cos q2, what the singularity metrics need.
    q, qd : ndarray, shape (N, K, 2) or None
        Joint angles [rad] and rates [rad/s], when ``keep_samples`` was set.
    status : ndarray of str, shape (N,)
        "completed", "singularity" or "diverged".
    t_stop : ndarray, shape (N,)
        Where a run stopped [s]; NaN for completed runs.
    q_final, qd_final : ndarray, shape (N, 2)
        Where each run ended (a diverged run: its last good state).
    plant_lengths, model_lengths : ndarray, shape (N, 2)
    torque_limit : ndarray, shape (N, 2)
        inf where none.
    damping, damping_band : ndarray, shape (N,)
        The singularity policy per run: lambda_max 0 is "stop"; band inf is constant damping.
    settings : dict
        The batch's step, duration, rates, and whether the kernel was compiled.
    controller_state : ndarray, shape (N, K, nz) or None
        The law's state at the samples (an adaptive law's estimates), when ``keep_samples`` was set.
    """

    grid: np.ndarray
    t: np.ndarray
    error_norm: np.ndarray
    tau_demand: np.ndarray
    trig_q2: np.ndarray
    q: np.ndarray | None
    qd: np.ndarray | None
    status: np.ndarray
    t_stop: np.ndarray
    q_final: np.ndarray
    qd_final: np.ndarray
    plant_lengths: np.ndarray
    model_lengths: np.ndarray
    torque_limit: np.ndarray
    damping: np.ndarray
    damping_band: np.ndarray
    settings: dict
    controller_state: np.ndarray | None = None
    contact: "BatchContact | None" = None


@dataclass(frozen=True, eq=False)
class BatchContact:
    """What the walls did in a batch's runs: each run's initial phase and its contact events.

    Attributes
    ----------
    initial : ndarray of bool, shape (N, n_walls)
        Each wall's phase at t = 0.
    event_times : tuple of ndarray
        Run by run, each onset and loss [s], in time order (an array of the run's own length).
    event_codes : tuple of ndarray
        Run by run, +(wall + 1) for an onset, -(wall + 1) for a loss.
    failure : ndarray of str, shape (N,)
        Why a run stopped as an integrator failure ("" for none).
    """

    initial: np.ndarray
    event_times: tuple
    event_codes: tuple
    failure: np.ndarray

    def events(self, i: int) -> list[tuple[float, int, str]]:
        """Run ``i``'s events as (t [s], wall, "onset" or "loss"), as a single run's trajectory lists them."""
        return [
            (float(t), int(abs(code)) - 1, "onset" if code > 0 else "loss")
            for t, code in zip(self.event_times[i], self.event_codes[i])
        ]


def _param_rows(arm: RRArm, overrides: dict, n: int, what: str, names=ARM_FIELDS) -> np.ndarray:
    nominal = [getattr(arm, name) for name in names]
    if not overrides:  # the arm itself, already checked by RRArm
        return np.tile(nominal, (n, 1))
    rows = np.empty((n, len(names)))
    friction = sorted(set(overrides) & set(FRICTION_PARAMETERS) - set(names))
    if friction:
        raise ValueError(
            f"{what}: joint friction ({friction[0]}) is not run by the vectorized kernel of the "
            "exercise's law; pass kinds= (the loop of every kind) to run it"
        )
    unknown = sorted(set(overrides) - set(names))
    if unknown:
        raise ValueError(f"{what}: unknown arm parameter {unknown[0]!r}; choose from {', '.join(names)}")
    for j, name in enumerate(names):
        value = np.asarray(overrides.get(name, nominal[j]), dtype=float)
        if value.ndim > 1 or (value.ndim == 1 and value.shape[0] not in (1, n)):
            raise ValueError(f"{what}[{name!r}] must be a number or an array of length {n}, got shape {value.shape}")
        rows[:, j] = value
    if not np.all(np.isfinite(rows)) or np.any(rows[:, [0, 1, 4, 5]] <= 0) or np.any(rows[:, [6, 7, 8]] < 0):
        raise ValueError(f"{what}: lengths and masses must be > 0, inertias and g >= 0 (some run breaks this)")
    if np.any(rows[:, 2] > rows[:, 0]) or np.any(rows[:, 3] > rows[:, 1]) or np.any(rows[:, 2:4] < 0):
        raise ValueError(f"{what}: every centre of mass must lie on its link, 0 <= r_i <= l_i")
    if len(names) > len(ARM_FIELDS) and (np.any(rows[:, 9:13] < 0) or not np.all(rows[:, 13] > 0)):
        raise ValueError(f"{what}: friction coefficients must be >= 0 and coulomb_velocity > 0 (some run breaks this)")
    return rows


def _column(value, n, name, width=None):
    """``value`` as shape (n,) or, with ``width`` 2, (n, 2).

    For a per-axis quantity (width 2) a 1-D array of length 2 is always the
    two axes, (x, y) or (joint 1, joint 2); another 1-D length is one value
    per run for both axes; give shape (N, 2) for both per run and per axis.
    """
    if np.ndim(value) == 0:  # the common case, a scalar for every run: no broadcasting machinery
        return np.full((n,) if width is None else (n, width), float(value))
    a = np.asarray(value, dtype=float)
    if width is None:
        target = (n,)
    else:
        target = (n, width)
        if a.ndim == 1 and a.shape[0] != width:
            a = a[:, None]
    try:
        return np.broadcast_to(a, target).astype(float).copy()
    except ValueError:
        raise ValueError(f"{name} must broadcast to shape {target}, got shape {np.shape(value)}") from None


def _lumped(rows: np.ndarray) -> np.ndarray:
    """alpha, beta, delta, (m1 r1 + m2 l1) g, m2 r2 g of parameter rows (N, 9) -> shape (5, N)."""
    l1, _, r1, r2, m1, m2, iz1, iz2, g = rows.T  # the order of ARM_FIELDS
    return np.stack(
        [
            iz1 + iz2 + m1 * r1 * r1 + m2 * (l1 * l1 + r2 * r2),
            m2 * l1 * r2,
            iz2 + m2 * r2 * r2,
            (m1 * r1 + m2 * l1) * g,
            m2 * r2 * g,
        ]
    )


def _kernel_parameters(P, M, G, R, L, D, S, step):
    """The kernel's parameter matrix, shape (len(KERNEL_ROWS), N), from the checked per-run arrays."""
    with np.errstate(over="ignore", invalid="ignore"):
        lumped = {"plant": _lumped(P), "model": _lumped(M)}
    for what, values in lumped.items():
        if not np.isfinite(values).all():
            raise ValueError(
                f"{what}: the dynamic parameters (alpha, beta, delta, gravity terms) overflow for some run"
            )
    half = 0.5 * step * R[:, 3]
    K = np.vstack(
        [P[:, :2].T, lumped["plant"], M[:, :2].T, lumped["model"], G.T, R.T, L.T, D.T, S.T, np.cos(half), np.sin(half)]
    )
    assert K.shape[0] == len(KERNEL_ROWS)
    return np.ascontiguousarray(K)


def _rows(values, n) -> np.ndarray:
    """A kind's parameter rows, shape (n, width): one row for every run, or one per run."""
    a = np.atleast_2d(np.asarray(values, dtype=float))
    if a.shape[0] not in (1, n):
        raise ValueError(f"a kind's parameters must have 1 or {n} rows, got {a.shape[0]}")
    return np.broadcast_to(a, (n, a.shape[1]))


def _whole_steps(period, step, what):
    count = int(round(period / step))
    if count < 1 or abs(count * step - period) > 1e-9 * max(1.0, period):
        raise ValueError(f"{what} must be a whole number of steps of {step:g} s")
    return count


def run_batch(
    arm: RRArm,
    q0,
    qd0,
    duration: float,
    *,
    n_runs: int | None = None,
    plant: dict | None = None,
    model: dict | None = None,
    kp=DEFAULT_KP,
    kd=DEFAULT_KD,
    center=_CIRCLE.center,
    radius=_CIRCLE.radius,
    omega=_CIRCLE.omega,
    phase=_CIRCLE.phase,
    torque_limit=np.inf,
    damping=0.0,
    damping_band=np.inf,
    step: float = DEFAULT_BATCH_STEP,
    control_rate: float | None = None,
    q_std=0.0,
    qd_std=0.0,
    noise_seed=0,
    output_rate: float = DEFAULT_OUTPUT_RATE,
    singularity_threshold: float = DEFAULT_SINGULARITY_THRESHOLD,
    keep_samples: bool = False,
    kinds: KernelKinds | None = None,
    walls: BatchWalls | None = None,
) -> BatchSamples:
    """Simulate N runs of the operational-space loop, each with its own parameters; see :func:`rrarm.simulate_batch`.

    With ``kinds``, the runs' controller and reference are those kinds' (any registered kind, the law's
    state integrated with the arm, joint friction in ``plant`` and ``model``) on the loop assembled from the
    rows, and ``kp`` to ``phase``, ``damping`` and ``damping_band`` are not used. With ``walls`` as well
    (:class:`BatchWalls`), the plant is pressed by each run's walls, every contact onset and loss located inside
    its step (:mod:`rrarm.compiled.contact_loop`), and ``BatchSamples.contact`` has the events.

    Returns
    -------
    BatchSamples
    """
    sizes = [np.shape(v)[0] for v in (q0, qd0, center) if np.ndim(v) == 2]
    sizes += [np.size(v) for v in (radius, omega, phase, damping, damping_band, noise_seed) if np.ndim(v) == 1]
    per_axis = (kp, kd, torque_limit, q_std, qd_std)  # a 1-D array of length 2 is the two axes, not two runs
    sizes += [np.shape(v)[0] for v in per_axis if np.ndim(v) == 2 or (np.ndim(v) == 1 and np.size(v) != 2)]
    sizes += [np.size(v) for d in (plant or {}, model or {}) for v in d.values() if np.ndim(v) == 1]
    if n_runs is not None:
        sizes.append(int(n_runs))
    n = max(sizes) if sizes else 1
    if any(s not in (1, n) for s in sizes):
        raise ValueError(f"per-run arguments have different lengths {sorted(set(sizes))}; give them all length N")
    if not (duration > 0 and step > 0):
        raise ValueError(f"duration ({duration!r} s) and step ({step!r} s) must be > 0")
    n_steps = _whole_steps(duration, step, f"duration ({duration!r} s)")
    stride = _whole_steps(1.0 / output_rate, step, f"the output period 1/{output_rate:g} s")
    hold_every = (
        0
        if control_rate is None
        else _whole_steps(1.0 / control_rate, step, f"the control period 1/{control_rate:g} s")
    )
    ticks = n_steps // hold_every + 1 if hold_every else 0
    problem = batch_size_problem(n, n_steps // stride + 2, noise_per_run=NORMALS_PER_TICK * ticks)
    if problem is not None:
        raise ValueError(problem)

    if walls is not None and kinds is None:
        raise ValueError("walls run on the loop of every kind: pass kinds= as well")
    contact_record = None
    if kinds is None and arm.has_friction:
        raise ValueError(
            "the arm has joint friction (fv1, fv2, fc1, fc2), which the vectorized kernel of the "
            "exercise's law does not run; pass kinds= (the loop of every kind) to run it"
        )
    names = ARM_FIELDS if kinds is None else KINDS_ARM_FIELDS
    P = _param_rows(arm, plant or {}, n, "plant", names)
    M = _param_rows(arm, model or {}, n, "model", names)
    Y0 = np.column_stack([_column(q0, n, "q0", 2), _column(qd0, n, "qd0", 2)])
    L = _column(torque_limit, n, "torque_limit", 2)
    if np.any(L <= 0) or np.any(np.isnan(L)):
        raise ValueError("torque_limit must be > 0 N m (inf for none)")
    S = np.column_stack([_column(q_std, n, "q_std", 2), _column(qd_std, n, "qd_std", 2)])
    if not np.all(np.isfinite(S)) or np.any(S < 0):
        raise ValueError("q_std and qd_std must be finite and >= 0")
    noisy = bool(np.any(S > 0))
    if noisy and control_rate is None:
        raise ValueError("measurement noise needs sampled-data control: set control_rate (one draw per tick)")
    seeds = np.broadcast_to(np.asarray(noise_seed), (n,))
    # int64 and uint64 hold only valid seeds once >= 0; a larger Python int arrives as an object array.
    if seeds.dtype.kind not in "iu" or (seeds.dtype.kind == "i" and np.any(seeds < 0)):
        raise ValueError(f"noise_seed must be whole numbers from 0 to {MAX_SEED}, got {noise_seed!r}")
    if np.any(np.abs(Y0[:, :2]) >= 1e3):
        raise ValueError(
            "|q0| must stay below 1000 rad (the kernel's sine and cosine are accurate to 1 ulp only there)"
        )
    noise = None
    if noisy:
        # The same standard normals a single run draws from its seed (rrarm.sim.noise), scaled in the kernel.
        counters = np.arange(NORMALS_PER_TICK * (n_steps // hold_every + 1), dtype=np.uint64)
        noise = np.stack([standard_normals(np.uint64(int(s)), counters) for s in seeds])
    z = None
    if kinds is None:
        G = np.column_stack([_column(kp, n, "kp", 2), _column(kd, n, "kd", 2)])
        if np.any(G <= 0) or not np.all(np.isfinite(G)):
            raise ValueError("kp and kd must be finite and > 0 for every run")
        R = np.column_stack(
            [
                _column(center, n, "center", 2),
                _column(radius, n, "radius"),
                _column(omega, n, "omega"),
                _column(phase, n, "phase"),
            ]
        )
        if not np.all(np.isfinite(R)) or np.any(R[:, 2] < 0):
            raise ValueError("center, omega and phase must be finite, radius finite and >= 0 (0: a fixed point)")
        D = np.column_stack([_column(damping, n, "damping"), _column(damping_band, n, "damping_band")])
        if not np.all(np.isfinite(D[:, 0])) or np.any(D[:, 0] < 0) or not np.all(D[:, 1] > 0):
            raise ValueError("damping must be finite and >= 0 m, damping_band > 0 m (inf: damping everywhere)")
        if np.any(np.abs(R[:, 3]) * duration + np.abs(R[:, 4]) >= SINCOS_MAX_ARGUMENT):
            raise ValueError(
                f"|omega| * duration + |phase| must stay below {SINCOS_MAX_ARGUMENT:g} rad (the kernel's"
                " sine and cosine are accurate to 1 ulp only there)"
            )
        K = _kernel_parameters(P, M, G, R, L, D, S, step)
        final_state, stats, errors, demands, trig_q2, angles, rates = run_kernel(
            K,
            np.ascontiguousarray(Y0.T),
            noise,
            n_steps,
            float(step),
            hold_every,
            stride,
            float(singularity_threshold),
            keep_samples,
            damped=bool(np.any(D[:, 0] > 0)),
        )
        damping_rows = D
    else:
        from .kernel_arm import FC1, FC2, arm_rows
        from .kernel_walls import WALL_WIDTH
        from .row_kernel import LoopKinds, assemble, run_rows

        if kinds.states and control_rate is not None:
            raise ValueError(
                "a law with state (an adaptive law's estimates) runs under continuous control only: drop control_rate"
            )
        plant_rows, model_rows = arm_rows(P), arm_rows(M)
        if not (np.isfinite(plant_rows).all() and np.isfinite(model_rows).all()):
            raise ValueError(
                "plant or model: the dynamic parameters (alpha, beta, delta, gravity terms) overflow for some run"
            )
        z0 = kinds.initial_state(model_rows, Y0) if kinds.states else np.empty((n, 0))
        C, R = _rows(kinds.law_parameters, n), _rows(kinds.reference_parameters, n)
        # The module of this combination of kinds: its law and reference inlined into the loop (compiled once per
        # combination, then cached on disk: rrarm.compiled.row_kernel).
        plant_coulomb = bool(np.any(plant_rows[:, FC1 : FC2 + 1] != 0.0))
        model_coulomb = kinds.reads_coulomb_velocity or bool(np.any(model_rows[:, FC1 : FC2 + 1] != 0.0))
        module = assemble(
            LoopKinds(
                kinds.law,
                kinds.reference,
                kinds.states,
                kinds.elbow,
                C.shape[1],
                R.shape[1],
                plant_coulomb,
                model_coulomb,
                0 if walls is None else _rows(walls.rows, n).shape[1] // WALL_WIDTH,
            ),
            "rows" if walls is None else "contact",
        )
        loop = (np.column_stack([Y0, z0]), noise, n_steps, step, hold_every, stride, singularity_threshold)
        if walls is None:
            final_state, stats, errors, demands, trig_q2, angles, rates, z = run_rows(
                module, kinds.states, C, R, plant_rows, model_rows, np.column_stack([L, S]), *loop, keep_samples
            )
        else:
            common = (module, kinds.states, C, R, plant_rows, model_rows)
            stats, contact_record, outputs = _run_against_walls(
                walls, common, loop, L, S, P, Y0, seeds, control_rate, n, n_steps, hold_every, keep_samples
            )
            final_state, errors, demands, trig_q2, angles, rates, z = outputs
        damping_rows = np.column_stack(
            [
                np.zeros(n) if kinds.damping is None else _column(kinds.damping, n, "damping"),
                np.full(n, np.inf) if kinds.damping_band is None else _column(kinds.damping_band, n, "damping_band"),
            ]
        )
    n_samples = stats[:, 1].astype(int)
    status = np.array(STATUSES)[stats[:, 0].astype(int)]
    t_stop = stats[:, 2].copy()
    columns = np.arange(errors.shape[1])
    grid = columns * (stride * step)
    t = np.where(columns[None, :] < n_samples[:, None], grid[None, :], np.nan)
    stopped_sample = (status == "singularity")[:, None] & (columns[None, :] == n_samples[:, None] - 1)
    t = np.where(stopped_sample, t_stop[:, None], t)
    return BatchSamples(
        grid=grid[:-1],
        t=t,
        error_norm=errors,
        tau_demand=demands,
        trig_q2=trig_q2,
        q=angles if keep_samples else None,
        qd=rates if keep_samples else None,
        status=status,
        t_stop=t_stop,
        q_final=final_state[:, :2],
        qd_final=final_state[:, 2:],
        plant_lengths=P[:, :2].copy(),
        model_lengths=M[:, :2].copy(),
        torque_limit=L,
        damping=damping_rows[:, 0].copy(),
        damping_band=damping_rows[:, 1].copy(),
        settings={
            "n_runs": n,
            "step": step,
            "duration": duration,
            "control_rate": control_rate,
            "output_rate": output_rate,
            "compiled": NUMBA_AVAILABLE,
            "kernel": "vectorized" if kinds is None else ("rows" if walls is None else "contact"),
        },
        controller_state=z if keep_samples and z is not None and z.shape[-1] > 0 else None,
        contact=contact_record,
    )


def _run_against_walls(walls, common, loop, L, S, P, Y0, seeds, control_rate, n, n_steps, hold_every, keep):
    """The runs on the loop with walls: (stats, BatchContact, the outputs :func:`run_rows` returns but stats)."""
    from .contact_loop import FAILURE_CHATTER, FAILURE_EVENTS
    from .kernel_walls import WALL_WIDTH
    from .row_kernel import run_contact_rows

    rows = _rows(walls.rows, n)
    if rows.shape[1] == 0 or rows.shape[1] % WALL_WIDTH:
        raise ValueError(f"walls.rows must hold {WALL_WIDTH} numbers per wall, got {rows.shape[1]}")
    force_std = _column(walls.force_std, n, "force_std", 2)
    if not np.all(np.isfinite(force_std)) or np.any(force_std < 0):
        raise ValueError("force_std must be finite and >= 0 N")
    force_noise = None
    if np.any(force_std > 0):
        if control_rate is None:
            raise ValueError("force sensor noise needs sampled-data control: set control_rate (one draw per tick)")
        ticks = n_steps // hold_every + 1
        counters = np.uint64(FORCE_COUNTER_OFFSET) + np.arange(2 * ticks, dtype=np.uint64)
        force_noise = np.stack([standard_normals(np.uint64(int(s)), counters) for s in seeds])
    switches = np.full((n, 1), np.inf) if walls.switches is None else _rows(walls.switches, n)
    phases = np.zeros((n, switches.shape[1] + 1)) if walls.phases is None else _rows(walls.phases, n)
    if phases.shape[1] != switches.shape[1] + 1:
        raise ValueError("walls.phases must have one more column than walls.switches")
    initial = initial_contact(rows, P, Y0)
    lim = np.column_stack([L, S, force_std])
    module, states, C, R, P_rows, M_rows = common
    Y0z, noise, *settings = loop
    per_run = [C, R, P_rows, M_rows, lim, Y0z, noise, rows, initial, force_noise, switches, phases]

    def run(runs, capacity):
        a = [None if v is None else np.ascontiguousarray(v[runs]) for v in per_run]
        return run_contact_rows(module, states, *a[:6], a[6], *settings, keep, *a[7:], capacity)

    capacity = int(walls.capacity)
    outputs = list(run(slice(None), capacity))
    stats = outputs[1]
    times = [row[: int(count)] for row, count in zip(outputs[8], stats[:, 3])]
    codes = [row[: int(count)] for row, count in zip(outputs[9], stats[:, 3])]
    # A run with more events than the record holds is run again with a longer one (a tip bouncing for a long
    # run), so that no run stops on the batch's account where `rrarm run` goes on; past the longest, it says so.
    # The runs again are taken in chunks whose records hold at most MAX_EVENT_ENTRIES events together.
    while capacity < MAX_EVENT_CAPACITY:
        over = np.flatnonzero(stats[:, 4] == FAILURE_EVENTS)
        if over.size == 0:
            break
        capacity = min(16 * capacity, MAX_EVENT_CAPACITY)
        size = max(1, MAX_EVENT_ENTRIES // capacity)
        for chunk in (over[a : a + size] for a in range(0, over.size, size)):
            again = run(chunk, capacity)
            for k, value in enumerate(again[:8]):
                if k in _RUNS_SECOND:
                    outputs[k][:, chunk] = value
                elif k not in _SAMPLE_STATES or keep:
                    outputs[k][chunk] = value
            for j, i in enumerate(chunk):
                count = int(again[1][j, 3])
                times[i], codes[i] = again[8][j, :count].copy(), again[9][j, :count].copy()
    outputs[8], outputs[9] = tuple(times), tuple(codes)
    final_state, stats, errors, demands, trig_q2, angles, rates, z, times, codes = outputs
    reasons = {
        FAILURE_CHATTER: "a wall's contact chatters: onset and loss many times at one instant",
        FAILURE_EVENTS: f"more than {capacity:,} contact events in one run",
    }
    failure = np.array([reasons.get(float(r), "") for r in stats[:, 4]])
    record = BatchContact(initial.astype(bool), times, codes, failure)
    return stats, record, (final_state, errors, demands, trig_q2, angles, rates, z)
