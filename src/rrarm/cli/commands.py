"""The commands' handlers: each parses nothing, calls one library function per case, writes, and prints.

:mod:`rrarm.cli.parser` binds each subcommand to its ``cmd_NAME(args) -> exit status``; an error is raised as
:class:`~rrarm.cli.errors.BadInput` or :class:`~rrarm.cli.errors.WriteFailed` and mapped to its status by
:func:`rrarm.cli.main`.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from pathlib import Path

from ..config.scenario import PlanarScenario, load_scenario, load_two_link_scenario
from ..config.shipped import EXERCISE_SCENARIOS, exercise_scenario_path

from ..io.summaries import run_summary, sweep_verdict_line
from .errors import EXIT_FAIL, EXIT_PASS, BadInput, WriteFailed

__all__ = [
    "cmd_run",
    "cmd_demo",
    "cmd_compare",
    "cmd_sweep",
    "cmd_explore",
    "cmd_derive",
    "cmd_export",
    "cmd_schema",
    "cmd_excitation",
    "cmd_identify",
    "cmd_grade",
]


def _refuse_a_file_as_folder(out: Path) -> None:
    """An output folder asked for that is an existing file is bad input (a file is never replaced)."""
    if out.exists() and not out.is_dir():
        raise BadInput(f"--out {out} exists and is not a folder; choose another output folder")


def _with_model(scenario, model_path):
    """``scenario`` with its controller's model the ``[controller.model]`` table of ``model_path`` (``--model``)."""
    import copy

    from ..config.scenario import ScenarioError, parse_scenario
    from ..config.toml import read_toml

    table = read_toml(Path(model_path), ScenarioError, what="a TOML file with a [controller.model] table")
    model = table.get("controller", {}).get("model") if isinstance(table.get("controller"), dict) else None
    if not isinstance(model, dict):
        raise BadInput(
            f"--model {model_path}: no [controller.model] table; give the controller_model.toml `rrarm identify` "
            "wrote, or a file with that table"
        )
    document = copy.deepcopy(scenario.document)
    document.setdefault("controller", {})["model"] = model
    # Messages name both files; the run's record names the scenario's (the model is in its scenario.toml).
    with_model = parse_scenario(document, origin=f"{scenario.source} with --model {model_path}")
    return dataclasses.replace(with_model, source=scenario.source)


#: A run or demo expected to take at least this long [s] says so before it starts (the demo, about 3 s, does not).
QUOTED_SECONDS = 5.0


def _quote_cases(scenarios, formats) -> None:
    """Say how long the runs of ``scenarios`` and their folders will take, if long (on standard error)."""
    from ..io.case_time import command_seconds
    from ..io.cases import worker_count
    from ..io.folders import ANIMATION_FORMATS
    from ..sim.limits import duration_text

    seconds = command_seconds(scenarios, ANIMATION_FORMATS[formats] if formats else (), worker_count(len(scenarios)))
    if seconds >= QUOTED_SECONDS:
        simulated = ", ".join(f"{s.name} ({s.simulation.duration:g} s simulated)" for s in scenarios)
        print(f"running {simulated}: about {duration_text(seconds)} in all", file=sys.stderr)


