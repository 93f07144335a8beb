"""The planar arm of n links (rrarm.PlanarArm) against the two-link closed forms, MuJoCo, Pinocchio and SymPy.

One formulation (closed-form sums over the links, rrarm/model/planar.py) for 2 to 7 links: for two it is the
exercise's arm to 1e-12; for 3, 5 and 7 random arms its B, C q' + N, q'', p, J and J' q' are MuJoCo's and
Pinocchio's, from the exported MJCF and URDF, at random states; its three-link B, C, N, p, J, J' are a SymPy
Euler-Lagrange derivation's; B' - 2C is skew-symmetric.
"""

import numpy as np
import pytest
from helpers import REPO, rrarm_cli

import rrarm
from rrarm.config.scenario import load_arm
from rrarm.model.planar import Link, PlanarArm, preset


def random_arm(rng, n: int, *, g: float = 9.81, friction: bool = False) -> PlanarArm:
    links = []
    for _ in range(n):
        length = rng.uniform(0.3, 1.2)
        links.append(Link(length, rng.uniform(0.0, length), rng.uniform(0.2, 3.0), rng.uniform(0.01, 0.5),
                          *(rng.uniform(0.0, 0.5, 2) if friction else (0.0, 0.0))))  # fmt: skip
    return PlanarArm(tuple(links), g=g)


def test_two_links_are_the_exercises_closed_forms_to_1e_12():
    rng = np.random.default_rng(4)
    for _ in range(5):
        arm = rrarm.RRArm(l1=rng.uniform(0.5, 1.5), l2=rng.uniform(0.5, 1.5), r1=0.3, r2=0.4, m1=rng.uniform(0.5, 2),
                          m2=rng.uniform(0.5, 2), iz1=0.2, iz2=0.3, g=9.81, fv1=0.1, fc2=0.2)  # fmt: skip
        planar = PlanarArm.from_two_link(arm)
        assert planar.two_link() == arm
        q, qd, tau = rng.normal(size=(3, 40, 2))
        for name, args in (("tip_position", (q,)), ("jacobian", (q,)), ("jacobian_dot", (q, qd)),
                           ("mass_matrix", (q,)), ("coriolis_matrix", (q, qd)), ("gravity_torque", (q,)),
                           ("friction_torque", (qd,)), ("bias_torque", (q, qd)), ("inverse_dynamics", (q, qd, tau)),
                           ("forward_dynamics", (q, qd, tau)), ("kinetic_energy", (q, qd)),
                           ("potential_energy", (q,))):  # fmt: skip
            assert np.max(np.abs(getattr(planar, name)(*args) - getattr(arm, name)(*args))) < 1e-12, name
        jd_qd = np.einsum("...ij,...j->...i", arm.jacobian_dot(q, qd), qd)
        assert np.max(np.abs(planar.jacobian_dot_times_qd(q, qd) - jd_qd)) < 1e-12
        joints = planar.joint_positions(q)
        assert np.array_equal(joints[:, 0], np.zeros((40, 2)))
        assert np.max(np.abs(joints[:, 1] - arm.elbow_position(q))) < 1e-15
        assert np.max(np.abs(joints[:, 2] - arm.tip_position(q))) < 1e-15


@pytest.mark.parametrize("n", [3, 5, 7])
def test_the_n_link_model_is_mujocos_and_pinocchios(n):
    from rrarm.model.engines import MujocoArm, PinocchioArm, worst_differences

    rng = np.random.default_rng(n)
    arm = random_arm(rng, n)
    bounds = {"qdd": 1e-9, "B": 1e-12, "bias": 1e-11, "p": 1e-13, "J": 1e-13, "Jd_qd": 1e-11}
    for engine in (MujocoArm(arm), PinocchioArm(arm)):
        worst = worst_differences(engine, arm, rng, 200)
        assert all(worst[k] < bounds[k] for k in bounds), (type(engine).__name__, worst)


