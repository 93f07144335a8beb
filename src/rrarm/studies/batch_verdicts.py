"""Each run of a batch sweep judged by its own kinds, with the verdict ``rrarm run`` gives the same point.

The compiled batch integrates the runs; this module reads each run back as the record :func:`rrarm.simulate`
makes (:meth:`rrarm.analysis.batch.BatchResult.run_result`) and judges it with :func:`rrarm.kinds.verdicts.judge`,
the function behind ``rrarm run``, the report and :func:`rrarm.verify`, against the scenario the point describes
(:func:`rrarm.studies.points.scenario_at`). So a batch sweep's ``verdict`` and ``check_<name>`` columns are the
single run's, check by check, with the kind's own rows (the reaching condition, the boundary layer's bound, V's
growth, a data run's condition number, the closed form); where the batch cannot make a check (what only
:func:`rrarm.simulate` integrates beside the motion: a mismatched model's forced error equation, an adaptive law's
dissipation) the row says "not evaluated in the batch: ..." with the reason, and ``rrarm run`` of the point makes
it.

Judging costs about a millisecond per run in this process, beside the microseconds the compiled loop takes to
simulate it (``benchmarks/bench_commands.py`` times the whole sweep).
"""

from __future__ import annotations

import numpy as np

from ..analysis.batch import BatchResult
from ..analysis.verdict_table import CheckTally, check_outcomes, verdict_row
from ..config.scenario import Scenario
from ..kinds.verdicts import judge
from .experiment import build_controller
from .points import scenario_at
from .wall_sweeps import contact_metrics

__all__ = ["judge_batch"]


#: Runs whose tip and reference are computed together (a block's arrays stay a few tens of MB).
KINEMATICS_BLOCK = 256


def _point(params: dict, i: int) -> dict:
    return {key: values[i].item() if hasattr(values[i], "item") else values[i] for key, values in params.items()}


def _shared(scenarios: list) -> dict:
    """Runs by their (plant, reference): the runs whose tip and reference arrays one call computes."""
    groups = {}
    for i, scenario in enumerate(scenarios):
        try:
            groups.setdefault((scenario.plant, scenario.reference), []).append(i)
        except TypeError:  # a reference that cannot be compared: a group of its own
            groups[("run", i)] = [i]
    return groups


def judge_batch(base: Scenario, params: dict, batch: BatchResult, *, every: int = 1) -> tuple[list[dict], CheckTally]:
    """Every run of a batch judged as ``rrarm run`` judges its point.

    Parameters
    ----------
    base : Scenario
        The sweep's base.
    params : dict of str to ndarray, shape (N,)
        Each run's varied values (the sweep's grid points or draws).
    batch : BatchResult
        The runs, simulated with ``keep_samples`` and measured with the base's tolerance and window.
    every : int
        Judge every ``every``-th sample: the runs at the base's output rate when the batch sampled them faster.

    Returns
    -------
    rows : list of dict
        Each run's :func:`rrarm.analysis.verdict_table.verdict_row`; against walls, then what a sweep of walls
        records of it (:func:`rrarm.studies.wall_sweeps.contact_metrics`).
    tally : CheckTally
        How many runs each check passed.
    """
    n = batch.samples.status.size
    scenarios = [scenario_at(base, _point(params, i)) for i in range(n)]
    rows, outcomes = [None] * n, [None] * n
    for runs in _shared(scenarios).values():
        for start in range(0, len(runs), KINEMATICS_BLOCK):
            block = runs[start : start + KINEMATICS_BLOCK]
            first = scenarios[block[0]]
            kinematics = batch.kinematics(block, first.plant, first.reference)
            for j, i in enumerate(block):
                verdict, contact = _judge_run(scenarios[i], batch, i, every, tuple(a[j] for a in kinematics))
                rows[i], outcomes[i] = {**verdict_row(verdict), **contact}, check_outcomes(verdict)
    tally = CheckTally()
    for row, checks in zip(rows, outcomes):  # in the runs' order, so the checks are listed as a run lists them
        tally.add(row["verdict"], checks)
    return rows, tally


def _judge_run(scenario: Scenario, batch: BatchResult, i: int, every: int, kinematics: tuple):
    controller = build_controller(scenario)
    limit = scenario.controller.torque_limit
    result = batch.run_result(
        i,
        arm=scenario.plant,
        controller=controller,
        reference=scenario.reference,
        limit=None if limit is None else np.asarray(limit),
        noise=scenario.noise,
        singularity_threshold=scenario.singularity_threshold,
        every=every,
        kinematics=kinematics,
        environment=scenario.environment,
    )
    # The batch measured every run with the base's tolerance and window (the same sample_metrics a single run's
    # loop_metrics calls); at a coarser judging rate they are measured again on the samples judged.
    metrics = batch.metrics.run(i) if every == 1 else None
    verdict, _ = judge(result, scenario.verification, metrics=metrics)
    contact = {} if scenario.environment is None else contact_metrics(scenario, result, controller)
    return verdict, contact
