"""The reference kinds of ``[reference]``: one row each, in :data:`REFERENCES`.

A reference's settings are the reference itself (a frozen dataclass of
:mod:`rrarm.control.references` that validates itself) except for the
excitation, whose link lengths come from the arm. Each row says whether
tracking is the run's specification (``tracking``; an
identification data run is judged on its data instead), adds the checks its
theory supports (``checks(record, result) -> list of Check``, the run's :class:`~rrarm.kinds.verdicts.RunRecord`), and how the
batch and the explorer take it (``kernel``: its compiled function and the
row it reads, ``batch``: the exercise's vectorized kernel's arguments,
``explorer``: the page's configuration).
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis.data_quality import CONDITION_ALLOWANCE, excitation_checks
from ..control.excitation import FourierExcitation
from ..control.references import Circle, Ellipse, FixedPoint, Lemniscate, Segment
from .keys import Key
from .registry import (
    BATCH_COMMAND,
    EXPLORER_COMMAND,
    RUN_COMMAND,
    Backends,
    Builder,
    FileForm,
    KernelForm,
    Kind,
    Registry,
    Report,
    Theory,
)

__all__ = ["REFERENCES", "reference_kind", "find_reference_kind", "DIRECTIONS"]

#: The reference kinds, by ``[reference].type``; a table without ``type`` is a circle.
REFERENCES = Registry("reference", default="circle")

DIRECTIONS = ("counterclockwise", "clockwise")
_DEG = math.pi / 180.0


def _direction(field_default: bool = False):
    # "direction" sets the boolean field ``clockwise``; the reader maps the string (see _CONVERSIONS).
    return Key(
        "direction",
        "string",
        "direction of travel",
        default="clockwise" if field_default else "counterclockwise",
        choices=DIRECTIONS,
        field="clockwise",
        what="direction of travel",
    )


def _phase():
    return (
        Key(
            "phase_deg",
            "number",
            "angle of the point at t = 0",
            "deg",
            default=0.0,
            field="phase",
            scale=_DEG,
            what="angle at t = 0, deg",
        ),
        Key(
            "phase_rad",
            "number",
            "angle of the point at t = 0 (instead of phase_deg)",
            "rad",
            field="phase",
            what="angle at t = 0, rad",
        ),
    )


def _center(default):
    return Key("center", "pair", "centre (x, y)", "m", default=default, what="centre (x, y) in m")


def _build(settings, **_):
    return settings


def _circle_in_batch(circle: Circle) -> dict:
    """The vectorized kernel's reference arguments for a circle."""
    return {"center": circle.center, "radius": circle.radius, "omega": circle.signed_omega, "phase": circle.phase}


def _point_in_batch(point: FixedPoint) -> dict:
    # The kernel's circle of radius 0 is a fixed point.
    return {"center": point.point, "radius": 0.0, "omega": 0.0, "phase": 0.0}


def _compiled_references():
    """The batch's scalar references, :mod:`rrarm.compiled.kernel_references` (imported when a batch runs)."""
    from ..compiled import kernel_references

    return kernel_references


def _kernel(name: str, parameters) -> KernelForm:
    return KernelForm(lambda: getattr(_compiled_references(), name), parameters)


_ALL = frozenset({RUN_COMMAND, BATCH_COMMAND})


def _whole_circle(circle: Circle) -> tuple[np.ndarray, str]:
    """The circle's full turn (361 points) [m], whatever part of it the run covers."""
    angle = np.linspace(0.0, 2.0 * np.pi, 361)
    cx, cy = circle.center
    return np.column_stack([cx + circle.radius * np.cos(angle), cy + circle.radius * np.sin(angle)]), "reference circle"


def _circle_on_page(circle: Circle) -> dict:
    return {
        "type": "circle",
        "center": list(circle.center),
        "radius": circle.radius,
        "omega": circle.omega,
        "phase": circle.phase,
        "clockwise": circle.clockwise,
    }


def _clockwise(params: dict) -> dict:
    if "clockwise" in params:
        params["clockwise"] = params["clockwise"] == "clockwise"
    return params


