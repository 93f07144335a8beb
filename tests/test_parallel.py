"""The one process-pool helper: results in the items' order, each call's finish and messages back in this process."""

import os

import pytest

from rrarm.studies.parallel import run_each


def _square_telling(x, *, send, offset=0):
    send(("started", x))
    return x * x + offset


def _square(x, offset=0):
    return x * x + offset


def _pid(_):
    return os.getpid()


@pytest.mark.parametrize("workers, start", [(1, "spawn"), (2, "spawn"), (2, "fork")])
def test_results_come_in_the_items_order_with_every_finish_and_message(workers, start):
    finished, messages, progress = [], [], []
    items = [3, 1, 4, 1, 5]
    results = run_each(_square_telling, items, workers=workers, start=start, finished=finished.append,
                       messages=messages.append, progress=lambda done, total: progress.append((done, total)),
                       offset=1)  # fmt: skip
    assert results == [x * x + 1 for x in items]
    assert sorted(finished) == list(range(len(items)))
    assert progress[-1] == (len(items), len(items)) and [d for d, _ in progress] == list(range(1, len(items) + 1))
    assert sorted(messages) == sorted(("started", x) for x in items)  # every message arrived, whichever process


def test_workers_are_other_processes_and_one_worker_runs_here():
    assert run_each(_pid, [0, 1], workers=1) == [os.getpid()] * 2
    assert os.getpid() not in run_each(_pid, [0, 1], workers=2)


def test_a_call_without_messages_is_given_no_send_keyword():
    assert run_each(_square, [2, 3], workers=2) == [4, 9]


def test_an_unknown_start_method_is_refused_naming_the_choices():
    with pytest.raises(ValueError, match="start must be one of"):
        run_each(_square, [1], start="thread")
