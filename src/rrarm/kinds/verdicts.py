"""One verdict everywhere: a run judged from its own record by its kinds' theory.

:func:`verify` is ``rrarm.verify``, and it is what ``rrarm run``, the report
and a sweep call (through :func:`judge`): the controller
the run recorded picks its row of :data:`~rrarm.kinds.controllers.CONTROLLERS`,
the reference its row of :data:`~rrarm.kinds.references.REFERENCES`,
and each row's checks read the conditions the run was made under from the
result itself (:class:`RunRecord`: the plant, the controller's model, the
rate, the noise, the torque limit), never from a scenario beside it. So the
library and the command line give the same rows for the same run, check by
check (``tests/test_every_kind.py`` holds them to it for every kind).

A run of a law no row makes (a plain function) has no theory to read: it is
judged by the closed form of the gains given, as :func:`rrarm.analysis.verdict.verify`
does, or by tracking alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.adaptive import EnergyBalance
from ..analysis.verdict import Verdict, VerificationSettings
from ..analysis.verdict import verify as verdict_of_checks
from ..model.arm import RRArm
from ..sim.noise import MeasurementNoise
from ..sim.result import SimulationResult
from .controllers import CONTROLLERS, Findings
from .references import find_reference_kind

__all__ = ["RunRecord", "verify", "judge", "controller_kind_of", "INTERACTION_REASON", "DATA_RUN_REASON"]

#: Why tracking is not judged under interaction control: the reference may lie inside a wall by design.
INTERACTION_REASON = (
    "interaction control: the law's contact checks judge the run; the reference may lie inside a "
    "wall by design, so tracking it is not the specification"
)
#: Why tracking is not judged on an identification data run.
DATA_RUN_REASON = "an identification data run: its specification is its data (for `rrarm identify`), not tracking"


@dataclass(frozen=True, eq=False)
class RunRecord:
    """The conditions a run was made under, as its result records them: what a kind's checks read.

    Attributes
    ----------
    plant : RRArm
        The simulated arm.
    arm_hat : RRArm
        The controller's model of the arm (the plant where the law declares none).
    rate : float or None
        The controller's rate under sampled-data control [Hz]; None for continuous control.
    torque_limit : tuple of float, shape (2,), or None
        The loop's saturation [N m].
    noise : MeasurementNoise or None
    reference : callable
        The reference the run recorded.
    theory_integrals : bool
        Whether the run's integrals are its law's theory's (:meth:`rrarm.control.law.Law.theory_integrand`).
    verification : VerificationSettings
        The thresholds the run is judged by.
    simulated_by : str
        What made the run (:attr:`rrarm.sim.result.RunSettings.simulated_by`): a run out of a compiled batch
        integrated the loop only, so a check of what a law's theory integrates beside it cannot be made on it.
    """

    plant: RRArm
    arm_hat: RRArm
    rate: float | None
    torque_limit: tuple | None
    noise: MeasurementNoise | None
    reference: object
    theory_integrals: bool
    verification: VerificationSettings
    simulated_by: str = "rrarm.simulate"

    @classmethod
    def of(cls, result: SimulationResult, settings: VerificationSettings) -> "RunRecord":
        """The record of ``result``, judged with ``settings``."""
        run = result.settings
        return cls(
            plant=result.arm,
            arm_hat=run.model if run.model is not None else result.arm,
            rate=run.control_rate_hz,
            torque_limit=run.torque_limit_n_m,
            noise=run.noise,
            reference=result.reference,
            theory_integrals=run.theory_integrals,
            verification=settings,
            simulated_by=run.simulated_by,
        )


def controller_kind_of(controller):
    """The row of :data:`CONTROLLERS` whose builder makes ``controller``, or None (a plain function)."""
    return next((kind for kind in CONTROLLERS if kind.builder.builds is not None and kind.made(controller)), None)


def judge(
    result: SimulationResult, settings: VerificationSettings = VerificationSettings(), *, metrics=None
) -> tuple[Verdict, EnergyBalance | None]:
    """The verdict on a run of a registered law, and the adaptive law's energy balance (None for the others).

    Parameters
    ----------
    result : SimulationResult
        A run whose ``controller`` a row of :data:`CONTROLLERS` makes.
    settings : VerificationSettings
    metrics : LoopMetrics, optional
        The run's metrics, already measured (a batch's run): see :func:`rrarm.analysis.verdict.verify`.

    Returns
    -------
    verdict : Verdict
    energy : EnergyBalance or None

    Raises
    ------
    ValueError
        If no row makes the run's controller.
    """
    controller = result.controller
    kind = controller_kind_of(controller)
    if kind is None:
        raise ValueError(
            f"no controller kind is registered for {type(controller).__name__}: judge it with "
            "rrarm.verify(result, kp, kd), or register a row in rrarm.kinds.controllers"
        )
    record = RunRecord.of(result, settings)
    theory = kind.theory.checks(record, controller, result)
    reference = find_reference_kind(result.reference)
    reference_checks = ()
    tracking_reason = ""
    if reference is not None:
        reference_checks = tuple(reference.theory.checks(record, result)) if reference.theory.checks is not None else ()
        tracking_reason = "" if reference.theory.tracking else DATA_RUN_REASON
    touched = _first_contact(result)
    if touched is not None and kind.theory.tracking:
        # A free-motion law's theory (its closed form, its forced equation, its balance) has no contact force in it.
        why = f"the tip touched wall {touched[1] + 1} at t = {touched[0]:.4g} s: the law's theory is free motion's"
        theory = Findings(
            checks=tuple(c if c.passed is None else c.not_evaluated(why) for c in theory.checks),
            design_reason=why,
            energy=theory.energy,
        )
    elif not kind.theory.tracking and not tracking_reason:
        tracking_reason = INTERACTION_REASON
    verdict = verdict_of_checks(
        result,
        theory.kp,
        theory.kd,
        settings,
        joint_error=theory.joint_error,
        extra_checks=(*theory.checks, *reference_checks),
        design_reason=theory.design_reason,
        tracking_reason=tracking_reason,
        metrics=metrics,
    )
    return verdict, theory.energy


def _first_contact(result: SimulationResult) -> tuple[float, int] | None:
    """(t, wall) of the run's first contact (at t = 0 if it starts in contact), or None for free motion."""
    log = result.contact
    if log is None or not log.contact.any():
        return None
    if log.contact[0].any():
        return 0.0, int(np.argmax(log.contact[0]))
    first = next(e for e in log.events if e.kind == "onset")
    return first.t, first.wall


