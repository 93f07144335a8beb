"""A student's submission in a separate, limited process: it receives inputs and returns outputs, nothing more.

Each :class:`Sandbox` is one child process (:mod:`rrarm.grading.child`) started with
``python -I`` (no user site, no PYTHONPATH, no current folder on the path) in an empty
temporary folder, under limits set before it runs a line of the submission:

* CPU time (``RLIMIT_CPU``) and wall time (each reply must come within ``wall_seconds``),
* address space (``RLIMIT_AS``), so a runaway allocation ends in a MemoryError or a kill,
* the size of any file it writes (``RLIMIT_FSIZE``): its stdout and stderr go to a file
  outside its folder, so printing megabytes kills it (SIGXFSZ) rather than the grader,
* no core dumps, a single BLAS thread, an environment reduced to PATH, HOME and LANG.

The child answers on its own pipe, so nothing the submission prints can pose as an answer;
whatever it returns is checked by the grader (shape, finiteness, type). A child that dies
(``sys.exit`` is caught; ``os._exit``, a signal or a limit kills it) or hangs costs only the
part being graded: the grader notes why and starts a fresh child for the next part.

The child then confines itself (:func:`rrarm.grading.child._confine`): Landlock limits its
reads to the Python installation and its writes to its own folder, and refuses TCP and signals
outside it; a seccomp filter refuses sockets, programs and tracing. A refused act costs the part
that made it, named. A kernel without one of them leaves that open, and the report says so in one
line (:attr:`Sandbox.unconfined`). It runs as the same user, so it is not a boundary against a
determined attacker with a kernel exploit: grade hostile code in a throw-away container as well.
"""

from __future__ import annotations

import json
import math
import os
import resource
import select
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from .child import STATE_FRAME, TORQUE_FRAME

__all__ = ["Limits", "Sandbox", "SandboxError", "LoadError", "ClosedLoopChannel"]

_CHILD = Path(__file__).with_name("child.py")


