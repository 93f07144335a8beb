"""An identification Monte Carlo: every run of a sweep identified from its controller's log, at batch speed.

A sweep with an ``[identify]`` table runs its base (an excitation run under
sampled-data control, say) through the compiled batch with one output sample
per control tick, rebuilds each run's controller log exactly as a single run
writes it (the measured angles: the true ones plus the run's own noise, drawn
from its seed; the torque held over each tick, saturated) and identifies the
base parameters from it (:func:`rrarm.analysis.identification.identify_parameters`,
as ``rrarm identify`` does on that run's folder). Each run's row then has its
estimates, their standard errors and z-scores against the run's true plant;
:func:`identification_spread` says whether the standard errors the fit reports
match the spread of the estimates over the seeds (the z-scores' standard
deviation near 1).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..model.regressor import BASE_PARAMETERS, base_parameters
from ..config.sweep_format import IDENTIFY_FRICTION, IDENTIFY_KEYS, IdentifySettings

__all__ = ["IDENTIFY_KEYS", "IdentifySettings", "identify_runs", "identification_spread", "IDENTIFY_FRICTION"]


def _column_names() -> list[str]:
    return [f"{p}_{what}" for p in BASE_PARAMETERS for what in ("estimate", "se", "z")]


def identify_runs(batch, spec, base, settings: IdentifySettings) -> dict[str, np.ndarray]:
    """Each run's estimates, standard errors and z-scores, identified from its controller log.

    Parameters
    ----------
    batch : BatchResult
        Runs of ``spec``, sampled once per control tick, with q kept.
    spec : BatchSpec
        Their parameters (plant variations, noise seeds).
    base : Scenario
        The sweep's base (its noise, torque limit and controller model).
    settings : IdentifySettings

    Returns
    -------
    dict of str to ndarray, shape (N,)
        ``<p>_estimate``, ``<p>_se``, ``<p>_z`` per base parameter, ``identified`` (bool), ``friction_model`` and
        ``identification_problem`` (why a run could not be identified, "" else).
    """
    from ..analysis.identification import identify_parameters

    s = batch.samples
    n = s.status.size
    out = {name: np.full(n, np.nan) for name in _column_names()}
    out["identified"] = np.zeros(n, dtype=bool)
    out["friction_model"] = np.array([""] * n, dtype=object)
    out["identification_problem"] = np.array([""] * n, dtype=object)
    known = base.arm_hat
    seeds = np.broadcast_to(np.asarray(spec.noise_seed), (n,))
    limit = np.broadcast_to(np.asarray(spec.torque_limit, dtype=float), (n, 2))
    for i in range(n):
        if s.status[i] != "completed":
            out["identification_problem"][i] = f"the run stopped ({s.status[i]})"
            continue
        keep = ~np.isnan(s.t[i])
        t, q = s.t[i][keep], s.q[i][keep]
        if base.noise is not None:
            noise = dataclasses.replace(base.noise, seed=int(seeds[i]))
            q = q + noise.deviations(t.size)[:, :2]
        tau = np.clip(s.tau_demand[:, i, keep].T, -limit[i], limit[i])
        plant = dataclasses.replace(
            base.plant, **{p: float(np.broadcast_to(v, (n,))[i]) for p, v in spec.plant.items()}
        )
        try:
            model = identify_parameters(
                t,
                q,
                tau,
                l1=known.l1,
                g=known.g,
                coulomb_velocity=known.coulomb_velocity,
                cutoff_hz=settings.cutoff_hz,
                zero_order_hold=True,
                friction=None if settings.friction == "auto" else settings.friction,
            )
        except ValueError as exc:
            out["identification_problem"][i] = str(exc)
            continue
        truth = base_parameters(plant)
        for j, p in enumerate(BASE_PARAMETERS):
            se = model.standard_error[j]
            out[f"{p}_estimate"][i] = model.estimate[j]
            out[f"{p}_se"][i] = se
            out[f"{p}_z"][i] = (model.estimate[j] - truth[j]) / se if se > 0 else math.nan  # fixed: not estimated
        out["identified"][i] = True
        out["friction_model"][i] = model.friction
    return out


def identification_spread(metrics: dict, truth: np.ndarray | None) -> dict:
    """Per base parameter, over the identified runs: the estimates' mean and spread against the standard errors.

    Parameters
    ----------
    metrics : dict of str to ndarray
        A sweep's metrics with :func:`identify_runs`'s columns.
    truth : ndarray, shape (9,), or None
        The true base parameters when every run has the same plant.

    Returns
    -------
    dict
        JSON-ready: ``runs_identified``, and per parameter ``true``, ``mean``, ``spread`` (the estimates'
        standard deviation), ``mean_standard_error``, ``spread_over_standard_error``, ``z_mean``, ``z_std`` and
        ``within_2_se`` (the fraction of runs with |z| < 2; about 0.95 when the standard errors are right).
    """
    ok = np.asarray(metrics["identified"], dtype=bool)
    out = {"runs_identified": int(ok.sum()), "parameters": {}}
    for j, p in enumerate(BASE_PARAMETERS):
        est, se, z = (np.asarray(metrics[f"{p}_{w}"], dtype=float)[ok] for w in ("estimate", "se", "z"))
        finite = np.isfinite(z)
        if est.size == 0 or not finite.any():
            out["parameters"][p] = {"true": None if truth is None else float(truth[j]), "estimated": False}
            continue
        spread = float(np.std(est[finite], ddof=1)) if finite.sum() > 1 else math.nan
        mean_se = float(np.mean(se[finite]))
        out["parameters"][p] = {
            "estimated": True,
            "true": None if truth is None else float(truth[j]),
            "mean": float(np.mean(est[finite])),
            "spread": spread,
            "mean_standard_error": mean_se,
            "spread_over_standard_error": spread / mean_se if mean_se > 0 else None,
            "z_mean": float(np.mean(z[finite])),
            "z_std": float(np.std(z[finite], ddof=1)) if finite.sum() > 1 else None,
            "within_2_se": float(np.mean(np.abs(z[finite]) < 2.0)),
        }
    return out
