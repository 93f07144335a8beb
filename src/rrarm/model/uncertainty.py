"""Arms that differ from the nominal one: payloads, parameter errors, random perturbations.

Used to give the controller a model (``arm_hat``) other than the plant, or the
plant a payload the controller may not know about.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .arm import ARM_PARAMETERS, RRArm

__all__ = [
    "with_payload",
    "with_relative_errors",
    "with_link_errors",
    "LINK_ERROR_PARAMETERS",
    "perturbed_arm",
    "MASS_PARAMETERS",
    "ARM_PARAMETERS",
]

#: The link parameters of a planar arm of n links a model may get wrong (its kinematics, the lengths, it may not:
#: the task is the tip's).
LINK_ERROR_PARAMETERS = ("com", "mass", "inertia", "fv", "fc")

#: The parameters that scale the dynamics (not the geometry).
MASS_PARAMETERS = ("m1", "m2", "iz1", "iz2")


def with_payload(arm: RRArm, mass: float) -> RRArm:
    """The arm carrying a point mass at the tip, as an equivalent homogeneous arm.

    The dynamics depend on each link only through its mass, centre of mass and
    barycentric inertia, so link 2 plus a point mass m_p at distance l2 is
    exactly a link of mass m2 + m_p, centre of mass
    r2' = (m2 r2 + m_p l2) / (m2 + m_p) and inertia (parallel-axis theorem)
    Iz2' = Iz2 + m2 (r2 - r2')^2 + m_p (l2 - r2')^2.

    Parameters
    ----------
    arm : RRArm
    mass : float
        Payload [kg], >= 0.

    Returns
    -------
    RRArm

    Examples
    --------
    >>> loaded = with_payload(RRArm(), 1.0)
    >>> loaded.m2, loaded.r2, loaded.iz2
    (2.0, 0.75, 1.125)
    """
    mass = float(mass)
    if not (np.isfinite(mass) and mass >= 0.0):
        raise ValueError(f"payload mass must be a finite number >= 0 kg, got {mass!r}")
    if mass == 0.0:
        return arm
    m2 = arm.m2 + mass
    r2 = (arm.m2 * arm.r2 + mass * arm.l2) / m2
    iz2 = arm.iz2 + arm.m2 * (arm.r2 - r2) ** 2 + mass * (arm.l2 - r2) ** 2
    return dataclasses.replace(arm, m2=m2, r2=r2, iz2=iz2)


def with_relative_errors(arm: RRArm, errors: dict | None = None, /, **by_name: float) -> RRArm:
    """The arm with some parameters scaled by (1 + error): ``{"m2": 0.2}`` (or ``m2=0.2``) is 20 % heavier.

    Parameters
    ----------
    arm : RRArm
    errors : dict of str to float, optional
        Relative error per parameter name (of :data:`rrarm.model.arm.ARM_PARAMETERS`), > -1.
    **by_name : float
        The same as keywords, ``with_relative_errors(arm, m1=0.2, m2=0.2)``; a name given both ways is refused.

    Returns
    -------
    RRArm

    Raises
    ------
    ValueError
        For an unknown parameter name or an error that makes the arm non-physical.

    Examples
    --------
    >>> from rrarm import RRArm
    >>> with_relative_errors(RRArm(), m2=0.2).m2 == with_relative_errors(RRArm(), {"m2": 0.2}).m2 == 1.2
    True
    """
    errors = dict(errors or {})
    twice = sorted(set(errors) & set(by_name))
    if twice:
        raise ValueError(f"relative error of {twice[0]} given twice (in the dict and as a keyword)")
    errors.update(by_name)
    changes = {}
    for name, error in errors.items():
        if name not in ARM_PARAMETERS:
            raise ValueError(f"unknown arm parameter {name!r}; choose from {', '.join(ARM_PARAMETERS)}")
        error = float(error)
        if not (np.isfinite(error) and error > -1.0):
            raise ValueError(f"relative error of {name} must be a finite number > -1, got {error!r}")
        changes[name] = getattr(arm, name) * (1.0 + error)
    return dataclasses.replace(arm, **changes)


def perturbed_arm(arm: RRArm, rng: np.random.Generator, *, relative: float = 0.2, parameters=MASS_PARAMETERS) -> RRArm:
    """A random arm with each named parameter scaled by a uniform factor in [1 - relative, 1 + relative].

    Parameters
    ----------
    arm : RRArm
    rng : numpy.random.Generator
        Seeded by the caller, so a robustness study is reproducible.
    relative : float
        Half-width of the relative perturbation, in [0, 1).
    parameters : sequence of str
        Names of the parameters to perturb; masses and inertias by default.

    Returns
    -------
    RRArm

    Examples
    --------
    >>> a = perturbed_arm(RRArm(), np.random.default_rng(0), relative=0.2)
    >>> bool(0.8 <= a.m1 <= 1.2), a.l1
    (True, 1.0)
    """
    if not 0.0 <= relative < 1.0:
        raise ValueError(f"relative must be in [0, 1), got {relative!r}")
    draws = rng.uniform(-relative, relative, size=len(parameters))
    return with_relative_errors(arm, dict(zip(parameters, draws)))


def with_link_errors(arm, errors: dict):
    """A planar arm of n links with link parameters scaled by (1 + error), one error per link.

    Parameters
    ----------
    arm : rrarm.PlanarArm
    errors : dict of str to sequence of float
        ``{"mass": (0.2, 0.2, 0.2)}`` makes every link 20 % heavier: a name of :data:`LINK_ERROR_PARAMETERS`, and
        one relative error per link, each > -1.

    Returns
    -------
    rrarm.PlanarArm
        With the same gravity, friction smoothing and joint limits.

    Raises
    ------
    ValueError
        An unknown name, the wrong number of errors, or an arm that is no longer physical (a centre of mass off
        its link), naming the parameter.
    """
    links = list(arm.links)
    for name, values in errors.items():
        if name not in LINK_ERROR_PARAMETERS:
            raise ValueError(f"{name}: a link's {', '.join(LINK_ERROR_PARAMETERS)} may be wrong in a model, not {name}")
        values = tuple(float(v) for v in values)
        if len(values) != len(links):
            raise ValueError(f"{name} must give {len(links)} relative errors, one per link, got {len(values)}")
        if not all(np.isfinite(v) and v > -1.0 for v in values):
            raise ValueError(f"{name} relative errors must be > -1 (-1 would make it 0), got {list(values)}")
        links = [dataclasses.replace(link, **{name: getattr(link, name) * (1.0 + v)}) for link, v in zip(links, values)]
    return dataclasses.replace(arm, links=tuple(links))
