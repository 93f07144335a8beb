"""The exercise's task law on a redundant planar arm (rrarm.RedundantTaskController) against its theory.

Each resolution (Khatib's, the joint-space compensation, the pseudo-inverse's resolved acceleration) gives the
tip the designed acceleration a* through MuJoCo's and Pinocchio's dynamics, whatever the null-space command is;
on two links each is the exercise's law; along a run the tip error is the closed form of
e'' + K_D e' + K_P e = 0, the plant's energy balances, and the spare joints settle where each resolution's
theory puts them: the objective's optimum on the self-motion manifold (joint-space, pseudo-inverse), or the
minimum of U - k0 w, gravity included (Khatib's, whose null space feels gravity). Without null-space damping the
self-motion drifts; the joint-range objective keeps joints inside limits the plain law leaves.
"""

import io

import numpy as np
import pytest

import rrarm
from rrarm.analysis.redundant import redundancy_profile, verify_redundant
from rrarm.control.objectives import objective_gradient
from rrarm.control.redundant import COMPENSATIONS, RedundantTaskController
from rrarm.model.planar import Link, PlanarArm, preset
from rrarm.sim.planar_run import simulate_planar

CIRCLE = rrarm.Circle(center=(0.9, 0.3), radius=0.3, omega=1.0)
TARGET = rrarm.FixedPoint((0.8, 0.6))
Q0 = np.array([0.2, 0.6, 0.4])  # the 3R arm's tip 0.66 m off the circle's start
POSTURE = (0.0, 1.0, 1.0)
# Gains of the posture objective by resolution: u is a torque [N m] for the two dynamically consistent laws, an
# acceleration [rad/s^2] for the pseudo-inverse.
POSTURE_GAINS = {"khatib": (2.0, 1.0), "joint_space": (2.0, 1.0), "pseudo_inverse": (25.0, 10.0)}


def _posture_law(arm, reference, compensation):
    k0, damping = POSTURE_GAINS[compensation]
    return RedundantTaskController(arm, reference, compensation=compensation, secondary="posture", k0=k0,
                                   null_damping=damping, posture=POSTURE)  # fmt: skip


def _random_arm(rng, n):
    links = [Link(length, rng.uniform(0.1, 0.9) * length, rng.uniform(0.3, 3.0), rng.uniform(0.01, 0.4))
             for length in rng.uniform(0.3, 1.0, n)]  # fmt: skip
    return PlanarArm(tuple(links), g=9.81)


@pytest.mark.parametrize("n", [3, 5, 7])
def test_every_resolution_gives_the_tip_a_star_in_mujoco_and_pinocchio_whatever_the_null_space_does(n):
    from rrarm.model.engines import MujocoArm, PinocchioArm

    rng = np.random.default_rng(n)
    arm = _random_arm(rng, n)
    engines = (MujocoArm(arm), PinocchioArm(arm))
    for compensation in COMPENSATIONS:
        for secondary, extra in ((None, {}), ("manipulability", {"k0": 3.0}),
                                 ("posture", {"k0": 5.0, "posture": tuple(rng.normal(size=n))})):  # fmt: skip
            law = RedundantTaskController(arm, CIRCLE, kp=(30.0, 20.0), kd=(9.0, 11.0), compensation=compensation,
                                          secondary=secondary, null_damping=2.0, **extra)  # fmt: skip
            for _ in range(5):
                t, q, qd = rng.uniform(0, 6), rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n)
                if arm.manipulability(q) < 0.05:
                    continue
                tau, tau_null = law.torques(t, q, qd)
                p_d, pd_d, pdd_d = CIRCLE(t)
                a_star = pdd_d + law.kd * (pd_d - arm.jacobian(q) @ qd) + law.kp * (p_d - arm.tip_position(q))
                for engine in engines:
                    full, without = engine.quantities(q, qd, tau), engine.quantities(q, qd, tau - tau_null)
                    tip = full["J"] @ full["qdd"] + full["Jd_qd"]
                    assert np.max(np.abs(tip - a_star)) < 1e-8 * max(1.0, np.abs(a_star).max()), compensation
                    # The null-space torque alone: no tip acceleration, though the joints feel it.
                    assert np.max(np.abs(full["J"] @ (full["qdd"] - without["qdd"]))) < 1e-9
                    if secondary is not None:
                        assert np.max(np.abs(full["qdd"] - without["qdd"])) > 1e-6


