"""Scenario files of arms of 3 to 7 links: `rrarm run` and the library run them as the n-link library does.

A scenario of [[arm.links]] (or a preset of more than two links) runs its controller kind's n-link law
(the row's ``Builder.planar``) through `rrarm.simulate_planar`, judged by `rrarm.verify_planar`. Here each
such kind is run from a file and, independently, built by hand from the library's classes with the same
numbers: the two runs agree bit for bit and their verdicts check by check, and each kind's theory rows pass
(the closed form against the simulation, the null space, the plant's energy balance). Every way a file can
ask for what this path does not model is refused in one line naming the key, before anything is written;
the commands that run two-link arms only refuse naming [arm].
"""

import csv
import dataclasses
import json
import math
import tomllib

import numpy as np
import pytest

from helpers import REPO, rrarm_cli

import rrarm
from rrarm.config.planar_scenario import PlanarScenario
from rrarm.control.clik import ClikSettings, closed_loop_inverse_kinematics
from rrarm.io.toml_text import toml_text
from rrarm.kinds.controllers import CONTROLLERS
from rrarm.model.planar import preset
from rrarm.model.uncertainty import with_link_errors

SHIPPED = sorted((REPO / "scenarios" / "redundant").glob("*.toml"))
#: The vertical 3R arm of sec. 3.7.5 on a circle it reaches, 0.1 m off its start: a run of about a second.
BASE = {
    "arm": {"preset": "siciliano_3r", "plane": "vertical"},
    "initial": {"q_deg": [30.0, 60.0, -45.0]},
    "reference": {"type": "circle", "center": [0.8, 0.3], "radius": 0.2},
    "simulation": {"duration": 1.0},
}
DURATION = BASE["simulation"]["duration"]  # [s]: enough for every theory row, short for make test
Q0 = np.radians([30.0, 60.0, -45.0])
CIRCLE = rrarm.Circle(center=(0.8, 0.3), radius=0.2)


def _file(tmp_path, document, name="planar"):
    path = tmp_path / f"{name}.toml"
    path.write_text(toml_text({"name": name, **document}))
    return path


def _with(**tables):
    return {**BASE, **tables}


#: A start on the circle for the adaptive law (its sigma(0) = q_d'(0) - q'(0) drives the start: from BASE's start,
#: 0.1 m off, the joint path sets off at 19 rad/s and the arm at rest meets it with 3,700 N m).
ON_CIRCLE_DEG = [-45.53, 113.341, -45.0]
KIND_START = {"adaptive_joint": ON_CIRCLE_DEG}


def _by_hand(kind: str, arm):
    """The law a file of ``kind`` describes, built from the library's classes alone (not from the rows)."""
    if kind == "operational_space":
        return rrarm.RedundantTaskController(
            arm, CIRCLE, compensation="khatib", secondary="posture", k0=20.0, null_damping=5.0, posture=tuple(Q0)
        )
    if kind == "sliding_mode":
        return rrarm.RedundantSlidingModeController(arm, CIRCLE, null_damping=2.0)
    q0 = np.radians(KIND_START[kind]) if kind in KIND_START else Q0
    clik = closed_loop_inverse_kinematics(
        arm, CIRCLE, q0, DURATION, settings=ClikSettings(gain=10.0, secondary="manipulability", k0=1.0)
    )
    path = rrarm.JointPath.from_clik(clik, CIRCLE)
    if kind == "adaptive_joint":
        return rrarm.PlanarAdaptiveController(arm, path, sliding_gain=10.0, kd=2.0, adaptation_gain=2.0)
    return rrarm.PlanarJointComputedTorque(arm, path, 100.0, 20.0)


