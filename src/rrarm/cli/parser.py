"""The ``rrarm`` command's argument parser, as a table: one :class:`Command` row per subcommand.

Each row holds the subcommand's name, its handler (:mod:`rrarm.cli.commands`), its help and description and
its options (:class:`Option`, the arguments of :meth:`argparse.ArgumentParser.add_argument`; :class:`Exclusive`
for options that exclude each other); :func:`build_parser` only walks the table. The help texts of the formats
come from the declared keys (:mod:`rrarm.config.scenario_format`, :mod:`rrarm.config.sweep_format`), never
written here.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass, field
import math

from . import commands

__all__ = ["Option", "Exclusive", "Command", "command_table", "build_parser"]


_DESCRIPTION = """\
rrarm: operational-space feedback-linearizing control of a planar RR arm
tracking a moving circle (Siciliano et al.), with a verdict against the
designed error dynamics e'' + K_D e' + K_P e = 0."""


def _run_epilog() -> str:
    # The format comes from the kinds' rows and the declared keys (rrarm.config.scenario_format), never written here.
    from ..config.scenario_format import help_text

    return (
        help_text() + "\n\nWrites into DIR: timeseries.csv, metrics.json, the figures, animation.mp4/.gif, and "
        "report.html, one self-contained page with all of them.\n"
        "Exit status: 0 PASS, 1 FAIL (or a write error), 2 bad input (nothing written), 3 an internal error (a bug "
        "in rrarm; the message names the file holding its traceback)."
    )


def _sweep_epilog() -> str:
    from ..studies.identification_sweep import IDENTIFY_KEYS
    from ..config.sweep_format import GRID_KEYS, MONTE_CARLO_KEYS, SWEEP_KEYS

    def names(keys):
        return ", ".join(k.name + (f" ({k.unit})" if k.unit else "") for k in keys if k.type != "table")

    grid = [k for k in GRID_KEYS if not k.name.startswith(("model_", "plant_"))]
    return (
        "A sweep file (`rrarm schema sweep` prints its JSON Schema):\n"
        f"  top level        {names(SWEEP_KEYS)}; base is required\n"
        f"  [grid]           lists of values of {names(grid)}, model_<p>, plant_<p> (relative errors)\n"
        f"  [monte_carlo]    {names(MONTE_CARLO_KEYS)}; [monte_carlo.model_relative] and .plant_relative: "
        "p = half-width x draws uniformly in [1 - x, 1 + x] times nominal; [monte_carlo.uniform]: key = "
        "[low, high] draws a key of the base's kinds uniformly\n"
        f"  [identify]       {names(IDENTIFY_KEYS)}: identify each run from its controller log (estimates, "
        "standard errors, z-scores)\n"
        "A grid varies the keys of the base's own controller and reference kinds; kp, kd take the unit of "
        "the base's kind.\n"
        "The base scenario may use what the batch runs (its kinds' rows say which); a feature it does not run "
        "is refused, naming the key. A base with [[environment.walls]] runs on the batch's loop with walls "
        "(each contact onset and loss located inside its step), each run judged as `rrarm run` judges it, and "
        "wall_* vary its one wall. A base of 3 to 7 links ([[arm.links]]) takes a [grid] of its kinds' keys and of "
        "[controller.redundancy]'s numbers (k0, null_damping, clik_gain, clik_damping) and of the model's link errors "
        "(model_mass, model_inertia, ...: every link), or [monte_carlo] draws (model_relative: mass, inertia, com, "
        "fv, fc, each link drawn on its own; uniform: those keys), each point a whole run judged as `rrarm run` "
        "judges it: the task law's and sliding mode's in the compiled n-link batch, the others' side by side on the cores. Too big a "
        "sweep is refused with its estimate.\n"
        "Exit status: 0 written, 1 a write error, 2 bad input (nothing written)."
    )