def test_on_two_links_every_resolution_is_the_exercises_law():
    rng = np.random.default_rng(2)
    two = rrarm.RRArm(g=9.81, fv1=0.2, fc2=0.1)
    exercise = rrarm.OperationalSpaceController(two, CIRCLE, kp=(30.0, 20.0), kd=(9.0, 11.0))
    for compensation in COMPENSATIONS:
        law = RedundantTaskController(PlanarArm.from_two_link(two), CIRCLE, kp=(30.0, 20.0), kd=(9.0, 11.0),
                                      compensation=compensation)  # fmt: skip
        t, q, qd = rng.uniform(0, 6, 20), rng.uniform(0.3, 2.8, (20, 2)), rng.uniform(-2, 2, (20, 2))
        assert np.max(np.abs(law(t, q, qd) - exercise(t, q, qd))) < 1e-9, compensation


@pytest.mark.parametrize(
    "compensation",
    [pytest.param(c, marks=() if i == 0 else pytest.mark.slow) for i, c in enumerate(COMPENSATIONS)],
    ids=list(COMPENSATIONS),
)  # the first compensation in the fast tier, every one in the slow tier (3.3 to 3.6 s each)
def test_the_tip_error_is_the_closed_form_whatever_the_null_space_does_and_the_verdict_passes(compensation):
    arm = preset("siciliano_3r", g=9.81)
    run = simulate_planar(arm, _posture_law(arm, CIRCLE, compensation), Q0, np.zeros(3), 6.0, step=2e-3)
    verdict = verify_redundant(run)
    assert verdict.passed, verdict.reason
    rows = {c.name: c for c in verdict.checks}
    assert rows["matches_error_dynamics"].measured < 1e-9  # measured 1e-11 to 5e-11 m (RK4 at 2 ms)
    assert rows["null_space_inert"].measured < 1e-13  # round-off: measured 2e-16 to 4e-16
    assert rows["plant_energy_balance"].measured < 1e-8  # measured 1e-10 to 1e-9
    assert rows["self_motion_lyapunov"].passed is None  # the target moves
    assert rows["within_joint_limits"].reason == "the arm has no joint limits"
    assert np.linalg.norm(redundancy_profile(run).error[0]) > 0.5  # the tip did start far off the circle


@pytest.mark.slow  # 12 to 18 s of a 3-link arm on the single run: 5 to 9 s each
def test_each_resolution_settles_the_spare_joint_where_its_theory_says():
    arm = preset("siciliano_3r", g=9.81)
    ends = {}
    for compensation in COMPENSATIONS:
        law = _posture_law(arm, TARGET, compensation)
        run = simulate_planar(arm, law, Q0, np.zeros(3), 6.0, step=2e-3)
        verdict = verify_redundant(run)
        assert verdict.passed, (compensation, verdict.reason)
        ends[compensation] = q = run.q[-1]
        along_self_motion = np.eye(3) - arm.pseudo_inverse(q) @ arm.jacobian(q)
        gradient = law.k0 * objective_gradient(arm, q, "posture", POSTURE)
        rows = {c.name: c for c in verdict.checks}
        if compensation == "khatib":
            # The null space feels gravity: the spare joint settles at a minimum of U - k0 w, not of -w alone.
            assert np.linalg.norm(along_self_motion @ (gradient - arm.gravity_torque(q))) < 1e-5
            assert np.linalg.norm(along_self_motion @ gradient) > 0.1
            assert rows["self_motion_lyapunov"].passed  # V = T + U - k0 w never grew
        else:
            assert np.linalg.norm(along_self_motion @ gradient) < 1e-4  # the posture's optimum, gravity or not
        if compensation == "pseudo_inverse":
            assert rows["self_motion_lyapunov"].passed  # V = |q'|^2 / 2 - k0 w never grew
        if compensation == "joint_space":
            assert rows["self_motion_lyapunov"].passed is None and "B' q'" in rows["self_motion_lyapunov"].reason
    assert np.max(np.abs(ends["joint_space"] - ends["pseudo_inverse"])) < 1e-4
    assert np.max(np.abs(ends["khatib"] - ends["joint_space"])) > 0.1


