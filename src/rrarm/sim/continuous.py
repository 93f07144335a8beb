"""Continuous control integrated by one of SciPy's adaptive solvers, stepped here so a run can stop cleanly.

This is ``solve_ivp``'s loop (the same solver classes, dense output at the
sample times, the singular crossing located by Brent's method on the dense
output as its terminal events are), with the run's stop rules added after
every accepted step: a state that has diverged (:func:`rrarm.sim.loop.stop_status`)
ends the run at its last good sample, and an integrator that needs more
right-hand side evaluations than :func:`evaluation_budget` allows (stiff or
absurd parameters drive its step towards zero) ends it with a message saying
when, instead of running on for hours.
"""

from __future__ import annotations

import math

import numpy as np

from .loop import closed_loop_rhs, stop_message, stop_status
from .trajectory import Trajectory

__all__ = ["integrate_continuous", "SOLVERS", "solver_class", "evaluation_budget", "EVALUATIONS_PER_SECOND"]

#: The adaptive methods, as ``solve_ivp`` names them.
SOLVERS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")


def solver_class(method: str):
    """SciPy's solver class of ``method`` (one of :data:`SOLVERS`).

    Imported on first use: ``scipy.integrate`` loads ``scipy.optimize``, a third of a second that
    ``import rrarm`` and every command that runs no continuous simulation should not pay.
    """
    import scipy.integrate

    return getattr(scipy.integrate, method)


#: Right-hand side evaluations per simulated second the exercise takes at the
#: default tolerances (4,388 for its 10 s in DOP853), the base of the budget.
EVALUATIONS_PER_SECOND = 450.0

_EPS = np.finfo(float).eps


def evaluation_budget(duration: float) -> int:
    """Right-hand side evaluations a run of ``duration`` [s] may take: 50 times the exercise's rate, at least 20,000.

    About 30 s of NumPy per 10 s run at most; the stiffest shipped study (a Jacobian-transpose PD at 1600 N/m)
    needs 11 times the exercise's rate.

    Examples
    --------
    >>> evaluation_budget(10.0)
    225000
    """
    return int(max(20_000, 50.0 * EVALUATIONS_PER_SECOND * duration))


class _BudgetExceeded(Exception):
    pass


