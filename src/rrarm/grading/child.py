"""The grader's child process: runs a student's submission and answers calls, nothing more.

Started by :mod:`rrarm.grading.sandbox` as ``python -I child.py`` in an empty
temporary folder, under CPU, memory and file-size limits. It imports neither rrarm nor
anything of the grader's: it receives the submission's source and then, one message at a
time, a function name and the arguments of each call (or the grader's model, to rebind in
place of parts that failed their tests: :mod:`rrarm.grading.reference`); it sends back each call's result (a
nested list of floats, or what went wrong). The grader's reference values and seeds never
reach it. Messages are JSON lines on two pipes of their own (their file descriptors are the
arguments), so whatever the submission prints (on stdout and stderr, a capped file) cannot
be mistaken for an answer.

A closed loop calls the controller thousands of times in sequence, so for it the child
switches to fixed binary frames (:data:`STATE_FRAME` in, :data:`TORQUE_FRAME` out): a JSON
round trip costs several times the controller itself.
"""

import json
import math
import os
import struct
import sys
import traceback

#: One closed-loop request: t [s], q (2) [rad], q' (2) [rad/s]; a NaN t ends the loop.
STATE_FRAME = struct.Struct("<5d")
#: One closed-loop answer: status (0 torque, 1 a JSON answer follows, its length next), u (2) [N m].
TORQUE_FRAME = struct.Struct("<bI2d")

__all__ = ["main"]


def _describe(value):
    """The value as JSON data: a nested list of numbers, or {"type": ...} when it is not numeric."""
    import numpy as np

    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return {"not_numeric": type(value).__name__, "repr": repr(value)[:200]}
    if not np.all(np.isfinite(array)):
        return {"not_finite": array.tolist() if array.size <= 16 else None, "shape": list(array.shape)}
    return {"value": array.tolist(), "shape": list(array.shape)}


def _circle(spec):
    """reference(t) -> (p_d, p_d', p_d'') of a circle, as the exercise defines it."""
    import numpy as np

    cx, cy = spec["center"]
    r, w, phase = spec["radius"], spec["omega"], spec["phase"]

    def reference(t):
        a = w * t + phase
        return (
            np.array([cx + r * math.cos(a), cy + r * math.sin(a)]),
            np.array([-r * w * math.sin(a), r * w * math.cos(a)]),
            np.array([-r * w * w * math.cos(a), -r * w * w * math.sin(a)]),
        )

    return reference


class _Forbidden:
    """What a forbidden package's names are: anything done with them raises, naming the package."""

    def __init__(self, package):
        self._message = f"imports {package}, which this assignment does not allow"

    def __call__(self, *args, **kwargs):
        raise ImportError(self._message)

    def __getattr__(self, name):
        raise ImportError(self._message)


class _ForbiddenFinder:
    """A meta-path finder that imports a forbidden package (or module in it) as a module of _Forbidden names.

    The import itself succeeds, so a file that imports it at the top still loads; each part that uses it
    raises when it does, and costs that part alone.
    """

    def __init__(self, packages):
        self.packages = set(packages)

    def find_spec(self, fullname, path=None, target=None):
        package = fullname.split(".")[0]
        if package not in self.packages:
            return None
        import importlib.util

        return importlib.util.spec_from_loader(fullname, self, is_package=True)

    def create_module(self, spec):
        import types

        package = spec.name.split(".")[0]

        class ForbiddenModule(types.ModuleType):
            def __getattr__(self, name):
                if name.startswith("__"):
                    raise AttributeError(name)
                return _Forbidden(package)

        return ForbiddenModule(spec.name)

    def exec_module(self, module):
        module.__path__ = []