REFERENCES.add(
    Kind(
        name="circle",
        title="circle",
        doc="The exercise's target: p_ref = c + r (cos(s omega t + phi), sin(s omega t + phi)), s = +1 counterclockwise.",
        noun="a circle reference",
        file=FileForm(
            settings=Circle,
            keys=(
                _center((1.0, 1.0)),
                Key("radius", "number", "radius", "m", default=0.5),
                Key("omega", "number", "angular speed, > 0", "rad/s", default=1.0),
                *_phase(),
                _direction(),
            ),
            convert=_clockwise,
            example={
                "center": [1.0, 1.0],
                "radius": 0.5,
                "omega": 1.0,
                "phase_deg": 0.0,
                "direction": "counterclockwise",
            },
        ),
        builder=Builder(build=_build),
        theory=Theory(summary="tracking: the verdict's settling, final and steady-state error", tracking=True),
        report=Report(path=_whole_circle),
        backends=Backends(
            paths=frozenset({RUN_COMMAND, BATCH_COMMAND, EXPLORER_COMMAND}),
            vectorized=_circle_in_batch,
            explorer=_circle_on_page,
            rows=_kernel("circle", lambda c: (*c.center, c.radius, c.signed_omega, c.phase)),
        ),
    )
)
REFERENCES.add(
    Kind(
        name="point",
        title="fixed point",
        doc="A fixed target: regulation to a point.",
        noun="a fixed-point reference",
        file=FileForm(
            settings=FixedPoint,
            keys=(Key("point", "pair", "target (x, y)", "m", default=(1.0, 1.0), what="target (x, y) in m"),),
            example={"point": [1.0, 1.0]},
        ),
        builder=Builder(build=_build),
        theory=Theory(summary="tracking (regulation)", tracking=True),
        backends=Backends(
            run_cost_factor=0.33,  # against the circle (bench_estimates.py --references)
            paths=frozenset({RUN_COMMAND, BATCH_COMMAND, EXPLORER_COMMAND}),
            vectorized=_point_in_batch,
            explorer=lambda point: {"type": "point", "point": list(point.point)},
            rows=_kernel("point", lambda p: p.point),
        ),
    )
)
REFERENCES.add(
    Kind(
        name="segment",
        title="straight segment",
        doc="A rest-to-rest straight line with a quintic time law (zero speed and acceleration at both ends).",
        noun="a segment reference",
        file=FileForm(
            settings=Segment,
            keys=(
                Key("start", "pair", "start point (x, y)", "m", default=(1.0, 0.0), what="start point (x, y) in m"),
                Key("end", "pair", "end point (x, y)", "m", default=(1.0, 1.0), what="end point (x, y) in m"),
                Key("travel_time", "number", "time from start to end", "s", default=2.0, field="duration"),
                Key("start_time", "number", "when the motion starts", "s", default=0.0, field="t0"),
            ),
            example={"start": [1.0, 0.0], "end": [1.0, 1.0], "travel_time": 2.0, "start_time": 0.0},
        ),
        builder=Builder(build=_build),
        theory=Theory(summary="tracking", tracking=True),
        backends=Backends(
            run_cost_factor=0.44,  # against the circle (bench_estimates.py --references)
            paths=_ALL,
            rows=_kernel("segment", lambda s: (*s.start, *s.end, s.duration, s.t0, 1.0 / s.duration)),
        ),
    )
)
REFERENCES.add(
    Kind(
        name="ellipse",
        title="ellipse",
        doc="An ellipse at constant parameter speed, its axes rotated.",
        noun="an ellipse reference",
        file=FileForm(
            settings=Ellipse,
            keys=(
                _center((1.0, 1.0)),
                Key("semi_axes", "pair", "semi-axes (a, b)", "m", default=(0.6, 0.3), what="semi-axes (a, b) in m"),
                Key("omega", "number", "parameter speed, > 0", "rad/s", default=1.0),
                *_phase(),
                Key(
                    "rotation_deg",
                    "number",
                    "angle of the first axis from x",
                    "deg",
                    default=0.0,
                    field="rotation",
                    scale=_DEG,
                    what="angle of the ellipse's axis, deg",
                ),
                Key(
                    "rotation_rad",
                    "number",
                    "angle of the first axis from x (instead of rotation_deg)",
                    "rad",
                    field="rotation",
                    what="angle of the ellipse's axis, rad",
                ),
                _direction(),
            ),
            convert=_clockwise,
            example={
                "center": [1.0, 1.0],
                "semi_axes": [0.6, 0.3],
                "omega": 1.0,
                "phase_deg": 0.0,
                "rotation_deg": 30.0,
                "direction": "clockwise",
            },
        ),
        builder=Builder(build=_build),
        theory=Theory(summary="tracking", tracking=True),
        backends=Backends(
            run_cost_factor=1.1,  # against the circle (bench_estimates.py --references)
            paths=_ALL,
            rows=_kernel(
                "ellipse",
                lambda e: (*e.center, *e.semi_axes, -e.omega if e.clockwise else e.omega, e.phase, e.rotation),
            ),
        ),
    )
)
REFERENCES.add(
    Kind(
        name="lemniscate",
        title="lemniscate (figure eight)",
        doc="A figure eight of Gerono at constant parameter speed.",
        noun="a lemniscate reference",
        file=FileForm(
            settings=Lemniscate,
            keys=(
                _center((1.2, 0.6)),
                Key("half_width", "number", "half the width", "m", default=0.5),
                Key("half_height", "number", "half the height", "m", default=0.6),
                Key("omega", "number", "parameter speed, > 0", "rad/s", default=0.8),
                *_phase(),
            ),
            example={"center": [1.2, 0.6], "half_width": 0.5, "half_height": 0.6, "omega": 0.8, "phase_deg": 0.0},
        ),
        builder=Builder(build=_build),
        theory=Theory(summary="tracking", tracking=True),
        backends=Backends(
            run_cost_factor=1.1,  # against the circle (bench_estimates.py --references)
            paths=_ALL,
            rows=_kernel("lemniscate", lambda m: (*m.center, m.half_width, m.half_height, m.omega, m.phase)),
        ),
    )
)