#: Each n-link kind's [controller] and [controller.redundancy], as _by_hand builds it.
KIND_TABLES = {
    "operational_space": {
        "type": "operational_space",
        "redundancy": {
            "compensation": "khatib",
            "secondary": "posture",
            "k0": 20.0,
            "null_damping": 5.0,
            "posture_deg": [30.0, 60.0, -45.0],
        },
    },
    "sliding_mode": {"type": "sliding_mode", "redundancy": {"null_damping": 2.0}},
    "joint_computed_torque": {
        "type": "joint_computed_torque",
        "kp": 100.0,
        "kd": 20.0,
        "redundancy": {"clik_gain": 10.0, "secondary": "manipulability", "k0": 1.0},
    },
    "adaptive_joint": {
        "type": "adaptive_joint",
        "sliding_gain": 10.0,
        "kd": 2.0,
        "adaptation_gain": 2.0,
        "redundancy": {"clik_gain": 10.0, "secondary": "manipulability", "k0": 1.0},
    },
}
#: The rows of the theory each kind's verdict must pass (beside completed and the energy balance).
THEORY = {
    "operational_space": ("matches_error_dynamics", "null_space_inert"),
    "sliding_mode": ("reaching_condition", "boundary_layer_bound"),
    "joint_computed_torque": ("matches_joint_error_dynamics",),
    "adaptive_joint": ("energy_balance", "lyapunov_non_increasing"),
}


def test_every_controller_row_either_runs_on_n_links_or_is_refused_naming_the_type(tmp_path):
    runs = {k.name for k in CONTROLLERS if k.builder.planar is not None}
    assert runs == set(KIND_TABLES) | {"joint_pd"}  # PD + gravity: its own test, on a fixed point
    for kind in CONTROLLERS:
        if kind.builder.planar is None:
            path = _file(tmp_path, _with(controller={"type": kind.name}), kind.name)
            with pytest.raises(rrarm.ScenarioError, match=r"\[controller\]\.type: .* runs on two-link arms only"):
                rrarm.load_scenario(path)


N_LINK_KINDS = sorted(k.name for k in CONTROLLERS if k.builder.planar is not None)


@pytest.mark.parametrize("kind", N_LINK_KINDS)
def test_every_n_link_kind_runs_through_rrarm_run_with_nothing_but_its_type(tmp_path, kind):
    # Each law's own defaults (no gain given): a verdict, exit 0 or 1, never an internal error.
    form = next(k for k in CONTROLLERS if k.name == kind).builder.planar
    point = {"reference": {"type": "point", "point": [0.6, 0.7]}} if form.fixed_target else {}
    start = {"initial": {"q_deg": KIND_START[kind]}} if kind in KIND_START else {}
    document = _with(controller={"type": kind}, simulation={"duration": 0.2}, **point, **start)
    out = rrarm_cli("run", _file(tmp_path, document, kind), "--out", tmp_path / "out", "--no-animation")
    assert out.returncode in (0, 1) and "verdict" not in out.stderr, out.stdout + out.stderr
    assert json.loads((tmp_path / "out" / "metrics.json").read_text())["verdict"] in ("PASS", "FAIL")


# The fast tier's kind is the task law (khatib's compensation, a posture); the joint laws' 3.8 to 6.3 s each run in
# the slow tier, which CI runs too.
@pytest.mark.parametrize(
    "kind",
    [pytest.param(k, marks=() if k == "operational_space" else pytest.mark.slow) for k in sorted(KIND_TABLES)],
    ids=sorted(KIND_TABLES),
)
def test_a_file_runs_as_the_library_built_by_hand_bit_for_bit_and_passes_its_theory(tmp_path, kind):
    start = {"initial": {"q_deg": KIND_START[kind]}} if kind in KIND_START else {}
    path = _file(tmp_path, _with(controller=KIND_TABLES[kind], **start), kind)
    scenario = rrarm.load_scenario(path)
    assert isinstance(scenario, PlanarScenario) and scenario.arm.n == 3
    run = rrarm.run_scenario(scenario)
    arm = preset("siciliano_3r", g=9.81)
    assert scenario.arm == arm
    q0 = np.radians(KIND_START[kind]) if kind in KIND_START else Q0
    by_hand = rrarm.simulate_planar(arm, _by_hand(kind, arm), q0, np.zeros(3), DURATION)
    assert np.array_equal(run.result.table(), by_hand.table())
    verdict = rrarm.verify_planar(by_hand)
    assert run.verdict.to_dict() == verdict.to_dict()
    checks = {c.name: c for c in run.verdict.checks}
    for name in ("completed", "plant_energy_balance", *THEORY[kind]):
        assert checks[name].passed, (name, checks[name])


