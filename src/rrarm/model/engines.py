"""The arm in two independent engines, MuJoCo and Pinocchio, through rrarm's exported files.

Thin adapters used to cross-check rrarm's closed-form model (the test suite
and ``validation/crosscheck_engines.py``) and handy for users who want the
same arm in those engines. Each loads :meth:`RRArm.to_mjcf` or
:meth:`RRArm.to_urdf` (or a :class:`rrarm.PlanarArm`'s, n links) and answers, at one state, with the engine's own
algorithms: MuJoCo's ``mj_forward``, ``mj_fullM``, ``mj_jacSite`` and
``mj_jacDot``; Pinocchio's ABA, CRBA, RNEA and frame kinematics. Needs the
test extras (``pip install 'rrarm[test]'``): ``mujoco`` and ``pin``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["MujocoArm", "PinocchioArm", "QUANTITIES", "closed_form_quantities", "worst_differences"]

#: What :meth:`quantities` returns: q'' [rad/s^2], B [kg m^2], C q' + N [N m],
#: p [m], J [m/rad], J' q' [m/s^2].
QUANTITIES = ("qdd", "B", "bias", "p", "J", "Jd_qd")


class MujocoArm:
    """rrarm's exported MJCF loaded in MuJoCo, queried one state at a time.

    Parameters
    ----------
    arm : RRArm or PlanarArm
        Exported with its ``to_mjcf``.
    """

    def __init__(self, arm):
        import mujoco

        self._mujoco = mujoco
        self.model = mujoco.MjModel.from_xml_string(arm.to_mjcf())
        self.data = mujoco.MjData(self.model)
        self.tip = self.model.site("tip").id

    def _forward(self, q, qd, tau):
        d = self.data
        d.qpos[:], d.qvel[:], d.ctrl[:] = q, qd, tau
        self._mujoco.mj_forward(self.model, d)
        return d

    def forward_dynamics(self, q, qd, tau):
        """MuJoCo's q'' for one state; shapes (2,) in and out. Usable as ``simulate(..., plant_dynamics=)``."""
        return self._forward(q, qd, tau).qacc.copy()

    @property
    def n(self) -> int:
        """The number of joints."""
        return self.model.nv

    def quantities(self, q, qd, tau):
        """Every quantity of :data:`QUANTITIES` at one state, q, qd, tau shape (n,)."""
        mujoco, n = self._mujoco, self.n
        d = self._forward(q, qd, tau)
        mass = np.zeros((n, n))
        mujoco.mj_fullM(self.model, d, mass)
        jac, jac_dot = np.zeros((3, n)), np.zeros((3, n))
        mujoco.mj_jacSite(self.model, d, jac, None, self.tip)
        mujoco.mj_jacDot(self.model, d, jac_dot, None, d.site_xpos[self.tip], self.model.site_bodyid[self.tip])
        return {
            "qdd": d.qacc.copy(),
            "B": mass,
            "bias": d.qfrc_bias.copy(),
            "p": d.site_xpos[self.tip, :2].copy(),
            "J": jac[:2].copy(),
            "Jd_qd": (jac_dot @ qd)[:2],
        }


class PinocchioArm:
    """rrarm's exported URDF loaded in Pinocchio, queried one state at a time.

    The URDF's continuous joints take their configuration as (cos q, sin q).
    Gravity, which URDF cannot state, is set to (0, -g, 0).

    Parameters
    ----------
    arm : RRArm or PlanarArm
        Exported with its ``to_urdf`` (without joint limits: continuous joints).
    """

    def __init__(self, arm):
        import pinocchio as pin

        self._pin = pin
        self.n = getattr(arm, "n", 2)
        self.model = pin.buildModelFromXML(arm.to_urdf())
        self.model.gravity.linear = np.array([0.0, -arm.g, 0.0])
        self.data = self.model.createData()
        self.tip = self.model.getFrameId("tip")
        if (self.model.nq, self.model.nv) != (2 * self.n, self.n):
            raise RuntimeError(
                f"expected {self.n} continuous joints (nq {2 * self.n}, nv {self.n}), got nq {self.model.nq}, "
                f"nv {self.model.nv}"
            )

    def _configuration(self, q):
        """Pinocchio's configuration of continuous joints: (cos q1, sin q1, cos q2, ...)."""
        return np.column_stack([np.cos(q), np.sin(q)]).reshape(-1)

    def forward_dynamics(self, q, qd, tau):
        """Pinocchio's q'' (ABA) for one state; shapes (n,) in and out. Usable as ``simulate_planar(...,
        plant_dynamics=)``."""
        return self._pin.aba(self.model, self.data, self._configuration(q), qd, tau).copy()

    def quantities(self, q, qd, tau):
        """Every quantity of :data:`QUANTITIES` at one state, q, qd, tau shape (n,)."""
        pin = self._pin
        m, d = self.model, self.data
        qp = self._configuration(q)
        mass = pin.crba(m, d, qp)
        mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
        qdd = pin.aba(m, d, qp, qd, tau).copy()
        bias = pin.nonLinearEffects(m, d, qp, qd).copy()
        pin.forwardKinematics(m, d, qp, qd, np.zeros(self.n))
        pin.updateFramePlacements(m, d)
        frame = pin.LOCAL_WORLD_ALIGNED
        jac = pin.computeFrameJacobian(m, d, qp, self.tip, frame)
        # With q'' = 0 the frame's classical acceleration is J' q'.
        jd_qd = pin.getFrameClassicalAcceleration(m, d, self.tip, frame).linear
        return {
            "qdd": qdd,
            "B": mass,
            "bias": bias,
            "p": d.oMf[self.tip].translation[:2].copy(),
            "J": jac[:2].copy(),
            "Jd_qd": jd_qd[:2].copy(),
        }


def closed_form_quantities(arm, q, qd, tau) -> dict:
    """rrarm's own values of :data:`QUANTITIES` at one state, to compare with an engine's."""
    return {
        "qdd": arm.forward_dynamics(q, qd, tau),
        "B": arm.mass_matrix(q),
        "bias": arm.bias_torque(q, qd),
        "p": arm.tip_position(q),
        "J": arm.jacobian(q),
        "Jd_qd": arm.jacobian_dot(q, qd) @ qd,
    }


def worst_differences(engine, arm, rng, n_states: int = 1000) -> dict:
    """Largest absolute difference per quantity between rrarm and ``engine`` over random states.

    Parameters
    ----------
    engine : MujocoArm or PinocchioArm
        Built from ``arm``.
    arm : RRArm or PlanarArm
    rng : numpy.random.Generator
        Draws q in [-pi, pi] rad, q' in [-5, 5] rad/s, tau in [-50, 50] N m.
    n_states : int

    Returns
    -------
    dict of str to float
        Keyed by :data:`QUANTITIES`, in the quantity's SI unit.
    """
    worst, n = dict.fromkeys(QUANTITIES, 0.0), getattr(arm, "n", 2)
    for _ in range(n_states):
        q, qd, tau = rng.uniform(-np.pi, np.pi, n), rng.uniform(-5, 5, n), rng.uniform(-50, 50, n)
        ours, theirs = closed_form_quantities(arm, q, qd, tau), engine.quantities(q, qd, tau)
        for key in QUANTITIES:
            worst[key] = max(worst[key], float(np.max(np.abs(ours[key] - theirs[key]))))
    return worst
