"""The protocol the simulation loop talks to every control law through, with the defaults of a plain law.

A law is ``law(t, q, qd) -> tau``. What else the loop may ask of it has a
default here, and a law overrides only what differs (as SciPy's ``OdeSolver``
subclasses or ``gymnasium.Env`` do), so the loop never probes a law with
``hasattr``:

==========================  ===========================================  ================================
method                      what the loop asks                           default
==========================  ===========================================  ================================
``has_state``               whether it has a state the loop integrates   False
                            with the arm (an adaptive law's estimates,
                            a force loop's integral), through
                            ``torque_and_rate(t, q, qd, z)``
``initial_state_at(q0,      z(0) from the run's start (an admittance's   ``initial_state()``
qd0)``                      frame at the tip)
``state_names``             a name per state column (``alpha_hat``)      ()
``with_environment(env)``   the law holding its model of the walls       the law itself
``senses_force``            whether it reads the tip's force sensor      False
``with_force_sensor(s)``    the law reading ``s(q, qd) -> h_e`` [N]      the law itself
``segments(duration)``      where it switches, to integrate piecewise    None (one piece)
``theory_integrand(...)``   what its theory integrates beside the        None (nothing)
                            motion under continuous control (the
                            forced error equation, the adaptive law's
                            dissipation), for its verdict
==========================  ===========================================  ================================

A plain callable (a student's function, a lambda, an object of one's own with
``initial_state`` and ``torque_and_rate``) is given these defaults by
:func:`as_law`, which :func:`rrarm.simulate` calls once on entry: the one place
that looks at what a foreign object has.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["Law", "FunctionLaw", "as_law"]


class Law:
    """Base of rrarm's control laws: the loop's questions, each answered with a plain law's default."""

    #: Whether the law reads the tip's force sensor (the interaction laws that measure h_e).
    senses_force: bool = False
    #: Whether the loop integrates a state of the law's own: then ``torque_and_rate(t, q, qd, z) -> (tau, z')``.
    has_state: bool = False
    #: A name per column of the law's state (the CSV's extra columns); () for a stateless law.
    state_names: tuple = ()
    #: Whether the law's state is its estimates of the arm's base parameters (an adaptive law), not a state of
    #: another kind (a force loop's integral, a compliant frame): its run then shows and reports them as such.
    estimates_parameters: bool = False
    #: Whether the law closes a loop on the pressing force (direct force control): ``pressing_force(h_e)`` then
    #: gives the force along its normal [N], whose error's growth a wall sweep measures.
    controls_force: bool = False

    def initial_state(self) -> np.ndarray:
        """z(0) of the law's own state, shape (nz,); empty for a stateless law.

        Returns
        -------
        ndarray, shape (nz,)
        """
        return np.empty(0)

    def initial_state_at(self, q0, qd0) -> np.ndarray:
        """z(0) from the run's initial state, where the law's state starts from the arm's; by default
        :meth:`initial_state`.

        Parameters
        ----------
        q0, qd0 : ndarray, shape (2,)
            [rad], [rad/s].

        Returns
        -------
        ndarray, shape (nz,)
        """
        return self.initial_state()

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

    @property
    def has_state(self) -> bool:
        """True for a callable object that also has ``initial_state`` and ``torque_and_rate``."""
        return hasattr(self.function, "initial_state") and hasattr(self.function, "torque_and_rate")

    @property
    def state_names(self) -> tuple:
        """The object's own ``state_names``, if it has any."""
        return tuple(getattr(self.function, "state_names", ()))

    def initial_state(self) -> np.ndarray:
        """The object's own z(0), where it has state; else empty."""
        return np.asarray(self.function.initial_state(), dtype=float) if self.has_state else np.empty(0)

    def initial_state_at(self, q0, qd0) -> np.ndarray:
        """The object's own ``initial_state_at(q0, qd0)`` if it has one, else :meth:`initial_state`."""
        if self.has_state and hasattr(self.function, "initial_state_at"):
            return np.asarray(self.function.initial_state_at(q0, qd0), dtype=float)
        return self.initial_state()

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
