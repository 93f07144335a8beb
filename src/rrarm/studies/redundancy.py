"""The redundancy strategies compared: one tip task, the spare joints resolved each way, every run judged.

Three tasks, each run under every strategy of :data:`STRATEGIES` (the resolutions of
:class:`rrarm.RedundantTaskController`, with and without null-space damping and a secondary objective):

* ``"siciliano_3r"``: the planar 3R arm of Siciliano et al., sec. 3.7.5 (three links of 0.5 m), its circle
  p_d = (0.25 (1 - cos pi t), 0.25 (2 + sin pi t)) m from q = (pi, -pi/2, -pi/2), with a joint limit in the way
  (q3 >= -1.9 rad, which the plain law passes by 0.28 rad);
* ``"exercise_circle"``: the exercise's circle (centre (1, 1) m, radius 0.5 m, 1 rad/s) on three links of 0.7 m;
* ``"seven_links"``: the same circle on seven links of 0.3 m.

Each run is :func:`rrarm.simulate_planar`'s at a 1 ms RK4 step and judged by :func:`rrarm.verify_redundant`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..analysis.redundant import RedundancyProfile, redundancy_profile, verify_redundant
from ..analysis.verdict import Verdict
from ..control.redundant import RedundantTaskController
from ..control.references import Circle
from ..model.planar import Link, PlanarArm, preset
from ..sim.planar_run import PlanarRun, simulate_planar

__all__ = ["Strategy", "StudyCase", "StudyRun", "STRATEGIES", "study_cases", "run_redundancy_study"]


@dataclass(frozen=True)
class Strategy:
    """One way of resolving the redundancy: a :class:`rrarm.RedundantTaskController`'s null-space settings.

    Attributes
    ----------
    name, description : str
    compensation : str
        As the controller's.
    secondary : str or None
    k0, null_damping : float
        As the controller's (their units follow the compensation).
    needs_limits : bool
        Whether it needs the arm's joint limits (the joint-range objective).
    """

    name: str
    description: str
    compensation: str
    secondary: str | None = None
    k0: float = 0.0
    null_damping: float = 0.0
    needs_limits: bool = False

    def controller(self, arm, reference) -> RedundantTaskController:
        """The law on ``arm`` tracking ``reference``, with the exercise's task gains (K_P 25, K_D 10)."""
        return RedundantTaskController(
            arm,
            reference,
            compensation=self.compensation,
            secondary=self.secondary,
            k0=self.k0,
            null_damping=self.null_damping,
        )


#: The strategies compared, in the order the study reports them.
STRATEGIES = (
    Strategy("pseudo-inverse", "resolved acceleration with J^+, no null-space damping", "pseudo_inverse"),
    Strategy("pseudo-inverse + damping", "the same with k_N = 10 1/s", "pseudo_inverse", null_damping=10.0),
    Strategy("Khatib + damping", "bias compensated in the task only, k_N = 2 N m s/rad", "khatib", null_damping=2.0),
    Strategy("joint-space + damping", "whole bias compensated, k_N = 2 N m s/rad", "joint_space", null_damping=2.0),
    Strategy(
        "joint-space + manipulability",
        "the same, climbing sqrt(det J J^T) with k0 = 5 N m/m^2",
        "joint_space",
        "manipulability",
        5.0,
        2.0,
    ),
    Strategy(
        "joint-space + joint range",
        "the same, towards the joints' mid-range with k0 = 300 N m",
        "joint_space",
        "joint_range",
        300.0,
        2.0,
        needs_limits=True,
    ),
)


@dataclass(frozen=True)
class StudyCase:
    """A tip task for the strategies: the arm, its reference and its start.

    Attributes
    ----------
    name, description : str
    arm : rrarm.PlanarArm
    reference : callable
    q0 : tuple of float
        [rad].
    duration : float
        [s].
    """

    name: str
    description: str
    arm: PlanarArm
    reference: object
    q0: tuple
    duration: float


