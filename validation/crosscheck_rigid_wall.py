"""Hybrid force/motion control in the rigid-wall limit against the constraint force Pinocchio computes.

rrarm wipes the exercise's circle along a stiff frictionless wall (k = 1e6 N/m) with the hybrid law. At every
sample of the wipe where the force loop has settled (|e_f| <= 1e-6 f_d), the same state and the torque rrarm applied
go to Pinocchio's constrained forward dynamics (``pinocchio.forwardDynamics`` with the wall as one bilateral
constraint along its normal, n'(J q'' + J' q') = 0): the multiplier it returns is the force a rigid wall exerts.
It must equal the compliant wall's force k delta in rrarm, and both the commanded f_d, to 1e-6 relative: in the
limit the hybrid law's force loop is exactly the textbook's constrained one (Siciliano et al., sec. 9.7).

    .venv/bin/python validation/crosscheck_rigid_wall.py
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

import rrarm
from rrarm.model.engines import PinocchioArm

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "interaction" / "wipe_hybrid.toml"
#: The stiff wall [N/m]: 200 times the shipped one, penetration 10 um at 10 N.
STIFFNESS = 1e6
#: The wipe's settled samples: |e_f| at most this fraction of f_d.
SETTLED = 1e-6


def rigid_wall_force(engine: PinocchioArm, q, qd, tau, normal) -> float:
    """Pinocchio's constraint force [N] of a rigid wall with outward ``normal`` at the tip: lambda of
    B q'' + b = tau + (n'J)^T lambda with n'(J q'' + J' q') = 0."""
    pin = engine._pin
    m, d = engine.model, engine.data
    qp = np.array([np.cos(q[0]), np.sin(q[0]), np.cos(q[1]), np.sin(q[1])])
    pin.forwardKinematics(m, d, qp, qd, np.zeros(2))
    pin.updateFramePlacements(m, d)
    frame = pin.LOCAL_WORLD_ALIGNED
    jac = pin.computeFrameJacobian(m, d, qp, engine.tip, frame)[:2]
    drift = pin.getFrameClassicalAcceleration(m, d, engine.tip, frame).linear[:2]  # J' q' (q'' = 0)
    n = np.asarray(normal, dtype=float)
    pin.forwardDynamics(m, d, qp, qd, np.asarray(tau, dtype=float), (n @ jac)[None, :], np.array([n @ drift]))
    return float(d.lambda_c[0])


def crosscheck() -> dict:
    """The stiff wipe in rrarm and the rigid wall's force in Pinocchio at its settled samples."""
    data = tomllib.loads(SCENARIO.read_text())
    wall = data["environment"]["walls"][0]
    wall.update(stiffness=STIFFNESS, damping=0.0, friction=0.0)
    run = rrarm.run_scenario(rrarm.parse_scenario(data, origin=SCENARIO.name))
    result, law = run.result, run.controller.with_environment(run.result.contact.environment)
    n = np.asarray(law.normal)
    force = result.contact.normal_force[:, 0]
    force_error = law.force - STIFFNESS * ((np.asarray(law.wall.point) - result.p) @ n)
    settled = np.flatnonzero(law.on_wall(result.t) & result.contact.contact[:, 0] & (np.abs(force_error) <= SETTLED * law.force))
    engine = PinocchioArm(run.scenario.plant)
    rigid = np.array([rigid_wall_force(engine, result.q[i], result.qd[i], result.tau[i], n) for i in settled])
    return {"run": run, "samples": settled.size, "rigid_force": rigid, "compliant_force": force[settled],
            "force_difference": float(np.max(np.abs(rigid - force[settled])) / law.force),
            "commanded_difference": float(np.max(np.abs(rigid - law.force)) / law.force)}


def main():
    c = crosscheck()
    print(f"hybrid control wiping a k = {STIFFNESS:g} N/m wall: {c['samples']} settled samples of the wipe")
    print(f"  Pinocchio's rigid-wall force {c['rigid_force'].min():.9f} .. {c['rigid_force'].max():.9f} N")
    print(f"  max |lambda - k delta| / f_d = {c['force_difference']:.2e}, max |lambda - f_d| / f_d = "
          f"{c['commanded_difference']:.2e}; verdict {c['run'].verdict.label}")


if __name__ == "__main__":
    main()