def test_joint_pd_regulates_to_the_posture_the_inverse_kinematics_reaches_the_point_in(tmp_path):
    tables = {
        "reference": {"type": "point", "point": [0.6, 0.7]},
        "controller": {"type": "joint_pd", "kp": 20.0, "kd": 4.0, "redundancy": {"secondary": "manipulability", "k0": 1.0}},
    }
    scenario = rrarm.load_scenario(_file(tmp_path, _with(**tables)))
    run = rrarm.run_scenario(scenario)
    arm, point = preset("siciliano_3r", g=9.81), rrarm.FixedPoint((0.6, 0.7))
    clik = closed_loop_inverse_kinematics(arm, point, Q0, DURATION, settings=ClikSettings(secondary="manipulability"))
    law = rrarm.PlanarJointPDGravity(arm, tuple(clik.q[-1]), 20.0, 4.0)
    assert run.controller == law
    by_hand = rrarm.simulate_planar(arm, law, Q0, np.zeros(3), DURATION)
    assert np.array_equal(run.result.table(), by_hand.table())
    checks = {c.name: c for c in run.verdict.checks}
    assert checks["lyapunov_non_increasing"].passed and checks["plant_energy_balance"].passed
    assert np.linalg.norm(arm.tip_position(law.target) - (0.6, 0.7)) < 1e-9  # the posture puts the tip on the point
    moving = _with(controller=tables["controller"])
    out = rrarm_cli("run", _file(tmp_path, moving, "moving"), "--out", tmp_path / "out")
    fragment = "[reference].type: the joint PD controller regulates an arm of 3 links to a fixed posture"
    assert out.returncode == 2 and fragment in out.stderr and not (tmp_path / "out").exists()


def test_rrarm_run_writes_the_folder_whose_verdict_and_samples_are_the_librarys(tmp_path):
    path = _file(tmp_path, _with(controller=KIND_TABLES["operational_space"]), "task")
    out = rrarm_cli("run", path, "--out", tmp_path / "out", "--format", "gif")
    folder = tmp_path / "out"
    assert out.returncode in (0, 1) and "Traceback" not in out.stderr, out.stderr
    names = {p.name for p in folder.iterdir()}
    assert names == {
        "timeseries.csv",
        "timeseries.columns.json",
        "metrics.json",
        "scenario.toml",
        "provenance.json",
        "redundant_run.png",
        "animation.gif",
        "report.html",
    }
    run = rrarm.run_scenario(rrarm.load_scenario(path))
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["verdict"] == run.verdict.label and out.returncode == (0 if run.verdict.passed else 1)
    assert [c["name"] for c in metrics["checks"]] == [c.name for c in run.verdict.checks]
    table = np.genfromtxt(folder / "timeseries.csv", delimiter=",", names=True)
    assert np.array_equal(np.column_stack([table[c] for c in run.result.columns]), run.result.table())
    columns = json.loads((folder / "timeseries.columns.json").read_text())["columns"]
    assert all(c["unit"] and "described_by_suffix" not in c for c in columns), columns
    # The folder's scenario.toml runs again as the same scenario.
    again = rrarm.load_scenario(folder / "scenario.toml")
    assert dataclasses.replace(again, source=str(path)) == rrarm.load_scenario(path)
    assert "the null-space torque" in (folder / "report.html").read_text()
    assert f"files in {folder}/" in out.stdout and "null_space_inert" in out.stdout


