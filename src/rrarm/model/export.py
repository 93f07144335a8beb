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

from xml.sax.saxutils import quoteattr

__all__ = ["to_mjcf", "to_urdf"]


def _num(x: float) -> str:
    """Shortest text that reads back as the same double."""
    return repr(float(x))


def _check_name(name: str) -> str:
    if not name or not all(ch.isalnum() or ch in "-_" for ch in name):
        raise ValueError(f"name must be letters, digits, '-' or '_', got {name!r}")
    return name


def to_mjcf(arm, *, name: str = "rrarm", timestep: float = 1e-3) -> str:
    """The arm as a MuJoCo MJCF document.

    Parameters
    ----------
    arm : RRArm
    name : str
        The model's name.
    timestep : float
        MuJoCo's integration step [s] (RK4 integrator); it does not change
        the model, only how ``mj_step`` advances it.

    Returns
    -------
    str
        XML with joints ``q1``, ``q2``, motors ``tau1``, ``tau2`` (unit gear,
        unlimited) and a site ``tip`` at the end of link 2.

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
    iz1, iz2 = _num(arm.iz1), _num(arm.iz2)
    return f"""<mujoco model={quoteattr(name)}>
  <!-- Planar RR arm exported by rrarm: the {{x, y}} plane, joints about z, gravity along -y.
       alpha = {_num(arm.alpha)}, beta = {_num(arm.beta)}, delta = {_num(arm.delta)} kg m^2. -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 {_num(-arm.g)} 0" timestep="{_num(timestep)}" integrator="RK4">
    <flag contact="disable" energy="enable"/>
  </option>
  <default>
    <joint type="hinge" axis="0 0 1" damping="0" armature="0" frictionloss="0" limited="false"/>
    <geom type="capsule" size="0.03" contype="0" conaffinity="0" mass="0" rgba="0.3 0.3 0.35 1"/>
  </default>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="q1" damping="{_num(arm.fv1)}" frictionloss="{_num(arm.fc1)}"/>
      <inertial pos="{_num(arm.r1)} 0 0" mass="{_num(arm.m1)}" diaginertia="{iz1} {iz1} {iz1}"/>
      <geom name="link1" fromto="0 0 0 {_num(arm.l1)} 0 0"/>
      <body name="link2" pos="{_num(arm.l1)} 0 0">
        <joint name="q2" damping="{_num(arm.fv2)}" frictionloss="{_num(arm.fc2)}"/>
        <inertial pos="{_num(arm.r2)} 0 0" mass="{_num(arm.m2)}" diaginertia="{iz2} {iz2} {iz2}"/>
        <geom name="link2" fromto="0 0 0 {_num(arm.l2)} 0 0"/>
        <site name="tip" pos="{_num(arm.l2)} 0 0" size="0.02"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau1" joint="q1" gear="1" ctrllimited="false"/>
    <motor name="tau2" joint="q2" gear="1" ctrllimited="false"/>
  </actuator>
</mujoco>
"""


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
    _check_name(name)
    iz1, iz2 = _num(arm.iz1), _num(arm.iz2)
    return f"""<?xml version="1.0"?>
<robot name={quoteattr(name)}>
  <!-- Planar RR arm exported by rrarm: the {{x, y}} plane, joints about z.
       URDF has no gravity element: set gravity to (0, {_num(-arm.g)}, 0) m/s^2 in the simulator
       (Pinocchio: model.gravity.linear = [0, {_num(-arm.g)}, 0]).
       alpha = {_num(arm.alpha)}, beta = {_num(arm.beta)}, delta = {_num(arm.delta)} kg m^2. -->
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="{_num(arm.r1)} 0 0" rpy="0 0 0"/>
      <mass value="{_num(arm.m1)}"/>
      <inertia ixx="{iz1}" ixy="0" ixz="0" iyy="{iz1}" iyz="0" izz="{iz1}"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="{_num(arm.r2)} 0 0" rpy="0 0 0"/>
      <mass value="{_num(arm.m2)}"/>
      <inertia ixx="{iz2}" ixy="0" ixz="0" iyy="{iz2}" iyz="0" izz="{iz2}"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="q1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="{_num(arm.fv1)}" friction="{_num(arm.fc1)}"/>
  </joint>
  <joint name="q2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="{_num(arm.l1)} 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="{_num(arm.fv2)}" friction="{_num(arm.fc2)}"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="{_num(arm.l2)} 0 0" rpy="0 0 0"/>
  </joint>
</robot>
"""