# ----------------------------------------------------------------------------------------------------------
# Confinement: the kernel's own mechanisms, applied to this process before it runs a line of the submission.
# Landlock (Linux >= 5.13) limits the files it may read (the Python installation) and write (its own
# folder), TCP bind and connect (ABI >= 4) and signals to processes outside it (ABI >= 6); a seccomp filter
# refuses socket(), execve() and the calls that reach into other processes. Both are irreversible, need no
# privilege (no_new_privs), and are inherited by anything the submission forks.
# ----------------------------------------------------------------------------------------------------------
_SYS_LANDLOCK_CREATE_RULESET, _SYS_LANDLOCK_ADD_RULE, _SYS_LANDLOCK_RESTRICT_SELF = 444, 445, 446
_PR_SET_NO_NEW_PRIVS, _PR_SET_SECCOMP, _SECCOMP_MODE_FILTER = 38, 22, 2
_FS_EXECUTE, _FS_WRITE_FILE, _FS_READ_FILE, _FS_READ_DIR, _FS_TRUNCATE = 1 << 0, 1 << 1, 1 << 2, 1 << 3, 1 << 14
#: The filesystem rights each Landlock ABI handles (refer from 2, truncate from 3, ioctl on devices from 5).
_FS_RIGHTS = {1: (1 << 13) - 1, 2: (1 << 14) - 1, 3: (1 << 15) - 1, 4: (1 << 15) - 1, 5: (1 << 16) - 1}
_READ = _FS_EXECUTE | _FS_READ_FILE | _FS_READ_DIR
#: errno of a refused socket(): EAFNOSUPPORT, so the part's message can say what was refused.
_NO_NETWORK_ERRNO = 97
_EPERM, _EAGAIN, _ENOSYS = 1, 11, 38
_CLONE_THREAD = 0x00010000
#: clone's flags for a new namespace: mount, cgroup, UTS, IPC, user, PID, network.
_CLONE_NAMESPACES = 0x00020000 | 0x02000000 | 0x04000000 | 0x08000000 | 0x10000000 | 0x20000000 | 0x40000000
_PR_CAPBSET_DROP, _PR_CAP_AMBIENT, _PR_CAP_AMBIENT_CLEAR_ALL = 24, 47, 4
_SYS_CAPSET, _LINUX_CAPABILITY_VERSION_3 = 126, 0x20080522


def _landlock(read_rules, write_paths):
    """Confine file access (and TCP, signals where the ABI has them); returns what it could not do, or "".

    ``read_rules`` are (path, whole) pairs (:func:`_grants`): a whole path may be read beneath, another listed only.
    """
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    abi = libc.syscall(_SYS_LANDLOCK_CREATE_RULESET, None, ctypes.c_size_t(0), ctypes.c_uint32(1))
    if abi < 1:
        return (
            f"this kernel has no Landlock ({os.strerror(ctypes.get_errno())}): files outside the folder stay readable"
        )
    fs = _FS_RIGHTS[min(abi, 5)]

    class Ruleset(ctypes.Structure):
        _fields_ = [("fs", ctypes.c_uint64), ("net", ctypes.c_uint64), ("scoped", ctypes.c_uint64)]

    class PathBeneath(ctypes.Structure):
        _pack_ = 1
        _fields_ = [("allowed", ctypes.c_uint64), ("parent_fd", ctypes.c_int32)]

    # The net and scoped fields exist from ABI 4 and 6: pass the size the kernel knows.
    attr = Ruleset(fs, 3 if abi >= 4 else 0, 3 if abi >= 6 else 0)
    size = 24 if abi >= 6 else 16 if abi >= 4 else 8
    ruleset = libc.syscall(_SYS_LANDLOCK_CREATE_RULESET, ctypes.byref(attr), ctypes.c_size_t(size), ctypes.c_uint32(0))
    if ruleset < 0:
        return f"Landlock refused a ruleset ({os.strerror(ctypes.get_errno())})"
    file_rights = _FS_EXECUTE | _FS_WRITE_FILE | _FS_READ_FILE | (_FS_TRUNCATE if abi >= 3 else 0)
    rules = [(path, _READ if whole else _FS_READ_DIR) for path, whole in read_rules]
    rules += [(path, fs) for path in write_paths]
    for path, rights in rules:
        try:
            fd = os.open(path, os.O_PATH | os.O_CLOEXEC)
        except OSError:
            continue  # a path this machine does not have
        allowed = rights & (fs if os.path.isdir(path) else file_rights)
        rule = PathBeneath(allowed, fd)
        libc.syscall(
            _SYS_LANDLOCK_ADD_RULE, ctypes.c_int(ruleset), ctypes.c_int(1), ctypes.byref(rule), ctypes.c_uint32(0)
        )
        os.close(fd)
    libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0)
    if libc.syscall(_SYS_LANDLOCK_RESTRICT_SELF, ctypes.c_int(ruleset), ctypes.c_uint32(0)) != 0:
        return f"Landlock could not restrict this process ({os.strerror(ctypes.get_errno())})"
    os.close(ruleset)
    return ""