@pytest.mark.parametrize("tables, fragment", [
    ({"initial": {"q_deg": [30.0, 60.0]}}, "[initial].q_deg: must be a list of 3 numbers"),
    ({"initial": {"tip": [0.8, 0.5]}}, "[initial].tip: an arm of 3 links reaches a point in a continuum"),
    ({"initial": {"q_deg": [0.0, 0.0, 0.0]}}, "[initial].q_deg: the initial configuration is singular"),
    ({"controller": {"type": "adaptive_operational"}}, "[controller].type: the operational-space adaptive controller runs on two-link arms only"),
    ({"controller": {"rate": 100.0}}, "[controller].rate: sampled-data control is simulated on two-link arms only"),
    ({"controller": {"torque_limit": 10.0}}, "[controller].torque_limit: torque saturation is simulated"),
    ({"controller": {"model": {"m1": 2.0}}}, "[controller.model].m1: an arm of 3 links takes its model as [controller.model.relative_error]"),
    ({"controller": {"model": {"relative_error": {"m1": 0.2}}}}, "[controller.model.relative_error].m1: unknown key"),
    ({"controller": {"model": {"relative_error": {"mass": [0.2, 0.1]}}}}, "[controller.model.relative_error].mass: must be a number or a list of 3 numbers"),
    ({"controller": {"model": {"relative_error": {"com": [0.0, 2.0, 0.0]}}}}, "[controller.model.relative_error].com: must lie on the link"),
    ({"controller": {"model": {"relative_error": {"mass": -1.0}}}}, "[controller.model.relative_error].mass: relative errors must be > -1"),
    ({"controller": {"model": {"relative_error": {"fv": 0.5}}}}, "[controller.model.relative_error].fv: link 1's fv is 0, so a relative error"),
    ({"controller": {"singularity_policy": "damped", "damping": 0.1}}, "[controller].singularity_policy: on an arm of 3"),
    ({"controller": {"redundancy": {"secondary": "joint_range", "k0": 1.0}}}, "[controller.redundancy].secondary: 'joint_range' needs the arm's joint limits (limits_deg"),
    ({"controller": {"redundancy": {"secondary": "posture", "k0": 1.0}}}, "[controller.redundancy].posture_deg: must be given exactly when"),
    ({"controller": {"redundancy": {"secondary": "posture", "k0": 1.0, "posture_deg": [1.0, 2.0]}}}, "[controller.redundancy].posture_deg: must be a list of 3 numbers"),
    ({"controller": {"redundancy": {"k0": 1.0}}}, "[controller.redundancy].k0: must be > 0 exactly when"),
    ({"controller": {"redundancy": {"compensation": "khatibb"}}}, "(did you mean 'khatib'?)"),
    ({"controller": {"redundancy": {"clik_gain": 10.0}}}, "[controller.redundancy].clik_gain: is a joint-space law's inverse kinematics"),
    ({"controller": {"redundancy": {"speed": 1.0}}}, "[controller.redundancy].speed: unknown key"),
    ({"controller": {"type": "joint_computed_torque", "redundancy": {"null_damping": 1.0}}}, "[controller.redundancy].null_damping: is the torque-level resolution"),
    ({"controller": {"type": "joint_computed_torque", "kp": [25.0, 36.0], "kd": [10.0, 12.0]}}, "[controller].kp: on an arm of 3 or more links give one number"),
    ({"controller": {"type": "joint_computed_torque", "elbow": "down"}}, "[controller].elbow: is the two-link inverse kinematics' branch"),
    ({"controller": {"type": "joint_computed_torque", "redundancy": {"inverse": "damped"}}}, "[controller.redundancy].clik_damping: must be > 0"),
    ({"simulation": {"duration": 2.0, "method": "DOP853"}}, "[simulation].method: an arm of 3 or more links is integrated by RK4"),
    ({"simulation": {"duration": 2.0, "output_rate": 50.0}}, "[simulation].output_rate: is the two-link arm's"),
    ({"simulation": {"duration": 1e7}}, "RK4 steps of 0.001 s, more than 1,000,000 (about"),
    ({"payload": {"mass": 1.0}}, "[payload]: a payload at the tip is simulated on two-link arms only"),
    ({"noise": {"q_std_deg": 0.1}}, "[noise]: measurement noise"),
    ({"animation": {"ellipses": True}}, "[animation].ellipses: the manipulability ellipses are drawn on two-link arms only"),
    ({"reference": {"type": "circle", "center": [1.4, 0.3], "radius": 0.2}}, "[reference]: reference leaves the reachable workspace"),
    ({"reference": {"type": "excitation"}}, "[reference].type: an excitation trajectory is the two-link arm's identification data"),
])  # fmt: skip
def test_what_the_n_link_path_does_not_model_is_refused_in_one_line_naming_the_key(tmp_path, tables, fragment):
    path = _file(tmp_path, _with(**tables))
    out = rrarm_cli("run", path, "--out", tmp_path / "out")
    assert out.returncode == 2 and fragment in out.stderr and out.stderr.count("\n") == 1, out.stderr
    assert not (tmp_path / "out").exists()


