"""Scenario files: the shipped exercise, units, gains, and one clear error per kind of mistake."""

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import rrarm
from rrarm.config.shipped import exercise_scenario_path

REPO = Path(__file__).resolve().parents[1]


def minimal(**sections):
    data = {"initial": {"q_deg": [-60.0, 120.0]}}
    for key, value in sections.items():
        data[key] = value
    return data


@pytest.mark.parametrize("name, g", [("horizontal", 0.0), ("vertical", 9.81)])
def test_shipped_scenarios_are_the_exercise(name, g):
    s = rrarm.load_scenario(REPO / "scenarios" / f"{name}.toml")
    assert s.name == name and s.plane == name
    assert s.arm == rrarm.RRArm(g=g)
    np.testing.assert_allclose(s.q0, [-math.pi / 3, 2 * math.pi / 3], rtol=1e-15)
    assert s.qd0 == (0.0, 0.0)
    assert s.reference == rrarm.Circle(center=(1.0, 1.0), radius=0.5, omega=1.0)
    assert s.kp == (25.0, 25.0) and s.kd == (10.0, 10.0)
    assert s.simulation.duration == 10.0 and s.simulation.output_rate == 100.0
    assert s.verification.tolerance == 1e-3 and s.verification.accuracy == 1e-8


@pytest.mark.parametrize("name", ["horizontal", "vertical"])
def test_the_installed_package_ships_the_same_scenario_files(name):
    shipped = exercise_scenario_path(name).read_text()
    assert shipped == (REPO / "scenarios" / f"{name}.toml").read_text()


def test_an_empty_scenario_takes_the_exercise_defaults():
    s = rrarm.parse_scenario(minimal())
    assert s.arm == rrarm.RRArm() and s.plane == "horizontal"
    assert s.reference == rrarm.Circle()
    assert s.kp == (25.0, 25.0) and s.kd == (10.0, 10.0)


def test_vertical_plane_defaults_to_standard_gravity():
    assert rrarm.parse_scenario(minimal(arm={"plane": "vertical"})).arm.g == rrarm.STANDARD_GRAVITY


def test_degrees_and_radians_agree():
    deg = rrarm.parse_scenario({"initial": {"q_deg": [-60, 120], "qd_deg_s": [90, -45]}})
    rad = rrarm.parse_scenario({"initial": {"q_rad": [-math.pi / 3, 2 * math.pi / 3], "qd_rad_s": [math.pi / 2, -math.pi / 4]}})
    np.testing.assert_allclose(deg.q0, rad.q0, rtol=1e-15)
    np.testing.assert_allclose(deg.qd0, rad.qd0, rtol=1e-15)
    a = rrarm.parse_scenario(minimal(reference={"phase_deg": 90.0, "direction": "clockwise"}))
    assert a.reference.phase == pytest.approx(math.pi / 2) and a.reference.clockwise


def test_gains_as_kp_kd_or_as_natural_frequency_and_damping():
    by_design = rrarm.parse_scenario(minimal(controller={"wn": [4.0, 7.0], "zeta": [0.3, 1.5]}))
    by_gains = rrarm.parse_scenario(minimal(controller={"kp": [16.0, 49.0], "kd": [2.4, 21.0]}))
    assert by_design.kp == pytest.approx(by_gains.kp) and by_design.kd == pytest.approx(by_gains.kd)
    scalar = rrarm.parse_scenario(minimal(controller={"kp": 36, "kd": 12}))
    assert scalar.kp == (36.0, 36.0) and scalar.kd == (12.0, 12.0)


