"""Export the arm to the ecosystem's model formats: MuJoCo MJCF and URDF.

Both files describe the same arm as :class:`rrarm.RRArm`, in the same frame:
the arm moves in the {x, y} plane, both joints turn about z, q1 is measured
from the x axis and q2 relative to link 1. Link i's centre of mass lies at
r_i along the link and its barycentric inertia about z is Iz_i. There is no
armature, joint limit or contact, so a simulator loading the file integrates
B(q) q'' + C(q, q') q' + F(q') + N(q) = tau, exactly when the arm has no friction.

Joint friction: the viscous coefficient fv_i is MuJoCo's joint ``damping`` and
URDF's ``<dynamics damping=>``, exactly rrarm's term. The Coulomb level fc_i is
MuJoCo's ``frictionloss`` and URDF's ``<dynamics friction=>``: both mean a dry
friction of fc_i opposing the motion, which rrarm writes fc_i tanh(q_i'/v_c)
and MuJoCo imposes as a soft constraint; the two agree to machine precision
where the joint slides (|q_i'| > 20 v_c) and differ while it reverses.

Each link's inertia about its own x and y axes does not enter the planar
dynamics (the joints turn about z only); it is set to Iz_i, which satisfies
the triangle inequalities simulators check.

Gravity: MJCF states it (``<option gravity="0 -g 0"/>``). URDF has no gravity
element; the file says in a comment to set gravity to (0, -g, 0), e.g. in
Pinocchio ``model.gravity.linear = [0, -g, 0]``.
"""

from __future__ import annotations

from typing import NamedTuple
from xml.sax.saxutils import quoteattr

from .environment import WALL_LAW_ROWS

__all__ = ["to_mjcf", "to_urdf", "planar_to_mjcf", "planar_to_urdf"]


def _num(x: float) -> str:
    """Shortest text that reads back as the same double."""
    return repr(float(x))


def _check_name(name: str) -> str:
    if not name or not all(ch.isalnum() or ch in "-_" for ch in name):
        raise ValueError(f"name must be letters, digits, '-' or '_', got {name!r}")
    return name


#: MuJoCo's contact between the tip's sphere and a wall's plate: a stiff, critically damped soft constraint (time
#: constant 0.5 ms, impedance 0.99), so the wall's own spring and damper, on the plate's slide joint, set the contact.
#: Both geoms carry it: MuJoCo mixes the two geoms' parameters.
WALL_CONTACT_SOLREF, WALL_CONTACT_SOLIMP = (5e-4, 1.0), (0.99, 0.99, 0.001)
#: The tip's sphere [m] and a wall plate's mass [kg], thickness and half-length [m] in the exported model.
TIP_RADIUS, PLATE_MASS, PLATE_THICKNESS, PLATE_HALF_LENGTH = 0.01, 0.1, 0.02, 2.5


_solref = " ".join(_num(v) for v in WALL_CONTACT_SOLREF)
_solimp = " ".join(_num(v) for v in WALL_CONTACT_SOLIMP)