def _run_cases(scenario_paths, out_dirs, *, formats, command, index_root=None, ellipses=False, model=None) -> int:
    from ..io.cases import run_and_write_all
    from ..io.progress import SIMULATED_TIME, ProgressBoard

    # Validate every scenario before running or writing anything.
    scenarios = [load_scenario(p) for p in scenario_paths]
    if model is not None:
        scenarios = [_with_model(s, model) for s in scenarios]
    if ellipses:  # --ellipses: as the scenario's [animation] ellipses = true
        for s in scenarios:
            if isinstance(s, PlanarScenario):
                raise BadInput(
                    f"{s.source}: --ellipses: the manipulability ellipses are drawn on two-link arms only; run this "
                    f"arm of {s.arm.n} links without --ellipses"
                )
        scenarios = [
            dataclasses.replace(s, animation=dataclasses.replace(s.animation, ellipses=True)) for s in scenarios
        ]
    if formats:
        from ..io.folders import animation_problem

        for scenario in scenarios:
            problem = animation_problem(scenario)
            if problem is not None:
                raise BadInput(problem)
    jobs = list(zip(scenarios, out_dirs(scenarios)))
    for _, out_dir in jobs:
        _refuse_a_file_as_folder(out_dir)
    names = [s.name for s in scenarios]
    _quote_cases(scenarios, formats)
    # The simulated time of each case above its animation's frames (no closing line: the frames' or the verdict
    # follows).
    simulation = ProgressBoard(names, doing="simulating", done=None, unit="s", bar_format=SIMULATED_TIME)
    board = ProgressBoard(names, first_line=len(names))
    status = EXIT_PASS
    written = []
    outcomes = run_and_write_all(jobs, formats, board.update, command, simulating=simulation.update)
    for (_, out_dir), (run, error) in zip(jobs, outcomes):
        if error is not None:
            print(f"rrarm: error: {error}", file=sys.stderr)  # one case's folder; the others are still reported
            status = max(status, EXIT_FAIL)
            continue
        written.append(run)
        print(run_summary(run, out_dir))
        if not run.verdict.passed:
            status = max(status, EXIT_FAIL)
    if index_root is not None and len(written) == len(jobs):
        from ..io.folders import write_index

        print(f"reports side by side: {write_index(index_root, written)}")
    return status


def cmd_run(args) -> int:
    fmt = None if args.no_animation else args.format
    return _run_cases(
        [args.scenario],
        lambda scenarios: [Path(args.out) if args.out else Path("out") / scenarios[0].name],
        formats=fmt,
        command=args.command_line,
        ellipses=args.ellipses,
        model=args.model,
    )


def cmd_demo(args) -> int:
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


def cmd_compare(args) -> int:
    from ..config.scenario import load_scenarios
    from ..io.cases import COMPARISON_FILES, compare_and_write, compare_seconds, worker_count
    from ..io.progress import SIMULATED_TIME, ProgressBoard
    from ..sim.limits import duration_text
    from ..io.documents import comparison_markdown
    from ..io.planar_comparison import planar_comparison_markdown

    scenarios = [s for path in args.scenarios for s in load_scenarios(path)]
    planar = [isinstance(s, PlanarScenario) for s in scenarios]
    if any(planar) and not all(planar):
        odd = scenarios[planar.index(not planar[0])]
        raise BadInput(
            f"{odd.source}: [arm]: a comparison's scenarios are all of two links or all of 3 to 7 links (their "
            f"tables differ); {scenarios[0].name} and {odd.name} are not: compare them apart"
        )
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
    print(
        f"running {len(scenarios)} scenarios in {workers} process{'es' if workers > 1 else ''}: {', '.join(names)}; "
        f"about {duration_text(compare_seconds(scenarios, workers))} with their figures",
        file=sys.stderr,
    )
    simulation = ProgressBoard(names, doing="simulating", done=None, unit="s", bar_format=SIMULATED_TIME)
    board = ProgressBoard(
        ["scenarios"], doing="running", done="all scenarios run and written", unit="scenario", first_line=len(names)
    )
    count = iter(range(1, len(scenarios) + 1))
    runs = _write(
        out,
        lambda: compare_and_write(
            scenarios,
            out,
            workers=workers,
            command=args.command_line,
            finished=lambda name: board.update("scenarios", next(count), len(scenarios)),
            simulating=simulation.update,
        ),
    )
    print((planar_comparison_markdown if all(planar) else comparison_markdown)(runs), end="")
    print(f"files in {out}/ (each scenario's own report in {out}/NAME/, all of them linked from {out}/index.html)")
    return EXIT_PASS