def _seccomp(allow_fork=False):
    """Refuse socket() (EAFNOSUPPORT), execve/execveat, ptrace, process_vm_* and io_uring (EPERM), and without
    ``allow_fork`` a new process (EAGAIN; threads stay allowed); returns "" or why not."""
    import ctypes
    import platform

    if platform.machine() != "x86_64":
        return f"no seccomp filter on {platform.machine()} (written for x86_64): the submission may use the network and start programs"
    ld_w_abs, jeq_k, ret_k = 0x20, 0x15, 0x06  # BPF_LD|BPF_W|BPF_ABS, BPF_JMP|BPF_JEQ|BPF_K, BPF_RET|BPF_K
    jge_k, jset_k = 0x35, 0x45  # BPF_JMP|BPF_JGE|BPF_K, BPF_JMP|BPF_JSET|BPF_K
    allow, errno = 0x7FFF0000, 0x00050000  # SECCOMP_RET_ALLOW, SECCOMP_RET_ERRNO | errno
    # x86_64 system call numbers: socket 41, execve 59, ptrace 101, process_vm_readv/writev 310/311,
    # execveat 322, io_uring_setup 425; what would let a process outlive its grading or reach another's:
    # setsid 112 and setpgid 109 (out of the process group the grader ends), unshare 272 and setns 308 (into
    # namespaces), System V shmget 29, semget 64, msgget 68 and POSIX mq_open 240 (memory and queues that outlive
    # a process, open to a later submission). clone3 435 answers ENOSYS, so the C library falls back to clone
    # 56, whose flags a filter can read: one asking for a new namespace is refused.
    refused = {41: _NO_NETWORK_ERRNO, 59: _EPERM, 101: _EPERM, 310: _EPERM, 311: _EPERM, 322: _EPERM, 425: _EPERM}
    refused.update({112: _EPERM, 109: _EPERM, 272: _EPERM, 308: _EPERM, 29: _EPERM, 64: _EPERM, 68: _EPERM})
    refused.update({240: _EPERM, 435: _ENOSYS})
    if not allow_fork:  # fork 57, vfork 58; clone without CLONE_THREAD below
        refused.update({57: _EAGAIN, 58: _EAGAIN})
    program = [
        (ld_w_abs, 0, 0, 4),
        (jeq_k, 1, 0, 0xC000003E),
        (ret_k, 0, 0, errno | _EPERM),  # another ABI: nothing
        (ld_w_abs, 0, 0, 0),
        (jge_k, 0, 1, 0x40000000),
        (ret_k, 0, 0, errno | _EPERM),
    ]  # x32 calls: nothing
    for number, code in refused.items():
        program += [(jeq_k, 0, 1, number), (ret_k, 0, 0, errno | code)]
    # clone with a namespace flag in its first argument (the low word of args[0], offset 16); without
    # allow_fork, a clone that is not a thread (CLONE_THREAD) too.
    clone = [(ld_w_abs, 0, 0, 16), (jset_k, 0, 1, _CLONE_NAMESPACES), (ret_k, 0, 0, errno | _EPERM)]
    if not allow_fork:
        clone += [(jset_k, 1, 0, _CLONE_THREAD), (ret_k, 0, 0, errno | _EAGAIN)]
    program += [(jeq_k, 0, len(clone), 56), *clone, (ret_k, 0, 0, allow)]

    class Filter(ctypes.Structure):
        _fields_ = [("code", ctypes.c_uint16), ("jt", ctypes.c_uint8), ("jf", ctypes.c_uint8), ("k", ctypes.c_uint32)]

    class Program(ctypes.Structure):
        _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.POINTER(Filter))]

    filters = (Filter * len(program))(*[Filter(*f) for f in program])
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0)
    prog = Program(len(program), filters)
    if libc.prctl(_PR_SET_SECCOMP, _SECCOMP_MODE_FILTER, ctypes.byref(prog), 0, 0) != 0:
        return f"this kernel refused a seccomp filter ({os.strerror(ctypes.get_errno())}): the network and programs stay open"
    return ""


