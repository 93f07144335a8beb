"""Progress of the long jobs: tqdm bars on a terminal, only the closing line elsewhere."""

import io

import numpy as np
import pytest

from rrarm.io.progress import SIMULATED_TIME, ProgressBoard


class Terminal(io.StringIO):
    def isatty(self):
        return True


def run_board(stream):
    board = ProgressBoard(["horizontal", "vertical"], stream=stream, doing="rendering", done="all done")
    for done in range(0, 6):
        board.update("horizontal", done, 5)
        board.update("vertical", min(done + 1, 5), 5)
    return stream.getvalue()


def test_off_a_terminal_only_the_closing_line_is_written():
    assert run_board(io.StringIO()) == "  all done\n"


def test_on_a_terminal_each_case_has_a_bar_that_reaches_its_total():
    text = run_board(Terminal())
    assert "rendering horizontal" in text and "rendering vertical" in text and "5/5" in text
    assert text.endswith("  all done\n") and text.count("all done") == 1


def test_a_simulation_reports_the_time_it_reached_a_few_times_a_second_and_its_end(monkeypatch):
    import numpy as np

    import rrarm
    from rrarm.sim import progress

    monkeypatch.setattr(progress, "REPORT_INTERVAL_S", 0.0)  # every step, so that a short run reports
    plant = rrarm.RRArm(g=9.81)
    controller = rrarm.OperationalSpaceController(plant, rrarm.Circle())
    for options in ({}, {"method": "RK4"}, {"control_rate": 200.0}):
        reports = []
        rrarm.simulate(plant, controller, [-np.pi / 3, 2 * np.pi / 3], [0.0, 0.0], 0.5,
                       progress=lambda t, duration: reports.append((t, duration)), **options)  # fmt: skip
        times = [t for t, _ in reports]
        assert len(times) > 10 and times == sorted(times) and 0.0 <= times[0], options
        assert reports[-1] == (0.5, 0.5) and all(d == 0.5 for _, d in reports)


def test_a_simulated_time_is_passed_on_at_most_every_interval():
    from rrarm.sim.progress import SimulatedTime

    reports = []
    clock = SimulatedTime(lambda t, duration: reports.append(t), 10.0)
    for t in np.linspace(0.0, 10.0, 10_000):
        clock(t)
    clock.finish()
    # A loop of 10,000 steps in well under a second: at most a report or two, then the end.
    assert reports[-1] == 10.0 and len(reports) <= 4


def test_a_simulation_board_writes_no_closing_line_and_a_bar_of_simulated_seconds():
    board = ProgressBoard(["vertical"], stream=Terminal(), doing="simulating", done=None, unit="s",
                          bar_format=SIMULATED_TIME)
    for t in (0.0, 2.5, 5.0, 10.0):
        board.update("vertical", t, 10.0)
    text = board.stream.getvalue()
    assert "simulating vertical" in text and "10.0/10.0 s simulated" in text and "done" not in text
    quiet = ProgressBoard(["vertical"], stream=io.StringIO(), doing="simulating", done=None, unit="s")
    quiet.update("vertical", 10.0, 10.0)
    assert quiet.stream.getvalue() == ""


def _read_until(leader, end, seconds=10.0):
    """What a pseudo-terminal's far side was written, read until ``end`` arrives (the kernel passes it on
    asynchronously: one read right after the writes may see only their start)."""
    import os
    import select
    import time

    text, deadline = "", time.monotonic() + seconds
    while end not in text and time.monotonic() < deadline:
        if select.select([leader], [], [], 0.1)[0]:
            text += os.read(leader, 65536).decode()
    return text


@pytest.mark.parametrize("columns", [0, 100], ids=["no-size", "columns-only"])
def test_a_terminal_that_reports_no_size_still_gets_its_bars(columns):
    import fcntl
    import os
    import pty
    import struct
    import termios

    leader, follower = pty.openpty()  # never sized: 0 x 0, as `script` opens it; `stty cols 100` sets columns only
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 0, columns, 0, 0))
    assert os.get_terminal_size(follower).lines == 0
    with os.fdopen(follower, "w") as stream:
        board = ProgressBoard(["a sweep"], stream=stream, doing="running", done="all done", unit="run")
        for done in range(1, 6):
            board.update("a sweep", done, 5)
    text = _read_until(leader, "all done")
    os.close(leader)
    assert "running a sweep" in text and "5/5" in text and "100%" in text