def _build_excitation(settings: dict, *, arm, **_):
    return FourierExcitation(arm.l1, arm.l2, **settings)


REFERENCES.add(
    Kind(
        name="excitation",
        title="excitation trajectory for identification",
        doc="A Fourier series per joint (Swevers et al. 1997) followed by the tip, designed by `rrarm excitation` "
        "for a well-conditioned regressor; its run is data for `rrarm identify`, not a tracking task.",
        noun="an excitation trajectory",
        file=FileForm(
            settings=dict,
            keys=(
                Key("period", "number", "base period T", "s", what="base period in s"),
                Key("offset_rad", "pair", "q_i0, the joint offsets", "rad", field="offset", what="q_i0 in rad"),
                Key(
                    "sine_rad_s",
                    "rows",
                    "a_ik, amplitudes of q_i' (one row per joint)",
                    "rad/s",
                    field="sine",
                    what="a_ik, amplitudes of q_i' in rad/s",
                ),
                Key(
                    "cosine_rad_s",
                    "rows",
                    "b_ik, amplitudes of q_i' (one row per joint)",
                    "rad/s",
                    field="cosine",
                    what="b_ik, amplitudes of q_i' in rad/s",
                ),
                Key(
                    "rate_limit_rad_s",
                    "number",
                    "the bound on |q_i'| the design kept (the data run is checked against it)",
                    "rad/s",
                    field="rate_limit",
                    what="rad/s, > 0",
                ),
            ),
            required=("period", "offset_rad", "sine_rad_s", "cosine_rad_s"),
            required_hint="(`rrarm excitation` designs them)",
            example={
                "period": 4.0,
                "offset_rad": [-0.2, 1.9],
                "sine_rad_s": [[0.3], [0.2]],
                "cosine_rad_s": [[0.2], [-0.4]],
                "rate_limit_rad_s": 2.0,
            },
        ),
        builder=Builder(build=_build_excitation, builds=FourierExcitation),
        theory=Theory(
            summary=f"data quality, not tracking: cond(Y) of the run at most the design's (+{CONDITION_ALLOWANCE:.0%}), the "
            "design's rate bound kept, no torque saturation",
            checks=lambda record, result: excitation_checks(result, record.reference, record.plant),
            tracking=False,
        ),
        backends=Backends(
            run_cost_factor=1.8,  # against the circle (bench_estimates.py --references)
            paths=_ALL,
            rows=_kernel(
                "excitation",
                # Harmonic by harmonic (a_1k, a_2k, b_1k, b_2k), with w and 1 / w: the compiled reference's row.
                lambda e: (
                    e.l1,
                    e.l2,
                    2.0 * np.pi / e.period,
                    *e.offset,
                    e.period / (2.0 * np.pi),
                    *np.column_stack([e.sine[0], e.sine[1], e.cosine[0], e.cosine[1]]).ravel(),
                ),
            ),
        ),
    )
)


def find_reference_kind(reference) -> Kind | None:
    """The row of a built reference object, or None for one no row makes (a user's callable)."""
    return next((kind for kind in REFERENCES if kind.made(reference)), None)


def reference_kind(reference) -> Kind:
    """The row of a built reference object (a Circle is "circle", a FourierExcitation "excitation")."""
    for kind in REFERENCES:
        if kind.made(reference):
            return kind
    raise ValueError(
        f"no reference kind is registered for {type(reference).__name__}; register a row in "
        "rrarm.kinds.references.REFERENCES"
    )