BAD = [
    ({"arm": {"mass1": 1.0}}, r"\[arm\]\.mass1: unknown key; allowed keys: plane, g, l1"),
    ({"arm": {"m1": "heavy"}}, r"\[arm\]\.m1: must be a finite number \(kg\), got 'heavy'"),
    ({"arm": {"m1": -1.0}}, r"\[arm\]\.m1: m1 must be > 0 kg"),
    ({"arm": {"r2": 1.5}}, r"\[arm\]\.r2: r2 must lie on the link"),
    ({"arm": {"iz1": -0.5}}, r"\[arm\]\.iz1: iz1 must be >= 0"),
    ({"arm": {"plane": "diagonal"}}, r"\[arm\]\.plane: must be one of 'horizontal', 'vertical'"),
    ({"arm": {"g": 9.81}}, r"\[arm\]\.g: gravity acts only in the vertical plane"),
    ({"reference": {"center": [1.5, 1.0]}}, r"\[reference\]: circle leaves the reachable workspace"),
    ({"reference": {"center": [0.0, 0.0], "radius": 2.0}}, r"\[reference\]: circle passes through or too near a singularity"),
    ({"reference": {"radius": 0.0}}, r"\[reference\]\.radius: radius must be a finite number > 0 m"),
    ({"reference": {"type": "square"}}, r"\[reference\]\.type: must be one of 'circle'"),
    ({"reference": {"center": [1.0]}}, r"\[reference\]\.center: must be a list of two numbers"),
    ({"controller": {"kp": [25.0, 25.0]}}, r"\[controller\]: missing value: kp is given, so give kd too"),
    ({"controller": {"kp": 25.0, "kd": 10.0, "wn": 5.0}}, r"\[controller\]\.kp: give either kp and kd, or wn and zeta"),
    ({"controller": {"wn": -5.0}}, r"\[controller\]\.wn: must be > 0"),
    ({"controller": {"kp": [25.0, 0.0], "kd": 10.0}}, r"\[controller\]\.kp: must be > 0"),
    ({"simulation": {"duration": 0.0}}, r"\[simulation\]\.duration: duration must be a finite number > 0 s"),
    ({"simulation": {"duration": -3.0}}, r"\[simulation\]\.duration: duration must be a finite number > 0 s"),
    ({"simulation": {"duration": True}}, r"\[simulation\]\.duration: must be a finite number"),
    ({"simulation": {"method": "Euler"}}, r"\[simulation\]\.method: must be one of 'DOP853'"),
    ({"verification": {"tolerance": 0}}, r"\[verification\]\.tolerance: tolerance must be"),
    ({"animation": {"fps": 2.5}}, r"\[animation\]\.fps: must be a whole number"),
    ({"animation": {"width_px": 641}}, r"\[animation\]\.width_px: width_px must be an even whole number"),
    ({"speling": 1}, r"speling: unknown key"),
    ({"arm": 3}, r"\[arm\]: must be a table"),
]


@pytest.mark.parametrize("sections, message", BAD, ids=[m.split(":")[0].replace("\\", "") for _, m in BAD])
def test_each_mistake_gets_a_message_naming_the_key(sections, message):
    with pytest.raises(rrarm.ScenarioError, match=message) as info:
        rrarm.parse_scenario(minimal(**sections), origin="case.toml")
    assert str(info.value).startswith("case.toml: ")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("sections, suggestion", [
    ({"simulation": {"duraton": 5.0}}, r"\[simulation\]\.duraton: unknown key \(did you mean 'duration'\?\); allowed keys"),
    ({"controler": {"wn": 5.0}}, r"controler: unknown key \(did you mean 'controller'\?\)"),
    ({"controller": {"type": "sliding_mod"}}, r"\[controller\]\.type: must be one of .*, got 'sliding_mod' \(did you "
                                             r"mean 'sliding_mode'\?\)"),
    ({"arm": {"plane": "vertcal"}}, r"\[arm\]\.plane: must be one of 'horizontal', 'vertical', got 'vertcal' \(did "
                                   r"you mean 'vertical'\?\)"),
])  # fmt: skip
def test_a_misspelt_key_type_or_choice_is_told_the_close_match(sections, suggestion):
    with pytest.raises(rrarm.ScenarioError, match=suggestion):
        rrarm.parse_scenario(minimal(**sections))


def test_a_word_close_to_nothing_gets_no_suggestion():
    with pytest.raises(rrarm.ScenarioError) as info:
        rrarm.parse_scenario(minimal(simulation={"zzzzzz": 1.0}))
    assert "did you mean" not in str(info.value)


