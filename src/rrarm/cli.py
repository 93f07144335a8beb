"""Command line: ``rrarm demo``, ``run``, ``compare``, ``sweep``, ``explore``, ``derive``, ``export``,
``excitation``, ``identify`` and ``grade``.

Each subcommand parses, calls one library function per case, writes, and
prints a summary; no numerics, process pools or cluster lifecycles live here
(:mod:`rrarm.io.cases`, :mod:`rrarm.app.cluster`).

Exit codes: 0 every case PASS; 1 a case ran but FAILed its verdict, or
writing failed; 2 bad input (arguments or scenario), with nothing written;
3 an internal error (a bug in rrarm): one line on standard error naming the
file that holds the traceback, and nothing half-written.
A handler raises; :func:`main` maps each exception to its status in one place
(:data:`EXIT_STATUSES`).
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import math
import shlex
import sys
from pathlib import Path

from .app.cluster import ClusterError
from .app.scenario import ScenarioError, load_scenario
from .app.shipped import EXERCISE_SCENARIOS, exercise_scenario_path

EXIT_PASS, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_INTERNAL_ERROR = 0, 1, 2, 3


class BadInput(Exception):
    """Input a command cannot use: exit status 2, the message in one line, nothing written."""


class WriteFailed(Exception):
    """A result that could not be written: exit status 1; earlier results there are untouched."""


#: Which exception ends a command with which exit status, and the only place that prints it.
EXIT_STATUSES = ((BadInput, EXIT_BAD_INPUT), (ScenarioError, EXIT_BAD_INPUT), (ClusterError, EXIT_BAD_INPUT),
                 (WriteFailed, EXIT_FAIL))  # fmt: skip

_DESCRIPTION = """\
rrarm: operational-space feedback-linearizing control of a planar RR arm
tracking a moving circle (Siciliano et al.), with a verdict against the
designed error dynamics e'' + K_D e' + K_P e = 0."""

def _run_epilog() -> str:
    # The format comes from the kinds' rows and the declared keys (rrarm.app.scenario_format), never written here.
    from .app.scenario_format import help_text

    return (help_text() + "\n\nWrites into DIR: timeseries.csv, metrics.json, the figures, animation.mp4/.gif, and "
            "report.html, one self-contained page with all of them.\n"
            "Exit status: 0 PASS, 1 FAIL (or a write error), 2 bad input (nothing written), 3 an internal error (a bug "
            "in rrarm; the message names the file holding its traceback).")


def _sweep_epilog() -> str:
    from .app.identification_sweep import IDENTIFY_KEYS
    from .app.sweep_format import GRID_KEYS, MONTE_CARLO_KEYS, SWEEP_KEYS

    def names(keys):
        return ", ".join(k.name + (f" ({k.unit})" if k.unit else "") for k in keys if k.type != "table")

    grid = [k for k in GRID_KEYS if not k.name.startswith(("model_", "plant_"))]
    return ("A sweep file (`rrarm schema sweep` prints its JSON Schema):\n"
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
            "is refused, naming the key. A base with [[environment.walls]] runs each point as `rrarm run` runs "
            "it (the reference path, in --workers processes or on --dask), and wall_* vary its one wall. Too big "
            "a sweep is refused with its estimate.\n"
            "Exit status: 0 written, 1 a write error, 2 bad input (nothing written).")


def _refuse_a_file_as_folder(out: Path) -> None:
    """An output folder asked for that is an existing file is bad input (a file is never replaced)."""
    if out.exists() and not out.is_dir():
        raise BadInput(f"--out {out} exists and is not a folder; choose another output folder")


def _summary(run, out_dir: Path) -> str:
    from .analysis.adaptive import estimate_errors
    from .analysis.verdict import COMMON_CHECKS

    m, d = run.verdict.loop, run.verdict.design
    tol = run.verdict.settings.tolerance
    verdict = "PASS" if run.verdict.passed else f"FAIL: {run.verdict.reason}"
    if run.verdict.not_evaluated_checks:
        n = len(run.verdict.not_evaluated_checks)
        verdict += f" ({n} check{'s' if n != 1 else ''} not evaluated: see metrics.json)"
    peak = m.peak_torque_n_m
    checks = {c.name: c for c in run.verdict.checks}
    if checks["settles"].passed is None:
        settling = f"tracking not judged: {checks['settles'].reason}"
    elif m.settled:
        settling = f"settled below {tol:g} m at {m.settling_time_s:.3f} s"
    else:
        settling = f"never settled below {tol:g} m"
    if math.isfinite(d.predicted_settling_time_s):
        settling += f" (predicted {d.predicted_settling_time_s:.3f} s)"
    theory = [c for c in run.verdict.checks if c.name not in COMMON_CHECKS and c.passed is not None]
    closed_form = checks.get("matches_error_dynamics")
    unjudged = f" (not judged: {closed_form.reason})" if closed_form is not None and closed_form.passed is None else ""
    if d.space == "task":
        design = f"largest deviation from e'' + K_D e' + K_P e = 0: {d.max_deviation_from_closed_form_m:.1e} m{unjudged}"
    elif d.space == "joint":
        design = (f"largest deviation of the joint error from its closed form: {d.max_deviation_from_closed_form_rad:.1e} "
                  f"rad{unjudged}")  # fmt: skip
    elif run.energy is not None:
        design = (f"energy balance of V to {run.energy.relative_residual:.1e} V(0), V from {run.energy.lyapunov_j[0]:.3g} "
                  f"to {run.energy.lyapunov_j[-1]:.3g} J")  # fmt: skip
        errors = estimate_errors(run.result)
        if errors:
            worst = max(errors, key=lambda k: abs(errors[k]))
            rigid = [abs(v) for k, v in errors.items() if k in ("alpha", "beta", "delta", "gamma1", "gamma2")]
            design += (f"; final estimates within {100 * max(rigid):.1f} % of the plant's rigid-body parameters, "
                       f"worst {worst} {100 * errors[worst]:+.1f} %")  # fmt: skip
    elif theory:
        design = "; ".join(f"{c.name} {c.measured:.3g}{' ' + c.unit if c.unit else ''} ({c.status})" for c in theory)
    else:
        design = "no designed error dynamics: tracking checks only"
    lines = [
        f"{run.scenario.name}: {verdict}",
        f"  final |e| {m.final_error_m:.2e} m, {settling}",
        f"  {design}; peak |tau| {peak[0]:.1f}, {peak[1]:.1f} N m; min |det J| {m.min_abs_det_j_m2:.3f} m^2",
    ]
    if m.saturation_fraction is not None:
        sat, limit = m.saturation_fraction, m.torque_limit_n_m
        lines.append(f"  saturated {100 * sat[0]:.1f} % / {100 * sat[1]:.1f} % of the time at {limit[0]:g}, "
                     f"{limit[1]:g} N m")  # fmt: skip
    if not run.result.success and run.result.message not in run.verdict.reason:
        lines.append(f"  simulation {run.result.message}")
    lines.append(f"  files in {out_dir}/")
    return "\n".join(lines)


