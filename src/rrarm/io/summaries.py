"""The terminal's summary of a finished run: its verdict in a line, the figures that explain it, its folder.

The command line prints it after ``rrarm run`` and ``rrarm demo`` (and a sweep's verdicts after ``rrarm sweep``); it holds no numerics (the verdict and the
metrics are the run's), only how they read.
"""

from __future__ import annotations

import math
from pathlib import Path

__all__ = ["run_summary", "planar_run_summary", "sweep_verdict_line"]


def run_summary(run, out_dir: Path) -> str:
    """What the terminal shows of one finished run: the verdict, the figures that explain it, where its files are.

    Parameters
    ----------
    run : ScenarioRun
    out_dir : Path
        Its folder.

    Returns
    -------
    str
        A few lines.
    """
    from ..analysis.adaptive import estimate_errors
    from ..analysis.verdict import COMMON_CHECKS
    from ..studies.planar_experiment import PlanarScenarioRun

    if isinstance(run, PlanarScenarioRun):
        return planar_run_summary(run, out_dir)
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
    elif math.isfinite(m.settling_time_s):  # in the band only for the run's last moments
        settling = (
            f"not settled: below {tol:g} m only from {m.settling_time_s:.3f} s, less than the "
            f"{m.steady_state_window_s:g} s window before the end"
        )
    else:
        settling = f"never settled below {tol:g} m"
    if math.isfinite(d.predicted_settling_time_s):
        settling += f" (predicted {d.predicted_settling_time_s:.3f} s)"
    theory = [c for c in run.verdict.checks if c.name not in COMMON_CHECKS and c.passed is not None]
    closed_form = checks.get("matches_error_dynamics")
    unjudged = f" (not judged: {closed_form.reason})" if closed_form is not None and closed_form.passed is None else ""
    if d.space == "task":
        design = (
            f"largest deviation from e'' + K_D e' + K_P e = 0: {d.max_deviation_from_closed_form_m:.1e} m{unjudged}"
        )
    elif d.space == "joint":
        design = (
            f"largest deviation of the joint error from its closed form: {d.max_deviation_from_closed_form_rad:.1e} "
            f"rad{unjudged}"
        )
    elif run.energy is not None:
        design = (
            f"energy balance of V to {run.energy.relative_residual:.1e} V(0), V from {run.energy.lyapunov_j[0]:.3g} "
            f"to {run.energy.lyapunov_j[-1]:.3g} J"
        )
        errors = estimate_errors(run.result)
        if errors:
            worst = max(errors, key=lambda k: abs(errors[k]))
            rigid = [abs(v) for k, v in errors.items() if k in ("alpha", "beta", "delta", "gamma1", "gamma2")]
            design += (
                f"; final estimates within {100 * max(rigid):.1f} % of the plant's rigid-body parameters, "
                f"worst {worst} {100 * errors[worst]:+.1f} %"
            )
    elif theory:
        design = "; ".join(_with_margin(c) for c in theory)
    else:
        design = "no designed error dynamics: tracking checks only"
    lines = [
        f"{run.scenario.name}: {verdict}",
        f"  final |e| {m.final_error_m:.2e} m, {settling}",
        f"  {design}; peak |tau| {peak[0]:.1f}, {peak[1]:.1f} N m; min |det J| {m.min_abs_det_j_m2:.3f} m^2",
    ]
    if m.saturation_fraction is not None:
        sat, limit = m.saturation_fraction, m.torque_limit_n_m
        lines.append(
            f"  saturated {100 * sat[0]:.1f} % / {100 * sat[1]:.1f} % of the time at {limit[0]:g}, {limit[1]:g} N m"
        )
    if not run.result.success and run.result.message not in run.verdict.reason:
        lines.append(f"  simulation {run.result.message}")
    lines.append(f"  files in {out_dir}/")
    return "\n".join(lines)


def _verdict_text(verdict) -> str:
    text = "PASS" if verdict.passed else f"FAIL: {verdict.reason}"
    if verdict.not_evaluated_checks:
        n = len(verdict.not_evaluated_checks)
        text += f" ({n} check{'s' if n != 1 else ''} not evaluated: see metrics.json)"
    return text


