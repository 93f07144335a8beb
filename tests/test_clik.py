"""Closed-loop inverse kinematics of a redundant planar arm (rrarm.control.clik) against what its theory says
(Siciliano et al., sec. 3.7): the tip error's closed form, the null space's invisibility to the tip, each
secondary objective climbed, the transpose law's Lyapunov decrease, and bad settings refused naming them."""

import numpy as np
import pytest

import rrarm
from rrarm.model.planar import preset
from rrarm.control.clik import ClikSettings, closed_loop_inverse_kinematics, secondary_gradient, secondary_objective

ARM = rrarm.PlanarArm([rrarm.Link(0.5, 0.25, 1.0, 0.02)] * 3)  # the 3R arm of sec. 3.7.5
CIRCLE = rrarm.Circle(center=(0.9, 0.3), radius=0.3, omega=1.0)
Q0 = np.array([0.2, 0.6, 0.4])  # the tip 0.66 m off the circle's start


def _path(**settings):
    return closed_loop_inverse_kinematics(ARM, CIRCLE, Q0, 2.0, step=1e-3, settings=ClikSettings(**settings))


def test_the_pseudo_inverse_makes_the_tip_error_decay_as_e0_exp_minus_k_t():
    path = _path(gain=20.0)
    expected = path.error[0] * np.exp(-20.0 * path.t)[:, None]
    assert np.abs(path.error - expected).max() < 5e-9  # measured 7.3e-10 m (RK4 at 1 ms)
    assert path.settings.inverse == "pseudo_inverse" and path.settings.damping == 0.0


@pytest.mark.parametrize("secondary, extra", [
    ("manipulability", {}), ("posture", {"posture": (0.0, 0.5, 0.5)}), ("joint_range", {}),
])  # fmt: skip
def test_a_secondary_objective_climbs_in_the_null_space_and_leaves_the_tip_as_it_was(secondary, extra):
    arm = ARM if secondary != "joint_range" else rrarm.PlanarArm(ARM.links, joint_limits=[(-2.0, 2.0)] * 3)
    run = {"gain": 20.0, "secondary": secondary, "k0": 5.0, **extra}
    plain = closed_loop_inverse_kinematics(arm, CIRCLE, Q0, 2.0, step=1e-3, settings=ClikSettings(gain=20.0))
    moving = closed_loop_inverse_kinematics(arm, CIRCLE, Q0, 2.0, step=1e-3, settings=ClikSettings(**run))
    assert np.abs(moving.error - plain.error).max() < 1e-10  # J (I - J^+ J) = 0
    assert np.any(np.abs(moving.q - plain.q) > 1e-3)  # and the joints did move otherwise
    w_plain = secondary_objective(arm, plain.q, moving.settings)
    assert moving.objective[-1] > w_plain[-1]
    assert np.all(np.isfinite(moving.objective))


def test_the_manipulability_gradient_is_the_objectives_slope():
    settings = ClikSettings(secondary="manipulability")
    q = np.array([0.3, 1.1, -0.7])
    direction = np.array([0.2, -0.5, 0.4])
    slope = (secondary_objective(ARM, q + 1e-5 * direction, settings)
             - secondary_objective(ARM, q - 1e-5 * direction, settings)) / 2e-5  # fmt: skip
    assert secondary_gradient(ARM, q, settings) @ direction == pytest.approx(slope, rel=1e-7)


def test_the_transpose_law_reaches_a_fixed_target_with_v_never_growing():
    target = rrarm.FixedPoint((0.8, 0.6))
    path = closed_loop_inverse_kinematics(ARM, target, Q0, 3.0, step=1e-3, settings=ClikSettings("transpose", 20.0))
    v = 0.5 * 20.0 * np.sum(path.error**2, axis=1)  # V = e^T K e / 2, V' = -e^T K J J^T K e <= 0
    assert np.all(np.diff(v) <= 1e-15) and np.linalg.norm(path.error[-1]) < 1e-4


def test_the_damped_inverse_crosses_the_outstretched_arm_where_the_pseudo_inverse_cannot():
    # A tip path out to the full reach: J J^T singular at the end, the damped inverse stays finite.
    far = rrarm.FixedPoint((1.5, 0.0))
    path = closed_loop_inverse_kinematics(ARM, far, Q0, 1.0, step=1e-3, settings=ClikSettings("damped", 20.0, 0.05))
    assert np.all(np.isfinite(path.q)) and np.linalg.norm(path.error[-1]) < 0.05
    assert path.settings.damping == 0.05


@pytest.mark.parametrize("call, fragment", [
    (lambda: closed_loop_inverse_kinematics(preset("exercise"), CIRCLE, [0.0, 1.0], 1.0,
                                            settings=ClikSettings(secondary="manipulability")),
     "secondary: an arm of 2 links has no spare joint"),
    (lambda: _path(secondary="joint_range"), "secondary: 'joint_range' needs the arm's joint limits"),
    (lambda: _path(secondary="posture", posture=(0.0, 0.0)), "posture must give 3 angles"),
    (lambda: ClikSettings("damped"), "damping must be > 0 m exactly when inverse is 'damped'"),
    (lambda: ClikSettings("inverse_of_choice"), "inverse must be one of pseudo_inverse, damped, transpose"),
    (lambda: ClikSettings(gain=-1.0), "gain must be a finite number > 0"),
    (lambda: closed_loop_inverse_kinematics(ARM, CIRCLE, Q0, 3.2e4, step=1e-3), "more than 1,000,000"),
])  # fmt: skip
def test_bad_settings_are_refused_naming_them(call, fragment):
    with pytest.raises(ValueError, match=None) as caught:
        call()
    assert fragment in str(caught.value)