def cmd_sweep(args) -> int:
    from ..studies.cluster import dask_client, require_dask
    from ..studies.planar_sweep import PlanarSweep
    from ..studies.sweep import fallback_notice, load_sweep, run_sweep
    from ..studies.sweep_time import batch_sweep_time, record_fixed
    from ..compiled.throughput import COMPILE_SECONDS, batch_steps_per_second
    from ..io.folders import write_sweep
    from ..studies.batch_runs import kernel_compiled_here, rows_loop
    from ..io.progress import ProgressBoard

    sweep = load_sweep(args.sweep)
    out = Path(args.out) if args.out else Path("out") / f"sweep-{sweep.name}"
    _refuse_a_file_as_folder(out)
    if isinstance(sweep, PlanarSweep):
        return _planar_sweep(args, sweep, out)
    require_dask(address=args.dask, workers=args.workers)  # before the estimate: nothing said of a run not to be
    notice = fallback_notice(sweep)
    if notice is not None:
        print(f"rrarm: note: {notice}", file=sys.stderr)
    else:
        # On standard output: standard error keeps to one line when the runs are refused.
        compiled, compile_seconds = kernel_compiled_here(sweep.base), COMPILE_SECONDS[sweep.kernel]
        compile_note = ""
        if compiled is False:
            compile_note = f" (plus about {compile_seconds:.0f} s to compile the kernel on this machine's first use; it is then cached)"
        elif compiled is None:
            compile_note = (
                f" (plus up to about {compile_seconds:.0f} s if this machine has not compiled the kernel yet)"
            )
        loop = rows_loop(sweep.base) if sweep.kernel in ("rows", "contact") else None
        rate = batch_steps_per_second(sweep.kernel, module=None if loop is None else loop.__name__)
        quoted = batch_sweep_time(sweep, rate)
        print(
            f"{sweep.name}: {sweep.n_runs:,} runs of {sweep.base.simulation.duration:g} s, {quoted.text()}{compile_note}"
        )
    started = time.perf_counter()
    board = ProgressBoard([sweep.name], doing="running", done=f"{sweep.name}: all runs done", unit="run")
    with dask_client(address=args.dask, workers=args.workers) as client:
        try:
            result = run_sweep(sweep, progress=lambda done, total: board.update(sweep.name, done, total), client=client)
        except ValueError as exc:  # a combination of values that simulate_batch refuses (nothing written yet)
            raise BadInput(f"{args.sweep}: {exc}") from None
    _write(out, lambda: write_sweep(result, out))
    if notice is None and compiled is True and client is None:  # what this machine took beyond the runs, alone
        record_fixed(sweep, quoted, time.perf_counter() - started)
    summary = result.summary()
    if sweep.base.environment is not None:  # against walls: the contact's verdicts, no tracking figures
        print(f"{sweep.name}: {summary['runs']} runs ({sweep.kind}), {summary['succeeded']} completed")
        print(sweep_verdict_line(summary))
        print(f"files in {out}/")
        return EXIT_PASS
    rms = summary["steady_state_rms_error_m"]
    tol = sweep.base.verification.tolerance
    # Settled as a single run counts it: the band held from at most the run's end less its steady-state window.
    settled = summary.get("settled", 0)
    line = (
        f"{sweep.name}: {summary['runs']} runs ({sweep.kind}), {summary['succeeded']} completed, {settled} settled "
        f"below {tol:g} m by {result.settled_by:g} s"
    )
    if summary.get("settled_settling_time_s"):
        times = summary["settled_settling_time_s"]
        line += f" (their settling time median {times['median']:.3f} s, p95 {times['p95']:.3f} s)"
    if rms:
        line += f"; steady-state RMS |e| median {rms['median']:.2e} m, p95 {rms['p95']:.2e} m"
    from ..kinds.references import reference_kind

    if not reference_kind(sweep.base.reference).theory.tracking:  # a data run: tracking is not its specification
        line = (
            f"{sweep.name}: {summary['runs']} runs ({sweep.kind}), {summary['succeeded']} completed; data "
            "runs (the reference is not a tracking task): add [identify] to identify each one"
        )
    if "identification" in summary:  # a data run: what was identified, not how well it tracked
        from ..io.identification_folder import identification_spread_table

        line = (
            f"{sweep.name}: {summary['runs']} runs ({sweep.kind}), {summary['succeeded']} completed, "
            f"{summary['identification']['runs_identified']} identified\n"
            + identification_spread_table(summary["identification"])
        )
    print(line)
    verdicts = sweep_verdict_line(summary)
    if verdicts:
        print(verdicts)
    print(f"files in {out}/")
    return EXIT_PASS