@pytest.mark.slow  # 12 to 18 s of a 3-link arm on the single run: 5 to 9 s each
def test_without_null_space_damping_the_self_motion_drifts_and_with_it_stays_bounded():
    arm = preset("siciliano_3r")
    fast = rrarm.Circle(center=(0.9, 0.3), radius=0.3, omega=2.0)
    energy = {}
    for damping in (0.0, 5.0):
        law = RedundantTaskController(arm, fast, compensation="joint_space", null_damping=damping)
        run = simulate_planar(arm, law, Q0, np.zeros(3), 8.0, step=2e-3)
        energy[damping] = redundancy_profile(run).self_motion_energy
    assert energy[0.0][-500:].max() > 20 * energy[0.0][:1000].max()  # measured 0.1 J in the first 2 s, 100s of J
    assert energy[5.0][-500:].max() < energy[5.0][:1000].max()


@pytest.mark.slow  # 12 to 18 s of a 3-link arm on the single run: 5 to 9 s each
def test_the_joint_range_objective_keeps_joints_inside_limits_the_plain_law_leaves():
    arm = PlanarArm(preset("siciliano_3r").links, joint_limits=[(-0.6, 1.5), (-1.0, 2.6), (-1.0, 2.6)])
    plain = RedundantTaskController(arm, CIRCLE, null_damping=2.0)
    kept = RedundantTaskController(arm, CIRCLE, secondary="joint_range", k0=300.0, null_damping=2.0)
    rows = {}
    for name, law in (("plain", plain), ("kept", kept)):
        verdict = verify_redundant(simulate_planar(arm, law, Q0, np.zeros(3), 7.0, step=2e-3))
        rows[name] = {c.name: c for c in verdict.checks}["within_joint_limits"]
    assert rows["plain"].passed is False and rows["plain"].measured < -0.4  # measured -0.52 rad
    assert rows["kept"].passed and rows["kept"].measured > 0.03  # measured 0.064 rad


def test_a_model_mismatch_leaves_the_exact_model_rows_not_evaluated_and_the_plants_balance_checked():
    arm = preset("siciliano_3r", g=9.81)
    heavier = PlanarArm(tuple(Link(k.length, k.com, 1.2 * k.mass, k.inertia) for k in arm.links), g=9.81)
    law = RedundantTaskController(heavier, CIRCLE, null_damping=1.0)
    rows = {c.name: c for c in verify_redundant(simulate_planar(arm, law, Q0, np.zeros(3), 2.0, step=2e-3)).checks}
    assert rows["matches_error_dynamics"].passed is None and "not the plant" in rows["matches_error_dynamics"].reason
    assert rows["null_space_inert"].passed is None
    assert rows["plant_energy_balance"].passed


def test_a_run_into_the_singularity_stops_and_every_other_row_says_so():
    arm = preset("siciliano_3r")
    beyond = rrarm.Segment(tuple(arm.tip_position(Q0)), (1.8, 0.3), duration=4.0)  # past the 1.5 m reach
    run = simulate_planar(arm, RedundantTaskController(arm, beyond, null_damping=1.0), Q0, np.zeros(3), 5.0)
    assert run.status == "singular" and 1.0 < run.t[-1] < 4.0 and "lost rank" in run.message  # measured 1.82 s
    verdict = verify_redundant(run)
    assert not verdict.passed and verdict.reason.startswith("completed: FAIL")
    assert all(c.passed is None for c in verdict.checks[1:])


