"""Conformance: every scenario feature, run along every execution path that claims it, against the reference path.

Run:  .venv/bin/python validation/conformance.py     (needs the test extras and Debian's chromium for the page)

The matrix below has a row for every feature of :data:`rrarm.studies.paths.FEATURES` (alone, and a few
combined). Each row runs

* ``run``: :func:`rrarm.run_scenario`, the reference (DOP853 under continuous control, RK4 restarted at
  every tick under sampled control);
* ``run-rk4``: the same with method "RK4", the fixed-step scheme the batch and the page use, which
  separates integration error from implementation error under continuous control;
* ``batch``: the row alone through the compiled batch (:func:`rrarm.studies.batch_runs.run_in_batch`): the
  vectorized kernel for the exercise's law on a circle or a point, the loop assembled from the rows for
  every other kind;
* ``explorer``: the page's JavaScript in headless Chromium, as the page starts;

and compares each path with its pair: batch and explorer against ``run-rk4`` (the same scheme: they
must agree to rounding), ``run-rk4`` against ``run`` (the integrator: they agree to its accuracy). The n-link
rows (:data:`PLANAR_MATRIX`) run along ``rrarm run``'s path (:func:`rrarm.simulate_planar`) and the compiled
n-link batch, the same RK4: every sample must agree to rounding, each run end the same way with the same verdict.
A path that does not claim a row's feature must refuse it, naming the key. Printed: the largest
deviation of each pair over the matrix, per quantity, beside the tolerance ``tests/test_conformance.py``
enforces.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

import rrarm
from rrarm.studies.batch_runs import batch_spec, run_in_batch
from rrarm.studies.parallel import run_each
from rrarm.studies.paths import BATCH, EXPLORER, scenario_features
from rrarm.config.scenario import ScenarioError
from rrarm.io.explorer import explorer_html

#: The conformance matrix: name -> scenario sections (over a 2 s vertical-plane exercise).
MATRIX = {
    "ideal": {},
    "sampled-200Hz": {"controller": {"rate": 200.0}},
    "torque-limit": {"controller": {"torque_limit": [40.0, 15.0]}},
    "model-mismatch": {"controller": {"model": {"relative_error": {"m2": 0.2, "iz1": -0.1}}}},
    "payload": {"arm": {"plane": "horizontal"}, "payload": {"mass": 0.5}},
    "noise": {"controller": {"rate": 250.0}, "noise": {"q_std_deg": 0.1, "qd_std_deg_s": 0.5, "seed": 3}},
    "damped-band": {"arm": {"plane": "horizontal"}, "reference": {"radius": 0.585686},
                    "controller": {"singularity_policy": "damped", "damping": 0.05, "damping_band": 0.1}},
    "damped-constant": {"controller": {"singularity_policy": "damped_constant", "damping": 0.05}},
    "fixed-point": {"reference": {"type": "point", "point": [1.2, 0.7]}},
    "per-axis-gains": {"controller": {"kp": [16.0, 36.0], "kd": [8.0, 10.0]}},
    "initial-rates": {"initial": {"q_deg": [-60.0, 120.0], "qd_deg_s": [20.0, -30.0]}},
    "clockwise-phase": {"reference": {"direction": "clockwise", "phase_deg": 40.0, "omega": 1.5}},
    "singular-stop": {"arm": {"plane": "horizontal"}, "reference": {"center": [0.0, 0.0], "radius": 1.9, "omega": 0.5},
                      "controller": {"kp": 100.0, "kd": 2.0}, "simulation": {"duration": 3.0, "singularity_threshold": 0.1}},
    # A fixed step may jump from outside the threshold straight to a diverged state, where the adaptive
    # step finds the crossing: the integrator pair compares only that both stopped, and when.
    "singular-jump": {"arm": {"plane": "horizontal"}, "reference": {"center": [0.0, 0.0], "radius": 1.9, "omega": 0.5},
                      "controller": {"kp": 100.0, "kd": 2.0}, "simulation": {"duration": 3.0}},
    "combined": {"controller": {"rate": 500.0, "torque_limit": 60.0, "singularity_policy": "damped", "damping": 0.1,
                                "model": {"relative_error": {"m1": 0.1}}},
                 "payload": {"mass": 0.3}, "noise": {"q_std_rad": 1e-3, "seed": 11}},
    # Kinds the explorer does not run (it must refuse them); the batch runs them on the loop of every kind.
    "joint-computed-torque": {"controller": {"type": "joint_computed_torque"}},
    "operational-pd": {"controller": {"type": "operational_pd", "kp": 400.0, "kd": 80.0}},
    "joint-pd": {"controller": {"type": "joint_pd"}},
    "segment": {"reference": {"type": "segment", "start": [1.0, 0.2], "end": [1.2, 1.0], "travel_time": 0.8}},
    "ellipse": {"reference": {"type": "ellipse", "center": [1.0, 0.8], "semi_axes": [0.4, 0.2]}},
    "lemniscate": {"reference": {"type": "lemniscate"}},
    "excitation": {"reference": {"type": "excitation", "period": 4.0, "offset_rad": [-0.2, 1.9],
                                 "sine_rad_s": [[0.3, -0.3], [0.2, -0.2]], "cosine_rad_s": [[0.2, -0.1], [-0.4, 0.2]]},
                   "initial": {"q_deg": [-16.93, 119.80]}},
    "adaptive-operational": {"controller": {"type": "adaptive_operational", "model": {"relative_error": {"m2": 0.2}}}},
    "adaptive-joint": {"controller": {"type": "adaptive_joint", "model": {"relative_error": {"m2": 0.2}}}},
    "sliding-mode": {"controller": {"type": "sliding_mode", "model": {"relative_error": {"m2": 0.2}}}},
    "joint-robust": {"controller": {"type": "joint_robust", "boundary_layer": 0.05,
                                    "model": {"relative_error": {"m1": 0.2, "m2": 0.2}}}},
    "friction-compensated": {"arm": {"fv1": 0.5, "fv2": 0.2, "fc1": 0.3, "fc2": 0.2, "coulomb_velocity": 0.05}},
    "friction-unknown": {"arm": {"fv1": 0.5, "fv2": 0.2, "fc1": 0.3, "fc2": 0.2, "coulomb_velocity": 0.05},
                         "controller": {"model": {"fv1": 0.0, "fv2": 0.0, "fc1": 0.0, "fc2": 0.0}}},
    # The kinds beyond the exercise's with the loop's conditions, on the loop assembled from the rows.
    "kinds-combined": {"arm": {"fv1": 0.3, "fc2": 0.2}, "payload": {"mass": 0.2},
                       "reference": {"type": "lemniscate"},
                       "controller": {"type": "joint_pd", "rate": 500.0, "torque_limit": [60.0, 25.0],
                                      "kp": [150.0, 80.0], "kd": [30.0, 15.0], "model": {"relative_error": {"m1": 0.1}}},
                       "noise": {"q_std_deg": 0.05, "qd_std_deg_s": 0.2, "seed": 5}},
    "adaptive-projection-friction": {"arm": {"fv1": 0.4, "fv2": 0.25, "fc1": 0.3, "fc2": 0.2},
                                     "reference": {"type": "ellipse", "center": [1.0, 0.8], "semi_axes": [0.4, 0.2]},
                                     "controller": {"type": "adaptive_joint", "projection": True, "torque_limit": 80.0,
                                                    "adaptation_gain": [10, 10, 10, 100, 100, 0, 10, 10, 10],
                                                    "model": {"fv1": 0.0, "fv2": 0.0, "fc1": 0.0, "fc2": 0.0}}},
    "sliding-mode-segment-limited": {"reference": {"type": "segment", "start": [1.0, 0.2], "end": [1.2, 1.0],
                                                  "travel_time": 0.8},
                                    "controller": {"type": "sliding_mode", "torque_limit": 50.0}},
}  # fmt: skip

#: The rows with walls: shipped interaction scenarios (path under scenarios/) and sections over them. `rrarm run`
#: integrates walls by DOP853 only (stopping at each onset and loss), so the batch's loop with walls is compared
#: with it directly ("batch vs run"), at :data:`WALL_STEP`, to the issue's tolerances below.
WALL_MATRIX = {
    "walls-force-position-loop": ("interaction/press_force.toml", {}),
    "walls-force-velocity-loop": ("interaction/press_force.toml", {"controller": {"inner_loop": "velocity", "kf": 1e-3}}),
    "walls-compliance": ("interaction/press_compliance.toml", {}),
    "walls-compliance-sampled-noisy": ("interaction/press_compliance.toml",
                                       {"controller": {"rate": 500.0, "torque_limit": 60.0},
                                        "noise": {"q_std_deg": 0.01, "qd_std_deg_s": 0.05, "force_std": 0.2, "seed": 4}}),
    "walls-impedance-sensor-friction": ("interaction/circle_impedance.toml", {}),
    "walls-impedance-hunt-crossley": ("interaction/circle_impedance.toml",
                                      {"controller": {"force_measurement": False},
                                       "environment": {"walls": [{"type": "hunt_crossley", "point": [1.4, 0.0],
                                                                  "normal": [-1.0, 0.0], "stiffness": 5000.0,
                                                                  "damping": 2000.0, "friction": 0.3}]}}),
    "walls-admittance": ("interaction/press_admittance.toml", {}),
    "walls-hybrid": ("interaction/wipe_hybrid.toml", {}),
    "walls-corner-compliance": ("interaction/press_compliance.toml",
                                {"reference": {"point": [1.321, 0.921]},
                                 "environment": {"walls": [{"point": [1.3, 0.0], "normal": [-1.0, 0.0], "stiffness": 1e4,
                                                            "damping": 50.0},
                                                           {"point": [0.0, 0.9], "normal": [0.0, -1.0], "stiffness": 5e3,
                                                            "damping": 20.0, "friction": 0.1}]}}),
    # The exercise's circle touching a wall 0.1 nm inside its rightmost point: onset and loss 31 us apart, both
    # inside one step (found where the penetration's rate turns).
    "walls-graze": ("interaction/circle_impedance.toml",
                    {"controller": {"type": "operational_space", "md": None, "kd": None, "kp": None,
                                    "force_measurement": None},
                     "initial": {"q_deg": None, "on_reference": True}, "reference": {"phase_deg": 90.0},
                     "simulation": {"duration": 5.0},
                     "environment": {"walls": [{"point": [1.5 - 1e-10, 0.0], "normal": [-1.0, 0.0],
                                                "stiffness": 5000.0, "damping": 10.0}]}}),
    "walls-exercise-law-model-mismatch": ("interaction/circle_impedance.toml",
                                          {"controller": {"type": "operational_space", "md": None, "kd": None, "kp": None,
                                                          "force_measurement": None,
                                                          "model": {"relative_error": {"m2": 0.1}}}}),
}  # fmt: skip

#: The batch's step for the wall rows [s]: a stiff wall's impact is the loop's fastest motion (a 1e4 N/m wall
#: under the corner row's compliance law: its normal force 4.8e-6 of the peak from DOP853's at 1 ms, 3.7e-7 at
#: 0.5 ms, RK4's fourth order).
WALL_STEP = 5e-4

#: The walls' tolerances, batch against `rrarm run` (the issue's): each contact event's time [s], the tip's
#: position [m] at every sample, the walls' normal force at every sample relative to max(f_d, its peak).
WALL_TOLERANCES = {"status": 0.0, "events": 0.0, "contact_time": 1e-6, "position": 1e-7, "force": 1e-6,
                   "verdict": 0.0}  # fmt: skip

#: Tolerances per pair and quantity: "same scheme" pairs agree to rounding, run-rk4 vs run to the integrator.
#: Units: m for |e| along the run and the error metrics, s for times, m^2 and m for the singularity metrics;
#: torques relative to max(1 N m, |torque|); fractions of the samples.
TOLERANCES = {
    "same scheme": {"trajectory": 1e-10, "error": 1e-10, "time": 1e-6, "torque": 1e-9, "singular": 1e-12,
                    "fraction": 1e-12, "stop_time": 1e-9},
    "integrator": {"trajectory": 2e-6, "error": 2e-6, "time": 1e-3, "torque": 1e-5, "singular": 1e-6,
                   "fraction": 0.02, "stop_time": 5e-3},
}  # fmt: skip

_KIND = {
    "final_error_m": "error", "max_error_m": "error", "steady_state_rms_error_m": "error", "settling_time_s": "time",
    "peak_torque_n_m": "torque", "steady_state_peak_torque_n_m": "torque", "max_torque_excess_n_m": "torque",
    "saturation_fraction": "fraction", "damping_active_fraction": "fraction", "min_abs_det_j_m2": "singular",
    "min_singular_value_m": "singular",
}  # fmt: skip


#: Rows run for 1 s instead of 2 s: the kinds beyond the exercise's law, whose single RK4 runs (with their
#: theory's integrands) cost the most in Python; a second is 1,000 steps of every term of each law.
SHORT_ROWS = ("joint-computed-torque", "operational-pd", "joint-pd", "segment", "ellipse", "lemniscate", "excitation",
              "adaptive-operational", "adaptive-joint", "sliding-mode", "joint-robust", "friction-compensated", "friction-unknown",
              "kinds-combined", "adaptive-projection-friction", "sliding-mode-segment-limited")  # fmt: skip


def scenario_of(name: str) -> rrarm.Scenario:
    """The matrix row ``name`` as a scenario."""
    duration = 1.0 if name in SHORT_ROWS else 2.0
    data = {"arm": {"plane": "vertical"}, "initial": {"q_deg": [-60.0, 120.0]}, "simulation": {"duration": duration},
            "verification": {"steady_state_window": duration / 4.0}}  # fmt: skip
    for section, table in MATRIX[name].items():
        data[section] = {**data.get(section, {}), **table}
    return rrarm.parse_scenario(data, origin=f"{name}.toml", default_name=name)


def wall_scenario_of(name: str) -> rrarm.Scenario:
    """The wall row ``name`` as a scenario: its shipped file with the row's sections over it (None drops a key)."""
    import tomllib

    path, sections = WALL_MATRIX[name]
    data = tomllib.loads((Path(__file__).resolve().parents[1] / "scenarios" / path).read_text())
    for section, table in sections.items():
        merged = {**data.get(section, {}), **table}
        data[section] = {k: v for k, v in merged.items() if v is not None}
    return rrarm.parse_scenario(data, origin=f"{name}.toml", default_name=name)


