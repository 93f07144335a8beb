"""The command line end to end: files written, verdicts, exit codes, bad input, atomic output."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import pytest
from helpers import SHORT_SCENARIO, rrarm_cli, rrarm_subprocess
from PIL import Image

import rrarm
from rrarm.sim.result import CSV_COLUMNS

REPO = Path(__file__).resolve().parents[1]
FIGURES = ["tip_path", "tip_coordinates", "tracking_error", "joint_angles", "joint_rates", "joint_torques",
           "jacobian_determinant"]  # fmt: skip

SHORT = SHORT_SCENARIO


def write(tmp_path, text, name="case.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_run_writes_every_file(tmp_path):
    scenario = write(tmp_path, SHORT)
    out = tmp_path / "result"
    proc = rrarm_cli("run", scenario, "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert "short: PASS" in proc.stdout and str(out) in proc.stdout
    expected = {"timeseries.csv", "metrics.json", "animation.mp4", "animation.gif", "report.html",
                "timeseries.columns.json", "result.npz", "scenario.toml", "provenance.json"} | {
        f + ".png" for f in FIGURES
    }  # fmt: skip
    assert {p.name for p in out.iterdir()} == expected
    # No temporary folders are left beside the result.
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []

    with open(out / "timeseries.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert tuple(rows[0]) == CSV_COLUMNS
    assert len(rows) == 1 + 251  # 100 Hz over 2.5 s, both ends included
    data = rrarm.SimulationResult.read_csv(out / "timeseries.csv")
    assert data["t"][-1] == 2.5
    assert data["ex"][0] == pytest.approx(0.5) and data["ey"][0] == pytest.approx(1.0)

    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["verdict"] == "PASS" and metrics["failed_checks"] == []
    assert {c["name"] for c in metrics["checks"]} == {
        "completed", "matches_error_dynamics", "settles", "final_error", "steady_state_rms", "clear_of_singularity"
    }  # fmt: skip
    m = metrics["metrics"]
    assert m["natural_frequency_rad_s"] == [5.0, 5.0] and m["damping_ratio"] == [1.0, 1.0]
    assert m["max_deviation_from_closed_form_m"] < 1e-8
    assert abs(m["measured_settling_time_s"] - m["predicted_settling_time_s"]) < 1e-3
    assert metrics["scenario"]["arm"]["g"] == 9.81

    for name in FIGURES:
        with Image.open(out / f"{name}.png") as im:
            assert im.width >= 600 and im.height >= 400
    # Real time: 2.5 s at 10 fps is 25 frames lasting exactly 2.5 s.
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(out / "animation.mp4")
    assert frames == 25 and seconds == pytest.approx(2.5, abs=1e-6)
    with Image.open(out / "animation.gif") as gif:
        assert gif.n_frames == 25 and gif.size == (320, 320)
        assert gif.info["duration"] == 100  # ms per frame


@pytest.mark.slow  # the fast tier: test_records.py's Monte Carlo, test_run_writes_every_file's animations
def test_format_and_no_animation_options(tmp_path):
    scenario = write(tmp_path, SHORT)
    assert rrarm_cli("run", scenario, "--out", tmp_path / "gif", "--format", "gif").returncode == 0
    assert (tmp_path / "gif" / "animation.gif").exists() and not (tmp_path / "gif" / "animation.mp4").exists()
    assert rrarm_cli("run", scenario, "--out", tmp_path / "none", "--no-animation").returncode == 0
    assert not list((tmp_path / "none").glob("animation.*"))
    assert (tmp_path / "none" / "metrics.json").exists()


def test_default_output_folder_is_named_after_the_scenario(tmp_path):
    scenario = write(tmp_path, SHORT)
    assert rrarm_cli("run", scenario, "--no-animation", cwd=tmp_path).returncode == 0
    assert (tmp_path / "out" / "short" / "metrics.json").exists()


@pytest.mark.parametrize(
    "text, message",
    [
        (SHORT.replace("[arm]", "[arm]\nmass1 = 1.0"), r"[arm].mass1: unknown key"),
        (SHORT.replace("[arm]", "[arm]\nm1 = 'heavy'"), r"[arm].m1: must be a finite number"),
        (SHORT.replace("q_deg = [-60.0, 120.0]", ""), r"[initial]: missing value"),
        (SHORT.replace("[arm]", "[arm]\nm2 = -1.0"), r"[arm].m2: m2 must be > 0 kg"),
        (SHORT + "[reference]\ncenter = [1.5, 1.0]\n", r"circle leaves the reachable workspace"),
        (SHORT + "[reference]\ncenter = [0.0, 0.0]\nradius = 2.0\n", r"circle passes through or too near a singularity"),
        (SHORT.replace("duration = 2.5", "duration = 0"), r"[simulation].duration: duration must be a finite number > 0 s"),
        (SHORT.replace("duration = 2.5", "duration = -1.0"), r"[simulation].duration"),
        ("this is = = not toml", "not valid TOML"),
    ],
    ids=["unknown-key", "wrong-type", "missing-value", "non-physical", "outside-workspace", "through-singularity",
         "zero-duration", "negative-duration", "syntax"],  # fmt: skip
)
def test_bad_scenarios_exit_2_with_one_line_and_write_nothing(tmp_path, text, message):
    scenario = write(tmp_path, text)
    out = tmp_path / "result"
    out.mkdir()
    (out / "earlier.txt").write_text("an earlier result")
    proc = rrarm_cli("run", scenario, "--out", out)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rrarm: error: ") and message in lines[0], proc.stderr
    assert proc.stdout == ""
    assert [p.name for p in out.iterdir()] == ["earlier.txt"]
    assert (out / "earlier.txt").read_text() == "an earlier result"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml", "result"]


def test_an_output_path_that_is_a_file_is_refused_and_kept(tmp_path):
    precious = tmp_path / "notes.txt"
    precious.write_text("keep me")
    proc = rrarm_cli("run", write(tmp_path, SHORT), "--out", precious, "--no-animation")
    assert proc.returncode == 2 and "exists and is not a folder" in proc.stderr
    assert precious.read_text() == "keep me"
    from rrarm.io.atomic import atomic_directory

    with pytest.raises(NotADirectoryError):
        with atomic_directory(precious):
            pass
    assert precious.read_text() == "keep me"


def test_missing_scenario_file_and_bad_arguments_exit_2(tmp_path):
    proc = rrarm_cli("run", tmp_path / "nope.toml")
    assert proc.returncode == 2 and "no such file" in proc.stderr and "Traceback" not in proc.stderr
    proc = rrarm_cli("run", write(tmp_path, SHORT), "--format", "avi")
    assert proc.returncode == 2 and "invalid choice" in proc.stderr


def test_a_run_stopped_at_a_singularity_writes_its_partial_results_and_fails(tmp_path):
    text = SHORT + '[reference]\ncenter = [0.0, 0.0]\nradius = 1.9\nomega = 0.5\n[controller]\nkp = 100.0\nkd = 2.0\n'
    out = tmp_path / "singular"
    proc = rrarm_cli("run", write(tmp_path, text), "--out", out)
    assert proc.returncode == 1, proc.stderr
    assert "FAIL" in proc.stdout and "stopped at t = " in proc.stdout
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["verdict"] == "FAIL" and "completed" in metrics["failed_checks"]
    assert metrics["simulation"]["status"] == "singularity"
    assert (out / "animation.mp4").exists() and (out / "timeseries.csv").exists()


def test_a_failing_write_leaves_the_earlier_result_intact(tmp_path, monkeypatch):
    import rrarm.io.folders
    from rrarm.io.folders import write_run

    run = rrarm.run_scenario(rrarm.parse_scenario(__import__("tomllib").loads(SHORT)))
    out = tmp_path / "result"
    write_run(run, out, animation_formats=())
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def broken(*args, **kwargs):
        raise RuntimeError("encoder exploded")

    monkeypatch.setattr(rrarm.io.folders, "render_animation", broken)
    with pytest.raises(RuntimeError, match="encoder exploded"):
        write_run(run, out, animation_formats=("mp4",))
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result"]


def test_help_describes_every_command():
    top = rrarm_cli("--help")
    assert top.returncode == 0 and "demo" in top.stdout and "run" in top.stdout
    run = rrarm_cli("run", "--help")
    assert run.returncode == 0
    for word in ("[arm]", "[initial]", "[reference]", "[controller]", "--no-animation", "--format", "Exit status"):
        assert word in run.stdout, word
    demo = rrarm_cli("demo", "--help")
    assert demo.returncode == 0 and "--out" in demo.stdout


def test_console_script_and_python_m_agree():
    script = Path(sys.executable).with_name("rrarm")
    proc = subprocess.run([str(script), "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip() == f"rrarm {rrarm.__version__}"
    assert rrarm_subprocess("--version").stdout == proc.stdout == rrarm_cli("--version").stdout


@pytest.mark.slow
def test_demo_solves_both_cases(demo_run):
    proc, out = demo_run
    assert proc.returncode == 0, proc.stderr
    assert "horizontal: PASS" in proc.stdout and "vertical: PASS" in proc.stdout
    for case, g in (("horizontal", 0.0), ("vertical", 9.81)):
        folder = out / case
        metrics = json.loads((folder / "metrics.json").read_text())
        assert metrics["verdict"] == "PASS"
        assert metrics["scenario"]["arm"]["g"] == g
        assert metrics["metrics"]["max_deviation_from_closed_form_m"] < 1e-8
        frames, seconds = imageio_ffmpeg.count_frames_and_secs(folder / "animation.mp4")
        assert frames == 250 and seconds == pytest.approx(10.0, abs=1e-6)
        for name in FIGURES:
            assert (folder / f"{name}.png").stat().st_size > 10_000
        assert len((folder / "timeseries.csv").read_text().splitlines()) == 1002
        assert (folder / "report.html").stat().st_size > 100_000
    assert (out / "index.html").exists()


def test_every_subcommand_states_its_exit_statuses():
    from rrarm.cli import build_parser

    parser = build_parser()
    subparsers = next(a for a in parser._actions if a.dest == "command")
    for name, sub in subparsers.choices.items():
        assert "Exit status" in " ".join(sub.format_help().split()), name


def test_exceptions_map_to_exit_statuses_in_one_place(tmp_path):
    from rrarm.cli import EXIT_STATUSES, BadInput, WriteFailed

    assert dict(EXIT_STATUSES)[BadInput] == 2 and dict(EXIT_STATUSES)[WriteFailed] == 1
    source = "".join(path.read_text() for path in (Path(rrarm.__file__).parent / "cli").glob("*.py"))
    # Handlers raise; only main prints an error and picks the status.
    assert source.count('print(f"rrarm: error: {exc}"') == 1
    # A write that fails is exit 1 with one line, no traceback: a folder where the schema file should go.
    (tmp_path / "taken").mkdir()
    result = rrarm_cli("schema", "-o", tmp_path / "taken")
    assert result.returncode == 1 and "Traceback" not in result.stderr and result.stderr.count("\n") == 1


def test_a_reader_that_stops_reading_does_not_turn_a_run_into_an_internal_error(tmp_path):
    # `rrarm run ... | head -1`: the pipe closes before the summary is printed; the run still writes its folder
    # and its exit status is its verdict's, with nothing on standard error but the progress.
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT_SCENARIO)
    process = subprocess.Popen(
        [sys.executable, "-m", "rrarm", "run", scenario, "--out", tmp_path / "out", "--no-animation"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    process.stdout.close()  # the reader is gone before the first line
    with process.stderr:
        stderr = process.stderr.read()
    assert process.wait(timeout=120) in (0, 1), stderr
    assert "internal error" not in stderr and "Traceback" not in stderr and "BrokenPipe" not in stderr, stderr
    assert (tmp_path / "out" / "metrics.json").exists()


def test_the_console_script_returns_mains_status_and_freezes_what_is_left(monkeypatch):
    """``rrarm`` (and ``python -m rrarm``) is :func:`rrarm.cli.command`: the status of :func:`rrarm.cli.main`, with
    the objects left frozen out of the exit's garbage collection (the exit's 1.3 s after a sweep)."""
    import gc

    import rrarm.cli as cli

    frozen = []
    monkeypatch.setattr(cli, "main", lambda: 7)
    monkeypatch.setattr(gc, "freeze", lambda: frozen.append(True))
    assert cli.command() == 7 and frozen == [True]
    assert "sys.exit(command())" in (REPO / "src" / "rrarm" / "__main__.py").read_text()
