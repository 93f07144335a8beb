"""Both install modes give a working rrarm: `pip install .` (a wheel) and `pip install -e .` (editable).

Each installs the checkout into a fresh virtual environment (its dependencies borrowed from this one, so
nothing is downloaded) and runs the commands that need the shipped scenarios from outside the checkout.
`pip install -e .` then `rrarm demo` used to fail: the exercise's files existed only in a built wheel.
"""

import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

#: Builds the checkout into fresh environments (make test-all).
pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]


def fresh_environment(folder: Path) -> Path:
    """A new venv whose only packages are this environment's dependencies (via a .pth read last); its python."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(folder)], check=True, timeout=120)
    python = folder / "bin" / "python"
    site = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    # Read after the environment's own entries (and after an editable install's .pth): ours must not shadow it.
    (Path(site) / "zz_rrarm_test_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return python


def pip_install(python: Path, *args):
    proc = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
                           "--no-build-isolation", *args], capture_output=True, text=True, timeout=600)  # fmt: skip
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("mode", ["wheel", "editable"])
def test_both_install_modes_find_the_shipped_scenarios(tmp_path, mode):
    python = fresh_environment(tmp_path / "venv")
    pip_install(python, *(["-e"] if mode == "editable" else []), str(REPO))
    where = subprocess.run([str(python), "-c", "import rrarm, rrarm.config.shipped as s; print(rrarm.__file__); "
                                                "print(s.shipped_scenarios_folder())"],
                           capture_output=True, text=True, cwd=tmp_path, check=True).stdout.split()  # fmt: skip
    package, scenarios = Path(where[0]), Path(where[1])
    if mode == "editable":
        assert package.is_relative_to(REPO / "src") and scenarios == REPO / "scenarios"
    else:
        assert package.is_relative_to(tmp_path / "venv") and scenarios.is_relative_to(tmp_path / "venv")
    rrarm_command = tmp_path / "venv" / "bin" / "rrarm"
    env = {**os.environ, "PYTHONPATH": ""}
    if mode == "editable":  # the command that failed (make demo runs the wheel's, tests/test_cli.py the same)
        demo = subprocess.run([str(rrarm_command), "demo", "--out", str(tmp_path / "demo"), "--no-animation"],
                              capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)  # fmt: skip
        assert demo.returncode == 0, demo.stderr
        assert "horizontal: PASS" in demo.stdout and "vertical: PASS" in demo.stdout
    explore = subprocess.run([str(rrarm_command), "explore", "--no-browser", "--out", str(tmp_path / "x.html")],
                             capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)  # fmt: skip
    assert explore.returncode == 0, explore.stderr
    assert (tmp_path / "x.html").stat().st_size > 10_000
