"""Well-formed but extreme input is refused up front with an estimate, or stopped with a message; never a crash or a hang."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rrarm.sim.measured_rates import RATES_FILE_VARIABLE
from helpers import EXERCISE_Q0, rrarm_cli

import rrarm
from rrarm.io.atomic import PARTIAL_MARKER, atomic_directory, write_text_atomically

REPO = Path(__file__).resolve().parents[1]
VERTICAL = (REPO / "scenarios" / "vertical.toml").read_text()


def one_line_refusal(proc, *fragments):
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr
    for fragment in fragments:
        assert fragment in proc.stderr, proc.stderr


@pytest.mark.parametrize("edits, fragments", [
    ({"duration = 10.0": "duration = 1e9"}, ["[simulation].duration", "1e+11 output samples", "about 100 TB"]),
    ({"output_rate = 100.0": "output_rate = 1e9"}, ["[simulation].output_rate", "1e+10 output samples"]),
    ({"m1 = 1.0": "m1 = 1e308"}, ["[arm]", "dynamic parameters overflow", "(m1 r1 + m2 l1) g = inf"]),
    ({"duration = 10.0": "duration = 5e4", "output_rate = 100.0": "output_rate = 1.0"},
     ["[simulation].duration", "2.25e+07 integrator evaluations", "(about 2.19 h)"]),
])  # fmt: skip
def test_extreme_scenarios_are_refused_up_front_with_an_estimate(tmp_path, edits, fragments):
    # Each of these used to end in a MemoryError traceback or run past 90 s without end.
    text = VERTICAL
    for old, new in edits.items():
        text = text.replace(old, new)
    path = tmp_path / "extreme.toml"
    path.write_text(text)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "earlier.txt").write_text("kept")
    started = time.monotonic()
    proc = rrarm_cli("run", path, "--no-animation", "--out", tmp_path / "out", timeout=60)
    assert time.monotonic() - started < 30
    one_line_refusal(proc, *fragments)
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["earlier.txt"]


def test_an_animation_too_long_to_render_is_refused_naming_the_key(tmp_path):
    path = tmp_path / "long.toml"
    path.write_text(VERTICAL.replace("duration = 10.0", "duration = 5000.0"))
    one_line_refusal(rrarm_cli("run", path, "--out", tmp_path / "o"), "[animation].speed", "125,000 frames",
                     "--no-animation")  # fmt: skip
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("body, fragments", [
    ("[monte_carlo]\ndraws = 100000000000\n[monte_carlo.model_relative]\nm1 = 0.1\n",
     ["[monte_carlo].draws", "1e+11 runs", "years on two cores"]),
    ("[grid]\n" + "".join(f"{k} = [{', '.join(str(1 + i / 1000) for i in range(1000))}]\n"
                          for k in ("wn", "zeta")) + "".join(f"{k} = [{', '.join(str(i / 10000) for i in range(1000))}]\n"
                                                              for k in ("model_m1", "model_m2")),
     ["[grid]", "1e+12 runs"]),
    ("[monte_carlo]\ndraws = 400000\n[monte_carlo.model_relative]\nm1 = 0.1\n",
     ["[monte_carlo].draws", "samples of |e| would keep", "GB for the error envelope"]),
])  # fmt: skip
def test_sweeps_too_big_are_refused_before_anything_is_allocated(tmp_path, body, fragments):
    # A 10^12-point grid used to eat the machine's memory until the OS killed it.
    path = tmp_path / "big.toml"
    path.write_text(f'base = "{(REPO / "scenarios" / "vertical.toml").as_posix()}"\n' + body)
    started = time.monotonic()
    one_line_refusal(rrarm_cli("sweep", path, "--out", tmp_path / "o"), *fragments)
    assert time.monotonic() - started < 30 and not (tmp_path / "o").exists()


def test_a_batch_too_big_for_memory_is_refused_with_its_size():
    with pytest.raises(ValueError, match=r"1e\+07 runs x 10002 samples would need about 20 TB of memory; a batch may use 2 GB"):
        rrarm.simulate_batch(rrarm.RRArm(), EXERCISE_Q0, [0.0, 0.0], 100.0, n_runs=10_000_000)
    with pytest.raises(ValueError, match="output samples"):
        arm = rrarm.RRArm()
        rrarm.simulate(arm, rrarm.OperationalSpaceController(arm, rrarm.Circle()), EXERCISE_Q0, [0, 0], 1e9)


@pytest.mark.parametrize("method", [pytest.param("DOP853", marks=pytest.mark.slow), "RK4"])
def test_a_diverging_run_stops_with_status_diverged_and_says_when(method):
    # Gains far too high for the 1 ms step (RK4), or a plant whose model is off by orders of magnitude (DOP853).
    arm = rrarm.RRArm(g=9.81)
    ctrl = rrarm.OperationalSpaceController(rrarm.RRArm(g=9.81, m1=1e-3, m2=1e-3, iz1=1e-6, iz2=1e-6) if method == "DOP853"
                                            else arm, rrarm.Circle(), kp=1e8 if method == "RK4" else 25.0,
                                            kd=2e4 if method == "RK4" else 10.0)  # fmt: skip
    started = time.monotonic()
    res = rrarm.simulate(arm, ctrl, EXERCISE_Q0, [0.0, 0.0], 5.0, method=method, singularity_threshold=0.0)
    assert time.monotonic() - started < 60
    assert not res.success and res.status in ("diverged", "integrator failure"), res.message
    assert "at t = " in res.message and np.all(np.isfinite(res.q))


def test_an_absurdly_stiff_run_stops_at_its_evaluation_budget():
    # kp = 1e12 1/s^2: DOP853's step shrinks towards nothing; the run stops, saying so, instead of running for hours.
    arm = rrarm.RRArm()
    ctrl = rrarm.OperationalSpaceController(arm, rrarm.Circle(), kp=1e12, kd=2e6)
    started = time.monotonic()
    res = rrarm.simulate(arm, ctrl, EXERCISE_Q0, [0.0, 0.0], 0.4)
    assert time.monotonic() - started < 30
    assert res.status == "integrator failure" and "20,000 right-hand side evaluations" in res.message
    assert res.t[-1] < 0.4 and res.t.size >= 1


def test_the_next_write_removes_what_a_killed_write_left_behind(tmp_path):
    # A process killed with SIGKILL in the middle of writing leaves its partial folder; the next write cleans it.
    target = tmp_path / "result"
    code = ("import sys, time\nfrom rrarm.io.atomic import atomic_directory\n"
            f"with atomic_directory({str(target)!r}) as tmp:\n"
            "    (tmp / 'half.csv').write_text('t,q1')\n    print('writing', flush=True)\n    time.sleep(60)\n")  # fmt: skip
    with subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True) as proc:
        assert proc.stdout.readline().strip() == "writing"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    stale = [p for p in tmp_path.iterdir() if p.name.startswith(".result.partial-")]
    assert len(stale) == 1 and (stale[0] / PARTIAL_MARKER).exists()
    # Somebody else's look-alike folder without rrarm's marker is left alone.
    foreign = tmp_path / f".result.partial-{proc.pid}-mine"
    foreign.mkdir()
    with atomic_directory(target) as tmp:
        (tmp / "metrics.json").write_text("{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([foreign.name, "result"])
    assert [p.name for p in target.iterdir()] == ["metrics.json"]


def test_a_write_killed_between_the_two_renames_gets_its_earlier_result_back(tmp_path):
    # The earlier result moved aside (.old-PID-...) and the new one not yet in place: the next write restores it.
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    aside = tmp_path / f".result.old-{pid}-abcd"
    aside.mkdir()
    (aside / "metrics.json").write_text("earlier")
    (tmp_path / f".page.html.partial-{pid}-x1").write_text("half a page")
    write_text_atomically(tmp_path / "page.html", "<html></html>")
    with pytest.raises(RuntimeError):
        with atomic_directory(tmp_path / "result"):
            raise RuntimeError("this write fails: the earlier result must be back and untouched")
    assert (tmp_path / "result" / "metrics.json").read_text() == "earlier"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["page.html", "result"]


def test_a_comparison_is_estimated_as_its_runs_and_folders_share_the_workers(monkeypatch, tmp_path):
    from rrarm.config.scenario import load_scenarios
    from rrarm.config.run_time import START_SECONDS
    from rrarm.io.case_time import FOLDER_SECONDS
    from rrarm.io.cases import COMPARISON_SECONDS, compare_seconds

    monkeypatch.setenv(RATES_FILE_VARIABLE, str(tmp_path / "rates.json"))  # a machine that has measured nothing
    scenarios = load_scenarios(REPO / "scenarios" / "studies" / "mass_error.toml")  # three runs alike
    row = scenarios[0].controller.kind.backends.run_seconds_per_second
    each = row * scenarios[0].simulation.duration + FOLDER_SECONDS  # the kind's recorded rate, then the folder
    # Two workers: two rounds; three: one; one: all three in turn. Then the comparison's own figures.
    assert compare_seconds(scenarios, 2) == pytest.approx(START_SECONDS + 2 * each + COMPARISON_SECONDS)
    assert compare_seconds(scenarios, 3) == pytest.approx(START_SECONDS + each + COMPARISON_SECONDS)
    assert compare_seconds(scenarios, 1) == pytest.approx(START_SECONDS + 3 * each + COMPARISON_SECONDS)


def test_a_run_is_then_estimated_at_the_rate_this_machine_measured_for_its_kind(monkeypatch, tmp_path):
    from rrarm.config.run_time import record_run, run_key, run_seconds
    from rrarm.config.scenario import load_scenarios

    monkeypatch.setenv(RATES_FILE_VARIABLE, str(tmp_path / "rates.json"))
    scenarios = load_scenarios(REPO / "scenarios" / "studies" / "robust_control.toml")
    exact, sliding = (next(s for s in scenarios if s.controller.kind.name == k) for k in ("operational_space", "sliding_mode"))
    before = run_seconds(sliding)
    for seconds in (3.0, 9.0, 4.0):  # three runs of 10 s measured: their median rate, 10 s per 4 s
        record_run(sliding, 10.0, seconds)
    assert run_seconds(sliding) == pytest.approx(4.0 * sliding.simulation.duration / 10.0) != before
    assert run_key(sliding) == "run/sliding_mode/circle/continuous" != run_key(exact)
    assert run_seconds(exact) == pytest.approx(
        exact.controller.kind.backends.run_seconds_per_second * exact.simulation.duration
    )  # another kind keeps the project machine's rate
    record_run(sliding, 10.0, 0.01)  # too short to time: not recorded
    record_run(sliding, 0.2, 1.5)  # too short a run: its time is the process's first calls, not its rate
    record_run(sliding, 0.2, 1.5)
    assert run_seconds(sliding) == pytest.approx(4.0 * sliding.simulation.duration / 10.0)


def test_a_sweeps_fixed_part_is_then_quoted_as_this_machine_took_it_for_sweeps_of_its_sort(monkeypatch, tmp_path):
    from rrarm.studies.sweep import load_sweep
    from rrarm.studies.sweep_time import (KERNEL_START_SECONDS, WRITE_SECONDS_PER_FIGURE, WRITE_SECONDS_PER_RUN,
                                          batch_sweep_time, figures, fixed_key, record_fixed)

    monkeypatch.setenv(RATES_FILE_VARIABLE, str(tmp_path / "rates.json"))  # a machine that has measured nothing
    grid, draws = (load_sweep(REPO / "scenarios" / "sweeps" / f"{n}.toml") for n in ("gains", "mass_monte_carlo"))
    assert fixed_key(grid) == "sweep fixed/operational_space/grid of 2" != fixed_key(draws)
    quoted = batch_sweep_time(grid, 1e7)
    assert (figures(grid), figures(draws)) == (3, 1)  # its three heat maps; the Monte Carlo's envelope
    assert quoted.overhead == pytest.approx(
        KERNEL_START_SECONDS + 3 * WRITE_SECONDS_PER_FIGURE + WRITE_SECONDS_PER_RUN * grid.n_runs
    )
    # Three sweeps of its sort took 2, 4 and 3 s beyond their runs as quoted: the next is quoted their median.
    for rest in (2.0, 4.0, 3.0):
        record_fixed(grid, quoted, quoted.simulating + quoted.judging + WRITE_SECONDS_PER_RUN * grid.n_runs + rest)
    again = batch_sweep_time(grid, 1e7)
    assert again.overhead == pytest.approx(3.0 + WRITE_SECONDS_PER_RUN * grid.n_runs)
    assert (again.simulating, again.judging) == (quoted.simulating, quoted.judging)
    assert batch_sweep_time(draws, 1e7).overhead == pytest.approx(
        KERNEL_START_SECONDS + WRITE_SECONDS_PER_FIGURE + WRITE_SECONDS_PER_RUN * draws.n_runs
    )  # another sort keeps the project machine's
    # A sweep whose runs dwarf what is left beyond them records nothing: there it is the runs' own spread.
    big = batch_sweep_time(draws, 1e6)
    runs = big.simulating + big.judging
    assert runs > 10.0
    record_fixed(draws, big, runs + WRITE_SECONDS_PER_RUN * draws.n_runs + 0.4 * runs)
    assert batch_sweep_time(draws, 1e6).overhead == big.overhead
    record_fixed(draws, big, runs + WRITE_SECONDS_PER_RUN * draws.n_runs + 0.6 * runs)
    assert batch_sweep_time(draws, 1e6).overhead == pytest.approx(0.6 * runs + WRITE_SECONDS_PER_RUN * draws.n_runs)


def test_a_run_on_another_reference_is_quoted_at_its_cost_against_the_circle_and_recorded_apart(monkeypatch, tmp_path):
    from rrarm.config.run_time import record_run, run_key, run_seconds
    from rrarm.kinds.references import REFERENCES

    monkeypatch.setenv(RATES_FILE_VARIABLE, str(tmp_path / "rates.json"))  # a machine that has measured nothing
    circle = rrarm.load_scenario(REPO / "scenarios" / "identification" / "adaptive_excitation.toml")
    document = {k: v for k, v in circle.document.items() if k != "reference"}
    circle = rrarm.parse_scenario(document, origin="circle.toml")  # the same law and arm on the default circle
    excitation = rrarm.load_scenario(REPO / "scenarios" / "identification" / "adaptive_excitation.toml")
    row = excitation.controller.kind.backends.run_seconds_per_second
    factor = REFERENCES["excitation"].backends.run_cost_factor
    assert factor > 1.0 and REFERENCES["point"].backends.run_cost_factor < 1.0 == REFERENCES["circle"].backends.run_cost_factor
    assert run_seconds(excitation) == pytest.approx(row * factor * excitation.simulation.duration)
    assert run_seconds(circle) == pytest.approx(row * circle.simulation.duration)
    # This machine's own runs on the circle do not stand for the excitation's.
    record_run(circle, 10.0, 2.0)
    assert run_key(circle) == "run/adaptive_operational/circle/continuous" != run_key(excitation)
    assert run_seconds(circle) == pytest.approx(0.2 * circle.simulation.duration)
    assert run_seconds(excitation) == pytest.approx(row * factor * excitation.simulation.duration)


def test_an_n_link_batch_sweeps_fixed_part_is_then_quoted_as_this_machine_took_it(monkeypatch, tmp_path):
    from rrarm.studies.planar_points import BATCH_START_SECONDS, batch_runs_seconds
    from rrarm.studies.planar_sweep import (PLANAR_SWEEP_WRITE_SECONDS, batch_fixed_key, batch_fixed_seconds,
                                            record_batch_fixed)
    from rrarm.studies.sweep import load_sweep

    monkeypatch.setenv(RATES_FILE_VARIABLE, str(tmp_path / "rates.json"))  # a machine that has measured nothing
    grid = load_sweep(REPO / "scenarios" / "sweeps" / "redundancy_joint_range.toml")
    assert batch_fixed_key(grid) == "planar sweep fixed/operational_space/3 links"
    runs = batch_runs_seconds(grid.points[0], grid.n_runs)
    assert grid.seconds(2) == pytest.approx(runs + BATCH_START_SECONDS + PLANAR_SWEEP_WRITE_SECONDS)
    # Three sweeps took 0.6, 0.9 and 0.7 times their runs' time beyond them: the next is quoted their median.
    for rest in (0.6, 0.9, 0.7):
        record_batch_fixed(grid, runs + rest * runs)
    assert batch_fixed_seconds(grid) == pytest.approx(0.7 * runs)
    assert grid.seconds(2) == pytest.approx(1.7 * runs)
    # Beyond its runs by less than half their time: within their spread, not recorded.
    record_batch_fixed(grid, runs + 0.4 * runs)
    assert batch_fixed_seconds(grid) == pytest.approx(0.7 * runs)
