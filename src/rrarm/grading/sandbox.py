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

import functools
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

__all__ = [
    "Limits",
    "Sandbox",
    "SandboxError",
    "LoadError",
    "ProtocolError",
    "BudgetSpent",
    "ClosedLoopChannel",
    "checked_answer",
]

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
        Largest stdout + stderr file [KiB], and largest file it writes in its folder.
    submission_seconds : float
        Wall time of one submission's whole grading, every part and closed loop [s]: a file that sleeps just
        under ``wall_seconds`` in every reply is stopped at this budget, the parts left scoring zero.
    processes : int
        Processes the child may start (0: ``fork`` is refused; more: allowed, and, graded as a user, the
        kernel's per-user process limit holds it to that many more than run now).
    disk_mb : float
        Most its folder may hold [MiB], checked after every reply.
    """

    cpu_seconds: float = 20.0
    wall_seconds: float = 20.0
    memory_mb: int = 1024
    output_kb: int = 256
    submission_seconds: float = 300.0
    processes: int = 0
    disk_mb: float = 50.0

    def __post_init__(self):
        for name in ("cpu_seconds", "wall_seconds", "memory_mb", "output_kb", "submission_seconds", "disk_mb"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ValueError(f"limits.{name} must be a number > 0, got {value!r}")
        if isinstance(self.processes, bool) or not isinstance(self.processes, int) or self.processes < 0:
            raise ValueError(f"limits.processes must be a whole number >= 0, got {self.processes!r}")
        if self.memory_mb < 256:
            raise ValueError(f"limits.memory_mb must be at least 256 (Python and NumPy need it), got {self.memory_mb}")


class SandboxError(Exception):
    """The child could not answer: it died, hung or broke a limit; the message says which, in words."""


class LoadError(SandboxError):
    """The submission's file itself could not be loaded (it raised, exited, hung or broke a limit at import)."""


class BudgetSpent(SandboxError):
    """The submission's whole grading ran past ``limits.submission_seconds``: the parts left are not graded."""


class ProtocolError(SandboxError):
    """The child sent something that is not the grader's answer (code of the submission wrote on the channel)."""


#: Longest string the grader keeps of anything the child says (an error message, a repr, a name).
_MAX_TEXT = 2000
#: Most names a loaded file may report, and most notebook cells it may list.
_MAX_ITEMS = 10_000


def _unreadable(doing: str, why: str) -> ProtocolError:
    return ProtocolError(
        f"the grader could not read your answers while {doing}: {why} (does your code write on file descriptors "
        "it did not open?)"
    )


def _text(value, doing: str, what: str) -> str:
    if not isinstance(value, str):
        raise _unreadable(doing, f"{what} is not text")
    return value[:_MAX_TEXT]


def _numbers(value, depth: int = 0) -> bool:
    """Whether ``value`` is a number or a nested list of them (at most 3 deep), JSON's way."""
    if isinstance(value, bool):
        return False
    if isinstance(value, (int, float)):
        return True
    return isinstance(value, list) and depth < 3 and len(value) <= 64 and all(_numbers(v, depth + 1) for v in value)


def checked_answer(answer, doing: str) -> dict:
    """One answer from the child, validated field by field; raises ProtocolError for anything else.

    Parameters
    ----------
    answer : object
        As decoded from the child's JSON.
    doing : str
        What the grader was asking, for the message.

    Returns
    -------
    dict
        Exactly one of: ``value`` (numbers) with ``shape``; ``error`` (text, ``refused`` a flag); ``not_numeric``
        with ``repr``; ``not_finite`` with ``shape``.
    """
    if not isinstance(answer, dict):
        raise _unreadable(doing, "an answer is not a record")
    if "value" in answer:
        shape = answer.get("shape", [])
        if not _numbers(answer["value"]) or not (isinstance(shape, list) and all(type(n) is int for n in shape)):
            raise _unreadable(doing, "a value is not an array of numbers")
        return {"value": answer["value"], "shape": shape}
    if "error" in answer:
        return {"error": _text(answer["error"], doing, "an error"), "refused": answer.get("refused") is True}
    if "not_numeric" in answer:
        return {
            "not_numeric": _text(answer["not_numeric"], doing, "a type"),
            "repr": _text(answer.get("repr", ""), doing, "a repr"),
        }
    if "not_finite" in answer:
        values = answer["not_finite"]
        return {"not_finite": values if values is None or _numbers(values) else None, "shape": answer.get("shape")}
    raise _unreadable(doing, "an answer says neither a value nor what went wrong")


class Sandbox:
    """One child process running a submission's source.

    Parameters
    ----------
    source : str or list of (int, str)
        The submission's Python source, or a notebook's code cells as (cell number, source): each cell
        runs on its own, and one that raises is skipped and listed in :attr:`skipped_cells`.
    limits : Limits
    forbidden : sequence of str
        Packages the child imports as names that raise when used (:mod:`rrarm.grading.imports`), and may not
        read a file of.
    deadline : float, optional
        When the submission's whole grading must end (``time.monotonic()``): no reply is waited for past it
        (:class:`BudgetSpent`).
    modules : dict of str to str, optional
        The student's helper modules (file name to source), written into the child's folder, which is first on
        its import path.
    """

    def __init__(self, source, limits: Limits, forbidden=(), *, deadline: float | None = None, modules=None):
        self.limits = limits
        self.deadline = deadline
        self._folder = tempfile.TemporaryDirectory(prefix="rrarm-grade-")
        self._output = tempfile.NamedTemporaryFile(prefix="rrarm-grade-output-", delete=False)
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()
        cwd = Path(self._folder.name) / "work"
        cwd.mkdir()
        for name, text in (modules or {}).items():  # the student's own helper modules, importable from its folder
            (cwd / Path(name).name).write_text(text, encoding="utf-8")
        env = {
            "PATH": os.environ.get("PATH", "/usr/bin:/bin"),
            "HOME": str(cwd),
            "LANG": "C.UTF-8",
            "PYTHONUNBUFFERED": "1",
            "OPENBLAS_NUM_THREADS": "1",
            "OMP_NUM_THREADS": "1",
            "MKL_NUM_THREADS": "1",
        }

        # Graded as root, the child runs as an unprivileged user where one can run Python here; it owns its folder.
        user = unprivileged_user()
        if user is not None:
            for path in (self._folder.name, cwd, *cwd.iterdir()):
                os.chown(path, user.uid, user.gid)
        # The kernel counts a user's processes (not root's): allowed ones are this many more than run now.
        processes = None
        if limits.processes and (user is not None or os.geteuid() != 0):
            # The child itself and its interpreter's threads (a few) besides what the submission may start.
            processes = _user_processes(user.uid if user else os.getuid()) + limits.processes + _CHILD_TASKS

        def limit_child():  # runs in the child between fork and exec
            cpu = int(limits.cpu_seconds) + 1
            resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))
            memory = int(limits.memory_mb) * 1024 * 1024
            resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
            size = int(limits.output_kb) * 1024
            resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))
            resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
            if processes is not None:
                resource.setrlimit(resource.RLIMIT_NPROC, (processes, processes))
            if user is not None:
                _become(user)

        self._closed = False
        self._process = None
        try:
            self._start(source, limits, forbidden, cwd, env, limit_child, to_child_r, from_child_w)
        except BaseException:
            self.close()  # whatever went wrong, nothing is left running or in the temporary folder
            raise

    def _start(self, source, limits, forbidden, cwd, env, limit_child, to_child_r, from_child_w) -> None:
        """Start the child and load the submission in it; raises LoadError, SandboxError."""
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
        self._send({**code, "forbidden": list(forbidden), "processes": limits.processes})
        doing = "loading your file"
        try:
            reply = self._receive(doing)
            if reply.get("loaded") not in (True, False):
                raise _unreadable(doing, "the first reply is not the one that says whether your file loaded")
            if reply["loaded"] is False:
                error = _text(reply.get("error"), doing, "the error")
                if "File too large" in error:
                    error = f"it printed more than {limits.output_kb} KiB"
                elif "MemoryError" in error:
                    error = f"it ran out of memory (the limit is {limits.memory_mb} MiB)"
                raise LoadError(f"your file could not be loaded: {error}")
            names, skipped, unconfined = reply.get("names"), reply.get("skipped_cells", []), reply.get("unconfined", [])
            if not (isinstance(names, list) and len(names) <= _MAX_ITEMS and all(isinstance(n, str) for n in names)):
                raise _unreadable(doing, "the names of your functions are not a list of names")
            if not (isinstance(skipped, list) and len(skipped) <= _MAX_ITEMS and all(_is_cell(c) for c in skipped)):
                raise _unreadable(doing, "the skipped cells are not a list of cells")
            if not (isinstance(unconfined, list) and all(isinstance(u, str) for u in unconfined)):
                raise _unreadable(doing, "the sandbox's state is not a list of lines")
        except LoadError:
            raise
        except SandboxError as exc:
            raise LoadError(str(exc)) from None
        self.names = set(names)
        #: The notebook cells that raised and were skipped: dicts of cell (number), first_line, error.
        self.skipped_cells = [
            {"cell": c["cell"], "first_line": c["first_line"][:80], "error": c["error"][:300]} for c in skipped
        ]
        #: What the kernel could not confine (no Landlock, no seccomp), one line each; empty when all held.
        self.unconfined = [u[:300] for u in unconfined]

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
        budget = self.deadline is not None and self.deadline < deadline
        if budget:
            deadline = self.deadline
        while not enough(self._buffer):
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                self.close()
                if budget:
                    raise BudgetSpent(
                        f"the grading's time budget of {self.limits.submission_seconds:g} s for one submission "
                        f"ran out while {doing}"
                    )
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
        """The child's next JSON line, a dict; raises SandboxError (ProtocolError for what is not JSON)."""
        self._fill(lambda buffer: b"\n" in buffer, doing)
        line, self._buffer = self._buffer.split(b"\n", 1)
        try:
            message = json.loads(line)
        except ValueError:  # JSONDecodeError and UnicodeDecodeError: not the grader's child speaking
            self.close()
            raise _unreadable(doing, "the channel carried something that is not the grader's reply") from None
        if not isinstance(message, dict):
            self.close()
            raise _unreadable(doing, "the reply is not a record")
        if self._buffer:  # one reply per request: more on the channel than was asked for
            self.close()
            raise _unreadable(doing, "more than one reply came")
        self._check_disk(doing)
        return message

    def _check_disk(self, doing: str) -> None:
        """Raise SandboxError when the child's folder holds more than ``limits.disk_mb``."""
        total = 0
        for root, _, files in os.walk(self._folder.name):
            for name in files:
                try:
                    total += os.lstat(os.path.join(root, name)).st_size
                except OSError:
                    pass
        if total > self.limits.disk_mb * 1024 * 1024:
            self.close()
            raise SandboxError(
                f"it wrote {total / 2**20:.0f} MiB of files while {doing}; a submission may keep at most "
                f"{self.limits.disk_mb:g} MiB"
            )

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
        doing = f"running {function}"
        answers = self._receive(doing).get("answers")
        if not isinstance(answers, list) or len(answers) != len(calls):
            self.close()
            raise _unreadable(doing, f"{len(calls)} answers were asked for, the reply is not that")
        try:
            return [checked_answer(a, doing) for a in answers]
        except ProtocolError:
            self.close()
            raise

    def substitute(self, source: str, parts) -> None:
        """Run ``source`` (a model of the submission's functions) in the child and rebind ``parts`` to it.

        Raises
        ------
        SandboxError
            The child died or hung.
        """
        self._send({"substitute": {"source": source, "parts": list(parts)}})
        doing = "taking the grader's model in place of your " + ", ".join(parts)
        if self._receive(doing).get("substituted") != list(parts):
            self.close()
            raise _unreadable(doing, "the reply is not the substitution's")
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
        if self._process is not None and self._process.poll() is None:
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
        doing = "running control_torque"
        box._send_bytes(STATE_FRAME.pack(float(t), float(q[0]), float(q[1]), float(qd[0]), float(qd[1])))
        status, length, u1, u2 = TORQUE_FRAME.unpack(box._receive_bytes(TORQUE_FRAME.size, doing))
        if status == 0:
            return {"value": [u1, u2]}
        if status != 1 or length > 1 << 20:
            box.close()
            raise _unreadable(doing, "a frame of the closed loop is not the grader's")
        try:
            return checked_answer(json.loads(box._receive_bytes(length, doing)), doing)
        except ValueError:
            box.close()
            raise _unreadable(doing, "a frame of the closed loop is not the grader's") from None
        except ProtocolError:
            box.close()
            raise

    def end(self) -> None:
        """Leave the binary loop: the child reads JSON requests again."""
        self._sandbox._send_bytes(STATE_FRAME.pack(math.nan, 0.0, 0.0, 0.0, 0.0))


