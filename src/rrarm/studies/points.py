"""The scenario one point of a sweep describes: the base with that point's values, as a file giving them reads.

A sweep holds each point to this scenario: the batch judges its run of the point by it
(:mod:`rrarm.studies.batch_verdicts`) and checks it before any run (:mod:`rrarm.studies.wall_sweeps`), so a
sweep's row and ``rrarm run`` of the point are one scenario.
"""

from __future__ import annotations

import dataclasses
import math

from ..config.scenario import Scenario
from ..config.sweep_format import ARM_VARIATION_PARAMETERS, VARIATION_KEYS, WALL_VARIATION_KEYS
from ..sim.noise import MeasurementNoise
from .batch_runs import kind_variation_keys, vary_kinds

__all__ = ["scenario_at"]


#: What a sweep varies besides its kinds' keys: the loop's values, the wall's, relative arm errors.
_NOT_KIND_KEYS = frozenset(
    [*VARIATION_KEYS, *WALL_VARIATION_KEYS, *(f"{w}_{p}" for w in ("model", "plant") for p in ARM_VARIATION_PARAMETERS)]
)


def _noise_changes(values: dict) -> dict:
    """The measurement-noise keys among ``values`` as :class:`MeasurementNoise` fields (SI units, both joints)."""
    out = {}
    if "noise_q_std_deg" in values:
        out["q_std"] = (math.radians(float(values["noise_q_std_deg"])),) * 2
    if "noise_qd_std_deg_s" in values:
        out["qd_std"] = (math.radians(float(values["noise_qd_std_deg_s"])),) * 2
    if "noise_seed" in values:
        out["seed"] = int(values["noise_seed"])
    return out


def scenario_at(base: Scenario, values: dict) -> Scenario:
    """The base with one run's values: its kinds' keys, the wall's, a torque limit, noise, relative arm errors.

    Parameters
    ----------
    base : Scenario
    values : dict of str to float
        Keys of the sweep's grid or draws, one value each.

    Returns
    -------
    Scenario
        What a scenario file with those values would read as, ``rrarm run``'s input.

    Raises
    ------
    FieldError
        A value a kind refuses, naming the key.
    """
    own = [k for k in values if k not in _NOT_KIND_KEYS]  # keys the base's kinds may declare
    kinds = kind_variation_keys(base) if own else {}
    out = vary_kinds(base, {k: values[k] for k in own if k in kinds})
    walls = {WALL_VARIATION_KEYS[k][2]: float(v) for k, v in values.items() if k in WALL_VARIATION_KEYS}
    if walls:
        environment = dataclasses.replace(
            out.environment, walls=(dataclasses.replace(out.environment.walls[0], **walls),)
        )
        out = dataclasses.replace(out, environment=environment)
    noise = _noise_changes(values)
    if noise:
        out = dataclasses.replace(out, noise=dataclasses.replace(out.noise or MeasurementNoise(), **noise))
    if "torque_limit" in values:
        out = dataclasses.replace(
            out, controller=dataclasses.replace(out.controller, torque_limit=(float(values["torque_limit"]),) * 2)
        )
    plant = {
        p: getattr(base.arm, p) * (1.0 + values[f"plant_{p}"])
        for p in ARM_VARIATION_PARAMETERS
        if f"plant_{p}" in values
    }
    model = {
        p: getattr(base.arm_hat, p) * (1.0 + values[f"model_{p}"])
        for p in ARM_VARIATION_PARAMETERS
        if f"model_{p}" in values
    }
    if plant or model:
        # Parameters not varied in the model stay the controller's nominal model, not the varied plant.
        controller = dataclasses.replace(out.controller, model=dataclasses.replace(base.arm_hat, **model))
        arm = dataclasses.replace(base.arm, **plant) if plant else base.arm
        out = dataclasses.replace(out, arm=arm, controller=controller)
    return out
