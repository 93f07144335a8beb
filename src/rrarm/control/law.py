"""The protocol the simulation loop talks to every control law through, with the defaults of a plain law.

A law is ``law(t, q, qd) -> tau``. What else the loop may ask of it has a
default here, and a law overrides only what differs (as SciPy's ``OdeSolver``
subclasses or ``gymnasium.Env`` do), so the loop never probes a law with
``hasattr``:

==========================  ===========================================  ================================
method                      what the loop asks                           default
==========================  ===========================================  ================================
``with_environment(env)``   the law holding its model of the walls       the law itself
``senses_force``            whether it reads the tip's force sensor      False
``with_force_sensor(s)``    the law reading ``s(q, qd) -> h_e`` [N]      the law itself
``segments(duration)``      where it switches, to integrate piecewise    None (one piece)
``theory_integrand(...)``   what its theory integrates beside the        None (nothing)
                            motion under continuous control (the
                            forced error equation, the adaptive law's
                            dissipation), for its verdict
==========================  ===========================================  ================================

A plain callable (a student's function, a lambda) is given these defaults by
:func:`as_law`, which :func:`rrarm.simulate` calls once on entry.
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["Law", "FunctionLaw", "as_law"]


class Law:
    """Base of rrarm's control laws: the loop's questions, each answered with a plain law's default."""

    #: Whether the law reads the tip's force sensor (the interaction laws that measure h_e).
    senses_force: bool = False

    def with_environment(self, environment) -> "Law":
        """This law as it runs against ``environment``'s walls (its model of them); by default itself.

        Parameters
        ----------
        environment : Environment

        Returns
        -------
        Law
        """
        return self

    def with_force_sensor(self, sensor: Callable) -> "Law":
        """This law reading ``sensor(q, qd) -> h_e`` [N], shape (2,); by default itself (it reads none).

        Parameters
        ----------
        sensor : callable

        Returns
        -------
        Law
        """
        return self

    def segments(self, duration: float):
        """``[(start, end, law), ...]`` [s] where the law switches at known instants; None: one piece.

        Parameters
        ----------
        duration : float
            The run's length [s].

        Returns
        -------
        list of (float, float, Law) or None
        """
        return None

    def theory_integrand(self, plant, q0, qd0, torque_limit):
        """What the law's theory integrates beside the motion under continuous control; None: nothing.

        Parameters
        ----------
        plant : RRArm
            The simulated arm.
        q0, qd0 : ndarray, shape (2,)
            The run's initial joint angles [rad] and rates [rad/s].
        torque_limit : ndarray, shape (2,), or None
            The loop's saturation [N m].

        Returns
        -------
        callable or None
            An integrand of :func:`rrarm.simulate` (one with ``initial`` is a companion ODE).
        """
        return None


class FunctionLaw(Law):
    """A plain callable ``controller(t, q, qd) -> tau`` as a :class:`Law`, every other attribute its own.

    Parameters
    ----------
    function : callable
    """

    def __init__(self, function: Callable):
        self.function = function

    def __call__(self, t, q, qd):
        return self.function(t, q, qd)

    def __getattr__(self, name):
        # Only reached for what Law does not define: the function's own attributes (reference, design, ...).
        if name == "function":
            raise AttributeError(name)
        return getattr(self.function, name)

    def __repr__(self) -> str:
        return f"FunctionLaw({self.function!r})"


def as_law(controller) -> Law:
    """``controller`` itself if it is a :class:`Law`, else wrapped in :class:`FunctionLaw`.

    Parameters
    ----------
    controller : callable

    Returns
    -------
    Law
    """
    return controller if isinstance(controller, Law) else FunctionLaw(controller)