def integrate_continuous(
    controller,
    forward_dynamics,
    arm,
    y0,
    duration,
    t_eval,
    limit,
    threshold,
    *,
    method,
    rtol,
    atol,
    max_step,
    integrand=None,
    contact=None,
    segments=None,
    on_segment=None,
    on_time=None,
):
    """Integrate the loop under continuous control into a :class:`~rrarm.sim.trajectory.Trajectory`.

    y = (q, q', z, I) holds the controller's state z after the arm's, if it has one, and the integrals I of
    ``integrand`` (:func:`rrarm.sim.loop.closed_loop_rhs`). With ``contact`` (a
    :class:`rrarm.sim.contact.ContactPlant` whose ``forward_dynamics`` is the one given), every contact onset and
    loss is located on the dense output (Brent's method, to a few ulps of t), the phase switched and the solver
    restarted there, so no step straddles the change of force law; the events are the trajectory's ``events``.
    With ``segments`` (``[(start, end, law), ...]`` covering [0, duration], a law that switches at known
    instants: :meth:`rrarm.control.interaction.HybridController.segments`) each segment is integrated with its
    own law and the solver restarted at its start, so no step straddles a switch either. With ``on_segment``
    (``on_segment(k, t, y) -> law``, sampled-data control: :mod:`rrarm.sim.sampled_contact`) segment k's law is
    made at its start from the state there, the torque the controller holds until the next tick. With
    ``on_time`` (``on_time(t)``, a :class:`rrarm.sim.progress.SimulatedTime`) the time reached after every step.
    """
    budget = evaluation_budget(duration)
    if on_segment is not None:  # a solver started at every tick: about 13 evaluations each, whatever the rate
        budget += 20 * len(segments)
    evaluations = 0
    if segments is None:
        segments = [(0.0, float(duration), controller)]
    ends = np.array([end for _, end, _ in segments])
    segment = 0

    def law_loop(k, t, y):
        law = segments[k][2] if on_segment is None else on_segment(k, t, y)
        return closed_loop_rhs(law, forward_dynamics, limit, integrand)

    loop = law_loop(0, 0.0, np.asarray(y0, dtype=float))

    def rhs(t, y):
        nonlocal evaluations
        evaluations += 1
        if evaluations > budget:
            raise _BudgetExceeded
        return loop(t, y)

    def margin(y):
        # > 0 while clear of the singularity threshold; the run stops where it reaches 0.
        return abs(arm.l1 * arm.l2 * math.sin(y[1])) - threshold

    # The first sample is the initial state itself.
    ts, ys = [t_eval[:1]], [np.asarray(y0, dtype=float)[None, :]]
    next_sample = 1
    status, message = "completed", f"reached t = {duration:g} s"
    events = []

    def start(t0, state):
        end = float(ends[segment])
        # A held torque's segment (a tick) is smooth: its first step tries the whole tick, not the solver's guess
        # (two more evaluations and a cautious step at every one of thousands of ticks).
        first = {"first_step": min(end - t0, max_step)} if on_segment is not None and end > t0 else {}
        return solver_class(method)(rhs, t0, state, end, rtol=rtol, atol=atol, max_step=max_step, **first)

    y_previous = np.asarray(y0, dtype=float)  # the state at each step's start
    try:
        solver = start(0.0, np.asarray(y0, dtype=float))
        g = margin(y0)
        walls = contact.event_values(y0) if contact is not None else None
        while solver.status == "running" or (solver.status == "finished" and segment + 1 < len(segments)):
            if solver.status == "finished":  # the end of a segment: the next one's law from here
                segment += 1
                loop = law_loop(segment, solver.t, solver.y)
                solver = start(solver.t, solver.y)
                continue
            reason = solver.step()
            if solver.status == "failed":
                status = "integrator failure"
                message = f"integrator failed at t = {solver.t:g} s: {reason}"
                break
            step_start = y_previous
            t_old, t, y = solver.t_old, solver.t, solver.y
            if on_time is not None:
                on_time(t)
            y_previous = y
            stop = stop_status(y, arm.l1, arm.l2, -1.0)  # divergence only; the crossing is found below
            if stop == "diverged":
                status, message = stop, stop_message(stop, t, y, threshold)
                break
            sol = _LazyDense(solver)
            if contact is not None:
                walls_new = contact.event_values(y)
                changed = contact.crossed(walls, walls_new)
                # Both ends on one side, but the tip may have turned back within the step (a graze, a brief loss).
                grazed = None if changed else _graze(contact, sol, step_start, y, t_old, t)
                if changed or grazed is not None:
                    t, wall = _first_change(contact, sol, changed, t_old, t) if changed else grazed
                    y = sol(t)
                    if margin(y) > 0.0:  # a singular stop inside the same step comes first: found below
                        last = np.searchsorted(t_eval, t, side="right")
                        if last > next_sample:
                            ts.append(t_eval[next_sample:last])
                            ys.append(sol(t_eval[next_sample:last]).T)
                            next_sample = last
                        events.append((float(t), wall, contact.switch(wall)))
                        if _chatters(events):
                            status = "integrator failure"
                            message = (
                                f"the contact with wall {wall + 1} chatters at t = {t:.6g} s: onset and loss "
                                f"{CHATTER_EVENTS} times at one instant (the law and the wall hold the force "
                                "at 0, a sliding contact this integrator does not resolve)"
                            )
                            ts.append(np.array([t]))
                            ys.append(y[None, :])
                            break
                        g, walls = margin(y), contact.event_values(y)
                        # The switched wall's value starts on its new phase's side, whichever side of 0 Brent's
                        # method landed: the next crossing is one out of the new phase, even an immediate one.
                        walls[wall] = np.inf if contact.contact[wall] else -np.inf
                        solver = start(t, y)
                        y_previous = y
                        continue
                walls = walls_new
            g_new = margin(y)
            crossed = g >= 0.0 and g_new <= 0.0
            if crossed:
                from scipy.optimize import brentq  # loaded already with scipy.integrate's solvers

                t = brentq(lambda s: margin(sol(s)), t_old, t, xtol=4 * _EPS, rtol=4 * _EPS)
                y = sol(t)
            # Samples in (t_old, t]; the first sample (t = 0) is the initial state.
            last = np.searchsorted(t_eval, t, side="right")
            if last > next_sample:
                ts.append(t_eval[next_sample:last])
                ys.append(sol(t_eval[next_sample:last]).T)
                next_sample = last
            g = g_new
            if crossed:
                if ts[-1][-1] != t:  # the stop is a sample of its own, unless a sample fell exactly on it
                    ts.append(np.array([t]))
                    ys.append(y[None, :])
                status, message = "singularity", stop_message("singularity", t, y, threshold)
                break
    except _BudgetExceeded:
        reached = ts[-1][-1]
        status = "integrator failure"
        message = (
            f"integrator stopped after {budget:,} right-hand side evaluations, at t = {reached:.4g} s of "
            f"{duration:g} s: its step shrank towards zero (stiff or non-physical parameters or gains)"
        )
    return Trajectory(
        np.concatenate(ts), np.concatenate(ys), status, message, evaluations=evaluations, events=tuple(events)
    )


class _LazyDense:
    """The step's dense output, computed on first use: a step with no sample, no event and no crossing in it (most
    steps of a sampled run at a high rate) never pays DOP853's three extra evaluations for it."""

    def __init__(self, solver):
        self._solver = solver
        self._sol = None

    def __call__(self, t):
        if self._sol is None:
            self._sol = self._solver.dense_output()
        return self._sol(t)