def _walls_mjcf(environment) -> str:
    """Each wall as a plate on a slide joint along its normal: stiffness k, damping c, at rest at the surface."""
    import math

    bodies = []
    for i, wall in enumerate(environment.walls):
        if not WALL_LAW_ROWS[wall.law].mjcf:
            raise ValueError(
                f"walls[{i}]: only Kelvin-Voigt walls have an MJCF form (a spring and damper on a "
                f"slide joint); this one is {wall.law}"
            )
        nx, ny = wall.normal
        # The plate's face lies TIP_RADIUS behind the surface, so the sphere's centre (the tip) touches it at the
        # surface itself; the plate's body sits on its face, its box behind it.
        x, y = wall.point[0] - TIP_RADIUS * nx, wall.point[1] - TIP_RADIUS * ny
        half = PLATE_THICKNESS / 2
        inertia = _num(PLATE_MASS * PLATE_HALF_LENGTH**2 / 3)
        bodies.append(f"""    <body name="wall{i + 1}" pos="{_num(x)} {_num(y)} 0" gravcomp="1">
      <joint name="wall{i + 1}" type="slide" axis="{_num(nx)} {_num(ny)} 0" stiffness="{_num(wall.stiffness)}"
             damping="{_num(wall.damping)}" springref="0" armature="0" limited="false"/>
      <inertial pos="0 0 0" mass="{_num(PLATE_MASS)}" diaginertia="{inertia} {inertia} {inertia}"/>
      <geom name="wall{i + 1}" type="box" size="{_num(half)} {_num(PLATE_HALF_LENGTH)} 0.1"
            pos="{_num(-half * nx)} {_num(-half * ny)} 0" euler="0 0 {_num(math.atan2(ny, nx))}" contype="1"
            conaffinity="1" condim="{3 if wall.friction > 0 else 1}" friction="{_num(wall.friction)} 0 0"
            solref="{_solref}" solimp="{_solimp}" rgba="0.6 0.6 0.6 0.5"/>
    </body>
""")
    return "".join(bodies)


def to_mjcf(arm, *, name: str = "rrarm", timestep: float = 1e-3, environment=None) -> str:
    """The arm as a MuJoCo MJCF document, with its walls if given.

    Parameters
    ----------
    arm : RRArm
    name : str
        The model's name.
    timestep : float
        MuJoCo's integration step [s] (RK4 integrator; implicitfast with walls); it does not change
        the model, only how ``mj_step`` advances it.
    environment : Environment, optional
        Kelvin-Voigt walls (:mod:`rrarm.model.environment`), each a plate on a slide joint along its normal with
        the wall's stiffness and damping, at rest at the surface, in stiff contact with a sphere of radius
        :data:`TIP_RADIUS` at the tip (contacts on). A Hunt-Crossley wall has no such form and is refused.

    Returns
    -------
    str
        XML with joints ``q1``, ``q2``, motors ``tau1``, ``tau2`` (unit gear,
        unlimited) and a site ``tip`` at the end of link 2; with walls, slide joints ``wall1``, ... and a
        geom ``tip`` (the sphere).

    Raises
    ------
    ValueError
        If an inertia is zero: MuJoCo requires a positive inertia for every
        moving body.
    """
    _check_name(name)
    for key in ("iz1", "iz2"):
        if getattr(arm, key) <= 0.0:
            raise ValueError(f"{key} must be > 0 kg m^2 for MuJoCo, which rejects a zero inertia")
    walls = _walls_mjcf(environment) if environment is not None else ""
    tip_geom = (
        (
            f'\n        <geom name="tip" type="sphere" size="{_num(TIP_RADIUS)}" pos="{_num(arm.l2)} 0 0" '
            f'contype="1" conaffinity="1" condim="1" friction="0 0 0" mass="0" solref="{_solref}" '
            f'solimp="{_solimp}"/>'
        )
        if walls
        else ""
    )  # MuJoCo takes the larger friction: the wall's
    return _mjcf_document(
        _two_link_chain(arm),
        name=name,
        timestep=timestep,
        title="Planar RR arm",
        note=f"alpha = {_num(arm.alpha)}, beta = {_num(arm.beta)}, delta = {_num(arm.delta)} kg m^2.",
        contact=bool(walls),
        tip=tip_geom,
        walls=walls,
    )


class _Link(NamedTuple):
    """What the writers read of a link (:class:`rrarm.model.planar.Link`'s fields)."""

    length: float
    com: float
    mass: float
    inertia: float
    fv: float
    fc: float


class _Chain(NamedTuple):
    """What the writers read of an arm (a :class:`rrarm.PlanarArm` is one): its links, gravity and limits."""

    links: tuple
    g: float
    joint_limits: tuple | None = None

    @property
    def n(self) -> int:
        return len(self.links)