def _run_cases(scenario_paths, out_dirs, *, formats, command, index_root=None, ellipses=False) -> int:
    from .io.cases import run_and_write_all
    from .io.progress import ProgressBoard

    # Validate every scenario before running or writing anything.
    scenarios = [load_scenario(p) for p in scenario_paths]
    if ellipses:  # --ellipses: as the scenario's [animation] ellipses = true
        scenarios = [dataclasses.replace(s, animation=dataclasses.replace(s.animation, ellipses=True))
                     for s in scenarios]  # fmt: skip
    if formats:
        from .io.folders import animation_problem

        for scenario in scenarios:
            problem = animation_problem(scenario)
            if problem is not None:
                raise BadInput(problem)
    jobs = list(zip(scenarios, out_dirs(scenarios)))
    for _, out_dir in jobs:
        _refuse_a_file_as_folder(out_dir)
    board = ProgressBoard([s.name for s in scenarios])
    status = EXIT_PASS
    written = []
    for (_, out_dir), (run, error) in zip(jobs, run_and_write_all(jobs, formats, board.update, command)):
        if error is not None:
            print(f"rrarm: error: {error}", file=sys.stderr)  # one case's folder; the others are still reported
            status = max(status, EXIT_FAIL)
            continue
        written.append(run)
        print(_summary(run, out_dir))
        if not run.verdict.passed:
            status = max(status, EXIT_FAIL)
    if index_root is not None and len(written) == len(jobs):
        from .io.folders import write_index

        print(f"reports side by side: {write_index(index_root, written)}")
    return status


def _cmd_run(args) -> int:
    fmt = None if args.no_animation else args.format
    return _run_cases(
        [args.scenario],
        lambda scenarios: [Path(args.out) if args.out else Path("out") / scenarios[0].name],
        formats=fmt,
        command=args.command_line,
        ellipses=args.ellipses,
    )


def _cmd_demo(args) -> int:
    fmt = None if args.no_animation else args.format
    root = Path(args.out)
    paths = [exercise_scenario_path(name) for name in EXERCISE_SCENARIOS]
    return _run_cases(
        paths,
        lambda scenarios: [root / s.name for s in scenarios],
        formats=fmt,
        command=args.command_line,
        index_root=root,
    )


def _write(what: Path, write):
    """Call ``write()``, turning an OSError into WriteFailed naming ``what``."""
    try:
        return write()
    except OSError as exc:
        raise WriteFailed(f"writing {what} failed, earlier results there are untouched: {exc}") from None


def _cmd_compare(args) -> int:
    from .app.scenario import load_scenarios
    from .io.cases import COMPARISON_FILES, compare_and_write, compare_seconds, worker_count
    from .io.progress import ProgressBoard
    from .sim.limits import duration_text
    from .io.documents import comparison_markdown

    scenarios = [s for path in args.scenarios for s in load_scenarios(path)]
    names = [s.name for s in scenarios]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise BadInput(f"scenario names must differ to be compared; repeated: {', '.join(duplicates)}")
    taken = sorted(set(names) & set(COMPARISON_FILES))
    if taken:  # each scenario's folder sits beside the comparison's own files
        raise BadInput(f"a scenario named {taken[0]!r} would overwrite the comparison's file of that name; rename it")
    out = Path(args.out) if args.out else Path("out") / f"compare-{Path(args.scenarios[0]).stem}"
    _refuse_a_file_as_folder(out)
    workers = worker_count(len(scenarios), args.workers)
    print(f"running {len(scenarios)} scenarios in {workers} process{'es' if workers > 1 else ''}: {', '.join(names)}; "
          f"about {duration_text(compare_seconds(scenarios, workers))} with their figures", file=sys.stderr)  # fmt: skip
    board = ProgressBoard(["scenarios"], doing="running", done="all scenarios run and written", unit="scenario")
    count = iter(range(1, len(scenarios) + 1))
    runs = _write(out, lambda: compare_and_write(scenarios, out, workers=workers, command=args.command_line,
                                                 finished=lambda name: board.update("scenarios", next(count),
                                                                                    len(scenarios))))  # fmt: skip
    print(comparison_markdown(runs), end="")
    print(f"files in {out}/ (each scenario's own report in {out}/NAME/, all of them linked from {out}/index.html)")
    return EXIT_PASS