@pytest.mark.parametrize("n", [3, 6])
def test_b_dot_minus_two_c_is_skew_symmetric_and_the_energy_is_conserved(n):
    rng = np.random.default_rng(10 + n)
    arm = random_arm(rng, n)
    q, qd = rng.uniform(-np.pi, np.pi, (20, n)), rng.uniform(-3, 3, (20, n))
    b_dot = np.einsum("...jkl,...l->...jk", arm.mass_matrix_derivatives(q), qd)
    n_matrix = b_dot - 2.0 * arm.coriolis_matrix(q, qd)
    assert np.max(np.abs(n_matrix + np.swapaxes(n_matrix, -1, -2))) < 1e-12
    # dB/dq against central differences of B
    h = 1e-6
    for j in range(n):
        step = np.zeros(n)
        step[j] = h
        numeric = (arm.mass_matrix(q + step) - arm.mass_matrix(q - step)) / (2 * h)
        assert np.max(np.abs(numeric - arm.mass_matrix_derivatives(q)[..., j])) < 1e-7
    # Unforced and frictionless, T + U stays what it was (a fine RK4).
    state = np.concatenate([q[0], qd[0]])

    def rate(y):
        return np.concatenate([y[n:], arm.forward_dynamics(y[:n], y[n:], np.zeros(n))])

    energy = arm.kinetic_energy(state[:n], state[n:]) + arm.potential_energy(state[:n])
    dt = 1e-4
    for _ in range(2000):
        k1 = rate(state)
        k2 = rate(state + dt / 2 * k1)
        k3 = rate(state + dt / 2 * k2)
        k4 = rate(state + dt * k3)
        state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    after = arm.kinetic_energy(state[:n], state[n:]) + arm.potential_energy(state[:n])
    assert abs(after - energy) < 1e-8 * max(1.0, abs(energy))


@pytest.mark.slow
def test_three_links_are_the_sympy_euler_lagrange_derivation():
    from rrarm.model.symbolic_planar import derive_planar

    model = derive_planar(3)
    rng = np.random.default_rng(3)
    arm = random_arm(rng, 3)
    parameters = [[getattr(link, field) for link in arm.links] for field in ("length", "com", "mass", "inertia")]
    functions = {name: model.lambdify(name) for name in model.matrices()}
    for _ in range(100):
        q, qd = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-5, 5, 3)
        ours = {"B": arm.mass_matrix(q), "C": arm.coriolis_matrix(q, qd), "N": arm.gravity_torque(q),
                "p": arm.tip_position(q), "J": arm.jacobian(q), "Jd": arm.jacobian_dot(q, qd)}  # fmt: skip
        for name, function in functions.items():
            theirs = np.asarray(function(q, qd, *parameters, arm.g), dtype=float).reshape(np.shape(ours[name]))
            assert np.max(np.abs(theirs - ours[name])) < 1e-12 * max(1.0, np.max(np.abs(theirs))), name


def test_the_presets_and_the_refusals_name_the_field():
    arm = preset("siciliano_3r", g=9.81)
    assert (arm.n, arm.reach, arm.g) == (3, 1.5, 9.81)
    assert preset("exercise").two_link() == rrarm.RRArm()
    with pytest.raises(ValueError, match=r"links must be 2 to 7 links, got 8"):
        PlanarArm(arm.links * 2 + arm.links[:2])
    with pytest.raises(ValueError, match=r"links\[1\]\.com must lie on the link"):
        PlanarArm((arm.links[0], {"length": 0.5, "com": 0.7, "mass": 1.0, "inertia": 0.1}))
    with pytest.raises(ValueError, match=r"links\[0\]\.length must be > 0 m"):
        PlanarArm(({"length": 0.0, "com": 0.0, "mass": 1.0, "inertia": 0.1}, arm.links[1]))
    with pytest.raises(ValueError, match=r"joint_limits\[1\] must be finite with low < high"):
        PlanarArm(arm.links, joint_limits=((-1.0, 1.0), (1.0, -1.0), (-1.0, 1.0)))
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 3\)"):
        arm.tip_position([0.0, 0.0])


LINK = 'length = {length}\ncom = {com}\nmass = 1.0\ninertia = 0.02\n'


def _links_file(tmp_path, lengths, extra="", limits=None):
    """A scenario of links of ``lengths`` [m]; ``limits`` (low, high) [deg] per link, or None for none."""
    links = "".join(
        "[[arm.links]]\n" + LINK.format(length=l, com=l / 2)
        + ("" if limits is None or limits[i] is None else f"limits_deg = {list(limits[i])}\n")
        for i, l in enumerate(lengths)
    )  # fmt: skip
    path = tmp_path / "arm.toml"
    path.write_text(f'name = "arm"\n[arm]\nplane = "vertical"\n{extra}{links}[initial]\nq_deg = [-60.0, 120.0]\n')
    return path


def test_two_links_given_as_links_are_the_two_link_arm(tmp_path):
    scenario = rrarm.load_scenario(_links_file(tmp_path, [1.0, 1.0]))
    assert scenario.plant == rrarm.RRArm(iz1=0.02, iz2=0.02, g=9.81)