def test_a_wrong_model_is_the_law_built_on_it_and_the_exact_model_checks_say_they_do_not_apply(tmp_path):
    tables = {"controller": {"type": "sliding_mode", "redundancy": {"null_damping": 2.0}}}
    tables["controller"]["model"] = {"relative_error": {"mass": 0.2, "inertia": [0.2, 0.0, -0.1]}}
    scenario = rrarm.load_scenario(_file(tmp_path, _with(**tables)))
    plant = preset("siciliano_3r", g=9.81)
    model = with_link_errors(plant, {"mass": (0.2, 0.2, 0.2), "inertia": (0.2, 0.0, -0.1)})
    assert scenario.plant == plant and scenario.arm_hat == model
    assert [link.mass for link in model.links] == [1.2, 1.2, 1.2]
    run = rrarm.run_scenario(scenario)
    by_hand = rrarm.simulate_planar(
        plant, rrarm.RedundantSlidingModeController(model, CIRCLE, null_damping=2.0), Q0, np.zeros(3), DURATION
    )
    assert np.array_equal(run.result.table(), by_hand.table())
    checks = {c.name: c for c in run.verdict.checks}
    assert checks["reaching_condition"].passed is not None  # measured on the plant's own accelerations
    task = rrarm.load_scenario(_file(tmp_path, _with(controller={**KIND_TABLES["operational_space"], "model": tables["controller"]["model"]}), "task"))
    checks = {c.name: c for c in rrarm.run_scenario(task).verdict.checks}
    assert checks["matches_error_dynamics"].passed is None and "model is not the plant" in checks["matches_error_dynamics"].reason
    assert checks["null_space_inert"].passed is None


@pytest.mark.slow  # 7.3 s; the fast tier's compare is the two-link study's (tests/test_scenario_studies.py)
def test_compare_of_n_link_variants_tabulates_each_variant_s_own_verdict(tmp_path):
    document = _with(controller={"type": "operational_space"})
    document["variants"] = [
        {"name": "damped", "controller": {"redundancy": {"null_damping": 2.0}}},
        {"name": "khatib", "controller": {"redundancy": {"compensation": "khatib", "null_damping": 2.0}}},
    ]
    out = rrarm_cli("compare", _file(tmp_path, document), "--out", tmp_path / "out")
    assert out.returncode == 0, out.stderr
    folder = tmp_path / "out"
    assert {"metrics.csv", "metrics.md", "runs.json", "metrics.columns.json", "provenance.json", "index.html",
            "compare_redundancy.png", "damped", "khatib"} == {p.name for p in folder.iterdir()}  # fmt: skip
    with (folder / "metrics.csv").open() as table:
        rows = {row["name"]: row for row in csv.DictReader(table)}
    for name in ("damped", "khatib"):
        own = json.loads((folder / name / "metrics.json").read_text())
        assert rows[name]["verdict"] == own["verdict"] and rows[name]["failed_checks"] == " ".join(own["failed_checks"])
    assert rows["khatib"]["compensation"] == "khatib" and "| khatib | operational_space | khatib |" in out.stdout
    columns = json.loads((folder / "metrics.columns.json").read_text())["columns"]
    assert all("described_by_suffix" not in c for c in columns)


def test_compare_refuses_two_link_and_n_link_scenarios_together(tmp_path):
    two = tmp_path / "two.toml"
    two.write_text('name = "two"\n[initial]\nq_deg = [-60.0, 120.0]\n')
    out = rrarm_cli("compare", two, _file(tmp_path, BASE), "--out", tmp_path / "out")
    assert out.returncode == 2 and "a comparison's scenarios are all of two links or all of 3 to 7 links" in out.stderr
    assert not (tmp_path / "out").exists()