@dataclass(frozen=True)
class Limits:
    """What one child may use.

    Attributes
    ----------
    cpu_seconds : float
        CPU time per child [s].
    wall_seconds : float
        Longest wait for one reply [s] (loading the file, or one batch of calls).
    memory_mb : int
        Address space [MiB] (NumPy needs about 300).
    output_kb : int
        Largest stdout + stderr file [KiB].
    """

    cpu_seconds: float = 20.0
    wall_seconds: float = 20.0
    memory_mb: int = 1024
    output_kb: int = 256

    def __post_init__(self):
        for name in ("cpu_seconds", "wall_seconds", "memory_mb", "output_kb"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ValueError(f"limits.{name} must be a number > 0, got {value!r}")
        if self.memory_mb < 256:
            raise ValueError(f"limits.memory_mb must be at least 256 (Python and NumPy need it), got {self.memory_mb}")


class SandboxError(Exception):
    """The child could not answer: it died, hung or broke a limit; the message says which, in words."""


class LoadError(SandboxError):
    """The submission's file itself could not be loaded (it raised, exited, hung or broke a limit at import)."""


class Sandbox:
    """One child process running a submission's source.

    Parameters
    ----------
    source : str or list of (int, str)
        The submission's Python source, or a notebook's code cells as (cell number, source): each cell
        runs on its own, and one that raises is skipped and listed in :attr:`skipped_cells`.
    limits : Limits
    forbidden : sequence of str
        Packages the child imports as names that raise when used (:mod:`rrarm.grading.imports`).
    limits : Limits
    """

    def __init__(self, source, limits: Limits, forbidden=()):
        self.limits = limits
        self._folder = tempfile.TemporaryDirectory(prefix="rrarm-grade-")
        self._output = tempfile.NamedTemporaryFile(prefix="rrarm-grade-output-", delete=False)
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()
        cwd = Path(self._folder.name) / "work"
        cwd.mkdir()
        env = {
            "PATH": os.environ.get("PATH", "/usr/bin:/bin"),
            "HOME": str(cwd),
            "LANG": "C.UTF-8",
            "PYTHONUNBUFFERED": "1",
            "OPENBLAS_NUM_THREADS": "1",
            "OMP_NUM_THREADS": "1",
            "MKL_NUM_THREADS": "1",
        }

        def limit_child():  # runs in the child between fork and exec
            cpu = int(limits.cpu_seconds) + 1
            resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))
            memory = int(limits.memory_mb) * 1024 * 1024
            resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
            size = int(limits.output_kb) * 1024
            resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))
            resource.setrlimit(resource.RLIMIT_CORE, (0, 0))

        self._closed = False
        self._process = subprocess.Popen(
            [sys.executable, "-I", str(_CHILD), str(to_child_r), str(from_child_w)],
            cwd=cwd,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=self._output,
            stderr=subprocess.STDOUT,
            preexec_fn=limit_child,
            pass_fds=(to_child_r, from_child_w),
            start_new_session=True,
        )
        os.close(to_child_r)
        os.close(from_child_w)
        self._buffer = b""
        code = {"source": source} if isinstance(source, str) else {"cells": [list(c) for c in source]}
        self._send({**code, "forbidden": list(forbidden)})
        try:
            reply = self._receive("loading your file")
        except SandboxError as exc:
            self.close()
            raise LoadError(str(exc)) from None
        if not reply.get("loaded"):
            self.close()
            error = str(reply.get("error"))
            if "File too large" in error:
                error = f"it printed more than {limits.output_kb} KiB"
            elif "MemoryError" in error:
                error = f"it ran out of memory (the limit is {limits.memory_mb} MiB)"
            raise LoadError(f"your file could not be loaded: {error}")
        self.names = set(reply["names"])
        #: The notebook cells that raised and were skipped: dicts of cell (number), first_line, error.
        self.skipped_cells = reply.get("skipped_cells", [])
        #: What the kernel could not confine (no Landlock, no seccomp), one line each; empty when all held.
        self.unconfined = reply.get("unconfined", [])

    def _send(self, message: dict) -> None:
        self._send_bytes((json.dumps(message) + "\n").encode())

    def _send_bytes(self, data: bytes) -> None:
        try:
            os.write(self._to_child, data)
        except (BrokenPipeError, OSError):
            pass  # the child is gone; _receive says why

    def _fill(self, enough, doing: str) -> None:
        """Read from the child until ``enough(buffer)``, within the wall-time limit; raises SandboxError."""
        deadline = time.monotonic() + self.limits.wall_seconds
        while not enough(self._buffer):
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                self.close()
                raise SandboxError(f"no answer within {self.limits.wall_seconds:g} s while {doing} (an endless loop?)")
            ready, _, _ = select.select([self._from_child], [], [], min(remaining, 0.5))
            if ready:
                chunk = os.read(self._from_child, 1 << 20)
                if not chunk:
                    raise SandboxError(self._death(doing))
                self._buffer += chunk
                if len(self._buffer) > 64 << 20:
                    self.close()
                    raise SandboxError(f"answered with more than 64 MB while {doing}")
            elif self._process.poll() is not None:
                raise SandboxError(self._death(doing))

    def _receive(self, doing: str) -> dict:
        self._fill(lambda buffer: b"\n" in buffer, doing)
        line, self._buffer = self._buffer.split(b"\n", 1)
        return json.loads(line)

    def _receive_bytes(self, size: int, doing: str) -> bytes:
        self._fill(lambda buffer: len(buffer) >= size, doing)
        data, self._buffer = self._buffer[:size], self._buffer[size:]
        return data

    def _death(self, doing: str) -> str:
        try:
            code = self._process.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            self.close()
            return f"your code stopped answering while {doing}"
        if code == -signal.SIGXFSZ:
            why = f"it printed more than {self.limits.output_kb} KiB"
        elif code in (-signal.SIGXCPU, -signal.SIGKILL):
            why = f"it used more than {self.limits.cpu_seconds:g} s of CPU time (or was killed)"
        elif code < 0:
            why = f"it was killed by signal {signal.Signals(-code).name}"
        elif self._memory_error():
            why = f"it ran out of memory (the limit is {self.limits.memory_mb} MiB)"
        else:
            why = f"it exited with status {code} (os._exit or a crash)"
        return f"your code ended the grading process while {doing}: {why}"

    def _memory_error(self) -> bool:
        return "MemoryError" in self.output()

    def output(self, limit: int = 2000) -> str:
        """The first ``limit`` characters the submission printed."""
        try:
            with open(self._output.name, errors="replace") as f:
                return f.read(limit)
        except OSError:
            return ""

    def call(self, function: str, calls: list, *, reference: dict | None = None) -> list[dict]:
        """Call ``function`` with each argument list of ``calls``; one answer dict per call.

        Each answer has ``value`` (nested list of floats) and ``shape``, or ``error`` (what it raised),
        ``not_numeric`` (the type it returned) or ``not_finite``.

        Raises
        ------
        SandboxError
            The child died, hung or broke a limit.
        """
        message = {"function": function, "calls": calls}
        if reference is not None:
            message["reference"] = reference
        self._send(message)
        return self._receive(f"running {function}")["answers"]

    def substitute(self, source: str, parts) -> None:
        """Run ``source`` (a model of the submission's functions) in the child and rebind ``parts`` to it.

        Raises
        ------
        SandboxError
            The child died or hung.
        """
        self._send({"substitute": {"source": source, "parts": list(parts)}})
        self._receive("taking the grader's model in place of your " + ", ".join(parts))
        self.names |= set(parts)

    def closed_loop(self, params: dict, reference: dict, kp, kd) -> "ClosedLoopChannel":
        """A channel that asks ``control_torque(t, q, q', params, reference, kp, kd)`` one state at a time.

        Parameters
        ----------
        params : dict
            The arm's parameters, as the submission receives them.
        reference : dict
            The circle (center, radius, omega, phase).
        kp, kd : array_like, shape (2,)
            Gain diagonals [1/s^2], [1/s].
        """
        self._send(
            {
                "function": "control_torque",
                "closed_loop": {
                    "params": params,
                    "reference": reference,
                    "kp": list(map(float, kp)),
                    "kd": list(map(float, kd)),
                },
            }
        )
        return ClosedLoopChannel(self)

    def close(self) -> None:
        """End the child (and anything it started in its session) and remove its folder."""
        if self._closed:
            return
        self._closed = True
        if self._process.poll() is None:
            try:
                os.killpg(self._process.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                self._process.kill()
            self._process.wait()
        for fd in (self._to_child, self._from_child):
            try:
                os.close(fd)
            except OSError:
                pass
        self._folder.cleanup()
        self._output.close()
        try:
            os.unlink(self._output.name)
        except OSError:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class ClosedLoopChannel:
    """``channel(t, q, qd)``: the submission's torque at one state, over binary frames (see rrarm.grading.child).

    Returns the answer as the JSON calls do: ``{"value": [u1, u2]}`` or what went wrong.
    """

    def __init__(self, sandbox: Sandbox):
        self._sandbox = sandbox

    def __call__(self, t: float, q, qd) -> dict:
        box = self._sandbox
        box._send_bytes(STATE_FRAME.pack(float(t), float(q[0]), float(q[1]), float(qd[0]), float(qd[1])))
        status, length, u1, u2 = TORQUE_FRAME.unpack(box._receive_bytes(TORQUE_FRAME.size, "running control_torque"))
        if status == 0:
            return {"value": [u1, u2]}
        return json.loads(box._receive_bytes(length, "running control_torque"))

    def end(self) -> None:
        """Leave the binary loop: the child reads JSON requests again."""
        self._sandbox._send_bytes(STATE_FRAME.pack(math.nan, 0.0, 0.0, 0.0, 0.0))
