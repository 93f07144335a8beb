"""The README's examples run, and its scenario block is a valid scenario."""

import re
import tomllib
from pathlib import Path

import rrarm

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def blocks(language):
    return re.findall(rf"```{language}\n(.*?)```", README, flags=re.S)


def test_library_example_runs(capsys):
    (code,) = blocks("python")
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "True reached t = 10 s"
    assert out[1].startswith("PASS ")


def test_scenario_block_is_the_vertical_exercise():
    (text,) = blocks("toml")
    s = rrarm.parse_scenario(tomllib.loads(text))
    shipped = rrarm.load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "vertical.toml")
    assert s.arm == shipped.arm and s.q0 == shipped.q0 and s.reference == shipped.reference
    assert (s.kp, s.kd) == (shipped.kp, shipped.kd)
    assert s.simulation == shipped.simulation and s.verification == shipped.verification