def verify(
    result: SimulationResult, kp=None, kd=None, settings: VerificationSettings = VerificationSettings(), **options
) -> Verdict:
    """Judge a run by what its controller's and its reference's theory support, each check where it applies.

    The same verdict ``rrarm run`` writes into ``metrics.json`` for the same run: with the exact model, a
    feedback-linearizing law is held to the closed form of e'' + K_D e' + K_P e = 0 (joint space for
    computed torque); with a wrong model, to the forced error equation its run integrated; the adaptive law
    to its energy balance, sliding mode to its reaching condition and boundary layer, an interaction law to
    its contact theory, an excitation run to its data; every run to completing and, where it is the
    specification, to tracking.

    Parameters
    ----------
    result : SimulationResult
        The run (:func:`rrarm.simulate` records its controller, plant, reference and conditions).
    kp, kd : array_like, shape (2,), optional
        For a law no row makes (a plain function): the diagonals of K_P [1/s^2] and K_D [1/s] whose closed form
        it claims. For a registered law they may be given only as the law's own gains (its run's record decides
        the claim).
    settings : VerificationSettings
        Thresholds.
    **options
        For a plain function's run only: ``joint_error``, ``extra_checks``, ``design_reason``,
        ``tracking_reason`` of :func:`rrarm.analysis.verdict.verify`.

    Returns
    -------
    Verdict

    Raises
    ------
    ValueError
        Gains other than the registered law's own, or options the record decides.

    Examples
    --------
    >>> import numpy as np, rrarm
    >>> plant = rrarm.RRArm(g=9.81)
    >>> ctrl = rrarm.OperationalSpaceController(rrarm.with_relative_errors(plant, {"m2": 0.2}), rrarm.Circle())
    >>> res = rrarm.simulate(plant, ctrl, [-np.pi / 3, 2 * np.pi / 3], [0.0, 0.0], duration=1.0)
    >>> [(c.name, c.status) for c in rrarm.verify(res).checks][:3]
    [('completed', 'PASS'), ('matches_error_dynamics', 'not evaluated'), ('settles', 'FAIL')]
    >>> rrarm.verify(res).checks[-1].name
    'matches_forced_error_dynamics'
    """
    controller = result.controller
    if controller is None or controller_kind_of(controller) is None:
        return verdict_of_checks(result, kp, kd, settings, **options)
    if options:
        raise ValueError(
            f"{', '.join(sorted(options))}: the run's record decides these for a "
            f"{type(controller).__name__}; call rrarm.verify(result)"
        )
    design = getattr(controller, "design", None)
    for name, given in (("kp", kp), ("kd", kd)):
        own = None if design is None else getattr(design, name)
        if given is not None and (
            own is None or not np.allclose(np.broadcast_to(given, (2,)), own, rtol=1e-12, atol=0.0)
        ):
            raise ValueError(
                f"{name} = {given!r} is not the {type(controller).__name__}'s own "
                f"({'no closed form' if own is None else list(own)}): its run is judged by its own "
                "theory; call rrarm.verify(result)"
            )
    return judge(result, settings)[0]