def _two_link_chain(arm) -> _Chain:
    """A two-link RRArm as the n-link writers read an arm."""
    return _Chain(
        (
            _Link(arm.l1, arm.r1, arm.m1, arm.iz1, arm.fv1, arm.fc1),
            _Link(arm.l2, arm.r2, arm.m2, arm.iz2, arm.fv2, arm.fc2),
        ),
        arm.g,
    )


def to_urdf(arm, *, name: str = "rrarm") -> str:
    """The arm as a URDF document.

    Parameters
    ----------
    arm : RRArm
    name : str
        The robot's name.

    Returns
    -------
    str
        XML with links ``base``, ``link1``, ``link2``, ``tip``; continuous
        (unlimited revolute) joints ``q1``, ``q2`` about z; and a fixed joint
        placing the ``tip`` frame at the end of link 2.
    """
    return planar_to_urdf(
        _two_link_chain(arm),
        name=name,
        title="Planar RR arm",
        note=f"alpha = {_num(arm.alpha)}, beta = {_num(arm.beta)}, delta = {_num(arm.delta)} kg m^2.",
    )


# ---------------------------------------------------------------- planar arms of n links (rrarm.PlanarArm)


def _mjcf_chain(arm, depth: int = 0, tip: str = "") -> str:
    """Links ``depth`` .. n - 1 of a PlanarArm as nested MJCF bodies, the ``tip`` site on the last (``tip``: XML
    after it on its line, the two-link export's contact sphere)."""
    link, k = arm.links[depth], depth + 1
    indent = "    " + "  " * depth
    at = "0" if depth == 0 else _num(arm.links[depth - 1].length)
    inner = (
        _mjcf_chain(arm, depth + 1, tip)
        if k < arm.n
        else f'{indent}  <site name="tip" pos="{_num(link.length)} 0 0" size="0.02"/>{tip}\n'
    )
    iz = _num(link.inertia)
    return (
        f'{indent}<body name="link{k}" pos="{at} 0 0">\n'
        f'{indent}  <joint name="q{k}" damping="{_num(link.fv)}" frictionloss="{_num(link.fc)}"{_mjcf_range(arm, depth)}/>\n'
        f'{indent}  <inertial pos="{_num(link.com)} 0 0" mass="{_num(link.mass)}" diaginertia="{iz} {iz} {iz}"/>\n'
        f'{indent}  <geom name="link{k}" fromto="0 0 0 {_num(link.length)} 0 0"/>\n'
        f"{inner}{indent}</body>\n"
    )


def _mjcf_range(arm, joint: int) -> str:
    if arm.joint_limits is None:
        return ""
    low, high = arm.joint_limits[joint]
    return f' limited="true" range="{_num(low)} {_num(high)}"'


def planar_to_mjcf(arm, *, name: str = "rrarm", timestep: float = 1e-3) -> str:
    """A planar arm of n links as a MuJoCo MJCF document, in the two-link export's frame and names.

    Parameters
    ----------
    arm : PlanarArm
    name : str
        The model's name.
    timestep : float
        MuJoCo's integration step [s] (RK4).

    Returns
    -------
    str
        XML with hinge joints ``q1`` .. ``qn`` about z (each with its range where the arm has joint limits: MuJoCo
        then enforces them as constraints, which rrarm's model does not), motors ``tau1`` .. ``taun`` and a
        site ``tip`` at the end of the last link.

    Raises
    ------
    ValueError
        An inertia of zero (MuJoCo requires a positive inertia for every moving body).
    """
    return _mjcf_document(arm, name=name, timestep=timestep, title=f"Planar arm of {arm.n} links")


