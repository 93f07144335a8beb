"""src/ is as the formatter writes it, configured in pyproject.toml rather than skipped line by line."""

import pathlib
import shutil
import subprocess
import sys

SRC = pathlib.Path(__file__).resolve().parents[1] / "src"


def _ruff() -> str:
    # The test extras install ruff beside this interpreter; PATH may not hold the venv's bin.
    beside = pathlib.Path(sys.executable).with_name("ruff")
    return str(beside) if beside.exists() else (shutil.which("ruff") or "ruff")


def test_src_is_formatted():
    done = subprocess.run([_ruff(), "format", "--check", str(SRC)], capture_output=True, text=True)
    assert done.returncode == 0, f"run `make format`:\n{done.stdout}{done.stderr}"


def test_no_line_of_src_skips_the_formatter():
    skipping = [f"{p.relative_to(SRC)}:{n}" for p in sorted(SRC.rglob("*.py"))
                for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
                if "fmt: skip" in line or "fmt: off" in line]
    assert not skipping, f"configure the formatter instead of skipping lines: {skipping[:5]}"
