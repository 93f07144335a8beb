"""Kinds as rows: every controller, reference (and, later, environment) kind declared once, in one registry.

A :class:`Kind` holds everything that varies by kind: its name and title,
a frozen settings dataclass that validates itself, the keys a scenario file
gives it (with units and one-line docs), the builder that turns settings
into the object the simulation calls, the features it implies, the
execution paths that run it and the checks its theory supports. The
scenario reader, the builders, the verdict, the report's titles, the
``--help`` text, the manual's table of keys, the JSON Schema, feature
detection and the path table are all derived from the rows
(:mod:`rrarm.kinds.controllers`, :mod:`rrarm.kinds.references`).

Adding a kind is one module for its law and one ``REGISTRY.add(Kind(...))``
call; nothing else compares against its name.
"""

from __future__ import annotations

from collections.abc import Callable
import dataclasses
from dataclasses import dataclass

from .keys import Key

__all__ = ["Kind", "Backends", "KernelForm", "Registry", "RUN_COMMAND", "BATCH_COMMAND", "EXPLORER_COMMAND", "ALL_PATHS"]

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
        ``initial_state(model_base_parameters) -> ndarray (N, states)`` from the models' base parameters
        (N, 9), for a law with state.
    """

    scalar: Callable
    parameters: Callable
    states: int = 0
    initial_state: Callable | None = None

    @property
    def function(self) -> str:
        """``"module:function"`` of the scalar function, as the assembled batch imports it."""
        function = self.scalar()
        plain = getattr(function, "py_func", function)  # a Numba dispatcher's Python function
        return f"{plain.__module__}:{plain.__name__}"


@dataclass(frozen=True)
class Backends:
    """The back-ends that run a kind besides ``rrarm run``'s reference path, each by the name of what it is.

    Attributes
    ----------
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
    """

    vectorized: Callable | None = None
    rows: KernelForm | None = None
    explorer: Callable | None = None


@dataclass(frozen=True)
class Kind:
    """One kind of a registry: a row with everything that varies by kind.

    Attributes
    ----------
    name : str
        The ``type`` a scenario file writes, e.g. ``"sliding_mode"``.
    title : str
        What reports and captions call it.
    doc : str
        One or two sentences: the law or the curve, with the textbook's section.
    settings : type
        A frozen dataclass of the kind's options that validates itself in ``__post_init__``
        (Python construction obeys the same rules as a file).
    keys : tuple of Key
        The keys of the kind in its scenario table (beside ``type``), each setting a field of ``settings``.
    build : callable
        ``build(settings, **context) -> object``: the controller (``arm_hat``, ``reference``) or the
        reference (``arm``) the simulation calls.
    paths : frozenset of str
        The commands whose execution path runs the kind exactly (:data:`ALL_PATHS` for every path).
    features : callable or None
        ``features(settings) -> set of str``: the loop features the settings imply beyond the kind itself
        (per-axis gains, a damped singularity policy), names of :data:`rrarm.studies.paths.FEATURES`.
    theory : str
        The checks its theory supports, in a sentence (documentation; the checks themselves are ``checks``).
    checks : callable or None
        The kind's verdict rows, as its registry defines the call (:mod:`rrarm.kinds.controllers`), from the
        run's own record (:class:`rrarm.kinds.verdicts.RunRecord`): what the law's theory integrated beside the
        motion is the law's own (:meth:`rrarm.control.law.Law.theory_integrand`).
    caption : callable or None
        ``caption(built) -> str``: the law's gains in a line, for figure captions (e.g. "wn = 5 rad/s, zeta = 1").
    describe : callable or None
        ``describe(built) -> dict``: the law's own settings, JSON-ready with units in the keys, for
        ``metrics.json``'s ``scenario.controller``.
    builds : type or None
        The class of what ``build`` returns when it is not ``settings`` itself (tells a built object's kind).
    recognizes : callable or None
        ``recognizes(built) -> bool`` where two kinds build one class (the adaptive laws' ``space``).
    noun : str
        What a refusal calls the kind ("the sliding-mode controller"); default "the TITLE SECTION".
    sampled_control : bool
        Whether the kind runs under sampled-data control (a ``rate``); False for laws with integrated state.
    tracking : bool
        Whether tracking is the run's specification (False: an identification data run).
    convert : callable or None
        ``convert(params) -> params``: the file's values to the settings' (a "direction" string to a flag).
    required : tuple of str
        Keys a file must give (no defaults), and ``required_hint`` says where they come from.
    required_hint : str
    backends : Backends
        Where the kind runs besides ``rrarm run``'s reference path, each back-end by name (none by default).
    contact_theory : callable or None
        ``contact_theory(scenario, built, result) -> (label, values (N, 2)) or None``: what an interaction law's
        theory says the tip's force on the walls is at each sample, drawn against the measured one.
    contact_design : callable or None
        ``contact_design(built, wall) -> dict``: what the law's gains make of the contact with ``wall`` (its natural
        frequency and damping in contact, a force loop's Routh-Hurwitz margin), JSON-ready, for ``metrics.json``.
    premise : callable or None
        ``premise(settings, environment) -> (key, message) or None``: why a scenario of this kind cannot run as
        given (a force loop beyond its stability limit), checked before anything runs.
    example : dict
        The kind's documented example: keys of its table beside ``type``, as TOML values, every one of its
        own keys that can be given together. The manual prints it, and a test runs every row's example
        through ``rrarm run`` and the library (``tests/test_every_kind.py``).
    """

    name: str
    title: str
    doc: str
    settings: type
    keys: tuple[Key, ...]
    build: Callable
    paths: frozenset = ALL_PATHS
    features: Callable | None = None
    theory: str = ""
    checks: Callable | None = None
    caption: Callable | None = None
    describe: Callable | None = None
    builds: type | None = None
    recognizes: Callable | None = None
    noun: str = ""
    sampled_control: bool = True
    tracking: bool = True
    convert: Callable | None = None
    required: tuple = ()
    required_hint: str = ""
    contact_theory: Callable | None = None
    contact_design: Callable | None = None
    premise: Callable | None = None
    backends: "Backends" = dataclasses.field(default_factory=lambda: Backends())
    example: dict = dataclasses.field(default_factory=dict)

    def implied_features(self, settings) -> set[str]:
        """The features a kind's settings imply beyond the kind itself."""
        return set(self.features(settings)) if self.features is not None else set()

    def made(self, obj) -> bool:
        """True if ``obj`` is what this kind's builder makes."""
        return type(obj) is (self.builds or self.settings) and (self.recognizes is None or self.recognizes(obj))

    def key(self, name: str) -> Key | None:
        """The kind's key declaration called ``name``, or None."""
        return next((k for k in self.keys if k.name == name), None)

    @property
    def key_names(self) -> tuple[str, ...]:
        """The kind's keys as a file writes them, in declaration order."""
        return tuple(k.name for k in self.keys)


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
            raise ValueError(f"type must be one of {', '.join(repr(n) for n in self._kinds)}, got {name!r}") from None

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