def _is_cell(cell) -> bool:
    """Whether a skipped cell's record is one: its number, its first line and its error."""
    return (
        isinstance(cell, dict)
        and type(cell.get("cell")) is int
        and isinstance(cell.get("first_line"), str)
        and isinstance(cell.get("error"), str)
    )


@dataclass(frozen=True)
class User:
    """An account a child may run as: its name and ids."""

    name: str
    uid: int
    gid: int


#: The unprivileged accounts a root grader runs its children as, the first that exists and can run Python here.
UNPRIVILEGED_USERS = ("nobody",)


def _become(user: User) -> None:
    """Drop root for ``user`` (between fork and exec): the bounding set emptied first, then groups, gid, uid."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    for cap in range(64):
        libc.prctl(24, cap, 0, 0, 0)  # PR_CAPBSET_DROP; EINVAL past the last capability
    os.setgroups([])
    os.setgid(user.gid)
    os.setuid(user.uid)  # from root to another uid: every capability is cleared


@functools.cache
def unprivileged_user() -> User | None:
    """The account a root grader's children run as, or None (not root, no such account, or it cannot run Python).

    Checked once per process by starting this Python as that user: an installation it cannot read (under
    ``/root``, say) keeps the children as root, with every capability dropped all the same
    (:func:`rrarm.grading.child._drop_capabilities`).
    """
    import pwd

    if os.geteuid() != 0:
        return None
    for name in UNPRIVILEGED_USERS:
        try:
            entry = pwd.getpwnam(name)
        except KeyError:
            continue
        user = User(name, entry.pw_uid, entry.pw_gid)
        with tempfile.TemporaryDirectory(prefix="rrarm-grade-probe-") as folder:
            os.chown(folder, user.uid, user.gid)
            try:
                done = subprocess.run(
                    [sys.executable, "-I", "-c", "import json, numpy"],
                    cwd=folder,
                    capture_output=True,
                    timeout=60,
                    preexec_fn=lambda: _become(user),
                )
            except (OSError, subprocess.SubprocessError):
                continue
        if done.returncode == 0:
            return user
    return None


#: Tasks the child runs before the submission's first line (its main thread, and a margin for a library's).
_CHILD_TASKS = 4


def _user_processes(uid: int) -> int:
    """How many tasks ``uid`` runs now, threads included: the kernel's per-user count that RLIMIT_NPROC holds."""
    count = 0
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                if os.stat(f"/proc/{entry}").st_uid == uid:
                    count += len(os.listdir(f"/proc/{entry}/task"))
            except OSError:
                pass
    return count