@pytest.mark.parametrize("lengths, extra, fragment", [
    ([0.5] * 3, "", "[initial].q_deg: must be a list of 3 numbers"),  # the arm runs: the start names its joints
    ([0.5], "", "[arm].links: an arm has 2 to 7 links, got 1"),
    ([0.5] * 8, "", "[arm].links: an arm has 2 to 7 links, got 8"),
    ([1.0, 1.0], "l1 = 1.0\n", "[arm].l1: the arm is given by links"),
    ([1.0, 1.0], 'preset = "exercise"\n', "[arm].links: give the arm as a preset or as [[arm.links]], not both"),
    ([1.0, -1.0], "", "[arm.links[1]].length: length must be > 0 m"),
    ([1.0, 1.0], None, "[arm].links: limits_deg: joint limits are checked on arms of 3 or more links; a "
                       "two-link arm's runs do not check them yet"),
])  # fmt: skip
def test_a_wrong_link_list_is_refused_in_one_line_naming_the_key(tmp_path, lengths, extra, fragment):
    # extra None: the two links with joint limits, which no two-link path checks (run refuses, export writes them)
    path = _links_file(tmp_path, lengths, extra or "", None if extra is not None else [(-170, 170)] * len(lengths))
    out = rrarm_cli("run", path, "--out", tmp_path / "out")
    assert out.returncode == 2 and fragment in out.stderr and out.stderr.count("\n") == 1, out.stderr
    assert not (tmp_path / "out").exists()


def test_an_arm_of_n_links_exports_to_mjcf_and_urdf_that_the_engines_load(tmp_path):
    import mujoco
    import pinocchio

    path = _links_file(tmp_path, [0.5, 0.4, 0.3, 0.2])
    for fmt in ("mjcf", "urdf"):
        out = rrarm_cli("export", path, "--format", fmt, "-o", tmp_path / f"arm.{fmt}")
        assert out.returncode == 0 and "4 links" in out.stdout, out.stderr
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "arm.mjcf"))
    assert (model.nq, model.nu) == (4, 4)
    robot = pinocchio.buildModelFromXML((tmp_path / "arm.urdf").read_text())
    assert (robot.nq, robot.nv) == (8, 4)
    shipped = rrarm_cli("export", REPO / "scenarios" / "vertical.toml", "--format", "mjcf")
    assert shipped.returncode == 0 and '<joint name="q2"' in shipped.stdout


