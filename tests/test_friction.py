"""Joint friction F(q') = F_v q' + F_c tanh(q'/v_c): the model, its export, MuJoCo, Pinocchio and energy.

MuJoCo imposes the exported ``frictionloss`` as a soft constraint; where the
joints slide fast enough for it to saturate (|q'| >= 1 rad/s, |tau| <= 20 N m,
its stiffest time constant), its force is exactly -fc sgn(q') and the forward
dynamics agree with rrarm's to 1e-10. Pinocchio parses the URDF's ``<dynamics>`` into
``model.damping`` and ``model.friction`` (its algorithms do not apply them),
so its RNEA plus that friction must equal rrarm's inverse dynamics.
"""

import csv
import dataclasses
import json

import numpy as np
import pytest
from helpers import random_arm, rrarm_cli

import rrarm
from rrarm.model.symbolic import derive

FRICTION = {"fv1": 0.7, "fv2": 0.3, "fc1": 1.2, "fc2": 0.8}


def arms_with_friction():
    rng = np.random.default_rng(17)
    return [dataclasses.replace(random_arm(rng, g=g), **FRICTION) for g in (0.0, 9.81, 12.0)]


def sliding_states(rng, n):
    q = rng.uniform(-np.pi, np.pi, (n, 2))
    qd = rng.choice([-1.0, 1.0], (n, 2)) * rng.uniform(1.0, 5.0, (n, 2))
    return q, qd, rng.uniform(-20, 20, (n, 2))


def test_the_exercise_arm_has_no_friction_and_bad_values_are_named():
    assert not rrarm.RRArm().has_friction
    assert rrarm.RRArm(fc2=0.1).has_friction
    np.testing.assert_array_equal(rrarm.RRArm().friction_torque([[1.0, -2.0]]), [[0.0, 0.0]])
    with pytest.raises(ValueError, match="fv1 must be >= 0 N m s/rad"):
        rrarm.RRArm(fv1=-0.1)
    with pytest.raises(ValueError, match="coulomb_velocity must be > 0 rad/s"):
        rrarm.RRArm(coulomb_velocity=0.0)


@pytest.mark.slow
def test_friction_torque_is_the_derivation_and_opposes_motion():
    model = derive()
    friction = model.lambdify("F")
    rng = np.random.default_rng(2)
    arm = dataclasses.replace(arms_with_friction()[1], coulomb_velocity=0.05)
    for qd in rng.uniform(-3, 3, (100, 2)):
        ours = arm.friction_torque(qd)
        np.testing.assert_allclose(ours, np.ravel(friction(*model.arguments(arm, [0, 0], qd))), rtol=1e-14, atol=1e-15)
        assert np.all(ours * qd >= 0)  # dissipative
    # The tanh is sgn where the joint slides: |q'| > 20 v_c.
    np.testing.assert_array_equal(arm.friction_torque([1.0, -1.0]) - [0.7, -0.3], [1.2, -0.8])


@pytest.mark.parametrize("arm", arms_with_friction(), ids=lambda a: f"g{a.g:g}")
def test_mujoco_damping_and_frictionloss_are_rrarms_friction(arm):
    import mujoco

    model = mujoco.MjModel.from_xml_string(arm.to_mjcf())
    # MuJoCo's friction loss pulls the joint towards a reference deceleration b q' (solref's time constant,
    # 0.02 s by default); where the arm's own acceleration brakes harder than that, it is not Coulomb's
    # law. The shortest time constant the 1 ms step allows makes that reference dominate at these states.
    model.dof_solref[:] = [2 * model.opt.timestep, 1.0]
    data = mujoco.MjData(model)
    np.testing.assert_array_equal(model.dof_damping, [arm.fv1, arm.fv2])
    np.testing.assert_array_equal(model.dof_frictionloss, [arm.fc1, arm.fc2])
    rng = np.random.default_rng(3)
    for q, qd, tau in zip(*sliding_states(rng, 500)):
        data.qpos[:], data.qvel[:], data.ctrl[:] = q, qd, tau
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(data.qfrc_passive, -np.array([arm.fv1, arm.fv2]) * qd, rtol=0, atol=1e-12)
        np.testing.assert_allclose(data.qfrc_constraint, -np.array([arm.fc1, arm.fc2]) * np.sign(qd), atol=1e-9)
        np.testing.assert_allclose(data.qacc, arm.forward_dynamics(q, qd, tau), rtol=0, atol=1e-10)