def _whole_number_at_least_one(text: str) -> int:
    """argparse type: an int >= 1, else a usage error naming the value."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


@dataclass(frozen=True)
class Option:
    """One argument of a subcommand: the flags (or the positional's name) and ``add_argument``'s keywords."""

    flags: tuple[str, ...]
    settings: dict

    def __init__(self, *flags: str, **settings):
        object.__setattr__(self, "flags", flags)
        object.__setattr__(self, "settings", settings)

    def add_to(self, parser) -> None:
        parser.add_argument(*self.flags, **self.settings)


@dataclass(frozen=True)
class Exclusive:
    """Options of which a command line may give one (``add_mutually_exclusive_group``)."""

    options: tuple[Option, ...]

    def __init__(self, *options: Option):
        object.__setattr__(self, "options", options)

    def add_to(self, parser) -> None:
        group = parser.add_mutually_exclusive_group()
        for option in self.options:
            option.add_to(group)


@dataclass(frozen=True)
class Command:
    """One subcommand of ``rrarm``: its row of the table.

    Attributes
    ----------
    name : str
        What the command line writes, e.g. ``"run"``.
    handler : callable
        ``handler(args) -> int``: the exit status (:mod:`rrarm.cli.commands`).
    help, description : str
        The one-line help of ``rrarm --help`` and the paragraph of ``rrarm NAME --help``.
    epilog : str or None
        Text after the options (the formats' keys), printed as written when ``raw``.
    raw : bool
        Print the description and epilog as written (argparse's ``RawDescriptionHelpFormatter``).
    options : tuple of Option or Exclusive
        The arguments, in the order ``--help`` lists them.
    defaults : dict
        Values the parsed arguments carry without an option (``set_defaults``).
    """

    name: str
    handler: Callable
    help: str
    description: str
    epilog: str | None = None
    raw: bool = False
    options: tuple = ()
    defaults: dict = field(default_factory=dict)


def _output_options(out_help: str) -> tuple[Option, ...]:
    """The options of every command that writes a run's folder: where, and which animations."""
    return (
        Option("--out", metavar="DIR", help=out_help),
        Option("--no-animation", action="store_true", help="skip the animation (figures and data only)"),
        Option(
            "--format",
            choices=("mp4", "gif", "both"),
            default="both",
            help="animation format(s) to write (default: both)",
        ),
    )


def command_table() -> tuple[Command, ...]:
    """Every subcommand of ``rrarm``, in the order ``rrarm --help`` lists them.

    A function rather than a constant: some help texts name defaults of modules that ``rrarm --version`` need
    not import.
    """
    from ..analysis.identification import DEFAULT_CUTOFF_HZ

    return (
        Command(
            "demo",
            handler=commands.cmd_demo,
            help="solve the exercise: both planes, all figures and animations",
            description="Run the exercise's two cases (scenarios/horizontal.toml and scenarios/vertical.toml) "
            "and write DIR/horizontal/ and DIR/vertical/, each with timeseries.csv, metrics.json, figures, "
            "animations and a self-contained report.html, and DIR/index.html linking both. Exit status: 0 both PASS, 1 a case "
            "FAILed (its files are still written) or a write failed, 2 bad input (nothing written).",
            options=(*_output_options("parent folder of horizontal/ and vertical/ (default: out)"),),
            defaults={"out": "out"},
        ),
        Command(
            "run",
            handler=commands.cmd_run,
            help="run one scenario file",
            description="Run one scenario TOML file and write its results.",
            epilog=_run_epilog(),
            raw=True,
            options=(
                Option("scenario", metavar="SCENARIO.toml", help="scenario file"),
                *_output_options("output folder (default: out/NAME, NAME the scenario's name)"),
                Option(
                    "--ellipses",
                    action="store_true",
                    help="draw the velocity and force manipulability ellipses at the tip in the animation "
                    "(as [animation] ellipses = true)",
                ),
                Option(
                    "--model",
                    metavar="MODEL.toml",
                    help="the controller's model from this file's [controller.model] table, in place of the "
                    "scenario's (the controller_model.toml `rrarm identify` writes)",
                ),
            ),
        ),
        Command(
            "compare",
            handler=commands.cmd_compare,
            help="run several scenarios (or a file's [[variants]]) and compare them",
            description="Run every scenario given, each file's [[variants]] expanded, and write overlaid figures "
            "(tip paths, error norms on a log scale, torques) and a metrics table (metrics.csv, metrics.md, "
            "runs.json) into DIR, each scenario's own folder (figures, data, report; no animation) as DIR/NAME and "
            "DIR/index.html linking them. Prints the table. Exit status 0 when every run completed its comparison, "
            "whatever the verdicts; 2 for bad input.",
            options=(
                Option("scenarios", nargs="+", metavar="SCENARIO.toml", help="scenario files"),
                Option("--out", metavar="DIR", help="output folder (default: out/compare-STEM, STEM the first file's)"),
                Option(
                    "--workers",
                    type=_whole_number_at_least_one,
                    metavar="N",
                    default=None,
                    help="scenarios run side by side in N processes (default: one per core)",
                ),
            ),
        ),
        Command(
            "sweep",
            handler=commands.cmd_sweep,
            help="run a grid or Monte Carlo sweep of a scenario in batches",
            description="Run a sweep file: a base scenario (any controller and reference kind, with friction, noise, "
            "torque limits, sampled control, walls) and a [grid] or seeded [monte_carlo] draws, in batches of fixed-step RK4 runs (rrarm.simulate_batch). Writes "
            "runs.csv (one row per run; also runs.parquet when pyarrow is installed), summary.json and figures (heat maps for a 2-D grid, the error envelope "
            "for Monte Carlo) into DIR. With --workers N or --dask ADDRESS the batches run on a Dask cluster, with "
            "the same results to the last bit.",
            epilog=_sweep_epilog(),
            raw=True,
            options=(
                Option("sweep", metavar="SWEEP.toml", help="sweep file"),
                Option("--out", metavar="DIR", help="output folder (default: out/sweep-NAME)"),
                Exclusive(
                    Option("--dask", metavar="ADDRESS", help="scheduler address of a running Dask cluster"),
                    Option(
                        "--workers",
                        type=_whole_number_at_least_one,
                        metavar="N",
                        help="start a local Dask cluster of N worker processes",
                    ),
                ),
            ),
        ),
        Command(
            "explore",
            handler=commands.cmd_explore,
            help="open an interactive page: sliders for wn, zeta, mass error, controller rate",
            description="Write a self-contained web page that simulates the scenario in the browser (default: the "
            "vertical exercise) and open it. Sliders set the natural frequency, damping ratio, the mass error of "
            "the controller's model and the controller rate; every change re-simulates and redraws the arm, tip "
            "path and error at once. No server runs: the page is the whole program. Exit status: 0 written, 1 a write "
            "error, 2 a scenario the page does not run or cannot read (nothing written).",
            options=(
                Option(
                    "scenario",
                    nargs="?",
                    metavar="SCENARIO.toml",
                    help="scenario (operational_space on a circle or point; no noise, one gain per axis)",
                ),
                Option("--out", metavar="FILE", help="page to write (default: out/explore-NAME.html)"),
                Option("--no-browser", action="store_true", help="write the page without opening a browser"),
            ),
        ),
        Command(
            "derive",
            handler=commands.cmd_derive,
            help="print B, C, N, p, J, J' derived symbolically (needs rrarm[symbolic])",
            description="Derive the arm's model by Euler-Lagrange with SymPy and print alpha, beta, delta, B(q), "
            "C(q, q') (Christoffel symbols), N(q), p(q), J(q) and J'(q, q'), to check a hand derivation line by "
            "line. Symbolic by default; with --substitute, with a scenario's numbers (default: the vertical "
            "exercise). Needs SymPy: pip install 'rrarm[symbolic]'. Exit status: 0 printed, 2 bad input or SymPy missing.",
            options=(
                Option("scenario", nargs="?", metavar="SCENARIO.toml", help="scenario whose numbers --substitute uses"),
                Option("--latex", action="store_true", help="print LaTeX display equations instead of plain text"),
                Option("--substitute", action="store_true", help="substitute the scenario's parameters"),
                Option(
                    "--links",
                    type=int,
                    default=2,
                    metavar="N",
                    help="derive a planar arm of N links, 2 to 4 (B, C, N, p, J, J' in link symbols; 3: about "
                    "7 s, 4: about 45 s)",
                ),
            ),
        ),
        Command(
            "export",
            handler=commands.cmd_export,
            help="write the scenario's arm as MuJoCo MJCF or URDF",
            description="Write the scenario's arm as a MuJoCo MJCF model or a URDF (links, centres of mass at r_i, "
            "barycentric inertias Iz_i, joints about z, a tip frame, joint friction as MuJoCo damping/frictionloss "
            "and URDF <dynamics>; no armature or contacts). "
            "MJCF states gravity along -y; URDF has no gravity element, so its comment says what to set. Exit status: 0 "
            "written, 1 a write error, 2 bad input.",
            options=(
                Option("scenario", metavar="SCENARIO.toml", help="scenario file"),
                Option("--format", choices=("mjcf", "urdf"), required=True, help="model format"),
                Option("-o", "--output", metavar="FILE", help="file to write (default: standard output)"),
            ),
        ),
        Command(
            "excitation",
            handler=commands.cmd_excitation,
            help="design an excitation trajectory for identification and write its scenario",
            description="Design a finite Fourier series per joint (Swevers et al. 1997) that minimises the condition "
            "number of the regressor tau = Y pi over one period, starting at rest, with |sin q2| >= 0.3 and the "
            "model's torques within a limit, for the scenario's controller model; write the scenario with the "
            "excitation as its reference and its start as the initial state. Takes a few seconds per start. Exit status: "
            "0 written, 1 a write error, 2 bad input or no design within the limits.",
            options=(
                Option("scenario", metavar="SCENARIO.toml", help="base scenario (arm, controller, noise, loop)"),
                Option(
                    "-o",
                    "--output",
                    metavar="FILE",
                    help="scenario to write (default: NAME-excitation.toml beside the base)",
                ),
                Option(
                    "--period", type=_positive_float, default=argparse.SUPPRESS, help="base period in s (default 10)"
                ),
                Option(
                    "--harmonics",
                    type=_whole_number_at_least_one,
                    default=argparse.SUPPRESS,
                    help="harmonics per joint, >= 2 (default 5)",
                ),
                Option(
                    "--periods",
                    type=_whole_number_at_least_one,
                    default=argparse.SUPPRESS,
                    help="periods to run (default 3)",
                ),
                Option(
                    "--torque-limit",
                    type=_positive_float,
                    default=argparse.SUPPRESS,
                    metavar="N_M",
                    help="largest model torque in N m (default: 80 %% of the scenario's limit, else 20)",
                ),
                Option("--seed", type=int, default=argparse.SUPPRESS, help="seed of the random starts (default 0)"),
                Option(
                    "--starts",
                    type=_whole_number_at_least_one,
                    default=argparse.SUPPRESS,
                    help="random starts (default 8)",
                ),
            ),
        ),
        Command(
            "identify",
            handler=commands.cmd_identify,
            help="identify the arm's base parameters from a run or a CSV of t, q, tau",
            description="Least-squares identification of alpha, beta, delta, gamma1, gamma2 and the joint friction "
            "from sampled angles and torques: zero-phase filtering, differentiation, weighted least squares, "
            "standard errors, the condition number and a physical-consistency check (B(q) positive definite). "
            "Give a folder of `rrarm run` (its controller's log under sampled control, its time series otherwise) "
            "or a CSV with columns t, q1, q2, tau1, tau2 and --scenario for the arm's geometry and plane. Writes "
            "identification.json, controller_model.toml (a [controller.model] table to paste into a scenario) and "
            "figures. Exit status: 0 identified, 1 physically inconsistent estimates, 2 bad input.",
            options=(
                Option("samples", metavar="RUN_DIR_OR_CSV", help="a run's folder, or a CSV file"),
                Option(
                    "--out",
                    metavar="DIR",
                    help="folder to write (default: identify-NAME beside the run's folder or the CSV)",
                ),
                Option(
                    "--scenario",
                    metavar="SCENARIO.toml",
                    help="the arm's known geometry and gravity (its controller model); required for a CSV",
                ),
                Option(
                    "--cutoff",
                    type=_positive_float,
                    default=DEFAULT_CUTOFF_HZ,
                    metavar="HZ",
                    help=f"low-pass cut-off in Hz (default {DEFAULT_CUTOFF_HZ:g})",
                ),
                Option(
                    "--coulomb-velocity",
                    type=_positive_float,
                    default=None,
                    metavar="RAD_S",
                    help="v_c of the Coulomb model (default: the known arm's)",
                ),
                Option(
                    "--friction",
                    choices=("auto", "none", "viscous", "coulomb", "both"),
                    default="auto",
                    help="the friction model to fit (default auto: the one the data support, by BIC); "
                    "friction is kept >= 0 either way",
                ),
                Option(
                    "--columns",
                    metavar="MAP",
                    help="a CSV's header names for t, q1, q2, tau1, tau2, e.g. "
                    "t=time,q1=joint1,q2=joint2,tau1=torque1,tau2=torque2 (unmapped keep their names)",
                ),
            ),
        ),
        Command(
            "grade",
            handler=commands.cmd_grade,
            help="grade a student's model and controller for this exercise, naming the mistakes",
            description="Check each function of a submission (a .py file, or a notebook whose code cells define "
            "them: mass_matrix, coriolis_matrix, gravity_torque, tip_position, jacobian, jacobian_dot, control_torque) "
            "against rrarm's model at random states of random arms, check B symmetric positive definite, B' - 2C "
            "skew-symmetric, J and J' against finite differences, then run control_torque in closed loop on the "
            "exercise's two cases and a hidden one. A wrong part is matched against a catalogue of classic mistakes. "
            "Each part runs in its own limited process. Exit status: 0 graded (whatever the score), 2 the submission "
            "(or the grading file) cannot be read.",
            options=(
                Option(
                    "submission",
                    nargs="*",
                    metavar="PATH",
                    help="a student's .py or .ipynb, or a folder of "
                    "them or of one folder per student (GitHub Classroom, Gradescope exports): a class",
                ),
                Option(
                    "--config",
                    metavar="GRADING.toml",
                    help="points, tolerances, cases and limits (rrarm grade "
                    "--template writes one; default: a grading.toml in the class folder, or beside the file)",
                ),
                Option(
                    "--out",
                    metavar="DIR",
                    help="a class's folder: gradebook.csv, class_summary.json and .png, "
                    "one folder per submission (default out/grade-<first path>)",
                ),
                Option(
                    "--workers",
                    type=_whole_number_at_least_one,
                    default=None,
                    metavar="N",
                    help="grade N submissions at a time (default: one per core)",
                ),
                Option("--dask", metavar="ADDRESS", help="grade on the Dask cluster at ADDRESS (needs rrarm[dask])"),
                Option(
                    "--regrade",
                    nargs="+",
                    metavar="NAME",
                    help="grade again only these submissions of the class (names as in the gradebook), into the "
                    "existing --out folder, with the class's seed; every other row is kept as it was",
                ),
                Option(
                    "--classroom",
                    metavar="FILE",
                    help="append GitHub Classroom's runner result to FILE ($GITHUB_OUTPUT in the template's workflow)",
                ),
                Option(
                    "--gradescope-bundle",
                    metavar="DIR",
                    help="write Gradescope's autograder (setup.sh, run_autograder, grading.toml, autograder.zip) into DIR",
                ),
                Option(
                    "--install",
                    metavar="SPEC",
                    help="what the bundle's setup.sh installs with pip (default: a wheel of this rrarm, "
                    "inside the bundle; a version on an index or a git URL also works)",
                ),
                Option("--json", metavar="FILE", help="also write the result as JSON"),
                Option("--gradescope", metavar="FILE", help="also write Gradescope's results.json"),
                Option("--seed", type=int, default=None, help="fix the random arms and states (default: a new seed)"),
                Option("--template", metavar="DIR", help="write a starter submission.py and grading.toml into DIR"),
            ),
        ),
        Command(
            "schema",
            handler=commands.cmd_schema,
            help="print the JSON Schema of the scenario, sweep or grading files (for editors)",
            description="Print the JSON Schema (draft 2020-12) of a file format, generated from the same declarations "
            "the readers use. An editor that reads TOML files' `#:schema` lines (VS Code's Even Better TOML, Taplo) "
            "validates and completes keys with it; the shipped scenarios name the copy the package ships. "
            "Exit status: 0.",
            options=(
                Option(
                    "format",
                    nargs="?",
                    default="scenario",
                    choices=("scenario", "sweep", "grading"),
                    help="which format (default: scenario)",
                ),
                Option("-o", "--output", metavar="FILE", help="file to write (default: standard output)"),
            ),
        ),
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``rrarm`` command, built from :func:`command_table`."""
    from ..io.documents import package_version

    parser = argparse.ArgumentParser(
        prog="rrarm", description=_DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"rrarm {package_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in command_table():
        formatter = {"formatter_class": argparse.RawDescriptionHelpFormatter} if command.raw else {}
        subparser = sub.add_parser(
            command.name, help=command.help, description=command.description, epilog=command.epilog, **formatter
        )
        for option in command.options:
            option.add_to(subparser)
        subparser.set_defaults(handler=command.handler, **command.defaults)
    return parser