def _mjcf_document(arm, *, name, timestep, title, note="", contact=False, tip="", walls=""):
    """The MJCF document of a PlanarArm: its chain, motors, and a two-link arm's walls and contact sphere."""
    _check_name(name)
    for i, link in enumerate(arm.links):
        if link.inertia <= 0.0:
            key = f"iz{i + 1}" if note else f"links[{i}].inertia"  # as the two-link arm names it
            raise ValueError(f"{key} must be > 0 kg m^2 for MuJoCo, which rejects a zero inertia")
    motors = "".join(
        f'    <motor name="tau{k}" joint="q{k}" gear="1" ctrllimited="false"/>\n' for k in range(1, arm.n + 1)
    )
    comment = f"{title} exported by rrarm: the {{x, y}} plane, joints about z, gravity along -y."
    if note:
        comment += f"\n       {note}"
    return f"""<mujoco model={quoteattr(name)}>
  <!-- {comment} -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 {_num(-arm.g)} 0" timestep="{_num(timestep)}" integrator="RK4">
    <flag contact="{"enable" if contact else "disable"}" energy="enable"/>
  </option>
  <default>
    <joint type="hinge" axis="0 0 1" damping="0" armature="0" frictionloss="0" limited="false"/>
    <geom type="capsule" size="0.03" contype="0" conaffinity="0" mass="0" rgba="0.3 0.3 0.35 1"/>
  </default>
  <worldbody>
{_mjcf_chain(arm, 0, tip)}{walls}  </worldbody>
  <actuator>
{motors}  </actuator>
</mujoco>
"""


def planar_to_urdf(arm, *, name: str = "rrarm", title: str = "", note: str = "") -> str:
    """A planar arm of n links as a URDF document, in the two-link export's frame and names.

    Parameters
    ----------
    arm : PlanarArm
    name : str
        The robot's name.
    title, note : str
        The header comment's first words (default "Planar arm of n links") and a last line (the two-link
        export's lumped parameters).

    Returns
    -------
    str
        XML with links ``base``, ``link1`` .. ``linkn``, ``tip``; joints ``q1`` .. ``qn`` about z (continuous, or
        revolute with their limits where the arm has joint limits); a fixed joint placing ``tip`` at the end of
        the last link.
    """
    _check_name(name)
    parts = ['  <link name="base"/>']
    for k, link in enumerate(arm.links, start=1):
        iz = _num(link.inertia)
        parts.append(f"""  <link name="link{k}">
    <inertial>
      <origin xyz="{_num(link.com)} 0 0" rpy="0 0 0"/>
      <mass value="{_num(link.mass)}"/>
      <inertia ixx="{iz}" ixy="0" ixz="0" iyy="{iz}" iyz="0" izz="{iz}"/>
    </inertial>
  </link>""")
    parts.append('  <link name="tip"/>')
    for k, link in enumerate(arm.links, start=1):
        parent = "base" if k == 1 else f"link{k - 1}"
        at = "0" if k == 1 else _num(arm.links[k - 2].length)
        kind, limit = "continuous", ""
        if arm.joint_limits is not None:
            low, high = arm.joint_limits[k - 1]
            kind = "revolute"
            limit = f'\n    <limit lower="{_num(low)}" upper="{_num(high)}" effort="1e9" velocity="1e9"/>'
        parts.append(f"""  <joint name="q{k}" type="{kind}">
    <parent link="{parent}"/>
    <child link="link{k}"/>
    <origin xyz="{at} 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>{limit}
    <dynamics damping="{_num(link.fv)}" friction="{_num(link.fc)}"/>
  </joint>""")
    parts.append(f"""  <joint name="tip_joint" type="fixed">
    <parent link="link{arm.n}"/>
    <child link="tip"/>
    <origin xyz="{_num(arm.links[-1].length)} 0 0" rpy="0 0 0"/>
  </joint>""")
    body = "\n".join(parts)
    comment = (
        f"{title or f'Planar arm of {arm.n} links'} exported by rrarm: the {{x, y}} plane, joints about z.\n"
        f"       URDF has no gravity element: set gravity to (0, {_num(-arm.g)}, 0) m/s^2 in the simulator\n"
        f"       (Pinocchio: model.gravity.linear = [0, {_num(-arm.g)}, 0])."
    )
    if note:
        comment += f"\n       {note}"
    return f"""<?xml version="1.0"?>
<robot name={quoteattr(name)}>
  <!-- {comment} -->
{body}
</robot>
"""
