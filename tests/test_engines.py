"""rrarm against two independent engines: MuJoCo (MJCF export) and Pinocchio (URDF export).

For several random arms and both planes, at 1000 random states and torques
each: forward dynamics, mass matrix, bias C q' + N, tip position, tip
Jacobian and J' q' agree to 1e-10 absolute. Then a closed-loop run of the
exercise whose plant is MuJoCo's forward dynamics gives the same tip error as
rrarm's own plant.
"""

import dataclasses

import numpy as np
import pytest
from helpers import EXERCISE_Q0, random_arm

import rrarm
from rrarm.model.engines import QUANTITIES, MujocoArm, PinocchioArm, worst_differences

N_STATES = 1000
ATOL = 1e-10


def arms_under_test():
    rng = np.random.default_rng(7)
    arms = [rrarm.RRArm(), rrarm.RRArm(g=9.81)]
    for _ in range(3):
        base = random_arm(rng, g=0.0)
        arms += [base, dataclasses.replace(base, g=rng.uniform(5.0, 15.0))]
    return arms


ARMS = arms_under_test()


@pytest.mark.parametrize("engine_class", [MujocoArm, PinocchioArm], ids=["mujoco", "pinocchio"])
@pytest.mark.parametrize("arm", ARMS, ids=[f"arm{i}-g{a.g:.2f}" for i, a in enumerate(ARMS)])
def test_engine_agrees_with_closed_form(engine_class, arm):
    worst = worst_differences(engine_class(arm), arm, np.random.default_rng(11), N_STATES)
    assert set(worst) == set(QUANTITIES)
    for key, value in worst.items():
        assert value < ATOL, f"{key}: {value:.2e}"


def test_the_engines_are_really_independent_of_the_model_parameters():
    # A wrong export would be caught: a 1 % heavier link 2 changes MuJoCo's answer measurably.
    arm = rrarm.RRArm(g=9.81)
    heavier = MujocoArm(rrarm.RRArm(g=9.81, m2=1.01))
    q, qd, tau = np.array([0.3, 1.0]), np.array([0.5, -0.4]), np.array([2.0, 1.0])
    assert np.max(np.abs(heavier.forward_dynamics(q, qd, tau) - arm.forward_dynamics(q, qd, tau))) > 1e-3


@pytest.mark.parametrize("g", [0.0, 9.81])
def test_closed_loop_with_mujoco_plant_matches_rrarm(g):
    arm = rrarm.RRArm(g=g)
    ctrl = rrarm.OperationalSpaceController(arm, rrarm.Circle())
    engine = MujocoArm(arm)
    ours = rrarm.simulate(arm, ctrl, EXERCISE_Q0, [0.0, 0.0], 10.0)
    theirs = rrarm.simulate(arm, ctrl, EXERCISE_Q0, [0.0, 0.0], 10.0, plant_dynamics=engine.forward_dynamics)
    assert ours.success and theirs.success
    assert np.max(np.abs(ours.e - theirs.e)) < 1e-9
    assert "mujoco" not in ours.settings.plant_dynamics.lower()


def test_exported_files_parse_and_name_their_parts():
    import xml.etree.ElementTree as ET

    arm = rrarm.RRArm(g=9.81)
    mjcf = ET.fromstring(arm.to_mjcf())
    assert mjcf.find("option").get("gravity") == "0 -9.81 0"
    assert {j.get("name") for j in mjcf.find("worldbody").iter("joint")} == {"q1", "q2"}
    urdf = ET.fromstring(arm.to_urdf())
    assert {j.get("name"): j.get("type") for j in urdf.iter("joint")} == {
        "q1": "continuous", "q2": "continuous", "tip_joint": "fixed"
    }  # fmt: skip
    assert "(0, -9.81, 0)" in arm.to_urdf()
    with pytest.raises(ValueError, match="iz1 must be > 0"):
        rrarm.RRArm(iz1=0.0).to_mjcf()