def _planar_sweep(args, sweep, out: Path) -> int:
    """``rrarm sweep`` of a grid over an n-link base: its points side by side, each as ``rrarm run`` runs it."""
    from ..io.cases import worker_count
    from ..io.planar_sweep_folder import write_planar_sweep
    from ..io.progress import ProgressBoard
    from ..sim.limits import duration_text
    from ..studies.planar_points import BATCH_COMPILE_SECONDS, runs_in_batch
    from ..studies.planar_sweep import record_batch_fixed, run_planar_sweep

    if args.dask or args.workers:
        raise BadInput(
            f"{args.sweep}: --dask and --workers place the two-link batch's chunks; a grid over an arm of "
            f"{sweep.base.arm.n} links runs its points on this machine's cores: drop them"
        )
    workers = worker_count(sweep.n_runs)
    base = sweep.base
    compiled = False  # whether the n-link batch's loop is compiled already (the time then recorded is the sweep's)
    if runs_in_batch(base):
        from ..compiled.planar_kernel import planar_task_loop
        from ..compiled.throughput import compiled_on_disk

        how = "in the compiled n-link batch, each judged as `rrarm run` judges it"
        compiled = compiled_on_disk(planar_task_loop) is True
        if not compiled:
            how += f" (plus about {BATCH_COMPILE_SECONDS:.0f} s to compile the batch once; it is then cached on disk)"
    else:
        how = f"each as `rrarm run` runs it, {workers} at a time"
    print(
        f"{sweep.name}: {sweep.n_runs:,} runs of {base.simulation.duration:g} s on {base.arm.n} links, {how}: "
        f"about {duration_text(sweep.seconds(workers))}"
    )
    started = time.perf_counter()
    board = ProgressBoard([sweep.name], doing="running", done=f"{sweep.name}: all runs done", unit="run")
    result = run_planar_sweep(
        sweep, workers=workers, progress=lambda done, total: board.update(sweep.name, done, total)
    )
    _write(out, lambda: write_planar_sweep(result, out))
    if compiled:  # what this machine took beyond the runs, for the next quote (a compile is quoted apart)
        record_batch_fixed(sweep, time.perf_counter() - started)
    summary = result.summary()
    print(f"{sweep.name}: {summary['runs']} runs ({sweep.kind}), {summary['succeeded']} completed")
    print(sweep_verdict_line(summary))
    print(f"files in {out}/")
    return EXIT_PASS


def cmd_explore(args) -> int:
    from ..io.atomic import write_text_atomically
    from ..io.explorer import explorer_html

    scenario = load_two_link_scenario(args.scenario or exercise_scenario_path("vertical"), "rrarm explore")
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


#: Seconds `rrarm derive` takes where this machine has timed none (SymPy's import, the derivation, the printing:
#: 2.8 s in all, 3.7 s with --substitute, on the 2-core machine of 2026-12).
DERIVE_SECONDS = 2.5


#: Seconds `rrarm derive --links N` takes where this machine has timed none (measured on the 2-core machine of
#: 2026-12: 6.6 s for three links, 42 s for four; five take minutes, so N stops at four).
DERIVE_PLANAR_SECONDS = {3: 7.0, 4: 45.0}


def _derive_planar(args) -> int:
    """`rrarm derive --links N`, N = 3 or 4: the planar arm's model in link symbols."""
    if args.substitute or args.scenario or args.latex:
        raise BadInput("--links derives in symbols, as plain text: drop --substitute, the scenario and --latex")
    from ..sim.limits import duration_text
    from ..sim.measured_rates import rate_or, timed

    key = f"derive {args.links} links"
    seconds = 1.0 / rate_or(key, 1.0 / DERIVE_PLANAR_SECONDS[args.links])
    print(
        f"deriving B, C, N, p, J and J' of {args.links} links by Euler-Lagrange with SymPy: about "
        f"{duration_text(seconds)}",
        file=sys.stderr,
    )
    with timed(key, 1.0):
        try:
            from ..model.symbolic_planar import derive_planar, render_planar
        except ImportError:
            raise BadInput("rrarm derive needs SymPy; install it with: pip install 'rrarm[symbolic]'") from None
        text = (
            f"# Planar arm of {args.links} links derived by Euler-Lagrange (rrarm.model.symbolic_planar): link i "
            "of length l_i, centre of mass r_i along it, mass m_i, inertia iz_i\n\n"
            + render_planar(derive_planar(args.links))
        )
    sys.stdout.write(text)
    return EXIT_PASS