def compare_walls(batch, run) -> dict:
    """The batch's run against `rrarm run`'s, in :data:`WALL_TOLERANCES`' quantities (inf where they disagree in
    kind: status, the events' number or kinds, the samples, the verdict)."""
    s, result = batch.samples, run.result
    out = {"status": 0.0 if str(s.status[0]) == result.status else math.inf}
    if out["status"] or np.sum(np.isfinite(s.t[0])) != result.t.size:
        return {**out, "events": math.inf}
    events = s.contact.events(0)
    expected = [(e.t, e.wall, e.kind) for e in result.contact.events]
    same = len(events) == len(expected) and all(a[1:] == b[1:] for a, b in zip(events, expected))
    out["events"] = 0.0 if same else math.inf
    out["contact_time"] = max((abs(a[0] - b[0]) for a, b in zip(events, expected)), default=0.0) if same else math.inf
    q = np.stack([s.q[0, : result.t.size, 0], s.q[0, : result.t.size, 1]], axis=1)
    out["position"] = float(np.max(np.linalg.norm(result.arm.tip_position(q) - result.p, axis=1)))
    read_back = batch.run_result(0, arm=result.arm, controller=run.controller, reference=result.reference,
                                 singularity_threshold=result.settings.singularity_threshold_m2,
                                 environment=result.contact.environment)  # fmt: skip
    force, reference = read_back.contact.normal_force, result.contact.normal_force
    scale = max(float(getattr(run.controller, "force", 0.0)), float(np.max(np.abs(reference))), 1e-12)
    out["force"] = float(np.max(np.abs(force - reference))) / scale
    from rrarm.kinds.verdicts import judge

    verdict, _ = judge(read_back, run.scenario.verification)
    out["verdict"] = 0.0 if verdict.label == run.verdict.label else math.inf
    return out


