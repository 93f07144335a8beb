"""How we know it is right: rrarm's closed form against SymPy, MuJoCo and Pinocchio, with numbers.

Run:  .venv/bin/python validation/crosscheck_engines.py      (needs the test extras: make test installs them)

Prints, for the same arms and states the test suite uses (the exercise's two
arms and three random arms in both planes, 1000 random states and torques
each):
  * the largest absolute difference per quantity between rrarm and MuJoCo
    (exported MJCF) and Pinocchio (exported URDF);
  * the largest relative difference between rrarm and the SymPy derivation;
  * the largest difference in tip error between the exercise simulated with
    rrarm's plant and with MuJoCo's forward dynamics as the plant.
"""

from __future__ import annotations

import dataclasses

import numpy as np

import rrarm
from rrarm.model.engines import QUANTITIES, MujocoArm, PinocchioArm, worst_differences
from rrarm.model.symbolic import derive


def arms(rng):
    """The exercise's arms and random ones in both planes (the tests' set, seed 7)."""
    result = [rrarm.RRArm(), rrarm.RRArm(g=9.81)]
    for _ in range(3):
        l1, l2 = rng.uniform(0.3, 2.0, size=2)
        base = rrarm.RRArm(l1=l1, l2=l2, r1=rng.uniform(0.1, 0.9) * l1, r2=rng.uniform(0.1, 0.9) * l2,
                           m1=rng.uniform(0.2, 5.0), m2=rng.uniform(0.2, 5.0), iz1=rng.uniform(0.01, 2.0),
                           iz2=rng.uniform(0.01, 2.0), g=0.0)  # fmt: skip
        result += [base, dataclasses.replace(base, g=rng.uniform(5.0, 15.0))]
    return result


def main():
    test_arms = arms(np.random.default_rng(7))
    print(f"{len(test_arms)} arms x 1000 random states and torques; largest |rrarm - engine|:")
    print(f"  {'quantity':<8} {'MuJoCo':>10} {'Pinocchio':>10}")
    table = {}
    for name, engine in (("MuJoCo", MujocoArm), ("Pinocchio", PinocchioArm)):
        worst = dict.fromkeys(QUANTITIES, 0.0)
        for arm in test_arms:
            for key, value in worst_differences(engine(arm), arm, np.random.default_rng(11)).items():
                worst[key] = max(worst[key], value)
        table[name] = worst
    for key in QUANTITIES:
        print(f"  {key:<8} {table['MuJoCo'][key]:>10.1e} {table['Pinocchio'][key]:>10.1e}")

    model = derive()
    functions = {name: model.lambdify(name) for name in ("B", "C", "N", "p", "J", "Jd")}
    rng = np.random.default_rng(3)
    worst_rel = 0.0
    for arm in test_arms:
        for q, qd in zip(rng.uniform(-np.pi, np.pi, (200, 2)), rng.uniform(-4, 4, (200, 2))):
            args = model.arguments(arm, q, qd)
            ours = [arm.mass_matrix(q), arm.coriolis_matrix(q, qd), arm.gravity_torque(q), arm.tip_position(q),
                    arm.jacobian(q), arm.jacobian_dot(q, qd)]  # fmt: skip
            for name, value in zip(functions, ours):
                theirs = np.reshape(np.asarray(functions[name](*args), dtype=float), np.shape(value))
                scale = max(float(np.max(np.abs(theirs))), 1.0)
                worst_rel = max(worst_rel, float(np.max(np.abs(value - theirs))) / scale)
    print(f"SymPy derivation, {len(test_arms)} arms x 200 states, B C N p J J': largest relative difference {worst_rel:.1e}")

    # Planar arms of n links (rrarm.PlanarArm), random, in the vertical plane: the same engines, 1000 states each.
    from rrarm.model.planar import Link, PlanarArm

    rng = np.random.default_rng(21)
    print("planar arms of n links, random, g = 9.81, 1000 states each; largest |rrarm - engine|:")
    for n in (3, 5, 7):
        lengths = rng.uniform(0.3, 1.2, n)
        links = [Link(l, rng.uniform(0.0, l), rng.uniform(0.2, 3.0), rng.uniform(0.01, 0.5)) for l in lengths]
        arm = PlanarArm(tuple(links), g=9.81)
        for name, engine in (("MuJoCo", MujocoArm), ("Pinocchio", PinocchioArm)):
            worst = worst_differences(engine(arm), arm, np.random.default_rng(n))
            print(f"  n = {n} {name:<9} " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))

    q0 = np.array([-np.pi / 3, 2 * np.pi / 3])
    for g in (0.0, 9.81):
        arm = rrarm.RRArm(g=g)
        ctrl = rrarm.OperationalSpaceController(arm, rrarm.Circle())
        ours = rrarm.simulate(arm, ctrl, q0, [0.0, 0.0], 10.0)
        theirs = rrarm.simulate(arm, ctrl, q0, [0.0, 0.0], 10.0, plant_dynamics=MujocoArm(arm).forward_dynamics)
        print(f"exercise, g = {g:g}: largest |e_rrarm - e_mujoco-plant| over 10 s = {np.max(np.abs(ours.e - theirs.e)):.1e} m")


if __name__ == "__main__":
    main()
