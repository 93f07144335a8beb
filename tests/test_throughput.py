"""The batch's time estimates come from the rates this machine's own calls reached, recorded beside the kernels."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from rrarm.compiled import kernel_folder, throughput
from rrarm.sim.jit import NUMBA_AVAILABLE, num_threads
from rrarm.sim.measured_rates import RATES_FILE_VARIABLE

#: The environment of a fresh process whose rates go beside its kernels (the suite's own file left out).
_BESIDE_THE_KERNELS = {k: v for k, v in os.environ.items() if k != RATES_FILE_VARIABLE}


@pytest.fixture
def kernels_folder(tmp_path, monkeypatch):
    """An empty kernels' folder: no rate recorded yet."""
    monkeypatch.setenv(kernel_folder.KERNEL_DIRECTORY_VARIABLE, str(tmp_path))
    monkeypatch.delenv(RATES_FILE_VARIABLE, raising=False)
    return tmp_path


def test_the_estimate_uses_the_median_of_the_last_recorded_rates(kernels_folder):
    threads = num_threads()
    assert throughput.measured_steps_per_second("vectorized", threads) is None
    # None recorded: the project machine's constant (1e8 steps at 3e7 steps/s).
    assert throughput.batch_seconds(10_000, 10_000) == "3.3 s"
    for rate in (1e6, 9e6, 2e6, 4e6, 3e6, 5e6):  # the first falls out: five are kept
        throughput.record_steps_per_second("vectorized", threads, rate, 1.0)
    assert throughput.measured_steps_per_second("vectorized", threads) == 4e6
    assert throughput.batch_seconds(10_000, 10_000) == "25 s"
    # Another kernel, another thread count, and the fallback keep their own rates.
    assert throughput.measured_steps_per_second("rows", threads) is None
    assert throughput.measured_steps_per_second("vectorized", threads + 1) is None
    assert throughput.batch_seconds(10_000, 10_000, compiled=False) == "2.78 h"


def test_a_call_too_short_to_time_is_not_recorded(kernels_folder):
    throughput.record_steps_per_second("rows", 2, 1e5, 0.9 * throughput.MIN_TIMED_SECONDS)
    throughput.record_steps_per_second("rows", 2, 0.0, 1.0)
    assert not (kernels_folder / throughput.THROUGHPUT_FILE).exists()


@pytest.mark.parametrize("content", ["{not json", "[1, 2]", '{"rows/2": "fast"}', '{"rows/2": [-1, NaN, "x"]}'])
def test_a_damaged_file_costs_only_the_estimate(kernels_folder, content):
    (kernels_folder / throughput.THROUGHPUT_FILE).write_text(content)
    assert throughput.measured_steps_per_second("rows", 2) is None
    assert throughput.batch_steps_per_second("rows") == throughput.ROWS_STEPS_PER_SECOND
    throughput.record_steps_per_second("rows", 2, 3e6, 1.0)  # and is replaced by a sound one
    assert throughput.measured_steps_per_second("rows", 2) == 3e6
    assert not list(kernels_folder.glob("*.tmp"))


def test_an_unwritable_folder_costs_only_the_estimate(tmp_path, monkeypatch):
    monkeypatch.setenv(kernel_folder.KERNEL_DIRECTORY_VARIABLE, str(tmp_path / "a file, not a folder"))
    monkeypatch.delenv(RATES_FILE_VARIABLE, raising=False)
    (tmp_path / "a file, not a folder").write_text("")
    throughput.record_steps_per_second("rows", 2, 3e6, 1.0)  # no error
    assert throughput.measured_steps_per_second("rows", 2) is None
    assert throughput.batch_steps_per_second("rows") == throughput.ROWS_STEPS_PER_SECOND


