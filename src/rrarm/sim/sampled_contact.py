"""Sampled-data control against walls: the controller at its ticks, the plant and its contacts between them.

At tick k (t_k = k / rate) the controller reads the measured joint state (the true one plus the joints' noise)
and the force sensor (the walls' force on the true state, in the contact phase of that instant, plus the
sensor's noise); its torque, saturated, is held until the next tick. Between ticks the plant with its walls is
integrated by the adaptive solver, which still stops at every contact onset and loss
(:func:`rrarm.sim.continuous.integrate_continuous`, one segment per tick): the zero-order hold changes the law,
not how the contact is resolved.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..control.law import Law

from .limits import sample_count
from .loop import saturate
from .result import ControlLog

__all__ = ["HeldTorque", "SampledContactLoop"]


@dataclasses.dataclass(frozen=True, eq=False)
class HeldTorque(Law):
    """The torque a sampled controller holds between two ticks: ``law(t, q, qd) -> tau``, constant [N m]."""

    tau: np.ndarray

    def __call__(self, t, q, qd):
        """The held torque, shape (2,) [N m], whatever t, q and qd."""
        return self.tau


class SampledContactLoop:
    """The ticks of a sampled controller against walls, as segments for the adaptive integrator, and its log.

    Parameters
    ----------
    controller : callable
        ``controller(t, q, qd) -> tau``; one with ``with_force_sensor`` reads the tick's measured force.
    contact : ContactPlant
        The plant and its walls (its phase is the integrator's at each tick).
    duration : float
        [s].
    control_rate : float
        [Hz].
    limit : ndarray, shape (2,), or None
        Saturation [N m].
    noise : MeasurementNoise or None
        The joints' and the force sensor's noise, one draw per tick.
    """

    def __init__(self, controller, contact, duration: float, control_rate: float, limit, noise):
        self.controller = controller
        self.contact = contact
        self.limit = limit
        n_ticks = sample_count(duration, control_rate)
        self.ticks = np.arange(n_ticks) / control_rate
        self.joint_noise = noise.deviations(n_ticks) if noise is not None else np.zeros((n_ticks, 4))
        self.force_noise = noise.force_deviations(n_ticks) if noise is not None else np.zeros((n_ticks, 2))
        self.senses_force = controller.senses_force
        self._log = {k: [] for k in ("t", "y", "measured", "h_measured", "tau_demand", "tau")}
        ends = [*self.ticks[1:], float(duration)]
        self.segments = [(float(t0), float(t1), None) for t0, t1 in zip(self.ticks, ends) if t1 > t0]

    def law_at(self, k: int, t: float, y) -> HeldTorque:
        """Tick ``k`` at ``t`` [s] from the loop's true state ``y``: the controller's torque, held (and logged)."""
        y = np.asarray(y, dtype=float)
        measured = y[:4] + self.joint_noise[k]
        h_measured = self.contact.exerted_force(y[:2], y[2:4]) + self.force_noise[k]
        law = self.controller
        if self.senses_force:
            law = law.with_force_sensor(lambda q, qd, h=h_measured: h)
        tau_demand = np.asarray(law(t, measured[:2], measured[2:4]), dtype=float).reshape(2)
        tau = saturate(tau_demand, self.limit)
        for key, value in (
            ("t", t),
            ("y", y[:4].copy()),
            ("measured", measured),
            ("h_measured", h_measured),
            ("tau_demand", tau_demand),
            ("tau", tau),
        ):
            self._log[key].append(value)
        return HeldTorque(tau)

    def demand_at_samples(self, t_samples) -> np.ndarray:
        """The held demand at each output sample (the last tick at or before it), shape (N, 2) [N m]."""
        ticks = np.asarray(self._log["t"])
        index = np.clip(np.searchsorted(ticks, np.asarray(t_samples), side="right") - 1, 0, ticks.size - 1)
        return np.asarray(self._log["tau_demand"]).reshape(-1, 2)[index]

    def control_log(self, arm, reference) -> ControlLog:
        """The controller's grid: what it read and held at each tick it reached."""
        y = np.asarray(self._log["y"]).reshape(-1, 4)
        measured = np.asarray(self._log["measured"]).reshape(-1, 4)
        t = np.asarray(self._log["t"])
        return ControlLog(
            t=t,
            q=y[:, :2],
            qd=y[:, 2:],
            q_measured=measured[:, :2],
            qd_measured=measured[:, 2:],
            tau_demand=np.asarray(self._log["tau_demand"]).reshape(-1, 2),
            tau=np.asarray(self._log["tau"]).reshape(-1, 2),
            p=arm.tip_position(y[:, :2]),
            p_ref=np.asarray(reference(t)[0], dtype=float).reshape(-1, 2),
            h_measured=np.asarray(self._log["h_measured"]).reshape(-1, 2),
        )