def test_joint_limits_in_the_file_are_every_links_or_none_and_go_into_the_exports(tmp_path):
    import mujoco
    import pinocchio

    limits = [(-170.0, 170.0), (-150.0, 150.0), (-90.0, 120.0)]
    path = _links_file(tmp_path, [0.5, 0.5, 0.5], limits=limits)
    arm, _, _, _ = load_arm(path)
    np.testing.assert_allclose(arm.joint_limits, np.radians(limits), rtol=0, atol=1e-15)
    for fmt in ("mjcf", "urdf"):
        out = rrarm_cli("export", path, "--format", fmt, "-o", tmp_path / f"arm.{fmt}")
        assert out.returncode == 0 and "3 links, joint limits" in out.stdout, out.stderr
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "arm.mjcf"))
    np.testing.assert_allclose(model.jnt_range, np.radians(limits), rtol=0, atol=1e-12)
    assert model.jnt_limited.all()
    robot = pinocchio.buildModelFromXML((tmp_path / "arm.urdf").read_text())
    np.testing.assert_allclose(robot.lowerPositionLimit, np.radians(limits)[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(robot.upperPositionLimit, np.radians(limits)[:, 1], rtol=0, atol=1e-12)
    # Two links with limits: exported as the file gives them, not simulated without them.
    two = _links_file(tmp_path, [1.0, 1.0], limits=limits[:2])
    out = rrarm_cli("export", two, "--format", "urdf")
    assert out.returncode == 0 and out.stdout.count("<limit ") == 2, out.stderr


@pytest.mark.parametrize("limits, fragment", [
    ([(-90, 90), None, (-90, 90)], "[arm.links[1]]: give limits_deg in every link or in none: missing value"),
    ([None, (-90, 90), None], "[arm.links[1]].limits_deg: give limits_deg in every link or in none"),
    ([(-90, 90), (90, -90), (-90, 90)], "[arm.links[1]].limits_deg: must be [low, high] with low < high deg"),
    ([(-90, 90), (-90,), (-90, 90)], "[arm.links[1]].limits_deg"),
])  # fmt: skip
def test_wrong_joint_limits_are_refused_naming_the_link_and_nothing_is_written(tmp_path, limits, fragment):
    path = _links_file(tmp_path, [0.5, 0.5, 0.5], limits=limits)
    out = rrarm_cli("export", path, "--format", "mjcf", "-o", tmp_path / "arm.mjcf")
    assert out.returncode == 2 and fragment in out.stderr and out.stderr.count("\n") == 1, out.stderr
    assert not (tmp_path / "arm.mjcf").exists()


@pytest.mark.parametrize("n", [3, 5, 7])
def test_the_task_space_quantities_obey_their_theory_on_a_redundant_arm(n):
    # Khatib's dynamically consistent inverse and torque null space, Siciliano et al. sec. 3.5, 7.8.
    rng = np.random.default_rng(n)
    arm = random_arm(rng, n)
    q, qd = rng.uniform(-np.pi, np.pi, (50, n)), rng.uniform(-2.0, 2.0, (50, n))
    jac, b = arm.jacobian(q), arm.mass_matrix(q)
    jac_bar, null, lam = arm.dynamically_consistent_inverse(q), arm.null_space_projector(q), arm.task_inertia(q)
    np.testing.assert_allclose(jac @ jac_bar, np.broadcast_to(np.eye(2), (50, 2, 2)), atol=1e-9)
    np.testing.assert_allclose(null @ null, null, atol=1e-9)  # a projector
    b_inv_jt = np.linalg.solve(b, np.swapaxes(jac, -1, -2))
    leak = np.swapaxes(b_inv_jt, -1, -2) @ null  # J B^-1 (I - J^T J_bar^T) = 0
    assert np.max(np.abs(leak)) <= 1e-9 * np.max(np.abs(b_inv_jt))
    np.testing.assert_allclose(lam, np.swapaxes(lam, -1, -2), atol=1e-9)
    assert np.all(np.linalg.eigvalsh(lam) > 0.0)
    # A null-space torque leaves the tip's acceleration as it was, through the arm's own forward dynamics.
    tau, tau_0 = rng.normal(size=(50, n)), rng.normal(scale=10.0, size=(50, n))
    tip_acceleration = [
        np.einsum("...ij,...j->...i", jac, arm.forward_dynamics(q, qd, t)) + arm.jacobian_dot_times_qd(q, qd)
        for t in (tau, tau + np.einsum("...ij,...j->...i", null, tau_0))
    ]
    np.testing.assert_allclose(tip_acceleration[1], tip_acceleration[0], rtol=0, atol=1e-8)
    # J_bar p' is the least kinetic energy joint velocity for p', whose energy is p'^T Lambda p' / 2.
    p_dot = rng.normal(size=(50, 2))
    best = np.einsum("...ij,...j->...i", jac_bar, p_dot)
    np.testing.assert_allclose(arm.kinetic_energy(q, best), 0.5 * np.einsum("...i,...ij,...j->...", p_dot, lam, p_dot),
                               rtol=1e-9)  # fmt: skip
    self_motion = np.eye(n) - arm.pseudo_inverse(q) @ jac
    for _ in range(5):
        other = best + np.einsum("...ij,...j->...i", self_motion, rng.normal(size=(50, n)))
        np.testing.assert_allclose(np.einsum("...ij,...j->...i", jac, other), p_dot, atol=1e-9)
        assert np.all(arm.kinetic_energy(q, other) >= arm.kinetic_energy(q, best) - 1e-12)


def test_the_task_space_quantities_of_two_links_are_the_square_inverse():
    arm = preset("exercise")
    q = np.array([[-0.9, 1.7], [0.3, -2.2]])
    jac_inv = np.linalg.inv(arm.jacobian(q))
    np.testing.assert_allclose(arm.dynamically_consistent_inverse(q), jac_inv, rtol=1e-12)
    np.testing.assert_allclose(arm.pseudo_inverse(q), jac_inv, rtol=1e-12)
    np.testing.assert_allclose(arm.null_space_projector(q), 0.0, atol=1e-12)
    two = arm.two_link()
    square = np.swapaxes(jac_inv, -1, -2) @ two.mass_matrix(q) @ jac_inv
    np.testing.assert_allclose(arm.task_inertia(q), square, rtol=1e-11)


def test_the_damped_pseudo_inverse_is_the_damped_least_squares_solution():
    arm = preset("siciliano_3r")
    q = np.array([0.2, 0.0, 0.0])  # outstretched: J J^T singular
    damped = arm.pseudo_inverse(q, damping=0.1)
    jac = arm.jacobian(q)
    np.testing.assert_allclose(damped, np.linalg.solve(jac.T @ jac + 0.01 * np.eye(3), jac.T), atol=1e-12)
    np.testing.assert_allclose(arm.pseudo_inverse(q + 0.3), np.linalg.pinv(arm.jacobian(q + 0.3)), atol=1e-12)
    with pytest.raises(ValueError, match=r"damping must be a finite number >= 0 m"):
        arm.pseudo_inverse(q, damping=-1.0)