def _forbidden_locations(packages):
    """Where the forbidden packages live: each one's folder or file, its metadata and its import hooks (real paths).

    Found by the import system's own search (an editable install's finder included) without importing them, and
    by name in every folder on the path.
    """
    import importlib.util

    found = set()
    for package in packages:
        try:
            spec = importlib.util.find_spec(package)
        except (ImportError, ValueError):
            spec = None
        if spec is not None:
            found |= {os.path.realpath(p) for p in (spec.submodule_search_locations or [])}
            if spec.origin and os.path.isfile(spec.origin):
                found.add(os.path.realpath(spec.origin))
    names = {p.lower().replace("-", "_") for p in packages}
    for folder in {p for p in sys.path if p and os.path.isdir(p)}:
        try:
            entries = os.listdir(folder)
        except OSError:
            continue
        for entry in entries:
            # rrarm, rrarm.py, rrarm-0.1.0.dist-info, __editable___rrarm_0_1_0_finder.py, __editable__.rrarm-0.1.0.pth
            stem = entry.lower().replace("-", "_").removeprefix("__editable___").removeprefix("__editable__.")
            if any(stem == n or stem.startswith((n + ".", n + "_")) for n in names):
                found.add(os.path.realpath(os.path.join(folder, entry)))
    return found


def _grants(roots, hidden):
    """Landlock read rules for ``roots`` less ``hidden``: (path, whole) pairs, ``whole`` False for a folder that
    may be listed but whose own files and subfolders each have a rule of their own.

    A root holding a hidden path is split along the way to it, so what lies beside a forbidden package (the rest
    of site-packages, of /usr) stays readable and the package itself does not.
    """
    rules, seen = [], set()

    def grant(path):
        # Landlock follows a link to what it names: a link is granted as its target, split the same way
        # (a venv's lib64 -> lib would otherwise open the whole of lib, the forbidden package in it).
        path = os.path.realpath(path)
        if path in hidden or path in seen:
            return
        seen.add(path)
        inside = [h for h in hidden if h.startswith(path.rstrip("/") + "/")]
        if not inside or not os.path.isdir(path):
            rules.append((path, True))
            return
        rules.append((path, False))
        try:
            entries = os.listdir(path)
        except OSError:
            return
        for entry in entries:
            grant(os.path.join(path, entry))

    for root in sorted(roots):
        grant(root)
    return rules