def run_wall_matrix(names=None, workers=None) -> dict:
    """Every wall row, batch against `rrarm run`: row -> deviations by quantity (:data:`WALL_TOLERANCES`)."""
    names = list(names or WALL_MATRIX)
    runs = run_each(_wall_paths, names, workers=min(len(names), workers or os.cpu_count() or 1))
    return dict(zip(names, runs))


def _wall_paths(name: str) -> dict:
    scenario = wall_scenario_of(name)
    run = rrarm.run_scenario(scenario)
    batch = dataclasses.replace(batch_spec(scenario, step=WALL_STEP), keep_samples=True).simulate()
    return compare_walls(batch, run)


#: The n-link rows: name -> sections over the vertical 3R arm of sec. 3.7.5 on a circle, 1 s (the kinds whose
#: n-link law runs in the compiled n-link batch: the redundant task law and sliding mode), each run by `rrarm
#: run`'s path and by the batch the sweeps use.
PLANAR_MATRIX = {
    "3r-joint-space": {},
    "3r-khatib-posture": {"controller": {"redundancy": {"compensation": "khatib", "secondary": "posture", "k0": 20.0,
                                                        "null_damping": 5.0, "posture_deg": [30.0, 60.0, -45.0]}}},
    "3r-pseudo-inverse-manipulability": {"controller": {"redundancy": {"compensation": "pseudo_inverse",
                                                                       "secondary": "manipulability", "k0": 5.0,
                                                                       "null_damping": 2.0}}},
    "3r-joint-range": {"arm": {"links": [{"length": 0.5, "com": 0.25, "mass": 1.0, "inertia": 0.0208333333333,
                                          "limits_deg": limits} for limits in ([-180, 180], [-150, 150], [-110, 20])]},
                       "controller": {"redundancy": {"secondary": "joint_range", "k0": 3.0}}},
    "3r-model-mismatch": {"controller": {"model": {"relative_error": {"mass": [0.2, -0.1, 0.3], "com": 0.1}},
                                         "redundancy": {"null_damping": 1.0}}},
    "3r-segment": {"reference": {"type": "segment", "start": [1.0, 0.3], "end": [0.6, 0.6], "travel_time": 0.5}},
    "3r-singular-stop": {"reference": {"type": "point", "point": [1.49, 0.0]},  # the arm stretching out
                         "simulation": {"duration": 1.0, "singularity_threshold": 0.25}},
    "3r-sliding-mode-heavy-model": {"controller": {"type": "sliding_mode", "sliding_gain": 5.0, "disturbance_bound": 2.0,
                                                   "reaching_rate": 0.5, "boundary_layer": 0.005,
                                                   "model": {"relative_error": {"mass": 0.2, "inertia": 0.2}},
                                                   "redundancy": {"null_damping": 2.0}}},
    "3r-sliding-mode-khatib": {"controller": {"type": "sliding_mode", "redundancy": {"compensation": "khatib",
                                                                                     "null_damping": 1.0}}},
    "7-links-manipulability": {"arm": {"links": [{"length": 0.3, "com": 0.15, "mass": 1.0, "inertia": 0.0075}] * 7},
                               "initial": {"q_deg": [12.0] * 7},
                               "reference": {"center": [1.2, 0.8], "radius": 0.3},
                               "controller": {"redundancy": {"secondary": "manipulability", "k0": 2.0,
                                                             "null_damping": 1.0}}},
}  # fmt: skip
#: How far the batch's n-link runs may stray from `rrarm run`'s: every sample relative to 1 + |value| (round-off,
#: grown by the manipulability's central differences of step 1e-6), and each check's figure relative to its bound.
PLANAR_TOLERANCES = {"samples": 1e-7, "checks": 1e-6, "status": 0.0, "verdict": 0.0}