@pytest.mark.skipif(not NUMBA_AVAILABLE, reason="the compiled batch records its rate; the fallback does not")
def test_a_batch_call_records_the_loops_rate_without_the_compilers_time(tmp_path):
    # A fresh interpreter loads the kernel (from the cache, or compiling it) in its first call: about a second,
    # against about a millisecond for the 8,000 steps themselves. Timed with the load, the rate would be below
    # 1e5 steps/s.
    code = ("import rrarm.sim.measured_rates as t; t.MIN_TIMED_SECONDS = 0.0\n"
            "import numpy as np, rrarm\n"
            "rrarm.simulate_batch(rrarm.RRArm(g=9.81), np.tile([-1.0, 2.0], (8, 1)), [0.0, 0.0], 1.0)\n")  # fmt: skip
    env = {**_BESIDE_THE_KERNELS, kernel_folder.KERNEL_DIRECTORY_VARIABLE: str(tmp_path)}
    subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=300)
    table = json.loads((tmp_path / throughput.THROUGHPUT_FILE).read_text())
    (key, rates), = table.items()
    assert key.startswith("vectorized/") and len(rates) == 1
    assert rates[0] > 1e5, table


def test_the_kernel_run_as_python_records_nothing(tmp_path):
    # NUMBA_DISABLE_JIT=1 runs the same code as plain Python, about 2,000 times slower: not the compiled rate.
    code = ("import rrarm.sim.measured_rates as t; t.MIN_TIMED_SECONDS = 0.0\n"
            "import numpy as np, rrarm\n"
            "from rrarm.sim.jit import COMPILING; assert not COMPILING\n"
            "rrarm.simulate_batch(rrarm.RRArm(g=9.81), np.tile([-1.0, 2.0], (8, 1)), [0.0, 0.0], 0.05)\n")  # fmt: skip
    env = {**_BESIDE_THE_KERNELS, kernel_folder.KERNEL_DIRECTORY_VARIABLE: str(tmp_path), "NUMBA_DISABLE_JIT": "1"}
    subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=300)
    assert not (tmp_path / throughput.THROUGHPUT_FILE).exists()


@pytest.mark.skipif(not NUMBA_AVAILABLE, reason="the compiled batch needs Numba")
def test_a_kernel_compiled_here_is_told_apart_from_one_that_is_not(tmp_path):
    import numba

    import rrarm
    from rrarm.compiled import kernel

    rrarm.simulate_batch(rrarm.RRArm(), (-1.0, 2.0), (0.0, 0.0), 0.01, n_runs=1)  # compiles it, or loads it
    assert throughput.compiled_on_disk(kernel._blocks_exact) is True
    # A function compiled with no cache on disk: nothing to find.
    uncached = numba.njit(lambda x: x + 1.0)
    uncached(1.0)
    assert throughput.compiled_on_disk(uncached) is None
    # A cached function never compiled: its index is empty.
    module = tmp_path / "fresh_kernel_probe.py"
    module.write_text("from numba import njit\n\n@njit(cache=True)\ndef f(x):\n    return 2.0 * x\n")
    sys.path.insert(0, str(tmp_path))
    try:
        import fresh_kernel_probe

        assert throughput.compiled_on_disk(fresh_kernel_probe.f) is False
        fresh_kernel_probe.f(1.0)
        assert throughput.compiled_on_disk(fresh_kernel_probe.f) is True
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop("fresh_kernel_probe", None)


_COMPILE = f"{throughput.COMPILE_SECONDS['vectorized']:.0f} s"


@pytest.mark.parametrize("compiled, note", [(True, None), (False, f"plus about {_COMPILE} to compile"),
                                            (None, f"plus up to about {_COMPILE} if this machine has not compiled")])  # fmt: skip
def test_a_sweep_mentions_the_compile_only_when_one_will_happen(tmp_path, monkeypatch, capsys, compiled, note):
    from rrarm.cli import main
    from rrarm.studies import batch_runs

    monkeypatch.setattr(batch_runs, "kernel_compiled_here", lambda scenario: compiled)
    base = (Path(__file__).resolve().parents[1] / "scenarios" / "vertical.toml").as_posix()
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{base}"\n[grid]\nwn = [4.0, 5.0]\n')
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "o")]) in (0, 1)
    first = capsys.readouterr().out.splitlines()[0]
    assert ("compile" not in first) if note is None else (note in first), first