def _drop_capabilities():
    """Drop every capability: the bounding set emptied, the ambient set cleared, the effective, permitted and
    inheritable sets zero; returns "" or why not (the grader started as root keeps none: no reboot, no
    sethostname, no reading past file permissions)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    if os.geteuid() == 0:  # only a process holding CAP_SETPCAP may shrink the bounding set
        for cap in range(64):
            libc.prctl(_PR_CAPBSET_DROP, cap, 0, 0, 0)  # EINVAL past the kernel's last capability: ignored
    libc.prctl(_PR_CAP_AMBIENT, _PR_CAP_AMBIENT_CLEAR_ALL, 0, 0, 0)

    class Header(ctypes.Structure):
        _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]

    class Data(ctypes.Structure):
        _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32), ("inheritable", ctypes.c_uint32)]

    header, data = Header(_LINUX_CAPABILITY_VERSION_3, 0), (Data * 2)()
    if libc.syscall(_SYS_CAPSET, ctypes.byref(header), ctypes.byref(data)) != 0:
        return f"the capabilities could not be dropped ({os.strerror(ctypes.get_errno())})"
    return ""


def _confine(forbidden=(), processes=0):
    """Confine this process; returns the lines saying what this kernel could not do (empty when all held).

    It may read the Python installation less the ``forbidden`` packages (rrarm's own reference and grader among
    them): a filesystem rule, so no import trick, ``exec`` of a file or copy reaches them.
    """
    import site
    import sysconfig

    reads = {
        sys.prefix,
        sys.base_prefix,
        sys.exec_prefix,
        os.path.dirname(os.path.realpath(sys.executable)),
        *sysconfig.get_paths().values(),
        *site.getsitepackages(),
        *(p for p in sys.path if p),
        "/usr",
        "/lib",
        "/lib64",
        "/etc/ld.so.cache",
        "/etc/localtime",
        "/dev/null",
        "/dev/urandom",
    }
    reads = {os.path.realpath(p) for p in reads}
    # Its own folder by "." (its working directory): a path from / may cross folders it cannot enter.
    writes = {".", "/dev/null"}
    rules = _grants(reads, _forbidden_locations(forbidden))
    return [why for why in (_landlock(rules, sorted(writes)), _drop_capabilities(), _seccomp(processes > 0)) if why]


def _refusal(exc):
    """The act a confined process was refused, in words, or None."""
    if isinstance(exc, OSError) and exc.errno == _NO_NETWORK_ERRNO:
        return "network access is not allowed while grading"
    if isinstance(exc, OSError) and exc.errno == _EAGAIN and exc.filename is None:
        return "starting processes is not allowed while grading (the grading file's limits.processes is 0)"
    if isinstance(exc, PermissionError) and exc.errno == _EPERM and exc.filename is not None:
        return f"starting programs is not allowed while grading (it tried {exc.filename})"
    if isinstance(exc, PermissionError) and exc.filename is not None:
        return (
            f"opening {exc.filename} is not allowed while grading (a submission may read the Python installation "
            "and read or write its own folder only)"
        )
    if isinstance(exc, PermissionError) and exc.errno == _EPERM:
        return (
            "acting outside its own process group (signals, tracing, a new session or namespace, System V IPC) "
            "is not allowed while grading"
        )
    return None


def _error_text(exc):
    refusal = _refusal(exc)
    return refusal if refusal else "".join(traceback.format_exception_only(type(exc), exc)).strip()


def _answer(function, args):
    """One call's answer as JSON data: its value, or what it raised."""
    try:
        return _describe(function(*args))
    except SystemExit as exc:
        return {"error": f"called sys.exit({exc.code!r})"}
    except BaseException as exc:  # noqa: BLE001 - whatever the submission raises is its error
        return {"error": _error_text(exc)[:500], **({"refused": True} if _refusal(exc) else {})}


def _closed_loop(function, request, incoming, outgoing):
    """Answer STATE_FRAMEs with TORQUE_FRAMEs until a NaN t: control_torque at fixed params, reference, gains."""
    import numpy as np

    params, kp, kd = request["params"], np.asarray(request["kp"], float), np.asarray(request["kd"], float)
    reference = _circle(request["reference"])
    while True:
        frame = incoming.read(STATE_FRAME.size)
        if len(frame) < STATE_FRAME.size:
            return
        t, q1, q2, qd1, qd2 = STATE_FRAME.unpack(frame)
        if math.isnan(t):
            return
        answer = _answer(function, (t, np.array([q1, q2]), np.array([qd1, qd2]), params, reference, kp, kd))
        value = answer.get("value")
        if value is not None and len(value) == 2 and not isinstance(value[0], list):
            outgoing.write(TORQUE_FRAME.pack(0, 0, float(value[0]), float(value[1])))
        else:
            text = json.dumps(answer).encode()
            outgoing.write(TORQUE_FRAME.pack(1, len(text), 0.0, 0.0) + text)
        outgoing.flush()


