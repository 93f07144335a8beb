"""Kinds as rows: every controller, reference (and, later, environment) kind declared once, in one registry.

A :class:`Kind` holds everything that varies by kind: its name, title and
doc, then five sub-records named for what each is for: :class:`FileForm`
(the settings dataclass that validates itself, the keys a scenario file
gives it with units and one-line docs, its documented example),
:class:`Builder` (what the settings become and the features they imply),
:class:`Theory` (its checks, what it refuses up front, its contact closed
forms), :class:`Report` (its caption and ``metrics.json`` entry) and
:class:`Backends` (the commands that run it, the batch and explorer forms).
The scenario reader, the builders, the verdict, the report's titles, the
``--help`` text, the manual's table of keys, the JSON Schema, feature
detection and the path table are all derived from the rows
(:mod:`rrarm.kinds.controllers`, :mod:`rrarm.kinds.references`).

Adding a kind is one module for its law and one ``REGISTRY.add(Kind(...))``
call; nothing else compares against its name.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from .keys import Key, did_you_mean

__all__ = [
    "Kind",
    "FileForm",
    "Builder",
    "Theory",
    "ContactForce",
    "Report",
    "Backends",
    "KernelForm",
    "PlanarForm",
    "Registry",
    "RUN_COMMAND",
    "BATCH_COMMAND",
    "EXPLORER_COMMAND",
    "ALL_PATHS",
]

#: The commands of the three execution paths (:mod:`rrarm.studies.paths`).
RUN_COMMAND, BATCH_COMMAND, EXPLORER_COMMAND = "rrarm run", "rrarm sweep", "rrarm explore"
ALL_PATHS = frozenset({RUN_COMMAND, BATCH_COMMAND, EXPLORER_COMMAND})


@dataclass(frozen=True)
class KernelForm:
    """A kind's part of the compiled batch's loop for every kind (:mod:`rrarm.compiled.row_kernel`).

    Attributes
    ----------
    scalar : callable
        ``scalar() -> function``: the kind's compiled scalar function, a law of :mod:`rrarm.compiled.kernel_laws` or a
        reference of :mod:`rrarm.compiled.kernel_references` (whose docstring gives the row it reads), imported when
        a batch is assembled (they load Numba, which ``import rrarm`` does not).
    parameters : callable
        ``parameters(built) -> sequence of float``: that row, from the built controller or reference.
    states : int
        A law's state size (an adaptive law's nine estimates); 0 for a stateless law or a reference.
    initial_state : callable or None
        ``initial_state(model_rows, y0) -> ndarray (N, states)`` for a law with state, from the models' rows
        (N, 12, :data:`rrarm.compiled.kernel_arm.ARM_ROW`) and the arm's initial states (N, 4) [rad], [rad/s].
    switches : callable or None
        ``switches(built, duration) -> (times (m,), phases (m + 1,))`` for a law that switches at known instants
        (hybrid control's segments), from the controller bound to the run's walls.
    models_walls : bool
        Whether the law's row holds its model of the walls (built from the controller bound to each run's
        walls): a sweep of a wall's values then builds the law per run.
    elbow : int or None
        For a law on the joint reference: the entry of its row holding the elbow (+1 up, -1 down). The loop then
        computes the joint reference (inverse kinematics of the task reference) once per instant for the law to
        read beside the task reference (:data:`rrarm.compiled.kernel_arm.REFERENCE_WIDTH`).
    reads_coulomb_velocity : bool
        Whether the law reads the model's v_c whatever the arms' friction (an adaptive law's regressor has
        Coulomb terms): the loop then always hands it whole arm rows.
    variant : callable or None
        ``variant(rows) -> str``: for a law compiled in variants, the name of the function (beside ``scalar``'s)
        that a batch with these rows of parameters (N, width) runs: the exact inverse where no run is damped,
        as the vectorized kernel compiles it. None: ``scalar`` always.
    """

    scalar: Callable
    parameters: Callable
    states: int = 0
    initial_state: Callable | None = None
    switches: Callable | None = None
    models_walls: bool = False
    elbow: int | None = None
    reads_coulomb_velocity: bool = False
    variant: Callable | None = None

    @property
    def function(self) -> str:
        """``"module:function"`` of the scalar function, as the assembled batch imports it."""
        function = self.scalar()
        plain = getattr(function, "py_func", function)  # a Numba dispatcher's Python function
        return f"{plain.__module__}:{plain.__name__}"

    def function_for(self, rows) -> str:
        """``"module:function"`` that a batch with these rows of parameters, shape (N, width), runs."""
        if self.variant is None:
            return self.function
        return f"{self.function.split(':')[0]}:{self.variant(rows)}"


@dataclass(frozen=True)
class FileForm:
    """How a scenario file writes a kind: the settings its table fills and what the reader does with them.

    Attributes
    ----------
    settings : type
        A frozen dataclass of the kind's options that validates itself in ``__post_init__`` (Python construction
        obeys the same rules as a file), or ``dict`` for a kind whose builder takes the keys as they are.
    keys : tuple of Key
        The keys of the kind in its scenario table (beside ``type``), each setting a field of ``settings``.
    convert : callable or None
        ``convert(params) -> params``: the file's values to the settings' (a "direction" string to a flag).
    required : tuple of str
        Keys a file must give (no defaults); ``required_hint`` says where they come from.
    required_hint : str
    example : dict
        The kind's documented example: keys of its table beside ``type``, as TOML values, every one of its own keys
        that can be given together. The manual prints it, and a test runs every row's example through
        ``rrarm run`` and the library (``tests/test_every_kind.py``).
    vary : callable
        ``vary(settings, **changes) -> settings``: the settings with some keys' values changed, as a sweep varies
        them (by default :func:`dataclasses.replace`; a law given by ``wn`` and ``zeta`` keeps each axis's other
        gain).
    """

    settings: type
    keys: tuple[Key, ...] = ()
    convert: Callable | None = None
    required: tuple[str, ...] = ()
    required_hint: str = ""
    example: dict = dataclasses.field(default_factory=dict)
    vary: Callable = dataclasses.replace


@dataclass(frozen=True)
class PlanarForm:
    """A controller kind's law on an arm of 3 to 7 links (:mod:`rrarm.kinds.redundancy`), for ``rrarm run``.

    Attributes
    ----------
    build : callable
        ``build(settings, redundancy, *, arm_hat, reference, q0, duration, step) -> law``: the n-link law of
        :mod:`rrarm.control` (``settings`` the kind's, ``redundancy`` a
        :class:`~rrarm.kinds.redundancy.RedundancySettings`, ``arm_hat`` a :class:`rrarm.PlanarArm`, ``reference``
        the tip's, ``q0`` the start [rad], ``duration`` and ``step`` the run's [s]), whose verdict is
        :func:`rrarm.verify_planar`'s.
    check : callable
        ``check(settings, redundancy, *, arm_hat, reference) -> None``: what ``build`` would refuse, told before
        anything runs, by raising :class:`~rrarm.kinds.keys.FieldError` or ``ValueError`` whose message's first
        word is the field (a law built from a path is checked without computing the path).
    fixed_target : bool
        Whether the law regulates to a fixed target only (PD with gravity compensation): a scenario whose reference
        moves is refused naming ``[reference].type``.
    batch : bool
        Whether the law runs in the compiled n-link batch (:mod:`rrarm.compiled.planar_batch`: the redundant task
        law and sliding mode): a sweep's points then run there, many at once, instead of one per worker process.
    """

    build: Callable
    check: Callable
    fixed_target: bool = False
    batch: bool = False


@dataclass(frozen=True)
class Builder:
    """How a kind's settings become the object the simulation calls.

    Attributes
    ----------
    build : callable
        ``build(settings, **context) -> object``: the controller (``arm_hat``, ``reference``) or the reference
        (``arm``) the simulation calls.
    builds : type or None
        The class of what ``build`` returns when it is not ``settings`` itself (tells a built object's kind).
    recognizes : callable or None
        ``recognizes(built) -> bool`` where two kinds build one class (the adaptive laws' ``space``).
    features : callable or None
        ``features(settings) -> set of str``: the loop features the settings imply beyond the kind itself
        (per-axis gains, a damped singularity policy), names of :data:`rrarm.studies.paths.FEATURES`.
    sampled_control : bool
        Whether the kind runs under sampled-data control (a ``rate``); False for laws with integrated state.
    planar : PlanarForm or None
        The kind's law on an arm of 3 to 7 links; None: the kind runs on two links only, and a scenario of more
        is refused naming ``[controller].type``.
    """

    build: Callable
    builds: type | None = None
    recognizes: Callable | None = None
    features: Callable | None = None
    sampled_control: bool = True
    planar: PlanarForm | None = None


@dataclass(frozen=True)
class Theory:
    """What a kind's theory says of a run, and what it refuses before one.

    Attributes
    ----------
    summary : str
        The checks its theory supports, in a sentence (documentation; the checks themselves are ``checks``).
    checks : callable or None
        The kind's verdict rows, as its registry defines the call (:mod:`rrarm.kinds.controllers`), from the run's
        own record (:class:`rrarm.kinds.verdicts.RunRecord`): what the law's theory integrated beside the motion
        is the law's own (:meth:`rrarm.control.law.Law.theory_integrand`).
    tracking : bool
        Whether tracking is the run's specification (False: an identification data run, an interaction task).
    premise : callable or None
        ``premise(settings, environment) -> (key, message) or None``: why a scenario of this kind cannot run as
        given (a force loop beyond its stability limit), checked before anything runs.
    contact_force : callable or None
        ``contact_force(scenario, built, result) -> ContactForce or None``: what an interaction law's theory says
        the tip's force on the walls is at each sample (and its set-point), drawn against the measured one.
    contact_design : callable or None
        ``contact_design(built, wall) -> dict``: what the law's gains make of the contact with ``wall`` (its natural
        frequency and damping in contact, a force loop's Routh-Hurwitz margin), JSON-ready, for ``metrics.json``.
    """

    summary: str = ""
    checks: Callable | None = None
    tracking: bool = True
    premise: Callable | None = None
    contact_force: Callable | None = None
    contact_design: Callable | None = None


@dataclass(frozen=True, eq=False)
class ContactForce:
    """What an interaction law's theory says the tip's force on the walls is along a run, for its figure.

    Attributes
    ----------
    label : str
        The closed form in words ("f_inf, the rest the force loop comes to").
    values : ndarray, shape (N, 2)
        The force h_e [N] at every sample, as the measured one is.
    set_point : float or None
        f_d [N], the normal force the law is told to press with; None for a law without one.
    """

    label: str
    values: object
    set_point: float | None = None


@dataclass(frozen=True)
class Report:
    """How a built kind describes itself in figures and ``metrics.json``.

    Attributes
    ----------
    caption : callable or None
        ``caption(built) -> str``: the law's gains in a line, for figure captions (e.g. "wn = 5 rad/s, zeta = 1").
    describe : callable or None
        ``describe(built) -> dict``: the law's own settings, JSON-ready with units in the keys, for
        ``metrics.json``'s ``scenario.controller``.
    path : callable or None
        ``path(built) -> (points (M, 2) [m], label)``: the whole curve a reference's figures draw (a circle's
        full turn); None draws the path over the run.
    gains : callable or None
        ``gains(built) -> (kp, kd)``: the law's diagonal K_P and K_D (a number or one per axis, None where the law
        has none), for ``metrics.json``'s ``kp`` and ``kd``; None for a law with neither.
    """

    caption: Callable | None = None
    describe: Callable | None = None
    gains: Callable | None = None
    path: Callable | None = None


@dataclass(frozen=True)
class Backends:
    """Where a kind runs: the commands whose path runs it exactly, and the back-ends besides ``rrarm run``'s.

    Attributes
    ----------
    paths : frozenset of str
        The commands whose execution path runs the kind exactly (:data:`ALL_PATHS` for every path).
    vectorized : callable or None
        The exercise's vectorized kernel (:mod:`rrarm.compiled.kernel`, four runs per instruction), for a kind
        it runs: ``vectorized(controller_settings) -> dict`` of its arguments (the exercise's law), or
        ``vectorized(reference) -> dict`` (a circle, a fixed point). A scenario whose kinds both have it, without
        friction, runs there; any other batch runs on ``rows``.
    rows : KernelForm or None
        The kind in the compiled loop of every kind (:mod:`rrarm.compiled.row_kernel`); a kind with one is run
        by ``rrarm sweep``.
    explorer : callable or None
        ``explorer(built) -> dict``: the explorer page's configuration of the kind, where the page runs it.
    run_seconds_per_second : float
        A controller kind's cost in ``rrarm run`` [wall s per simulated s]: the simulation under continuous
        control in the default adaptive integrator, with its verdict, on the project's machine, for the time a
        command quotes where this machine has not yet run the kind (:mod:`rrarm.config.run_time`; measured by
        ``benchmarks/bench_estimates.py --rates`` over the kind's shipped scenarios).
    run_cost_factor : float
        A reference kind's cost in ``rrarm run`` against the circle's under the same law [1]: the adaptive
        integrator steps as the reference moves (a fixed point about a third, an excitation 1.8 times; the
        geometric mean over seven laws, ``benchmarks/bench_estimates.py --references``), for the time a command
        quotes where this machine has not yet run the combination (:mod:`rrarm.config.run_time`).
    """

    paths: frozenset = ALL_PATHS
    vectorized: Callable | None = None
    rows: KernelForm | None = None
    explorer: Callable | None = None
    run_seconds_per_second: float = 0.06
    run_cost_factor: float = 1.0


@dataclass(frozen=True)
class Kind:
    """One kind of a registry: a row with everything that varies by kind, in five sub-records.

    Attributes
    ----------
    name : str
        The ``type`` a scenario file writes, e.g. ``"sliding_mode"``.
    title : str
        What reports and captions call it.
    doc : str
        One or two sentences: the law or the curve, with the textbook's section.
    noun : str
        What a refusal calls the kind ("the sliding-mode controller"); default "the TITLE SECTION".
    file : FileForm
        How a scenario file writes it: settings, keys, required keys, the documented example.
    builder : Builder
        How the settings become the object the simulation calls, and the features they imply.
    theory : Theory
        Its checks, whether tracking is its specification, what it refuses up front, its contact closed forms.
    report : Report
        How a built one describes itself in captions and ``metrics.json``.
    backends : Backends
        The commands that run it and the batch and explorer back-ends, each by name.
    """

    name: str
    title: str
    doc: str
    file: FileForm
    builder: Builder
    noun: str = ""
    theory: Theory = dataclasses.field(default_factory=Theory)
    report: Report = dataclasses.field(default_factory=Report)
    backends: Backends = dataclasses.field(default_factory=Backends)

    def implied_features(self, settings) -> set[str]:
        """The features a kind's settings imply beyond the kind itself."""
        features = self.builder.features
        return set(features(settings)) if features is not None else set()

    def made(self, obj) -> bool:
        """True if ``obj`` is what this kind's builder makes."""
        builder = self.builder
        return type(obj) is (builder.builds or self.file.settings) and (
            builder.recognizes is None or builder.recognizes(obj)
        )

    def key(self, name: str) -> Key | None:
        """The kind's key declaration called ``name``, or None."""
        return next((k for k in self.file.keys if k.name == name), None)

    @property
    def keys(self) -> tuple[Key, ...]:
        """The kind's key declarations (:attr:`FileForm.keys`), as every table of keys reads them."""
        return self.file.keys

    @property
    def key_names(self) -> tuple[str, ...]:
        """The kind's keys as a file writes them, in declaration order."""
        return tuple(k.name for k in self.file.keys)


class Registry:
    """The kinds of one scenario table (``[controller]``, ``[reference]``), in declaration order.

    Parameters
    ----------
    section : str
        The table whose ``type`` picks the kind, e.g. ``"controller"``.
    default : str
        The kind taken when the table gives no ``type``.
    """

    def __init__(self, section: str, default: str):
        self.section = section
        self.default = default
        self._kinds: dict[str, Kind] = {}

    def add(self, kind: Kind) -> Kind:
        """Register a kind; a name used twice is a programming error."""
        if kind.name in self._kinds:
            raise ValueError(f"{self.section} kind {kind.name!r} is registered twice")
        self._kinds[kind.name] = kind
        return kind

    def __getitem__(self, name: str) -> Kind:
        try:
            return self._kinds[name]
        except KeyError:
            raise ValueError(
                f"type must be one of {', '.join(repr(n) for n in self._kinds)}, got {name!r}"
                f"{did_you_mean(name, self._kinds)}"
            ) from None

    def __contains__(self, name) -> bool:
        return name in self._kinds

    def __iter__(self):
        return iter(self._kinds.values())

    def __len__(self) -> int:
        return len(self._kinds)

    @property
    def names(self) -> tuple[str, ...]:
        """Every kind's name, in declaration order."""
        return tuple(self._kinds)

    def kinds_with_key(self, key: str) -> tuple[str, ...]:
        """The kinds that take ``key``."""
        return tuple(k.name for k in self if k.key(key) is not None)
