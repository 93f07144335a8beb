"""rrarm's contact against MuJoCo's: the compliance scenario pressing on its wall, in both engines.

The arm and its wall go to MuJoCo through rrarm's exporter (``RRArm.to_mjcf(environment=...)``: the wall a plate
on a slide joint with the wall's stiffness and damping, in stiff contact with a sphere at the tip). The same
controller (rrarm's compliance law, called at every MuJoCo step on MuJoCo's state) presses the tip on the wall in
both; the steady force and position must agree within max(1e-3, k / k_contact) relative (k_contact MuJoCo's own
contact stiffness, which adds its penetration to the wall's), and the contact's onset within one MuJoCo step.

    .venv/bin/python validation/crosscheck_contact.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import rrarm
from rrarm.analysis.interaction import compliance_steady_state
from rrarm.model.export import PLATE_MASS, WALL_CONTACT_SOLIMP, WALL_CONTACT_SOLREF

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "interaction" / "press_compliance.toml"
#: MuJoCo's step [s] and how long the MuJoCo run lasts [s] (the tip rests on the wall well before).
STEP, DURATION = 2e-4, 3.0


def contact_stiffness(tip_mass: float) -> float:
    """MuJoCo's soft-contact stiffness [N/m] at rest: m_eff d k_ref / (1 - d), k_ref = 1 / (d^2 tc^2 zeta^2).

    ``tip_mass`` is the arm's effective mass at the tip along the normal [kg]; the plate's is in series with it.
    """
    timeconst, ratio = WALL_CONTACT_SOLREF
    d = WALL_CONTACT_SOLIMP[1]
    mass = 1.0 / (1.0 / PLATE_MASS + 1.0 / tip_mass)
    return mass * d / (1.0 - d) / (d * timeconst * ratio) ** 2


def mujoco_press(scenario, controller, *, step=STEP, duration=DURATION) -> dict:
    """Run the scenario's arm and walls in MuJoCo under ``controller``; the tip, the plate's force and the onset."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(scenario.arm.to_mjcf(timestep=step, environment=scenario.environment))
    data = mujoco.MjData(model)
    data.qpos[:2] = scenario.q0
    data.qvel[:2] = scenario.qd0
    mujoco.mj_forward(model, data)
    site = model.site("tip").id
    wall = scenario.environment.walls[0]
    onset = None
    for _ in range(int(round(duration / step))):
        data.ctrl[:] = controller(data.time, data.qpos[:2].copy(), data.qvel[:2].copy())
        mujoco.mj_step(model, data)
        if onset is None and wall.penetration(data.site_xpos[site, :2]) > 0.0:
            onset = data.time  # the first step whose state has the tip inside the wall
    tip = data.site_xpos[site, :2].copy()
    # The plate's slide s along the normal (< 0: pushed in); its spring's -k s n balances the tip's push h_e = k s n.
    force = wall.stiffness * float(data.qpos[2]) * np.asarray(wall.normal)
    return {"tip": tip, "force": force, "onset": onset, "speed": float(np.hypot(*data.qvel[:2]))}


def crosscheck() -> dict:
    """The compliance scenario in rrarm and in MuJoCo, against the closed form; the figures ``main`` prints."""
    scenario = rrarm.load_scenario(SCENARIO)
    run = rrarm.run_scenario(scenario)
    wall = scenario.environment.walls[0]
    x_inf, h_inf = compliance_steady_state(run.controller.kp, scenario.reference(0.0)[0], [wall])
    theirs = mujoco_press(scenario, run.controller)
    q = run.result.q[-1]
    jac = scenario.arm.jacobian(q)
    # The arm's effective mass at the tip along the wall's normal: 1 / (n' J B^-1 J' n).
    n = np.asarray(wall.normal)
    tip_mass = 1.0 / float(n @ jac @ np.linalg.solve(scenario.arm.mass_matrix(q), jac.T @ n))
    k_contact = contact_stiffness(tip_mass)
    tolerance = max(1e-3, wall.stiffness / k_contact)
    force_error = float(np.hypot(*(theirs["force"] - h_inf)) / np.hypot(*h_inf))
    position_error = float(np.hypot(*(theirs["tip"] - x_inf)) / np.hypot(*(np.asarray(scenario.reference(0.0)[0]) - x_inf)))
    (onset,) = run.result.contact.events
    return {"x_inf": x_inf, "h_inf": h_inf, "run": run, "mujoco": theirs, "onset": onset.t, "k_contact": k_contact,
            "tolerance": tolerance, "force_error": force_error, "position_error": position_error,
            "onset_steps": abs(theirs["onset"] - onset.t) / STEP}


def main():
    c = crosscheck()
    x_inf, run, theirs = c["x_inf"], c["run"], c["mujoco"]
    print(f"closed form: x_inf = ({x_inf[0]:.9f}, {x_inf[1]:.9f}) m, h_inf = {np.hypot(*c['h_inf']):.9f} N")
    print(f"rrarm      : x(T)  = ({run.result.p[-1][0]:.9f}, {run.result.p[-1][1]:.9f}) m, "
          f"h(T)  = {np.hypot(*run.result.contact.exerted_force[-1]):.9f} N, onset at {c['onset']:.6f} s")
    print(f"MuJoCo     : x(T)  = ({theirs['tip'][0]:.9f}, {theirs['tip'][1]:.9f}) m, h(T)  = "
          f"{np.hypot(*theirs['force']):.9f} N, onset at {theirs['onset']:.4f} s (step {STEP:g} s)")
    print(f"MuJoCo against the closed form: force {c['force_error']:.2e}, position {c['position_error']:.2e} relative "
          f"(tolerance max(1e-3, k / k_contact) = {c['tolerance']:.2e}, k_contact = {c['k_contact']:.3g} N/m); "
          f"onset {c['onset_steps']:.2f} steps after rrarm's")


if __name__ == "__main__":
    main()