def _leave_the_channel(*fds):
    """In a process the submission forks: close the grader's channel, so that only the child itself answers."""
    for fd in fds:
        try:
            os.close(fd)
        except OSError:
            pass


def main():
    incoming = os.fdopen(int(sys.argv[1]), "rb")
    outgoing = os.fdopen(int(sys.argv[2]), "wb")
    # A copy of this process (os.fork in the submission) would read requests and answer them as its own.
    os.register_at_fork(after_in_child=lambda: _leave_the_channel(incoming.fileno(), outgoing.fileno()))

    def send(message):
        outgoing.write((json.dumps(message) + "\n").encode())
        outgoing.flush()

    submission = json.loads(incoming.readline())
    import numpy  # noqa: F401 - loaded before the confinement: its libraries read /proc and /sys once

    unconfined = _confine(submission.get("forbidden", ()), submission.get("processes", 0))
    if submission.get("forbidden"):
        for name in [m for m in sys.modules if m.split(".")[0] in submission["forbidden"]]:
            del sys.modules[name]
        sys.meta_path.insert(0, _ForbiddenFinder(submission["forbidden"]))
    sys.path.insert(0, os.getcwd())  # the student's own helper modules, copied beside it (python -I leaves it out)
    namespace = {"__name__": "submission"}
    skipped = []
    # A .py file is one piece that loads or fails; a notebook's cells run one by one, and one that
    # raises is skipped and reported (a stray last cell must not cost the functions defined before it).
    pieces = [(0, submission["source"])] if "source" in submission else submission["cells"]
    for cell, source in pieces:
        try:
            exec(compile(source, "submission.py" if cell == 0 else f"cell {cell}", "exec"), namespace)
        except SystemExit as exc:
            send({"loaded": False, "error": f"your file called sys.exit({exc.code!r}) while it was loading"})
            return
        except BaseException as exc:  # noqa: BLE001 - whatever the submission raises is its error
            error = _error_text(exc)
            if isinstance(exc, SyntaxError):  # one line, not the caret drawing
                error = f"SyntaxError: {exc.msg} (line {exc.lineno})"
            if cell == 0:
                send({"loaded": False, "error": error})
                return
            first = next((line.strip() for line in source.splitlines() if line.strip()), "")
            skipped.append({"cell": cell, "first_line": first[:80], "error": error[:300]})
    send(
        {
            "loaded": True,
            "names": sorted(k for k, v in namespace.items() if callable(v)),
            "skipped_cells": skipped,
            "unconfined": unconfined,
        }
    )
    import numpy as np

    for line in iter(incoming.readline, b""):
        request = json.loads(line)
        if "substitute" in request:  # the grader's model in place of failed parts, for the controller's grading
            reference = {"__name__": "reference_model"}
            exec(compile(request["substitute"]["source"], "reference_model.py", "exec"), reference)
            namespace.update({name: reference[name] for name in request["substitute"]["parts"]})
            send({"substituted": request["substitute"]["parts"]})
            continue
        function = namespace.get(request["function"])
        if "closed_loop" in request:
            _closed_loop(function, request["closed_loop"], incoming, outgoing)
            continue
        reference = _circle(request["reference"]) if "reference" in request else None
        answers = []
        for args in request["calls"]:
            args = [np.asarray(a, dtype=float) if isinstance(a, list) else a for a in args]
            if reference is not None:  # control_torque(t, q, qd, params, reference, kp, kd)
                t, q, qd, params, kp, kd = args
                args = (t, q, qd, params, reference, kp, kd)
            answers.append(_answer(function, args))
        send({"answers": answers})


if __name__ == "__main__":
    sys.setrecursionlimit(10_000)
    main()