def planar_scenario_of(name: str):
    """The n-link row ``name`` as a scenario."""
    data = {"arm": {"preset": "siciliano_3r", "plane": "vertical"}, "initial": {"q_deg": [30.0, 60.0, -45.0]},
            "reference": {"type": "circle", "center": [0.8, 0.3], "radius": 0.2},
            "controller": {"type": "operational_space"}, "simulation": {"duration": 1.0}}  # fmt: skip
    for section, table in PLANAR_MATRIX[name].items():
        replaced = section == "reference" and "type" in table  # another kind's keys, not the circle's
        data[section] = {**({} if replaced else data.get(section, {})), **table}
    if "links" in data["arm"]:
        data["arm"].pop("preset", None)
    return rrarm.parse_scenario(data, origin=f"{name}.toml", default_name=name)


def compare_planar(batch, run) -> dict:
    """The batch's n-link run against `rrarm run`'s, in :data:`PLANAR_TOLERANCES`' quantities."""
    alone = run.result
    out = {"status": 0.0 if (batch.status, batch.message) == (alone.status, alone.message) else math.inf}
    if out["status"] or batch.t.size != alone.t.size:
        return {**out, "samples": math.inf}
    out["samples"] = float(np.max(np.abs(batch.table() - alone.table()) / (1.0 + np.abs(alone.table()))))
    verdict = rrarm.verify_planar(batch, run.scenario.verification)
    same = verdict.label == run.verdict.label and [(c.name, c.passed) for c in verdict.checks] == [
        (c.name, c.passed) for c in run.verdict.checks
    ]
    out["verdict"] = 0.0 if same else math.inf
    worst = 0.0
    for a, b in zip(verdict.checks, run.verdict.checks):
        if b.measured is not None and np.isfinite(b.measured) and np.isfinite(a.measured):
            bound = b.threshold if isinstance(b.threshold, float) and b.threshold > 0 else abs(b.measured)
            worst = max(worst, abs(a.measured - b.measured) / max(bound, abs(b.measured), 1e-12))
    out["checks"] = worst
    return out