@pytest.mark.parametrize("elbow", ["up", "down"])
def test_the_start_can_be_the_tips_position_or_the_references_start(elbow):
    arm = rrarm.RRArm(l1=1.2, l2=0.7)
    data = {"arm": {"l1": 1.2, "l2": 0.7}, "reference": {"type": "point", "point": [1.1, 0.9]}}
    by_tip = rrarm.parse_scenario({**data, "initial": {"tip": [0.9, 0.4], "elbow": elbow}})
    np.testing.assert_allclose(arm.tip_position(np.asarray(by_tip.q0)), [0.9, 0.4], atol=1e-12)
    assert (by_tip.q0[1] > 0) == (elbow == "up")  # the branch asked for
    on_reference = rrarm.parse_scenario({**data, "initial": {"on_reference": True, "elbow": elbow}})
    np.testing.assert_allclose(arm.tip_position(np.asarray(on_reference.q0)), [1.1, 0.9], atol=1e-12)
    # The exercise's circle starts at (1.5, 1.0) m: a run from there starts with no position error (the tip at
    # rest, the reference moving at 0.5 m/s, so the error then grows to 3.7 cm before the law closes it).
    run = rrarm.run_scenario(rrarm.parse_scenario({"initial": {"on_reference": True},
                                                   "simulation": {"duration": 0.5}}))  # fmt: skip
    assert run.result.error_norm[0] < 1e-12 and 0.03 < np.max(run.result.error_norm) < 0.04


@pytest.mark.parametrize("initial, message", [
    ({"tip": [2.5, 0.0]}, r"\[initial\]\.tip: the tip \(2\.5, 0\) m is 2\.5 m from the base, outside the arm's reach "
                          r"\[0, 2\] m"),
    ({"tip": [1.0, 1.0], "q_deg": [0.0, 90.0]}, r"\[initial\]\.(q_deg|tip): give only one of q_deg, q_rad, tip, "
                                               r"on_reference"),
    ({"q_deg": [0.0, 90.0], "elbow": "down"}, r"\[initial\]\.elbow: is the branch of tip or on_reference; q_deg gives"),
    ({"on_reference": False}, r"\[initial\]\.on_reference: must be true where given"),
    ({"tip": [2.0, 0.0]}, r"\[initial\]\.tip: the initial configuration is singular .* stretches or folds the arm"),
])  # fmt: skip
def test_a_start_by_the_tip_is_refused_naming_the_key(initial, message):
    with pytest.raises(rrarm.ScenarioError, match=message):
        rrarm.parse_scenario({"initial": initial, "reference": {"type": "point", "point": [1.0, 1.0]}})


def test_initial_state_is_required_and_checked():
    with pytest.raises(rrarm.ScenarioError, match=r"missing value: \[initial\]"):
        rrarm.parse_scenario({})
    with pytest.raises(rrarm.ScenarioError, match=r"\[initial\]: missing value: give q_deg or q_rad or tip or on_"):
        rrarm.parse_scenario({"initial": {}})
    with pytest.raises(rrarm.ScenarioError, match=r"\[initial\]\.q_rad: give only one of q_deg, q_rad"):
        rrarm.parse_scenario({"initial": {"q_deg": [0, 90], "q_rad": [0, 1.5]}})
    with pytest.raises(rrarm.ScenarioError, match=r"\[initial\]\.q_deg: the initial configuration is singular"):
        rrarm.parse_scenario({"initial": {"q_deg": [30.0, 0.0]}})
    with pytest.raises(rrarm.ScenarioError, match=r"\[initial\]\.q_deg: must be a list of two numbers"):
        rrarm.parse_scenario({"initial": {"q_deg": [1, 2, 3]}})


def test_file_errors(tmp_path):
    with pytest.raises(rrarm.ScenarioError, match="no such file"):
        rrarm.load_scenario(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[arm\nl1 = 1\n")
    with pytest.raises(rrarm.ScenarioError, match="not valid TOML"):
        rrarm.load_scenario(bad)


def test_every_documented_key_is_accepted():
    # The format in the module docstring lists every key; a file using all of them must load.
    text = (REPO / "scenarios" / "horizontal.toml").read_text()
    data = tomllib.loads(text)
    data["simulation"].update(rtol=1e-10, atol=1e-12, method="DOP853", singularity_threshold=0.02)
    data["verification"].update(settling_margin=0.1, steady_state_window=4.0)
    data["animation"] = {"fps": 20, "speed": 2.0, "width_px": 480, "height_px": 400, "trace": False}
    s = rrarm.parse_scenario(data)
    assert s.animation.fps == 20 and not s.animation.trace and s.simulation.singularity_threshold == 0.02