@pytest.mark.parametrize("settings, fragment", [
    ({"arm_hat": preset("exercise"), "secondary": "manipulability", "k0": 1.0}, "no spare joint"),
    ({"arm_hat": preset("exercise"), "null_damping": 1.0}, "null_damping: an arm of 2 links has no null space"),
    ({"secondary": "posture", "k0": 1.0}, "posture must be given"),
    ({"secondary": "posture", "k0": 1.0, "posture": (0.0, 1.0)}, "posture must give 3 angles"),
    ({"secondary": "joint_range", "k0": 1.0}, "needs the arm's joint limits"),
    ({"secondary": "manipulability"}, "k0 must be > 0 exactly when"),
    ({"compensation": "operational"}, "compensation must be one of joint_space, khatib, pseudo_inverse"),
    ({"null_damping": -1.0}, "null_damping must be a finite number >= 0"),
    ({"kp": (25.0, 0.0)}, "kp must be two finite numbers > 0"),
])  # fmt: skip
def test_bad_settings_are_refused_naming_them(settings, fragment):
    arguments = {"arm_hat": preset("siciliano_3r"), "reference": CIRCLE, **settings}
    with pytest.raises(ValueError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        RedundantTaskController(**arguments)


def test_a_run_too_long_or_badly_started_is_refused_up_front_with_an_estimate():
    arm = preset("siciliano_3r")
    law = RedundantTaskController(arm, CIRCLE)
    with pytest.raises(ValueError, match=r"31,536,000,000 RK4 steps, more than 1,000,000 \(about [\d,]+ s here\)"):
        simulate_planar(arm, law, Q0, np.zeros(3), 365 * 86400.0)
    with pytest.raises(ValueError, match="q0 must be 3 finite numbers"):
        simulate_planar(arm, law, Q0[:2], np.zeros(3), 1.0)
    with pytest.raises(ValueError, match="qd0 must be 3 finite numbers"):
        simulate_planar(arm, law, Q0, [0.0, np.nan, 0.0], 1.0)
    with pytest.raises(ValueError, match=r"q0 = \[0.0, 0.0, 0.0\] rad is where the tip Jacobian lost rank"):
        simulate_planar(arm, law, [0.0, 0.0, 0.0], np.zeros(3), 1.0)  # outstretched


def test_the_figure_draws_every_link_the_closed_form_the_limits_and_the_objective():
    from rrarm.viz.planar_figures import plot_redundant_run

    arm = PlanarArm(preset("siciliano_3r").links, joint_limits=[(-0.6, 1.5), (-1.0, 2.6), (-1.0, 2.6)])
    law = RedundantTaskController(arm, CIRCLE, secondary="joint_range", k0=300.0, null_damping=2.0)
    run = simulate_planar(arm, law, Q0, np.zeros(3), 1.0, step=2e-3)
    fig = plot_redundant_run(run, verify_redundant(run))
    plane, error, joints, energy, manipulability, objective = fig.axes
    assert {"reference circle", "tip path", "the arm (paler: earlier)", "base"} <= set(
        t.get_text() for t in plane.get_legend().get_texts()
    )
    assert sum(len(line.get_xdata()) == arm.n + 1 for line in plane.get_lines()) == 6  # six snapshots, every link
    assert "|e| closed form" in [t.get_text() for t in error.get_legend().get_texts()]
    assert "joint limits" in [t.get_text() for t in joints.get_legend().get_texts()]
    assert "joint_range" in objective.get_title() and energy.get_ylabel().endswith("[J]")
    fig.savefig(io.BytesIO(), format="png")


def test_the_animation_draws_every_link_moving_and_encodes_gif_and_mp4(tmp_path):
    from rrarm.viz.planar_animation import PlanarArmAnimator, render_planar_animation

    arm = PlanarArm([Link(0.3, 0.15, 1.0, 0.0075)] * 7, g=9.81)
    law = RedundantTaskController(arm, CIRCLE, secondary="manipulability", k0=3.0, null_damping=1.0)
    run = simulate_planar(arm, law, [0.5, 0.4, 0.3, 0.3, 0.3, 0.2, 0.2], np.zeros(7), 1.0, step=2e-3)
    animator = PlanarArmAnimator(run, width_px=320, height_px=320)
    first = np.asarray(animator.frame(0.0)).copy()
    assert len(animator.links.get_xdata()) == 8  # the base, six joints and the tip: every link drawn
    later = np.asarray(animator.frame(0.5))
    assert first.shape == (320, 320, 4) and np.mean(np.any(first != later, axis=-1)) > 0.003  # the arm moved
    outputs = [("gif", tmp_path / "arm.gif"), ("mp4", tmp_path / "arm.mp4")]
    assert render_planar_animation(run, outputs, fps=10, width_px=320, height_px=320) == 10
    assert all(path.stat().st_size > 2000 for _, path in outputs)


@pytest.mark.slow  # 12 to 18 s of a 3-link arm on the single run: 5 to 9 s each
def test_the_study_finds_the_joint_limit_that_only_the_joint_range_objective_keeps():
    from rrarm.studies.redundancy import STRATEGIES, run_redundancy_study, study_cases

    siciliano = study_cases()[0]
    chosen = [s for s in STRATEGIES if s.name in ("joint-space + damping", "joint-space + joint range")]
    plain, kept = run_redundancy_study([siciliano], strategies=chosen, duration=6.0, step=2e-3)
    assert plain.verdict.reason.startswith("within_joint_limits: FAIL")  # q3 passes -1.9 rad near 5.5 s
    assert kept.verdict.passed and kept.summary()["min_joint_limit_margin_rad"] > 0.05  # measured 0.089 rad
    # Both still track the circle exactly: the strategies differ in the null space only.
    for item in (plain, kept):
        assert item.summary()["max_deviation_from_closed_form_m"] < 1e-9


@pytest.mark.slow
def test_the_shipped_study_writes_its_tables_figures_and_animation(tmp_path):
    import subprocess
    import sys

    from helpers import REPO

    subprocess.run([sys.executable, str(REPO / "examples" / "redundancy_study.py"), "--out", str(tmp_path),
                    "--duration", "1.5"], check=True, capture_output=True)  # fmt: skip
    document = (tmp_path / "study.md").read_text()
    assert document.count("| strategy | verdict |") == 3
    assert all((tmp_path / f"{name}.png").stat().st_size > 20_000 for name in ("siciliano_3r", "exercise_circle",
                                                                                "seven_links"))  # fmt: skip
    assert (tmp_path / "seven_links.gif").stat().st_size > 10_000


def test_an_rrarm_is_taken_as_its_two_links_and_anything_else_is_refused_naming_the_argument():
    two = rrarm.RRArm(g=9.81)
    law = RedundantTaskController(two, CIRCLE)
    run = simulate_planar(two, law, [-0.9, 2.0], [0.0, 0.0], 0.5, step=2e-3)
    assert law.arm_hat == run.arm == PlanarArm.from_two_link(two) and run.completed
    with pytest.raises(TypeError, match="arm_hat must be an rrarm.PlanarArm"):
        RedundantTaskController("3R", CIRCLE)
    with pytest.raises(TypeError, match="arm must be an rrarm.PlanarArm"):
        simulate_planar(None, law, [0.0, 1.0], [0.0, 0.0], 1.0)


@pytest.mark.slow
@pytest.mark.parametrize("n", [3, 5, 7])
def test_the_closed_loop_on_mujocos_and_pinocchios_dynamics_is_rrarms_to_round_off(n):
    from rrarm.model.engines import MujocoArm, PinocchioArm

    rng = np.random.default_rng(20 + n)
    arm = _random_arm(rng, n)
    reach = arm.reach
    circle = rrarm.Circle(center=(0.35 * reach, 0.35 * reach), radius=0.1 * reach, omega=1.5)
    q0 = np.full(n, 1.2 / n)  # a gentle curl, off the circle
    for compensation in COMPENSATIONS:
        law = RedundantTaskController(arm, circle, compensation=compensation, secondary="manipulability",
                                      k0=2.0, null_damping=1.0)  # fmt: skip
        ours = simulate_planar(arm, law, q0, np.zeros(n), 2.0, step=2e-3)
        assert ours.completed, ours.message
        for engine in (MujocoArm(arm), PinocchioArm(arm)):
            theirs = simulate_planar(arm, law, q0, np.zeros(n), 2.0, step=2e-3, plant_dynamics=engine.forward_dynamics)
            assert np.max(np.abs(theirs.tip - ours.tip)) < 1e-12, (compensation, type(engine).__name__)