def cmd_derive(args) -> int:
    if not 2 <= args.links <= 4:
        raise BadInput(f"--links must be 2 to 4, got {args.links} (5 links or more take SymPy minutes)")
    if args.links > 2:
        return _derive_planar(args)
    if args.scenario and not args.substitute:  # checked before the derivation, which takes seconds
        raise BadInput("a scenario is used only with --substitute; add --substitute or drop the file")
    scenario = (
        load_two_link_scenario(args.scenario or exercise_scenario_path("vertical"), "rrarm derive --substitute")
        if args.substitute
        else None
    )
    from ..sim.limits import duration_text
    from ..sim.measured_rates import rate_or, timed

    # On standard error: standard output is the model, for a file or a pipe.
    key = "derive" + (" with numbers" if scenario is not None else "")
    seconds = 1.0 / rate_or(key, 1.0 / DERIVE_SECONDS)
    print(
        f"deriving B, C, N, p, J and J' by Euler-Lagrange with SymPy: about {duration_text(seconds)}", file=sys.stderr
    )
    with timed(key, 1.0):  # SymPy's import too: it is most of the first second
        try:
            from ..model.symbolic import derive, render
        except ImportError:
            raise BadInput("rrarm derive needs SymPy; install it with: pip install 'rrarm[symbolic]'") from None
        model = derive()
        header = "Planar RR arm derived by Euler-Lagrange (rrarm.model.symbolic)"
        if scenario is not None:
            model = model.substitute(scenario.arm)
            header += f", with the numbers of {args.scenario or 'the vertical exercise (scenarios/vertical.toml)'}"
        comment = "% " if args.latex else "# "
        text = comment + header + "\n\n" + render(model, latex=args.latex)
    sys.stdout.write(text)
    return EXIT_PASS


def cmd_export(args) -> int:
    from ..io.atomic import write_text_atomically
    from ..config.scenario import load_arm
    from ..model.planar import PlanarArm

    arm, plane, name, has_walls = load_arm(args.scenario)
    if isinstance(arm, PlanarArm) and (arm.n > 2 or arm.joint_limits is not None):
        # Modelled, not yet simulated (3+ links, or joint limits): the arm alone, as the file gives it.
        if has_walls:
            raise BadInput(
                f"{args.scenario}: [environment]: walls are exported with an arm the simulation runs (two links, "
                "no joint limits) only; drop them"
            )
        limited = ", joint limits" if arm.joint_limits is not None else ""
        environment, what = None, f"{arm.n} links{limited}, {plane} plane"
    else:
        scenario = load_scenario(args.scenario)
        if scenario.environment is not None and args.format == "urdf":
            raise BadInput(
                f"{args.scenario}: [environment]: URDF has no contact model, so the walls cannot go with the "
                "arm: export with --format mjcf"
            )
        arm, name, environment, what = scenario.arm, scenario.name, scenario.environment, f"{scenario.plane} plane"
    try:
        if args.format == "urdf":
            text = arm.to_urdf(name=name)
        else:
            text = arm.to_mjcf(name=name) if environment is None else arm.to_mjcf(name=name, environment=environment)
    except ValueError as exc:
        raise BadInput(f"{args.scenario}: cannot export to {args.format}: {exc}") from None
    if args.output is None:
        sys.stdout.write(text)
        return EXIT_PASS
    _write(Path(args.output), lambda: write_text_atomically(args.output, text))
    print(f"wrote {args.output} ({args.format.upper()}, {what}, g = {arm.g:g} m/s^2)")
    return EXIT_PASS


