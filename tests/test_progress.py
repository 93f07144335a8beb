"""Progress of the long jobs: tqdm bars on a terminal, only the closing line elsewhere."""

import io

from rrarm.io.progress import ProgressBoard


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
