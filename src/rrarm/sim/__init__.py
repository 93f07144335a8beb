"""Running the closed loop: one run along the path its options choose, or many at once.

``simulate`` (entry point), ``continuous`` (solve_ivp), ``fixed_step``
(RK4, zero-order hold), ``loop`` (rules every path shares), ``noise``,
``result`` (SimulationResult, ControlLog), ``batch`` and ``kernel``
(simulate_batch, compiled with Numba), ``trig`` and ``jit`` (what the
kernel is compiled with), ``throughput`` (the rate the compiled batch
reached on this machine, for the time estimates of ``limits``). Imports :mod:`rrarm.model` and :mod:`rrarm.control`.
"""

__all__: list[str] = []