def planar_run_summary(run, out_dir: Path) -> str:
    """:func:`run_summary` of an n-link run: the verdict, the tip's settling, its law's checks, its folder.

    Parameters
    ----------
    run : PlanarScenarioRun
    out_dir : Path

    Returns
    -------
    str
    """
    from ..analysis.verdict import COMMON_CHECKS

    verdict = run.verdict
    m, d, tol = verdict.loop, verdict.design, verdict.settings.tolerance
    if m.settled:
        settling = f"settled below {tol:g} m at {m.settling_time_s:.3f} s"
    else:
        settling = f"not settled below {tol:g} m for the last {m.steady_state_window_s:g} s"
    if math.isfinite(d.predicted_settling_time_s):
        settling += f" (predicted {d.predicted_settling_time_s:.3f} s)"
    theory = [c for c in verdict.checks if c.name not in COMMON_CHECKS and c.passed is not None]
    closed_form = [c for c in verdict.checks if c.name.startswith("matches_") and c.passed is not None]
    judged = "; ".join(_with_margin(c) for c in (*closed_form, *(c for c in theory if c not in closed_form)))
    peak = ", ".join(f"{v:.1f}" for v in m.peak_torque_n_m)
    lines = [
        f"{run.scenario.name}: {_verdict_text(verdict)}",
        f"  {run.scenario.arm.n} links; final |e| {m.final_error_m:.2e} m, {settling}",
        f"  {judged or 'tracking checks only'}",
        f"  peak |tau| {peak} N m; min sqrt(det J J^T) {m.min_abs_det_j_m2:.3f} m^2",
    ]
    if not run.result.completed and run.result.message not in verdict.reason:
        lines.append(f"  simulation {run.result.message}")
    lines.append(f"  files in {out_dir}/")
    return "\n".join(lines)


def _with_margin(check) -> str:
    """A check of the kind's own theory with what its figure means: "reaching_condition -2.27 against 0 m/s^2
    (PASS, 2.27 to spare)"; a check whose figure is not an upper bound's prints as measured."""
    unit = f" {check.unit}" if check.unit else ""
    if check.measured is None or check.threshold is None:
        return f"{check.name} ({check.status})"
    margin = check.threshold - check.measured
    if check.passed and margin >= 0:
        meaning = f"PASS, {margin:.3g} to spare"
    elif not check.passed and margin < 0:
        meaning = f"FAIL, {-margin:.3g} over"
    else:
        meaning = check.status
    return f"{check.name} {check.measured:.3g} against {check.threshold:.3g}{unit} ({meaning})"


def sweep_verdict_line(summary: dict) -> str:
    """One line of a sweep's verdicts: how many runs PASSed, the checks that FAILed most, those not evaluated.

    Parameters
    ----------
    summary : dict
        A sweep's ``summary.json`` (:meth:`rrarm.studies.sweep.SweepResult.summary`), with ``verdicts`` and
        ``checks``.

    Returns
    -------
    str
        "" when the summary holds no verdicts.
    """
    verdicts, checks = summary.get("verdicts"), summary.get("checks", {})
    if not verdicts:
        return ""
    line = "verdicts (each run judged as `rrarm run` judges it): " + ", ".join(
        f"{n:,} {label}" for label, n in sorted(verdicts.items(), key=lambda item: item[0] != "PASS")
    )
    failed = sorted(((c["FAIL"], name) for name, c in checks.items() if c["FAIL"]), reverse=True)
    if failed:
        line += "; FAILed most: " + ", ".join(f"{name} {n:,}" for n, name in failed[:3])
    batch_only = [
        name
        for name, c in checks.items()
        if any(reason.startswith("not evaluated in the batch") for reason in c["not_evaluated_because"])
    ]
    if batch_only:
        line += f"; not evaluated in the batch (rrarm run of a point makes it): {', '.join(batch_only)}"
    # A check judged in some runs and not in others (a rest check where the tip still moves at the end): a PASS
    # then claims less in those runs, which the line says, with the commonest reason.
    runs = sum(verdicts.values())
    partial = sorted(
        (
            (c["not evaluated"], name, c)
            for name, c in checks.items()
            if 0 < c["not evaluated"] < runs and name not in batch_only
        ),
        key=lambda item: (-item[0], item[1]),
    )
    if partial:
        parts = []
        for n, name, c in partial[:3]:
            reason = (
                max(c["not_evaluated_because"].items(), key=lambda item: item[1])[0]
                if c["not_evaluated_because"]
                else ""
            )
            parts.append(f"{name} in {n:,}" + (f" ({reason})" if reason else ""))
        line += "; not evaluated in some runs: " + ", ".join(parts)
    return line