def test_a_secondary_task_on_two_links_is_refused_naming_the_table(tmp_path):
    document = {"initial": {"q_deg": [-60.0, 120.0]}, "controller": {"redundancy": {"k0": 1.0}}}
    out = rrarm_cli("run", _file(tmp_path, document), "--out", tmp_path / "out")
    assert out.returncode == 2 and "[controller].redundancy: an arm of 2 links has no spare joint" in out.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command, fragment", [
    (("explore", "{path}", "--no-browser", "--out", "{out}"), "[arm].preset: rrarm explore runs arms of two links"),
    (("run", "{path}", "--ellipses", "--out", "{out}"), "--ellipses: the manipulability ellipses are drawn on two-link"),
    (("derive", "--substitute", "{path}"), "rrarm derive --substitute runs arms of two links"),
])  # fmt: skip
def test_the_commands_of_two_link_arms_refuse_an_arm_of_more_naming_it(tmp_path, command, fragment):
    path = _file(tmp_path, BASE)
    out = rrarm_cli(*(part.format(path=path, out=tmp_path / "out") for part in command))
    assert out.returncode == 2 and fragment in out.stderr and out.stderr.count("\n") == 1, out.stderr
    assert not (tmp_path / "out").exists()


def test_joint_limits_are_read_in_degrees_and_judged(tmp_path):
    limits = [[0.0, 90.0], [0.0, 120.0], [-100.0, 0.0]]
    links = [{"length": 0.5, "com": 0.25, "mass": 1.0, "inertia": 0.5 / 24, "limits_deg": lim} for lim in limits]
    document = {**BASE, "arm": {"plane": "vertical", "links": links}, "simulation": {"duration": 0.5}}
    scenario = rrarm.load_scenario(_file(tmp_path, document))
    assert np.allclose(scenario.arm.joint_limits, np.radians(limits), rtol=0, atol=1e-15)
    run = rrarm.run_scenario(scenario)
    row = next(c for c in run.verdict.checks if c.name == "within_joint_limits")
    low, high = np.radians(limits).T
    expected = float(np.min(np.minimum(run.result.q - low, high - run.result.q)))
    assert row.passed is not None and math.isclose(row.measured, expected, rel_tol=1e-12)
    document["initial"] = {"q_deg": [30.0, 60.0, 10.0]}
    out = rrarm_cli("run", _file(tmp_path, document), "--out", tmp_path / "out")
    message = "[initial].q_deg: joint 3 starts at 10 deg, outside its limits [-100, 0] deg"
    assert out.returncode == 2 and message in out.stderr and out.stderr.count("\n") == 1, out.stderr


@pytest.mark.slow
@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_n_link_scenario_passes_through_rrarm_run(tmp_path, path):
    out = rrarm_cli("run", path, "--out", tmp_path / "out", "--no-animation")
    assert out.returncode == 0, out.stdout + out.stderr
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["verdict"] == "PASS"
    document = tomllib.loads(path.read_text())
    assert metrics["simulation"]["links"] == len(document["arm"].get("links", [None] * 3))


def _sweep(tmp_path, grid: str, extra: str = "", base=None):
    base_path = _file(tmp_path, base or _with(controller=KIND_TABLES["operational_space"], simulation={"duration": 1.0}), "base")
    path = tmp_path / "sweep.toml"
    path.write_text(f'name = "grid"\nbase = "{base_path.name}"\n{extra}[grid]\n{grid}\n')
    return path


def test_a_grid_over_an_n_link_base_judges_each_point_as_rrarm_run_does(tmp_path):
    path = _sweep(tmp_path, "k0 = [10.0, 40.0]\nwn = [6.0]")
    out = rrarm_cli("sweep", path, "--out", tmp_path / "out")
    assert out.returncode == 0 and "2 runs (grid), 2 completed" in out.stdout, out.stdout + out.stderr
    assert "verdicts (each run judged as `rrarm run` judges it)" in out.stdout
    folder = tmp_path / "out"
    with (folder / "runs.csv").open() as table:
        rows = list(csv.DictReader(table))
    assert [(float(r["k0"]), float(r["wn"])) for r in rows] == [(10.0, 6.0), (40.0, 6.0)]
    summary = json.loads((folder / "summary.json").read_text())
    # The point k0 = 40, wn = 6, run by itself: every check's figure and verdict are the sweep's row.
    point = _with(controller=KIND_TABLES["operational_space"], simulation={"duration": 1.0})
    point["controller"] = {**point["controller"], "wn": 6.0, "redundancy": {**point["controller"]["redundancy"], "k0": 40.0}}
    alone = rrarm_cli("run", _file(tmp_path, point, "alone"), "--out", tmp_path / "alone", "--no-animation")
    metrics = json.loads((tmp_path / "alone" / "metrics.json").read_text())
    row = rows[1]
    assert row["verdict"] == metrics["verdict"] and alone.returncode == (0 if metrics["verdict"] == "PASS" else 1)
    for check in metrics["checks"]:
        value = float(row[f"check_{check['name']}"])
        if check["passed"] is None:  # not evaluated: NaN, as verdict_row writes
            assert math.isnan(value)
        elif check["measured"] is None:  # metrics.json writes an infinite figure (never settled) as null
            assert math.isinf(value), check["name"]
        else:  # the same function on the same run; a worker process's arrays may round a sum differently
            assert math.isclose(value, check["measured"], rel_tol=1e-5, abs_tol=1e-15), check["name"]
        assert summary["checks"][check["name"]]["unit"] == check["unit"]
    assert sum(summary["verdicts"].values()) == 2
    columns = json.loads((folder / "runs.columns.json").read_text())["columns"]
    assert all("described_by_suffix" not in c for c in columns), [c["name"] for c in columns if "described_by_suffix" in c]
    assert {p.name for p in folder.glob("*.png")} == {
        "error_envelope.png", "heatmap_settling_time.png", "heatmap_peak_torque.png"
    }