def _first_change(contact, sol, changed, t_old: float, t_new: float) -> tuple[float, int]:
    """The earliest phase change in (t_old, t_new] among walls ``changed``: its time, located to a few ulps.

    A wall whose phase began at t_old starts the step at its crossing (Brent's method lands on either side of the
    zero), and it may dip into its phase and come back within the step (a tip released by a Kelvin-Voigt wall
    and pushed back in): the step is scanned on a grid of the dense output for the first time the value is on
    its phase's side, then for the first crossing after it, which Brent's method refines.
    """
    from scipy.optimize import brentq  # loaded already with scipy.integrate's solvers

    times = {}
    for wall in changed:

        def value(s, wall=wall):
            return contact.event_values(sol(s))[wall]

        inside = contact.contact[wall]
        # Scanned, then the scan's first interval again, finer, while no point lies on the phase's side: a graze
        # shorter than a 32nd of the step (a tip touching a wall by nanometres) is found, not taken for a phase
        # that ended where it began (which, switched back and forth at one instant, stopped the run as chattering).
        low, high = t_old, t_new
        for _ in range(_SCAN_ZOOMS):
            grid = np.linspace(low, high, _SCAN_POINTS)
            on_phase_side = [(v > 0.0) == inside for v in (value(s) for s in grid)]
            if any(on_phase_side[:-1]) or grid[1] <= grid[0]:
                break
            high = grid[1]
        if not any(on_phase_side[:-1]):  # across for the whole step: the phase ends where it began
            times[wall] = t_old
            continue
        first = on_phase_side.index(True)
        cross = next((j for j in range(first + 1, len(grid)) if not on_phase_side[j]), None)
        if cross is None:  # on the phase's side to the zoomed interval's end: the crossing lies in the step beyond
            grid = np.linspace(grid[first], t_new, _SCAN_POINTS)
            on_phase_side = [(v > 0.0) == inside for v in (value(s) for s in grid)]
            cross = next(j for j in range(1, len(grid)) if not on_phase_side[j])
        times[wall] = brentq(value, grid[cross - 1], grid[cross], xtol=4 * _EPS, rtol=4 * _EPS)
    wall = min(times, key=times.get)
    return times[wall], wall


def _graze(contact, sol, y_old, y_new, t_old: float, t_new: float):
    """A phase change inside a step whose ends are both on one side: (t, wall) of the first, or None.

    Out of contact, the tip can only have entered and left a wall within the step if its approach turned back
    (the penetration's rate delta' = -n'p' from > 0 to < 0); in contact, only if its retreat did (< 0 to > 0).
    Where it did, Brent's method finds that turn on the dense output, and where the event value there is on the
    other side of 0, the crossing before it: a graze of a tenth of a micrometre for a millisecond is an onset
    and a loss, not a step over the wall. Not seen: a Kelvin-Voigt wall's force vanishing and returning within
    one step while the tip still retreats inside it (its damping term dips, the penetration does not turn).
    """
    from scipy.optimize import brentq  # loaded already with scipy.integrate's solvers

    arm, found = contact.arm, []
    for wall, w in enumerate(contact.environment.walls):
        n = np.asarray(w.normal)

        def rate(s, n=n):  # delta' = -n' J q'
            state = sol(s)
            return -float(n @ arm.tip_velocity(state[:2], state[2:4]))

        r0, r1 = (-float(n @ arm.tip_velocity(v[:2], v[2:4])) for v in (y_old, y_new))
        inside = contact.contact[wall]
        if not ((r0 > 0.0 > r1) if not inside else (r0 < 0.0 < r1)):
            continue

        def value(s, wall=wall):
            return contact.event_values(sol(s))[wall]

        try:
            turn = brentq(rate, t_old, t_new, xtol=4 * _EPS, rtol=4 * _EPS)
            if (value(turn) > 0.0) == inside:  # it turned back on its own side: no change
                continue
            found.append((brentq(value, t_old, turn, xtol=4 * _EPS, rtol=4 * _EPS), wall))
        except ValueError:  # the dense output's ends differ from the states' by rounding: no bracket, no turn
            continue
    return min(found) if found else None


#: Points of the dense output a step is scanned on for a contact's phase change.
_SCAN_POINTS = 33
#: Times the scan's first interval is scanned again where no point lay on the phase's side (32^8: a 1e-12 of the
#: step).
_SCAN_ZOOMS = 8


#: Events of one wall at one instant after which a run stops as chattering.
CHATTER_EVENTS = 8


def _chatters(events) -> bool:
    """Whether the last :data:`CHATTER_EVENTS` events are one wall's, all at the same instant."""
    if len(events) < CHATTER_EVENTS:
        return False
    last = events[-CHATTER_EVENTS:]
    return len({wall for _, wall, _ in last}) == 1 and last[-1][0] - last[0][0] <= 4 * _EPS * max(1.0, last[-1][0])