def run_planar_matrix(names=None) -> dict:
    """Every n-link row, the compiled n-link batch against `rrarm run`: row -> deviations (:data:`PLANAR_TOLERANCES`)."""
    from rrarm.compiled.planar_batch import simulate_planar_task_batch
    from rrarm.studies.planar_points import reference_row, runs_in_batch

    rows = {}
    for name in names or PLANAR_MATRIX:
        scenario = planar_scenario_of(name)
        assert runs_in_batch(scenario), name
        run = rrarm.run_scenario(scenario)
        law = scenario.build_controller()
        [batch] = simulate_planar_task_batch(
            [scenario.plant], [law], [reference_row(law.reference)], [scenario.q0], [scenario.qd0],
            scenario.simulation.duration, step=scenario.step, singularity_threshold=scenario.singularity_threshold,
        )  # fmt: skip
        rows[name] = compare_planar(batch, run)
    return rows


def _as_rk4(scenario):
    return dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation, method="RK4"))


@dataclasses.dataclass
class Samples:
    """One path's record of a run: its samples, status and metrics (LoopMetrics-like fields)."""

    t: np.ndarray
    error_norm: np.ndarray
    status: str
    metrics: dict


def _from_run(run) -> Samples:
    return Samples(run.result.t, run.result.error_norm, run.result.status, dataclasses.asdict(run.verdict.loop))