def cmd_schema(args) -> int:
    from .schemas import schema_json
    from ..io.atomic import write_text_atomically

    text = schema_json(args.format)
    if args.output is None:
        sys.stdout.write(text)
    else:
        _write(Path(args.output), lambda: write_text_atomically(Path(args.output), text))
    return EXIT_PASS


def cmd_excitation(args) -> int:
    from ..studies.excitation_scenario import (
        MAX_GAIN_STEPS,
        design_option,
        excitation_seconds,
        trial_seconds,
        choose_tracking_gains,
        excitation_scenario,
    )
    from ..io.identification_folder import excitation_provenance
    from ..io.progress import ProgressBoard
    from ..sim.limits import duration_text
    from ..config.shipped import checkout_schema_path
    from ..io.atomic import write_text_atomically
    from ..io.toml_text import toml_text

    # Options left out are not set here: excitation_scenario holds the defaults.
    given = {
        k: getattr(args, k)
        for k in ("period", "harmonics", "torque_limit", "periods", "seed", "starts")
        if hasattr(args, k)
    }
    starts = design_option(given, "starts")
    print(
        f"designing the excitation: {starts} random starts, then a run of one period to check the controller's "
        f"gains: about {duration_text(excitation_seconds(args.scenario, **given))} in all",
        file=sys.stderr,
    )
    board = ProgressBoard(["excitation"], doing="designing", done="excitation designed", unit="start")
    document, design = excitation_scenario(
        args.scenario, progress=lambda done, total: board.update("excitation", done, total), **given
    )
    period = design.excitation.period
    print(
        f"checking that the controller tracks it: up to {MAX_GAIN_STEPS + 1} runs of one {period:g} s period, "
        f"about {duration_text(trial_seconds(args.scenario, period))} each",
        file=sys.stderr,
    )
    trials = ProgressBoard(["gains"], doing="trying gains", done="gains chosen", unit="run")
    document, choice = choose_tracking_gains(
        document, period, progress=lambda done, total: trials.update("gains", done, total)
    )
    out = Path(args.output) if args.output else Path(args.scenario).with_name(f"{document['name']}.toml")
    schema = checkout_schema_path("scenario")
    header = f"Written by `{args.command_line}`."
    if schema is None:  # an installed rrarm: no path to name that the next reader of the file would have
        header += "\nFor an editor's completion: `rrarm schema -o scenario.schema.json`, then `#:schema scenario.schema.json`."
    if choice.changed:
        header += f"\n{choice.note[0].upper()}{choice.note[1:]}."
    text = toml_text(document, header=header, schema=schema, relative_to=out.parent)
    provenance_path = out.with_name(f"{out.stem}.provenance.json")
    provenance = excitation_provenance(args.scenario, out, text, seed=given.get("seed"))
    _write(out, lambda: write_text_atomically(out, text))
    _write(provenance_path, lambda: write_text_atomically(provenance_path, json.dumps(provenance, indent=2) + "\n"))
    e = design.excitation
    print(
        f"excitation: {e.harmonics} harmonics of a {e.period:g} s period; cond(Y) {design.condition_number:.3g} "
        f"(best random start {design.starting_condition_number:.3g}); min |sin q2| {design.min_abs_sin_q2:.2f}; "
        f"peak model torque {design.peak_torque_n_m[0]:.1f}, {design.peak_torque_n_m[1]:.1f} N m; peak rate "
        f"{max(design.peak_rate_rad_s):.2f} rad/s"
    )
    print(("gains: " if choice.passes else "rrarm: warning: ") + choice.note)
    print(
        f"scenario written to {out} (its provenance in {provenance_path.name}); run it with `rrarm run {out}`, "
        "then `rrarm identify` its folder"
    )
    return EXIT_PASS