@pytest.mark.parametrize("grid, extra, fragment", [
    ("model_m1 = [0.1]", "", "[grid].model_m1: not a key this base's operational_space controller"),
    ("kk0 = [1.0]", "", "(did you mean 'k0'?)"),
    ("k0 = [0.0]", "", "[grid] point 1 (k0 = 0): [controller.redundancy].k0: must be > 0 exactly when"),
    ("k0 = [1.0]", "step = 0.002\n", "step: is the two-link batch's; a sweep of an arm of 3 links is a [grid]"),
    ("k0 = [1.0]", "[monte_carlo]\ndraws = 3\n", "give [grid] (key = [values]) or [monte_carlo] (seeded draws), one of the two"),
    ("k0 = " + str([float(v + 1) for v in range(1500)]) + "\nwn = " + str([float(v + 1) for v in range(1500)]), "", "would take about"),
])  # fmt: skip
def test_a_grid_over_an_n_link_base_refuses_what_it_cannot_run_naming_the_key(tmp_path, grid, extra, fragment):
    out = rrarm_cli("sweep", _sweep(tmp_path, grid, extra), "--out", tmp_path / "out")
    assert out.returncode == 2 and fragment in out.stderr and out.stderr.count("\n") == 1, out.stderr
    assert not (tmp_path / "out").exists()


def test_the_shipped_n_link_sweep_reads_every_point_as_a_scenario():
    sweep = rrarm.studies.sweep.load_sweep(REPO / "scenarios" / "sweeps" / "redundancy_joint_range.toml")
    assert sweep.n_runs == 12 and all(isinstance(p, PlanarScenario) for p in sweep.points)
    assert [p.redundancy.k0 for p in sweep.points[:3]] == [50.0] * 3
    assert [p.redundancy.null_damping for p in sweep.points[:3]] == [0.5, 2.0, 8.0]


def test_a_grid_varies_the_model_s_link_errors_on_every_link(tmp_path):
    sweep = rrarm.studies.sweep.load_sweep(_sweep(tmp_path, "model_mass = [0.0, 0.25]\nmodel_inertia = [0.5]"))
    assert [[link.mass for link in p.arm_hat.links] for p in sweep.points] == [[1.0] * 3, [1.25] * 3]
    assert all(p.plant == preset("siciliano_3r", g=9.81) for p in sweep.points)
    assert sweep.unit_of("model_mass") == ""


def test_a_two_link_grid_refuses_an_n_link_model_error(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(f'base = "{REPO / "scenarios" / "vertical.toml"}"\n[grid]\nmodel_mass = [0.1]\n')
    out = rrarm_cli("sweep", path, "--out", tmp_path / "out")
    assert out.returncode == 2 and "[grid].model_mass: varies a link parameter of an arm of 3 or more links" in out.stderr


def test_the_sweep_places_its_points_itself(tmp_path):
    out = rrarm_cli("sweep", _sweep(tmp_path, "k0 = [10.0]"), "--out", tmp_path / "out", "--workers", "2")
    assert out.returncode == 2 and "--dask and --workers place the two-link batch's chunks" in out.stderr
