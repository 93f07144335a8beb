"""Run a scenario: build the controller, simulate, verify."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.controllers import (
    JointComputedTorqueController,
    JointPDController,
    OperationalSpaceController,
    OperationalSpacePDController,
    wrap_angle,
)
from ..control.adaptive import AdaptiveController
from .scenario import Scenario
from ..sim.result import SimulationResult
from ..sim.simulate import simulate
from ..analysis.adaptive import EnergyBalance, balance_applies, dissipation_integrand, energy_balance
from ..analysis.verdict import Check, Verdict, verify

__all__ = ["ScenarioRun", "run_scenario", "build_controller"]


@dataclass(frozen=True, eq=False)
class ScenarioRun:
    """A scenario with the controller built for it, the run it produced and the verdict on it."""

    scenario: Scenario
    controller: object
    result: SimulationResult
    verdict: Verdict
    #: The adaptive law's V and dissipation along the run (adaptive controllers whose plant is in their span).
    energy: EnergyBalance | None = None

    def _repr_html_(self) -> str:
        # Display hook for notebooks; the display layer is imported only when shown.
        from ..viz.notebook import run_html

        return run_html(self)


def build_controller(scenario: Scenario):
    """The controller a scenario describes, with the scenario's model of the arm.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    callable
        ``controller(t, q, qd) -> tau``.
    """
    c = scenario.controller
    gains = {k: v for k, v in (("kp", c.kp), ("kd", c.kd)) if v is not None}
    arm_hat, reference = scenario.arm_hat, scenario.reference
    if c.type == "operational_space":
        policy = c.policy
        return OperationalSpaceController(arm_hat, reference, damping=policy.damping, damping_band=policy.band, **gains)
    if c.type == "joint_computed_torque":
        return JointComputedTorqueController(arm_hat, reference, elbow=c.elbow, **gains)
    if c.type == "operational_pd":
        return OperationalSpacePDController(arm_hat, reference, **gains)
    if c.type == "joint_pd":
        return JointPDController(arm_hat, reference, elbow=c.elbow, **gains)
    if c.type in ("adaptive_operational", "adaptive_joint"):
        options = {k: v for k, v in (("kd", c.kd), ("sliding_gain", c.sliding_gain),
                                     ("adaptation_gain", c.adaptation_gain)) if v is not None}  # fmt: skip
        space = "task" if c.type == "adaptive_operational" else "joint"
        return AdaptiveController(arm_hat, reference, space=space, elbow=c.elbow, **options)
    raise ValueError(f"unknown controller type {c.type!r}")


def run_scenario(scenario: Scenario) -> ScenarioRun:
    """Simulate a scenario and verify the run against the controller's designed error dynamics.

    The plant is the scenario's arm with its payload; the controller uses the
    scenario's model of the arm (the plant itself unless the scenario says
    otherwise). Feedback-linearizing controllers are verified against their
    closed-form error dynamics (task space, or joint space for computed
    torque); the PD laws, which have none, on convergence alone.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    ScenarioRun
    """
    controller = build_controller(scenario)
    settings = scenario.simulation
    options = settings.options()
    options["singularity_threshold"] = scenario.singularity_threshold
    if isinstance(controller, AdaptiveController):  # its theory's dissipated energy, integrated with the loop
        options["integrand"] = dissipation_integrand(scenario.plant, controller)
    result = simulate(
        scenario.plant, controller, scenario.q0, scenario.qd0, settings.duration,
        torque_limit=scenario.controller.torque_limit, control_rate=scenario.controller.rate,
        noise=scenario.noise, **options,
    )  # fmt: skip
    kind = scenario.controller.type
    energy = None  # the adaptive law's balance, computed only for the adaptive controllers
    if kind == "operational_space":
        verdict = verify(result, controller.kp, controller.kd, scenario.verification)
    elif kind == "joint_computed_torque":
        q_ref, qd_ref, _ = controller.joint_reference(result.t)
        joint_error = (wrap_angle(q_ref - result.q), np.asarray(qd_ref) - result.qd)
        verdict = verify(result, controller.kp, controller.kd, scenario.verification, joint_error=joint_error)
    elif kind in ("adaptive_operational", "adaptive_joint"):
        energy = energy_balance(result, controller) if balance_applies(result, controller) else None
        verdict = verify(result, None, None, scenario.verification, extra_checks=adaptive_checks(result, energy))
    else:
        verdict = verify(result, None, None, scenario.verification)
    return ScenarioRun(scenario=scenario, controller=controller, result=result, verdict=verdict, energy=energy)


#: How far V(t) - V(0) + dissipated(t) may stray, relative to V(0): the integrator's tolerance bounds it.
ENERGY_BALANCE_TOLERANCE = 1e-6


def adaptive_checks(result: SimulationResult, balance: EnergyBalance | None) -> list[Check]:
    """The adaptive law's own theory on a run: V non-increasing and the energy balance, as verdict checks."""
    if balance is None:
        return [Check("energy_balance", "the energy balance of V (not checked: the plant's Coulomb smoothing v_c "
                      "differs from the model's, so its friction is outside the regressor)", None, None, "", True)]  # fmt: skip
    tol = ENERGY_BALANCE_TOLERANCE
    checks = [Check("energy_balance", "max |V(t) - V(0) + integral of sigma' K_D sigma + friction + saturation| / V(0)",
                    balance.relative_residual, tol, "", result.success and balance.relative_residual <= tol)]  # fmt: skip
    if not balance.saturated:
        checks.append(Check("lyapunov_non_increasing", "largest rise of V between samples, / V(0)",
                            balance.max_relative_increase, tol, "", balance.max_relative_increase <= tol))  # fmt: skip
    return checks