def _whole_number_at_least_one(text: str) -> int:
    """argparse type: an int >= 1, else a usage error naming the value."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}")
    return value


def _sweep_on_reference_path(sweep, args, out: Path) -> int:
    """A sweep of a base with walls: each run as `rrarm run` runs it, in worker processes (or on a Dask cluster)."""
    from .app.cluster import dask_client
    from .app.reference_sweep import reference_seconds
    from .app.sweep import run_sweep
    from .io.cases import worker_count
    from .io.folders import write_sweep
    from .io.progress import ProgressBoard
    from .sim.limits import duration_text

    workers = worker_count(sweep.n_runs, args.workers)
    where = f"on the Dask cluster at {args.dask}" if args.dask else (
        f"in {workers} process{'es' if workers > 1 else ''}")  # fmt: skip
    print(f"{sweep.name}: {sweep.n_runs:,} runs of {sweep.base.simulation.duration:g} s with walls, each on the "
          f"reference path (the simulation and verdict of `rrarm run`), {where}: about "
          f"{duration_text(reference_seconds(sweep.base, sweep.n_runs, workers))}")  # fmt: skip
    board = ProgressBoard([sweep.name], doing="running", done=f"{sweep.name}: all runs done", unit="run")
    with dask_client(address=args.dask) as client:
        result = run_sweep(sweep, progress=lambda done, total: board.update(sweep.name, done, total), client=client,
                           workers=workers)  # fmt: skip
    _write(out, lambda: write_sweep(result, out))
    verdicts = ", ".join(f"{count} {label}" for label, count in result.summary()["verdicts"].items())
    print(f"{sweep.name}: {sweep.n_runs} runs ({sweep.kind}), {result.summary()['succeeded']} completed; "
          f"verdicts: {verdicts}")  # fmt: skip
    print(f"  files in {out}/")
    return 0


def _cmd_sweep(args) -> int:
    from .app.cluster import dask_client
    from .app.sweep import fallback_notice, load_sweep, run_sweep
    from .sim.limits import COMPILE_SECONDS, batch_seconds
    from .io.folders import write_sweep
    from .io.progress import ProgressBoard

    sweep = load_sweep(args.sweep)
    out = Path(args.out) if args.out else Path("out") / f"sweep-{sweep.name}"
    _refuse_a_file_as_folder(out)
    if sweep.kernel == "reference":
        return _sweep_on_reference_path(sweep, args, out)
    notice = fallback_notice(sweep)
    if notice is not None:
        print(f"rrarm: note: {notice}", file=sys.stderr)
    else:
        steps = sweep.base.simulation.duration / sweep.step
        # On standard output: standard error keeps to one line when the runs are refused.
        print(f"{sweep.name}: {sweep.n_runs:,} runs of {sweep.base.simulation.duration:g} s, about "
              f"{batch_seconds(sweep.n_runs, steps, kernel=sweep.kernel)} (plus about "
              f"{COMPILE_SECONDS[sweep.kernel]:.0f} s to compile the kernel on this machine's first use; it is then "
              "cached)")  # fmt: skip
    board = ProgressBoard([sweep.name], doing="running", done=f"{sweep.name}: all runs done", unit="run")
    with dask_client(address=args.dask, workers=args.workers) as client:
        try:
            result = run_sweep(sweep, progress=lambda done, total: board.update(sweep.name, done, total),
                               client=client)  # fmt: skip
        except ValueError as exc:  # a combination of values that simulate_batch refuses (nothing written yet)
            raise BadInput(f"{args.sweep}: {exc}") from None
    _write(out, lambda: write_sweep(result, out))
    summary = result.summary()
    settle, rms = summary["settling_time_s"], summary["steady_state_rms_error_m"]
    tol = sweep.base.verification.tolerance
    settled = summary["runs"] - summary["never_settled"]
    line = f"{sweep.name}: {summary['runs']} runs ({sweep.kind}), {summary['succeeded']} completed, {settled} settled below {tol:g} m"
    if settle:
        line += f" (settling time median {settle['median']:.3f} s, p95 {settle['p95']:.3f} s)"
    if rms:
        line += f"; steady-state RMS |e| median {rms['median']:.2e} m, p95 {rms['p95']:.2e} m"
    from .app.reference_kinds import reference_kind

    if not reference_kind(sweep.base.reference).tracking:  # a data run: tracking is not its specification
        line = (f"{sweep.name}: {summary['runs']} runs ({sweep.kind}), {summary['succeeded']} completed; data "
                "runs (the reference is not a tracking task): add [identify] to identify each one")  # fmt: skip
    if "identification" in summary:  # a data run: what was identified, not how well it tracked
        from .io.identification_folder import identification_spread_table

        line = (f"{sweep.name}: {summary['runs']} runs ({sweep.kind}), {summary['succeeded']} completed, "
                f"{summary['identification']['runs_identified']} identified\n"
                + identification_spread_table(summary["identification"]))  # fmt: skip
    print(line)
    print(f"files in {out}/")
    return EXIT_PASS


def _cmd_explore(args) -> int:
    from .io.atomic import write_text_atomically
    from .io.explorer import explorer_html

    scenario = load_scenario(args.scenario or exercise_scenario_path("vertical"))
    page = explorer_html(scenario)  # an ExplorerError is a ScenarioError: bad input
    out = Path(args.out) if args.out else Path("out") / f"explore-{scenario.name}.html"

    def write():
        out.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomically(out, page)

    _write(out, write)
    print(f"explorer written to {out}; open it in a browser: {out.resolve().as_uri()}")
    if not args.no_browser:
        import webbrowser

        webbrowser.open(out.resolve().as_uri())
    return EXIT_PASS


def _cmd_derive(args) -> int:
    if args.scenario and not args.substitute:  # checked before the derivation, which takes seconds
        raise BadInput("a scenario is used only with --substitute; add --substitute or drop the file")
    scenario = load_scenario(args.scenario or exercise_scenario_path("vertical")) if args.substitute else None
    try:
        from .model.symbolic import derive, render
    except ImportError:
        raise BadInput("rrarm derive needs SymPy; install it with: pip install 'rrarm[symbolic]'") from None
    model = derive()
    header = "Planar RR arm derived by Euler-Lagrange (rrarm.model.symbolic)"
    if scenario is not None:
        model = model.substitute(scenario.arm)
        header += f", with the numbers of {args.scenario or 'the vertical exercise (scenarios/vertical.toml)'}"
    comment = "% " if args.latex else "# "
    sys.stdout.write(comment + header + "\n\n" + render(model, latex=args.latex))
    return EXIT_PASS


def _cmd_export(args) -> int:
    from .io.atomic import write_text_atomically

    scenario = load_scenario(args.scenario)
    if scenario.environment is not None and args.format == "urdf":
        raise BadInput(f"{args.scenario}: [environment]: URDF has no contact model, so the walls cannot go with the "
                       "arm: export with --format mjcf")  # fmt: skip
    try:
        text = (scenario.arm.to_mjcf(name=scenario.name, environment=scenario.environment) if args.format == "mjcf"
                else scenario.arm.to_urdf(name=scenario.name))  # fmt: skip
    except ValueError as exc:
        raise BadInput(f"{args.scenario}: cannot export to {args.format}: {exc}") from None
    if args.output is None:
        sys.stdout.write(text)
        return EXIT_PASS
    _write(Path(args.output), lambda: write_text_atomically(args.output, text))
    print(f"wrote {args.output} ({args.format.upper()}, {scenario.plane} plane, g = {scenario.arm.g:g} m/s^2)")
    return EXIT_PASS


def _cmd_schema(args) -> int:
    from .app.schema import schema_json
    from .io.atomic import write_text_atomically

    text = schema_json(args.format)
    if args.output is None:
        sys.stdout.write(text)
    else:
        _write(Path(args.output), lambda: write_text_atomically(Path(args.output), text))
    return EXIT_PASS


def _cmd_excitation(args) -> int:
    from .app.excitation_scenario import excitation_scenario
    from .control.excitation import SECONDS_PER_START, design_excitation
    from .io.progress import ProgressBoard
    from .sim.limits import duration_text
    from .app.shipped import shipped_schema_path
    from .io.atomic import write_text_atomically
    from .io.toml_text import toml_text

    # Options left out are not set here: excitation_scenario holds the defaults.
    given = {k: getattr(args, k) for k in ("period", "harmonics", "torque_limit", "periods", "seed", "starts")
             if hasattr(args, k)}  # fmt: skip
    starts = given.get("starts", inspect.signature(design_excitation).parameters["starts"].default)
    print(f"designing the excitation: {starts} random starts, about {duration_text(starts * SECONDS_PER_START)}",
          file=sys.stderr)  # fmt: skip
    board = ProgressBoard(["excitation"], doing="designing", done="excitation designed", unit="start")
    document, design = excitation_scenario(args.scenario, progress=lambda done, total: board.update("excitation", done,
                                                                                                   total), **given)
    out = Path(args.output) if args.output else Path(args.scenario).with_name(f"{document['name']}.toml")
    text = toml_text(document, header=f"Written by `{args.command_line}`.", schema=shipped_schema_path("scenario"),
                     relative_to=out.parent)  # fmt: skip
    _write(out, lambda: write_text_atomically(out, text))
    e = design.excitation
    print(f"excitation: {e.harmonics} harmonics of a {e.period:g} s period; cond(Y) {design.condition_number:.3g} "
          f"(best random start {design.starting_condition_number:.3g}); min |sin q2| {design.min_abs_sin_q2:.2f}; "
          f"peak model torque {design.peak_torque_n_m[0]:.1f}, {design.peak_torque_n_m[1]:.1f} N m; peak rate "
          f"{max(design.peak_rate_rad_s):.2f} rad/s")  # fmt: skip
    print(f"scenario written to {out}; run it with `rrarm run {out}`, then `rrarm identify` its folder")
    return EXIT_PASS


def _cmd_identify(args) -> int:
    from .analysis.identification import identify_parameters
    from .app.identification_input import load_identification_samples, parse_column_mapping
    from .io.identification_folder import identification_summary, write_identification

    try:
        columns = parse_column_mapping(args.columns) if args.columns else None
        samples = load_identification_samples(args.samples, scenario=args.scenario, columns=columns)
        model = identify_parameters(samples.t, samples.q, samples.tau, l1=samples.known_arm.l1, g=samples.known_arm.g,
                                    coulomb_velocity=args.coulomb_velocity or samples.known_arm.coulomb_velocity,
                                    cutoff_hz=args.cutoff, zero_order_hold=samples.zero_order_hold,
                                    friction=None if args.friction == "auto" else args.friction)  # fmt: skip
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    out = Path(args.out) if args.out else Path("out") / f"identify-{samples.name}"
    files = _write(out, lambda: write_identification(model, samples, out, command=args.command_line))
    print(identification_summary(model, samples))
    if out / "controller_model.toml" in files:
        print(f"files in {out}/; the identified model as a scenario table: {out / 'controller_model.toml'}")
    else:
        print(f"files in {out}/; no physical arm has these estimates, so no controller_model.toml")
    return EXIT_PASS if model.physically_consistent else EXIT_FAIL


def _grading_config(args, paths):
    """The grading file: --config, else a grading.toml in the class folder or beside the single file; and its path.

    A student's own folder inside a class is not looked in: a submission cannot set its own grading.
    """
    from .app.grading_class import CONFIG_NAME
    from .app.grading_config import GradingConfig, load_grading_config

    found = Path(args.config) if args.config else None
    if found is None:
        folders = [p if p.is_dir() else p.parent for p in map(Path, paths)]
        found = next((f / CONFIG_NAME for f in folders if (f / CONFIG_NAME).is_file()), None)
    config = load_grading_config(found) if found else GradingConfig()
    if args.seed is not None:
        import dataclasses

        config = dataclasses.replace(config, seed=args.seed)
    return config, found


def _cmd_grade(args) -> int:
    import json

    from .app.grading import SubmissionError, grade_submission
    from .io.atomic import write_text_atomically
    from .io.grading_output import gradescope_json, report_json, report_text, write_templates

    paths = args.submission
    if args.gradescope_bundle:
        return _gradescope_bundle(args, paths)
    if args.template:
        if paths:
            raise BadInput("give a submission to grade or --template DIR, not both")
        try:
            files = write_templates(args.template)
        except OSError as exc:  # FileExistsError included: a template never overwrites
            raise BadInput(str(exc)) from None
        print("wrote " + ", ".join(str(f) for f in files) + "; a student runs `rrarm grade submission.py`; "
              "pushed as a GitHub Classroom template, the workflow grades each push")  # fmt: skip
        return EXIT_PASS
    if not paths:
        raise BadInput("give the submission to grade (a .py file or a notebook, or folders of them), or --template DIR")
    if len(paths) > 1 or Path(paths[0]).is_dir() or args.out or args.workers or args.dask:
        return _grade_class(args, paths)
    if not Path(paths[0]).exists():
        raise BadInput(f"{paths[0]}: no such file")
    config, found = _grading_config(args, paths)
    if found:
        print(f"grading with {found}")
    try:
        report = grade_submission(paths[0], config)
    except (ValueError, SubmissionError) as exc:
        raise BadInput(str(exc)) from None
    sys.stdout.write(report_text(report))

    def write():
        for path, document in ((args.json, report_json), (args.gradescope, lambda r: gradescope_json(r, config))):
            if path:
                Path(path).parent.mkdir(parents=True, exist_ok=True)
                write_text_atomically(path, json.dumps(document(report), indent=2) + "\n")
        if args.classroom:  # appended, as GitHub's step outputs are ($GITHUB_OUTPUT)
            from .io.grading_platforms import classroom_output_line

            with open(args.classroom, "a", encoding="utf-8") as f:
                f.write(classroom_output_line(report))

    _write(Path(args.json or args.gradescope or args.classroom or "."), write)
    return EXIT_PASS


def _gradescope_bundle(args, paths) -> int:
    """``rrarm grade --gradescope-bundle DIR``: Gradescope's autograder files, with the teacher's grading file."""
    from .io.grading_output import grading_toml
    from .io.grading_platforms import default_install_spec, write_gradescope_bundle

    if paths or args.template:
        raise BadInput("--gradescope-bundle DIR writes the autograder; give it alone (with --config and --install)")
    if args.config:
        from .app.grading_config import load_grading_config

        load_grading_config(args.config)  # refused here, not on Gradescope, when it cannot be read
        text = Path(args.config).read_text(encoding="utf-8")
    else:
        text = grading_toml()
    install = args.install or default_install_spec()
    try:
        files = write_gradescope_bundle(args.gradescope_bundle, text, install)
    except FileExistsError as exc:
        raise BadInput(str(exc)) from None
    print(f"wrote {', '.join(str(f) for f in files)}: upload autograder.zip as the assignment's autograder "
          f"(Ubuntu 24.04 base image); its setup.sh installs {install}")  # fmt: skip
    return EXIT_PASS


def _grade_class(args, paths) -> int:
    """``rrarm grade PATH...``: every submission under the paths, into a gradebook and a class summary."""
    from .app.cluster import dask_client
    from .app.grading import SubmissionError
    from .app.grading_class import SECONDS_PER_SUBMISSION, find_submissions, grade_class
    from .io.cases import worker_count
    from .io.grading_class_output import write_class
    from .io.progress import ProgressBoard
    from .sim.limits import duration_text

    if args.json or args.gradescope or args.classroom:
        raise BadInput("--json, --gradescope and --classroom are for one submission; a class's files go into --out DIR, one "
                       "folder per submission (result.json, results.json, feedback.md)")  # fmt: skip
    if args.workers and args.dask:
        raise BadInput("give --workers N (this machine) or --dask ADDRESS (a cluster), not both")
    try:
        submissions = find_submissions(paths)
    except SubmissionError as exc:
        raise BadInput(str(exc)) from None
    out = Path(args.out) if args.out else Path("out") / f"grade-{Path(paths[0]).resolve().name}"
    _refuse_a_file_as_folder(out)
    inside = [p for p in paths if Path(p).resolve() == out.resolve() or out.resolve() in Path(p).resolve().parents]
    if inside:  # the class's folder is replaced whole when written: never over the submissions
        raise BadInput(f"--out {out} would replace {inside[0]}, which is being graded; choose another folder")
    config, found = _grading_config(args, paths)
    workers = worker_count(len(submissions), args.workers)
    # SECONDS_PER_SUBMISSION is the default grading's (three closed loops); each loop is about a fifth of it.
    per = SECONDS_PER_SUBMISSION * (0.4 + 0.2 * len(config.cases))
    print(f"grading {len(submissions)} submission(s) " + (f"with {found}" if found else "with the default grading")
          + (f" on the Dask cluster at {args.dask}" if args.dask else
             f" on {workers} worker(s), about {duration_text(per * len(submissions) / workers)}"))  # fmt: skip
    board = ProgressBoard(["class"], doing="grading", done="all submissions graded", unit="submission")
    with dask_client(address=args.dask) as client:
        reports = grade_class(submissions, config, workers=workers, client=client,
                              progress=lambda done, total: board.update("class", done, total))  # fmt: skip
    summary = _write(out, lambda: write_class(submissions, reports, out, config))
    top = ", ".join(f"{m['part']}: {m['name']} ({m['count']})" for m in summary["mistakes"][:3]) or "none"
    print(f"{summary['submissions']} graded (seed {summary['seed']}): mean {summary['mean']:.1f} / "
          f"{summary['max_score']:g}, median {summary['median']:.1f}, full marks: {summary['full_marks']}; "
          f"most frequent mistakes: {top}")  # fmt: skip
    for name, why in summary["not_graded"].items():
        print(f"  {name}: not graded: {why}")
    print(f"files in {out}/ (gradebook.csv, class_summary.json, class_summary.png, one folder per submission)")
    return EXIT_PASS


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def _add_output_options(parser, out_help):
    parser.add_argument("--out", metavar="DIR", help=out_help)
    parser.add_argument("--no-animation", action="store_true", help="skip the animation (figures and data only)")
    parser.add_argument("--format", choices=("mp4", "gif", "both"), default="both",
                        help="animation format(s) to write (default: both)")  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``rrarm`` command."""
    from .analysis.identification import DEFAULT_CUTOFF_HZ
    from .io.documents import package_version

    parser = argparse.ArgumentParser(prog="rrarm", description=_DESCRIPTION,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--version", action="version", version=f"rrarm {package_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    demo = sub.add_parser(
        "demo", help="solve the exercise: both planes, all figures and animations",
        description="Run the exercise's two cases (scenarios/horizontal.toml and scenarios/vertical.toml) "
        "and write DIR/horizontal/ and DIR/vertical/, each with timeseries.csv, metrics.json, figures, "
        "animations and a self-contained report.html, and DIR/index.html linking both. Exit status: 0 both PASS, 1 a case "
        "FAILed (its files are still written) or a write failed, 2 bad input (nothing written).",
    )  # fmt: skip
    _add_output_options(demo, "parent folder of horizontal/ and vertical/ (default: out)")
    demo.set_defaults(handler=_cmd_demo, out="out")

    run = sub.add_parser(
        "run", help="run one scenario file", description="Run one scenario TOML file and write its results.",
        epilog=_run_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    run.add_argument("scenario", metavar="SCENARIO.toml", help="scenario file")
    _add_output_options(run, "output folder (default: out/NAME, NAME the scenario's name)")
    run.add_argument("--ellipses", action="store_true",
                     help="draw the velocity and force manipulability ellipses at the tip in the animation "
                          "(as [animation] ellipses = true)")  # fmt: skip
    run.set_defaults(handler=_cmd_run)

    compare = sub.add_parser(
        "compare", help="run several scenarios (or a file's [[variants]]) and compare them",
        description="Run every scenario given, each file's [[variants]] expanded, and write overlaid figures "
        "(tip paths, error norms on a log scale, torques) and a metrics table (metrics.csv, metrics.md, "
        "runs.json) into DIR, each scenario's own folder (figures, data, report; no animation) as DIR/NAME and "
        "DIR/index.html linking them. Prints the table. Exit status 0 when every run completed its comparison, "
        "whatever the verdicts; 2 for bad input.",
    )  # fmt: skip
    compare.add_argument("scenarios", nargs="+", metavar="SCENARIO.toml", help="scenario files")
    compare.add_argument("--out", metavar="DIR", help="output folder (default: out/compare-STEM, STEM the first file's)")
    compare.add_argument("--workers", type=_whole_number_at_least_one, metavar="N", default=None,
                         help="scenarios run side by side in N processes (default: one per core)")  # fmt: skip
    compare.set_defaults(handler=_cmd_compare)

    sweep = sub.add_parser(
        "sweep", help="run a grid or Monte Carlo sweep of a scenario in batches",
        description="Run a sweep file: a base scenario (any controller and reference kind, with friction, noise, "
        "torque limits, sampled control) and a [grid] or seeded [monte_carlo] draws, in batches of fixed-step RK4 runs (rrarm.simulate_batch). Writes "
        "runs.csv (one row per run; also runs.parquet when pyarrow is installed), summary.json and figures (heat maps for a 2-D grid, the error envelope "
        "for Monte Carlo) into DIR. With --workers N or --dask ADDRESS the batches run on a Dask cluster, with "
        "the same results to the last bit.",
    )  # fmt: skip
    sweep.epilog = _sweep_epilog()
    sweep.formatter_class = argparse.RawDescriptionHelpFormatter
    sweep.add_argument("sweep", metavar="SWEEP.toml", help="sweep file")
    sweep.add_argument("--out", metavar="DIR", help="output folder (default: out/sweep-NAME)")
    where = sweep.add_mutually_exclusive_group()
    where.add_argument("--dask", metavar="ADDRESS", help="scheduler address of a running Dask cluster")
    where.add_argument("--workers", type=_whole_number_at_least_one, metavar="N",
                       help="start a local Dask cluster of N worker processes (a base with walls: N processes, "
                            "default one per core)")  # fmt: skip
    sweep.set_defaults(handler=_cmd_sweep)

    explore = sub.add_parser(
        "explore", help="open an interactive page: sliders for wn, zeta, mass error, controller rate",
        description="Write a self-contained web page that simulates the scenario in the browser (default: the "
        "vertical exercise) and open it. Sliders set the natural frequency, damping ratio, the mass error of "
        "the controller's model and the controller rate; every change re-simulates and redraws the arm, tip "
        "path and error at once. No server runs: the page is the whole program. Exit status: 0 written, 1 a write "
        "error, 2 a scenario the page does not run or cannot read (nothing written).",
    )  # fmt: skip
    explore.add_argument("scenario", nargs="?", metavar="SCENARIO.toml",
                         help="scenario (operational_space on a circle or point; no noise, one gain per axis)")
    explore.add_argument("--out", metavar="FILE", help="page to write (default: out/explore-NAME.html)")
    explore.add_argument("--no-browser", action="store_true", help="write the page without opening a browser")
    explore.set_defaults(handler=_cmd_explore)

    derive = sub.add_parser(
        "derive", help="print B, C, N, p, J, J' derived symbolically (needs rrarm[symbolic])",
        description="Derive the arm's model by Euler-Lagrange with SymPy and print alpha, beta, delta, B(q), "
        "C(q, q') (Christoffel symbols), N(q), p(q), J(q) and J'(q, q'), to check a hand derivation line by "
        "line. Symbolic by default; with --substitute, with a scenario's numbers (default: the vertical "
        "exercise). Needs SymPy: pip install 'rrarm[symbolic]'. Exit status: 0 printed, 2 bad input or SymPy missing.",
    )  # fmt: skip
    derive.add_argument("scenario", nargs="?", metavar="SCENARIO.toml", help="scenario whose numbers --substitute uses")
    derive.add_argument("--latex", action="store_true", help="print LaTeX display equations instead of plain text")
    derive.add_argument("--substitute", action="store_true", help="substitute the scenario's parameters")
    derive.set_defaults(handler=_cmd_derive)

    export = sub.add_parser(
        "export", help="write the scenario's arm as MuJoCo MJCF or URDF",
        description="Write the scenario's arm as a MuJoCo MJCF model or a URDF (links, centres of mass at r_i, "
        "barycentric inertias Iz_i, joints about z, a tip frame, joint friction as MuJoCo damping/frictionloss "
        "and URDF <dynamics>; no armature or contacts). "
        "MJCF states gravity along -y; URDF has no gravity element, so its comment says what to set. Exit status: 0 "
        "written, 1 a write error, 2 bad input.",
    )  # fmt: skip
    export.add_argument("scenario", metavar="SCENARIO.toml", help="scenario file")
    export.add_argument("--format", choices=("mjcf", "urdf"), required=True, help="model format")
    export.add_argument("-o", "--output", metavar="FILE", help="file to write (default: standard output)")
    export.set_defaults(handler=_cmd_export)

    excitation = sub.add_parser(
        "excitation", help="design an excitation trajectory for identification and write its scenario",
        description="Design a finite Fourier series per joint (Swevers et al. 1997) that minimises the condition "
        "number of the regressor tau = Y pi over one period, starting at rest, with |sin q2| >= 0.3 and the "
        "model's torques within a limit, for the scenario's controller model; write the scenario with the "
        "excitation as its reference and its start as the initial state. Takes a few seconds per start. Exit status: "
        "0 written, 1 a write error, 2 bad input or no design within the limits.",
    )  # fmt: skip
    excitation.add_argument("scenario", metavar="SCENARIO.toml", help="base scenario (arm, controller, noise, loop)")
    excitation.add_argument("-o", "--output", metavar="FILE", help="scenario to write (default: NAME-excitation.toml "
                            "beside the base)")  # fmt: skip
    excitation.add_argument("--period", type=_positive_float, default=argparse.SUPPRESS, help="base period in s (default 10)")
    excitation.add_argument("--harmonics", type=_whole_number_at_least_one, default=argparse.SUPPRESS, help="harmonics per joint, "
                            ">= 2 (default 5)")  # fmt: skip
    excitation.add_argument("--periods", type=_whole_number_at_least_one, default=argparse.SUPPRESS, help="periods to run (default 3)")
    excitation.add_argument("--torque-limit", type=_positive_float, default=argparse.SUPPRESS, metavar="N_M",
                            help="largest model torque in N m (default: 80 %% of the scenario's limit, else 20)")  # fmt: skip
    excitation.add_argument("--seed", type=int, default=argparse.SUPPRESS, help="seed of the random starts (default 0)")
    excitation.add_argument("--starts", type=_whole_number_at_least_one, default=argparse.SUPPRESS, help="random starts (default 8)")
    excitation.set_defaults(handler=_cmd_excitation)

    identify = sub.add_parser(
        "identify", help="identify the arm's base parameters from a run or a CSV of t, q, tau",
        description="Least-squares identification of alpha, beta, delta, gamma1, gamma2 and the joint friction "
        "from sampled angles and torques: zero-phase filtering, differentiation, weighted least squares, "
        "standard errors, the condition number and a physical-consistency check (B(q) positive definite). "
        "Give a folder of `rrarm run` (its controller's log under sampled control, its time series otherwise) "
        "or a CSV with columns t, q1, q2, tau1, tau2 and --scenario for the arm's geometry and plane. Writes "
        "identification.json, controller_model.toml (a [controller.model] table to paste into a scenario) and "
        "figures. Exit status: 0 identified, 1 physically inconsistent estimates, 2 bad input.",
    )  # fmt: skip
    identify.add_argument("samples", metavar="RUN_DIR_OR_CSV", help="a run's folder, or a CSV file")
    identify.add_argument("--out", metavar="DIR", help="folder to write (default: out/identify-NAME)")
    identify.add_argument("--scenario", metavar="SCENARIO.toml", help="the arm's known geometry and gravity (its "
                          "controller model); required for a CSV")  # fmt: skip
    identify.add_argument("--cutoff", type=_positive_float, default=DEFAULT_CUTOFF_HZ, metavar="HZ",
                          help=f"low-pass cut-off in Hz (default {DEFAULT_CUTOFF_HZ:g})")  # fmt: skip
    identify.add_argument("--coulomb-velocity", type=_positive_float, default=None, metavar="RAD_S",
                          help="v_c of the Coulomb model (default: the known arm's)")  # fmt: skip
    identify.add_argument("--friction", choices=("auto", "none", "viscous", "coulomb", "both"), default="auto",
                          help="the friction model to fit (default auto: the one the data support, by BIC); "
                               "friction is kept >= 0 either way")  # fmt: skip
    identify.add_argument("--columns", metavar="MAP", help="a CSV's header names for t, q1, q2, tau1, tau2, e.g. "
                          "t=time,q1=joint1,q2=joint2,tau1=torque1,tau2=torque2 (unmapped keep their names)")  # fmt: skip
    identify.set_defaults(handler=_cmd_identify)

    grade = sub.add_parser(
        "grade", help="grade a student's model and controller for this exercise, naming the mistakes",
        description="Check each function of a submission (a .py file, or a notebook whose code cells define "
        "them: mass_matrix, coriolis_matrix, gravity_torque, tip_position, jacobian, jacobian_dot, control_torque) "
        "against rrarm's model at random states of random arms, check B symmetric positive definite, B' - 2C "
        "skew-symmetric, J and J' against finite differences, then run control_torque in closed loop on the "
        "exercise's two cases and a hidden one. A wrong part is matched against a catalogue of classic mistakes. "
        "Each part runs in its own limited process. Exit status: 0 graded (whatever the score), 2 the submission "
        "(or the grading file) cannot be read.",
    )  # fmt: skip
    grade.add_argument("submission", nargs="*", metavar="PATH", help="a student's .py or .ipynb, or a folder of "
                       "them or of one folder per student (GitHub Classroom, Gradescope exports): a class")  # fmt: skip
    grade.add_argument("--config", metavar="GRADING.toml", help="points, tolerances, cases and limits (rrarm grade "
                       "--template writes one; default: a grading.toml in the class folder, or beside the file)")  # fmt: skip
    grade.add_argument("--out", metavar="DIR", help="a class's folder: gradebook.csv, class_summary.json and .png, "
                       "one folder per submission (default out/grade-<first path>)")  # fmt: skip
    grade.add_argument("--workers", type=_whole_number_at_least_one, default=None, metavar="N",
                       help="grade N submissions at a time (default: one per core)")  # fmt: skip
    grade.add_argument("--dask", metavar="ADDRESS", help="grade on the Dask cluster at ADDRESS (needs rrarm[dask])")
    grade.add_argument("--classroom", metavar="FILE", help="append GitHub Classroom's runner result to FILE "
                       "($GITHUB_OUTPUT in the template's workflow)")  # fmt: skip
    grade.add_argument("--gradescope-bundle", metavar="DIR", help="write Gradescope's autograder (setup.sh, "
                       "run_autograder, grading.toml, autograder.zip) into DIR")  # fmt: skip
    grade.add_argument("--install", metavar="SPEC", help="what the bundle's setup.sh installs with pip (default: "
                       "this rrarm's version; a git URL or a wheel also works)")  # fmt: skip
    grade.add_argument("--json", metavar="FILE", help="also write the result as JSON")
    grade.add_argument("--gradescope", metavar="FILE", help="also write Gradescope's results.json")
    grade.add_argument("--seed", type=int, default=None, help="fix the random arms and states (default: a new seed)")
    grade.add_argument("--template", metavar="DIR", help="write a starter submission.py and grading.toml into DIR")
    grade.set_defaults(handler=_cmd_grade)

    schema = sub.add_parser(
        "schema", help="print the JSON Schema of the scenario, sweep or grading files (for editors)",
        description="Print the JSON Schema (draft 2020-12) of a file format, generated from the same declarations "
        "the readers use. An editor that reads TOML files' `#:schema` lines (VS Code's Even Better TOML, Taplo) "
        "validates and completes keys with it; the shipped scenarios name the copy the package ships. "
        "Exit status: 0.",
    )  # fmt: skip
    schema.add_argument("format", nargs="?", default="scenario", choices=("scenario", "sweep", "grading"),
                        help="which format (default: scenario)")  # fmt: skip
    schema.add_argument("-o", "--output", metavar="FILE", help="file to write (default: standard output)")
    schema.set_defaults(handler=_cmd_schema)
    return parser


def main(argv=None) -> int:
    """Entry point of ``rrarm`` and ``python -m rrarm``; returns the exit status."""
    argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
    args = build_parser().parse_args(argv)
    # What the report and metrics.json record as the command that made them.
    args.command_line = shlex.join(["rrarm", *argv])
    try:
        return args.handler(args)
    except tuple(error for error, _ in EXIT_STATUSES) as exc:
        print(f"rrarm: error: {exc}", file=sys.stderr)
        return next(status for error, status in EXIT_STATUSES if isinstance(exc, error))
    except KeyboardInterrupt:
        print("rrarm: interrupted; no partial results were left in place", file=sys.stderr)
        return 130
    except Exception as exc:  # anything else is rrarm's own bug: never a verdict, never a bare traceback
        print(f"rrarm: internal error (a bug in rrarm, not in your input): {_one_line(exc)}; nothing was "
              f"half-written; the traceback is in {_save_traceback(exc, argv)}, please report it",
              file=sys.stderr)  # fmt: skip
        return EXIT_INTERNAL_ERROR


def _one_line(exc: BaseException) -> str:
    """The exception's type and the first line of its message."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def _save_traceback(exc: BaseException, argv) -> str:
    """Write the command and the traceback to a new file in the temporary folder; returns its path."""
    import tempfile
    import traceback

    from .io.documents import package_version

    text = (f"rrarm {package_version()}, Python {sys.version.split()[0]}\ncommand: {shlex.join(['rrarm', *argv])}\n\n"
            + "".join(traceback.format_exception(exc)))  # fmt: skip
    try:
        fd, path = tempfile.mkstemp(prefix="rrarm-traceback-", suffix=".txt")
        with open(fd, "w", encoding="utf-8") as file:
            file.write(text)
    except OSError:
        return "(no file: the temporary folder is not writable)"
    return path