def _from_batch(batch) -> Samples:
    s = batch.samples
    keep = ~np.isnan(s.t[0])
    return Samples(s.t[0][keep], s.error_norm[0][keep], str(s.status[0]), dataclasses.asdict(batch.metrics.run(0)))


def _from_page(page, html: str, directory: Path, name: str) -> Samples:
    path = directory / f"{name}.html"
    path.write_text(html)
    page.goto(path.as_uri())
    page.wait_for_function("window.rrarmExplorer && window.rrarmExplorer.updates >= 1")
    r = page.evaluate("() => window.rrarmExplorer.last")
    metrics = {k: (tuple(v) if isinstance(v, list) else (math.inf if v is None and k == "settling_time_s" else v))
               for k, v in r.items() if k in _KIND or k in ("simulated_until_s",)}  # fmt: skip
    return Samples(np.array(r["t"]), np.array(r["e_norm"]), r["status"], metrics)


def compare(a: Samples, b: Samples, *, same_scheme: bool = True) -> dict:
    """Largest deviation of ``a`` from ``b`` per quantity kind (inf where they disagree in kind: status, samples).

    Across integrators (``same_scheme`` False) a run stopped as singular by one and as diverged by the other
    (a fixed step can jump past the threshold) agree if they stop at nearly the same time; their metrics,
    of a run that failed, are not compared.
    """
    stopped = a.status != "completed" and b.status != "completed"
    if not same_scheme and stopped and {a.status, b.status} <= {"singularity", "diverged"}:
        return {"status": 0.0, "stop_time": float(abs(a.t[-1] - b.t[-1]))}
    out = {"status": 0.0 if a.status == b.status else math.inf}
    if a.t.size != b.t.size:
        out["trajectory"] = math.inf
    else:
        out["trajectory"] = float(np.max(np.abs(a.error_norm - b.error_norm)))
        stopped = a.status != "completed"
        out["stop_time"] = float(abs(a.t[-1] - b.t[-1])) if stopped else 0.0
    for name, kind in _KIND.items():
        x, y = a.metrics.get(name), b.metrics.get(name)
        if x is None or y is None:
            d = 0.0 if x is None and y is None else math.inf
        else:
            x, y = np.atleast_1d(np.asarray(x, float)), np.atleast_1d(np.asarray(y, float))
            both_inf = np.isinf(x) & np.isinf(y) & (np.sign(x) == np.sign(y))
            with np.errstate(invalid="ignore"):
                gap = np.abs(x - y)
                if kind == "torque":  # near a singularity torques reach 10^4 N m: relative to max(1 N m, |torque|)
                    gap = gap / np.maximum(1.0, np.abs(y))
                d = float(np.max(np.where(both_inf, 0.0, gap)))
        out[kind] = max(out.get(kind, 0.0), d)
    return out


