"""`rrarm derive` and `rrarm export` from the command line."""

import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest
from helpers import rrarm_cli

import rrarm

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_derive_prints_every_quantity_symbolically():
    proc = rrarm_cli("derive")
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    for title in ("alpha =", "beta = l1*m2*r2", "delta = Iz2 + m2*r2**2", "B(q)", "C(q, q')", "N(q)", "p(q)",
                  "J(q)", "J'(q, q')"):  # fmt: skip
        assert title in out, title
    assert "[2,2] = Iz2 + m2*r2**2" in out


@pytest.mark.slow
def test_derive_latex_with_the_exercise_numbers():
    proc = rrarm_cli("derive", "--latex", "--substitute")
    assert proc.returncode == 0, proc.stderr
    assert r"\[ \alpha = \frac{7}{2} \]" in proc.stdout
    assert r"\[ \beta = \frac{1}{2} \]" in proc.stdout
    assert r"\begin{bmatrix}" in proc.stdout and r"\dot{q}_{1}" in proc.stdout.replace(r"\dot{q}_1", r"\dot{q}_{1}")


def test_derive_substitutes_a_given_scenario(tmp_path):
    scenario = tmp_path / "heavy.toml"
    scenario.write_text('[arm]\nplane = "vertical"\nm2 = 2.0\n[initial]\nq_deg = [0, 90]\n')
    proc = rrarm_cli("derive", scenario, "--substitute")
    assert proc.returncode == 0, proc.stderr
    assert "beta = 1\n" in proc.stdout  # m2 l1 r2 = 2 * 1 * 0.5
    assert rrarm_cli("derive", scenario).returncode == 2  # a scenario without --substitute is a mistake


def test_derive_without_sympy_says_how_to_get_it():
    code = "import sys; sys.modules['sympy'] = None; from rrarm.cli import main; sys.exit(main(['derive']))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "pip install 'rrarm[symbolic]'" in proc.stderr and "Traceback" not in proc.stderr


def test_export_mjcf_to_a_file_loads_in_mujoco(tmp_path):
    out = tmp_path / "vertical.xml"
    proc = rrarm_cli("export", REPO / "scenarios" / "vertical.toml", "--format", "mjcf", "-o", out)
    assert proc.returncode == 0, proc.stderr
    model = mujoco.MjModel.from_xml_path(str(out))
    np.testing.assert_array_equal(model.opt.gravity, [0.0, -9.81, 0.0])
    assert model.nq == 2 and model.nu == 2
    assert [p.name for p in tmp_path.iterdir()] == ["vertical.xml"]


def test_export_urdf_to_stdout():
    proc = rrarm_cli("export", REPO / "scenarios" / "horizontal.toml", "--format", "urdf")
    assert proc.returncode == 0, proc.stderr
    robot = ET.fromstring(proc.stdout.split("\n", 1)[1])
    assert robot.get("name") == "horizontal"
    assert proc.stdout == rrarm.RRArm().to_urdf(name="horizontal")


def test_export_bad_input_exits_2(tmp_path):
    proc = rrarm_cli("export", tmp_path / "missing.toml", "--format", "mjcf")
    assert proc.returncode == 2 and "no such file" in proc.stderr
    zero = tmp_path / "zero.toml"
    zero.write_text("[arm]\niz1 = 0.0\n[initial]\nq_deg = [0, 90]\n")
    proc = rrarm_cli("export", zero, "--format", "mjcf", "-o", tmp_path / "zero.xml")
    assert proc.returncode == 2 and "iz1 must be > 0" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "zero.xml").exists()
    assert rrarm_cli("export", zero, "--format", "sdf").returncode == 2