def cmd_identify(args) -> int:
    from ..analysis.identification import identify_parameters
    from ..config.identification_input import load_identification_samples, parse_column_mapping
    from ..io.identification_folder import identification_provenance, identification_summary, write_identification

    try:
        columns = parse_column_mapping(args.columns) if args.columns else None
        samples = load_identification_samples(args.samples, scenario=args.scenario, columns=columns)
        model = identify_parameters(
            samples.t,
            samples.q,
            samples.tau,
            l1=samples.known_arm.l1,
            g=samples.known_arm.g,
            coulomb_velocity=args.coulomb_velocity or samples.known_arm.coulomb_velocity,
            cutoff_hz=args.cutoff,
            zero_order_hold=samples.zero_order_hold,
            friction=None if args.friction == "auto" else args.friction,
        )
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    # Beside what was identified (a run's folder, a CSV), not under the current folder.
    out = Path(args.out) if args.out else Path(args.samples).parent / f"identify-{samples.name}"
    provenance = identification_provenance(args.samples, args.scenario)
    files = _write(
        out, lambda: write_identification(model, samples, out, command=args.command_line, provenance=provenance)
    )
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
    from ..grading.class_grading import CONFIG_NAME
    from ..grading.config import GradingConfig, load_grading_config

    found = Path(args.config) if args.config else None
    if found is None:
        folders = [p if p.is_dir() else p.parent for p in map(Path, paths)]
        found = next((f / CONFIG_NAME for f in folders if (f / CONFIG_NAME).is_file()), None)
    config = load_grading_config(found) if found else GradingConfig()
    if args.seed is not None:
        import dataclasses

        config = dataclasses.replace(config, seed=args.seed)
    return config, found


def cmd_grade(args) -> int:
    import json

    from ..grading.grade import SubmissionError, grade_submission
    from ..io.atomic import write_text_atomically
    from ..grading.output import gradescope_json, report_json, report_text, write_templates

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
        print(
            "wrote " + ", ".join(str(f) for f in files) + "; a student runs `rrarm grade submission.py`; "
            "pushed as a GitHub Classroom template, the workflow grades each push"
        )
        return EXIT_PASS
    if not paths:
        raise BadInput("give the submission to grade (a .py file or a notebook, or folders of them), or --template DIR")
    if len(paths) > 1 or Path(paths[0]).is_dir() or args.out or args.workers or args.dask or args.regrade:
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
            from ..grading.platforms import classroom_output_line

            with open(args.classroom, "a", encoding="utf-8") as f:
                f.write(classroom_output_line(report))

    _write(Path(args.json or args.gradescope or args.classroom or "."), write)
    return EXIT_PASS


def _gradescope_bundle(args, paths) -> int:
    """``rrarm grade --gradescope-bundle DIR``: Gradescope's autograder files, with the teacher's grading file."""
    from ..grading.output import grading_toml
    from ..grading.platforms import write_gradescope_bundle

    if paths or args.template:
        raise BadInput("--gradescope-bundle DIR writes the autograder; give it alone (with --config and --install)")
    if args.config:
        from ..grading.config import load_grading_config

        load_grading_config(args.config)  # refused here, not on Gradescope, when it cannot be read
        text = Path(args.config).read_text(encoding="utf-8")
    else:
        text = grading_toml()
    try:
        files = write_gradescope_bundle(args.gradescope_bundle, text, args.install)
    except FileExistsError as exc:
        raise BadInput(str(exc)) from None
    installs = args.install or f"the rrarm that wrote it ({files[-1].name}, inside autograder.zip)"
    print(
        f"wrote {', '.join(str(f) for f in files)}: upload autograder.zip as the assignment's autograder "
        f"(Ubuntu 24.04 base image); its setup.sh installs {installs}"
    )
    return EXIT_PASS


def _grading_provenance(submissions, reports, config_path) -> dict:
    """A class folder's ``provenance.json``: the grading file, every submission graded, the grading's seed."""
    from ..io.provenance import input_file, provenance_document

    inputs = [] if config_path is None else [input_file("grading file", config_path)]
    inputs += [input_file(f"submission {s.name}", s.path) for s in submissions if s.path is not None]
    # The seed the hidden case was drawn with (the grading file's, else one drawn for this grading).
    return provenance_document("grade", inputs=inputs, seeds={"grading": reports[0].seed if reports else None})