def _refuses(scenario, path) -> bool:
    if path is BATCH:
        try:
            run_in_batch(scenario)
        except ScenarioError as exc:
            return str(exc).count("\n") == 0 and "rrarm run" in str(exc)
        return False
    try:
        explorer_html(scenario)
    except ScenarioError as exc:
        return str(exc).count("\n") == 0 and "rrarm run" in str(exc)
    return False


def run_matrix(page=None, names=None, workers=None):
    """Every row along every path; returns (rows, refusals).

    Parameters
    ----------
    page : playwright Page, optional
        A headless Chromium page for the explorer; without it the explorer is left out.
    names : iterable of str, optional
        Rows to run (default: all).
    workers : int, optional
        Processes for the Python paths (default: one per core). The functions are pickled by reference,
        so this file must be importable as a module (run as a script, or imported from its folder).

    Returns
    -------
    rows : dict
        row -> pair ("batch vs run-rk4", "explorer vs run-rk4", "run-rk4 vs run") -> deviations by kind.
    refusals : dict
        row -> path command -> True if the path refused as it must (one line, naming the command that runs it).
    """
    rows, refusals, compared = {}, {}, []
    for name in names or MATRIX:
        scenario = scenario_of(name)
        features = {f.name for f in scenario_features(scenario)}
        claimed = [path for path in (BATCH, EXPLORER) if features <= path.runs]
        for path in (BATCH, EXPLORER):
            if path not in claimed:
                refusals.setdefault(name, {})[path.command] = _refuses(scenario, path)
        if claimed:  # a row only the reference runs has nothing to compare
            compared.append((name, BATCH in claimed, EXPLORER in claimed))
    # The Python runs (the reference and RK4 runs, the batch) are the matrix's cost and independent: one
    # process per core. The page stays in this process, with the browser.
    items = [(name, batch) for name, batch, _ in compared]
    runs = run_each(_python_paths, items, workers=min(len(items), workers or os.cpu_count() or 1))
    with tempfile.TemporaryDirectory() as tmp:
        for (name, _, explorer), (rk4, pairs) in zip(compared, runs):
            if explorer and page is not None:
                html = explorer_html(scenario_of(name))
                pairs["explorer vs run-rk4"] = compare(_from_page(page, html, Path(tmp), name), rk4)
            rows[name] = pairs
    return rows, refusals