def study_cases() -> tuple[StudyCase, ...]:
    """The study's three tasks (the module's docstring)."""
    siciliano = preset("siciliano_3r")
    limited = PlanarArm(siciliano.links, joint_limits=((1.5, 3.5), (-2.5, 0.0), (-1.9, 0.0)))
    exercise_circle = Circle(center=(1.0, 1.0), radius=0.5, omega=1.0)
    return (
        StudyCase(
            "siciliano_3r",
            "3R arm of sec. 3.7.5 (3 x 0.5 m), its circle, the joint limit q3 >= -1.9 rad in the way",
            limited,
            Circle(center=(0.25, 0.5), radius=0.25, omega=math.pi, phase=math.pi, clockwise=True),
            (math.pi, -math.pi / 2, -math.pi / 2),
            8.0,
        ),
        StudyCase(
            "exercise_circle",
            "the exercise's circle on 3 x 0.7 m links, from 0.3 m off it",
            PlanarArm(tuple(Link(0.7, 0.35, 1.0, 1.0 * 0.7**2 / 12.0) for _ in range(3))),
            exercise_circle,
            (0.3, 0.9, 0.6),
            10.0,
        ),
        StudyCase(
            "seven_links",
            "the exercise's circle on 7 x 0.3 m links",
            PlanarArm(tuple(Link(0.3, 0.15, 0.5, 0.5 * 0.3**2 / 12.0) for _ in range(7))),
            exercise_circle,
            (0.5, 0.4, 0.3, 0.3, 0.3, 0.2, 0.2),
            10.0,
        ),
    )


@dataclass(frozen=True, eq=False)
class StudyRun:
    """One strategy on one task, judged.

    Attributes
    ----------
    case : StudyCase
    strategy : Strategy
    run : rrarm.PlanarRun
    verdict : Verdict
    profile : RedundancyProfile
    """

    case: StudyCase
    strategy: Strategy
    run: PlanarRun = field(repr=False)
    verdict: Verdict = field(repr=False)
    profile: RedundancyProfile = field(repr=False)

    def summary(self) -> dict:
        """The row of the study's table: the verdict and what the spare joints did, SI units in the names."""
        checks = {c.name: c for c in self.verdict.checks}
        deviation = checks.get("matches_error_dynamics")
        return {
            "case": self.case.name,
            "strategy": self.strategy.name,
            "verdict": self.verdict.label,
            "reason": self.verdict.reason,
            "simulated_until_s": float(self.run.t[-1]),
            "max_deviation_from_closed_form_m": None if deviation is None else deviation.measured,
            "peak_self_motion_energy_j": float(np.max(self.profile.self_motion_energy)),
            "min_manipulability_m2": float(np.min(self.profile.manipulability)),
            "min_joint_limit_margin_rad": (
                None if self.run.arm.joint_limits is None else float(np.min(self.profile.limit_margin))
            ),
            "peak_torque_n_m": float(np.max(np.abs(self.run.tau))),
        }


def run_redundancy_study(cases=None, *, strategies=STRATEGIES, duration=None, step=1e-3, progress=None):
    """Run every strategy on every task and judge each run.

    Parameters
    ----------
    cases : sequence of StudyCase, optional
        Default :func:`study_cases`.
    strategies : sequence of Strategy
        Those needing joint limits are left out on an arm without them.
    duration : float, optional
        Every run's length [s] instead of each case's own.
    step : float
        The RK4 step [s].
    progress : callable, optional
        Called as ``progress(case, strategy)`` before each run.

    Returns
    -------
    list of StudyRun
    """
    results = []
    for case in study_cases() if cases is None else cases:
        for strategy in strategies:
            if strategy.needs_limits and case.arm.joint_limits is None:
                continue
            if progress is not None:
                progress(case, strategy)
            law = strategy.controller(case.arm, case.reference)
            length = case.duration if duration is None else duration
            run = simulate_planar(case.arm, law, case.q0, np.zeros(case.arm.n), length, step=step)
            results.append(StudyRun(case, strategy, run, verify_redundant(run), redundancy_profile(run)))
    return results