@pytest.mark.parametrize("arm", arms_with_friction(), ids=lambda a: f"g{a.g:g}")
def test_pinocchio_parses_the_friction_and_its_rnea_plus_it_is_rrarms(arm):
    import pinocchio as pin

    model = pin.buildModelFromXML(arm.to_urdf())
    model.gravity.linear = np.array([0.0, -arm.g, 0.0])
    data = model.createData()
    np.testing.assert_array_equal(model.damping, [arm.fv1, arm.fv2])
    np.testing.assert_array_equal(model.friction, [arm.fc1, arm.fc2])
    rng = np.random.default_rng(4)
    for q, qd, qdd in zip(*sliding_states(rng, 300)):
        qp = np.array([np.cos(q[0]), np.sin(q[0]), np.cos(q[1]), np.sin(q[1])])
        tau = pin.rnea(model, data, qp, qd, qdd) + model.damping * qd + model.friction * np.sign(qd)
        np.testing.assert_allclose(tau, arm.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-10)


def test_free_motion_loses_exactly_the_energy_friction_dissipates():
    # E(t) = T + U falls by the integral of q' . F(q'); nothing else acts (tau = 0).
    arm = rrarm.RRArm(g=9.81, fv1=0.4, fv2=0.2, fc1=0.5, fc2=0.3, coulomb_velocity=0.05)

    def no_torque(t, q, qd):
        return np.zeros(np.shape(q))

    result = rrarm.simulate(arm, no_torque, [0.3, 0.5], [0.0, 0.0], 6.0, output_rate=1000.0,
                            reference=rrarm.FixedPoint(), singularity_threshold=0.0)  # fmt: skip
    assert result.success
    energy = arm.kinetic_energy(result.q, result.qd) + arm.potential_energy(result.q)
    power = np.einsum("ni,ni->n", result.qd, arm.friction_torque(result.qd))
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(result.t))])
    assert energy[0] - energy[-1] > 5.0  # the arm falls and friction takes a lot
    assert np.max(np.abs(energy + dissipated - energy[0])) < 1e-4  # trapezoid at 1 kHz, solver at 1e-11


FRICTION_SCENARIO = """
name = "friction"
[arm]
plane = "vertical"
fv1 = 0.5
fc2 = 0.3
[initial]
q_deg = [-60.0, 120.0]
[simulation]
duration = 10.0
"""


def _friction_run(tmp_path):
    """The friction scenario's file and its `rrarm run` (the law's model knows F)."""
    scenario = tmp_path / "friction.toml"
    scenario.write_text(FRICTION_SCENARIO)
    run = rrarm_cli("run", str(scenario), "--out", str(tmp_path / "out"), "--no-animation")
    assert run.returncode == 0 and "friction: PASS" in run.stdout, run.stdout + run.stderr  # model knows F
    return scenario


def test_a_scenario_with_friction_runs_alone_and_the_explorer_refuses_naming_the_key(tmp_path):
    scenario = _friction_run(tmp_path)
    loaded = rrarm.load_scenario(scenario)
    assert loaded.plant.fv1 == 0.5 and loaded.plant.fc2 == 0.3 and loaded.arm_hat.has_friction
    explore = rrarm_cli("explore", str(scenario), "--no-browser", "--out", str(tmp_path / "x.html"))
    assert explore.returncode == 2
    assert "[arm].fv1: joint friction is not run by `rrarm explore`" in explore.stderr
    with pytest.raises(ValueError, match="joint friction"):  # the exercise's vectorized kernel alone has none
        rrarm.simulate_batch(rrarm.RRArm(fc1=0.2), [-1.0, 2.0], [0.0, 0.0], 1.0)


@pytest.mark.slow  # compiles a loop of its own (friction in the plant and the model): half a minute on a new machine
def test_a_swept_scenario_with_friction_ends_where_it_runs_alone(tmp_path):
    # The batch runs friction on the loop of every kind: the base's own design (wn = 5) ends where the run does.
    scenario = _friction_run(tmp_path)
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'base = "{scenario}"\n[grid]\nwn = [4.0, 5.0]\nplant_fc2 = [0.0, 0.5]\n')
    swept = rrarm_cli("sweep", str(sweep), "--out", str(tmp_path / "sweep"))
    assert swept.returncode == 0, swept.stdout + swept.stderr
    with open(tmp_path / "sweep" / "runs.csv") as f:
        rows = {(float(r["wn"]), float(r["plant_fc2"])): r for r in csv.DictReader(f)}
    alone = json.loads((tmp_path / "out" / "metrics.json").read_text())["metrics"]["final_error_m"]
    assert abs(float(rows[5.0, 0.0]["final_error_m"]) - alone) < 2e-6  # RK4 at 1 ms against DOP853
    assert float(rows[5.0, 0.5]["final_error_m"]) != float(rows[5.0, 0.0]["final_error_m"])  # the plant's fc2 acts