def _python_paths(item: tuple):
    """Row ``item = (name, batch)`` along the Python paths: (its RK4 run's samples, the pairs compared so far)."""
    name, batch = item
    scenario = scenario_of(name)
    reference = _from_run(rrarm.run_scenario(scenario))
    rk4 = _from_run(rrarm.run_scenario(_as_rk4(scenario)))
    pairs = {"run-rk4 vs run": compare(rk4, reference, same_scheme=scenario.controller.rate is not None)}
    if batch:
        pairs["batch vs run-rk4"] = compare(_from_batch(run_in_batch(scenario)), rk4)
    return rk4, pairs


def tolerance_of(pair: str) -> dict:
    """The tolerances a pair must meet."""
    return TOLERANCES["integrator" if pair == "run-rk4 vs run" else "same scheme"]


def main(argv=None) -> int:
    page = None
    try:
        from playwright.sync_api import sync_playwright

        playwright = sync_playwright().start()
        browser = playwright.chromium.launch(executable_path="/usr/bin/chromium", args=[
            "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-sync",
            "--disable-background-networking", "--disable-component-update"])  # fmt: skip
        page = browser.new_page()
    except Exception as exc:  # noqa: BLE001 - the table is still useful without the page
        print(f"(explorer left out: {exc})", file=sys.stderr)
    rows, refusals = run_matrix(page)
    kinds = ["status", "trajectory", "error", "time", "torque", "fraction", "singular", "stop_time"]
    for pair in ("batch vs run-rk4", "explorer vs run-rk4", "run-rk4 vs run"):
        worst = {k: max((r[pair].get(k, 0.0) for r in rows.values() if pair in r), default=0.0) for k in kinds}
        count = sum(pair in r for r in rows.values())
        tol = tolerance_of(pair)
        print(f"{pair} ({count} rows): " + ", ".join(f"{k} {worst[k]:.1e} (<= {tol.get(k, 0.0):g})" for k in kinds))
    walls = run_wall_matrix()
    worst = {k: max(r.get(k, 0.0) for r in walls.values()) for k in WALL_TOLERANCES}
    print(f"batch vs run, walls ({len(walls)} rows): "
          + ", ".join(f"{k} {worst[k]:.1e} (<= {WALL_TOLERANCES[k]:g})" for k in WALL_TOLERANCES))  # fmt: skip
    planar = run_planar_matrix()
    worst = {k: max(r.get(k, 0.0) for r in planar.values()) for k in PLANAR_TOLERANCES}
    print(f"n-link batch vs run ({len(planar)} rows): "
          + ", ".join(f"{k} {worst[k]:.1e} (<= {PLANAR_TOLERANCES[k]:g})" for k in PLANAR_TOLERANCES))  # fmt: skip
    for name, paths in refusals.items():
        print(
            f"{name}: refused by {', '.join(p for p, ok in paths.items() if ok)}"
            + ("" if all(paths.values()) else f"; NOT refused by {', '.join(p for p, ok in paths.items() if not ok)}")
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