def _regrade_plan(args, out: Path, submissions, config):
    """What ``--regrade NAME...`` grades: (the config with the class's seed, the kept reports by name, the
    submissions to grade); refuses, naming what is wrong, a folder that holds no earlier grading of this class."""
    import dataclasses
    import json

    from ..grading.output import report_from_json
    from ..kinds.keys import did_you_mean

    summary_path = out / "class_summary.json"
    if not (out / "gradebook.csv").is_file() or not summary_path.is_file():
        raise BadInput(f"--regrade: {out} holds no earlier grading of a class (no gradebook.csv); grade it whole first")
    seed = json.loads(summary_path.read_text(encoding="utf-8")).get("seed")
    if args.seed is not None and args.seed != seed:
        raise BadInput(f"--regrade grades with the class's seed {seed}, so that every row is graded alike; drop --seed")
    names = {s.name for s in submissions}
    for name in args.regrade:
        if name not in names:
            raise BadInput(
                f"--regrade {name}: no such submission in {', '.join(map(str, args.submission))}{did_you_mean(name, names)}"
            )
    kept = {}
    for s in submissions:
        if s.name in args.regrade:
            continue
        path = out / s.name / "result.json"
        try:
            kept[s.name] = report_from_json(json.loads(path.read_text(encoding="utf-8")))
        except (OSError, ValueError) as exc:
            raise BadInput(f"--regrade: {path} cannot be read ({exc}); grade the whole class again") from None
    return dataclasses.replace(config, seed=seed), kept, [s for s in submissions if s.name in args.regrade]


def _grade_class(args, paths) -> int:
    """``rrarm grade PATH...``: every submission under the paths, into a gradebook and a class summary."""
    from ..studies.cluster import dask_client
    from ..grading.grade import SubmissionError
    from ..grading.class_grading import find_submissions, grade_class, grading_seconds
    from ..io.cases import worker_count
    from ..grading.class_output import write_class
    from ..io.progress import ProgressBoard
    from ..sim.limits import duration_text

    if args.json or args.gradescope or args.classroom:
        raise BadInput(
            "--json, --gradescope and --classroom are for one submission; a class's files go into --out DIR, one "
            "folder per submission (result.json, results.json, feedback.md)"
        )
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
    everyone, kept = submissions, {}
    if args.regrade:
        config, kept, submissions = _regrade_plan(args, out, everyone, config)
    workers = worker_count(len(submissions), args.workers)
    print(
        f"grading {len(submissions)} submission(s) "
        + (f"with {found}" if found else "with the default grading")
        + (
            f" on the Dask cluster at {args.dask}"
            if args.dask
            else f" on {workers} worker(s), about {duration_text(grading_seconds(len(submissions), config, workers))}"
        )
    )
    board = ProgressBoard(["class"], doing="grading", done="all submissions graded", unit="submission")
    with dask_client(address=args.dask) as client:
        reports = grade_class(
            submissions,
            config,
            workers=workers,
            client=client,
            progress=lambda done, total: board.update("class", done, total),
        )
    if args.regrade:  # the rows graded again in their places, every other as the earlier grading left it
        fresh = dict(zip((s.name for s in submissions), reports))
        submissions, reports = everyone, [fresh.get(s.name) or kept[s.name] for s in everyone]
    summary = _write(
        out,
        lambda: write_class(
            submissions, reports, out, config, provenance=_grading_provenance(submissions, reports, found)
        ),
    )
    top = ", ".join(f"{m['part']}: {m['name']} ({m['count']})" for m in summary["mistakes"][:3]) or "none"
    unread = len(summary["not_graded"])
    counted = f"{summary['submissions'] - unread} graded" + (f", {unread} not graded (0 points)" if unread else "")
    print(
        f"{counted} (seed {summary['seed']}): mean {summary['mean']:.1f} / "
        f"{summary['max_score']:g}, median {summary['median']:.1f}, full marks: {summary['full_marks']}; "
        f"most frequent mistakes: {top}"
    )
    for name, why in summary["not_graded"].items():
        print(f"  {name}: not graded: {why}")
    print(f"files in {out}/ (gradebook.csv, class_summary.json, class_summary.png, one folder per submission)")
    return EXIT_PASS
